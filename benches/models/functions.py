# The function-heavy evaluation model (functions.scad) transcribed to Python, for scale: CPython 3.11
# is a mature bytecode interpreter; docs/benchmarks.md compares its time with the 10x target.
import random, time, sys
sys.setrecursionlimit(100000)
random.seed(42)
data = [random.uniform(0, 1000) for _ in range(30000)]
def quicksort(v):
    if len(v) <= 1: return v
    pivot = v[len(v) // 2]
    less = [x for x in v if x < pivot]
    equal = [x for x in v if x == pivot]
    greater = [x for x in v if x > pivot]
    return quicksort(less) + equal + quicksort(greater)
def fib(n): return n if n < 2 else fib(n - 1) + fib(n - 2)
t = time.perf_counter(); s = quicksort(data); t1 = time.perf_counter(); f = fib(21); t2 = time.perf_counter()
print(f"quicksort {1000*(t1-t):.1f} ms, fib(21) {1000*(t2-t1):.1f} ms, total {1000*(t2-t):.1f} ms", s[0] <= s[-1], f)
