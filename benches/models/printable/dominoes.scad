// A box of dominoes: 28 tiles in a grid, each with its pips drilled as spheres and a
// centre groove ($fn = 50 pips).
$fn = 50;
pips = [[], [[0, 0]], [[-1, -1], [1, 1]], [[-1, -1], [0, 0], [1, 1]],
        [[-1, -1], [-1, 1], [1, -1], [1, 1]], [[-1, -1], [-1, 1], [0, 0], [1, -1], [1, 1]],
        [[-1, -1], [-1, 0], [-1, 1], [1, -1], [1, 0], [1, 1]]];
module half(n) {
  for (p = pips[n]) translate([p[0] * 3.5, p[1] * 3.5, 3.2]) sphere(r = 1.2);
}
module domino(a, b) {
  difference() {
    translate([-6, -12, 0]) cube([12, 24, 4]);
    translate([0, -6, 0]) half(a);
    translate([0, 6, 0]) half(b);
    translate([-5, -0.3, 3.7]) cube([10, 0.6, 1]);
  }
}
k = 0;
for (a = [0 : 6], b = [a : 6]) {
  idx = a * 7 - a * (a - 1) / 2 + (b - a);
  translate([(idx % 7) * 15, floor(idx / 7) * 27, 0]) domino(a, b);
}
