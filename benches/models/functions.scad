// Function-heavy: recursive quicksort of 30,000 numbers with list comprehensions, and naive
// Fibonacci.
function quicksort(v) = len(v) <= 1 ? v : let(
    pivot = v[floor(len(v) / 2)],
    less = [for (x = v) if (x < pivot) x],
    equal = [for (x = v) if (x == pivot) x],
    greater = [for (x = v) if (x > pivot) x]
  ) concat(quicksort(less), equal, quicksort(greater));
function fib(n) = n < 2 ? n : fib(n - 1) + fib(n - 2);
data = rands(0, 1000, 30000, 42);
sorted = quicksort(data);
echo(first = sorted[0], last = sorted[len(sorted) - 1], n = len(sorted));
echo(fib = fib(21));
