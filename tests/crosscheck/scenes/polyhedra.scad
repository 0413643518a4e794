// Cross-check scene: a non-convex polyhedron (an L-shaped prism with a concave top face), a
// convex one, both under a rotation and scale, unioned and cut.
module l_prism(h) {
  pts = [[0, 0], [20, 0], [20, 6], [6, 6], [6, 16], [0, 16]];
  n = len(pts);
  polyhedron(
    points = concat([for (p = pts) [p[0], p[1], 0]], [for (p = pts) [p[0], p[1], h]]),
    faces = concat(
      [[for (i = [0:n - 1]) i]],
      [[for (i = [n - 1:-1:0]) i + n]],
      [for (i = [0:n - 1]) [i, i + n, (i + 1) % n + n, (i + 1) % n]]));
}
difference() {
  union() {
    rotate([0, 0, 20]) l_prism(8);
    translate([18, 10, 0]) scale([1, 1.5, 1])
      polyhedron(points = [[0, 0, 0], [10, 0, 0], [5, 8, 0], [5, 3, 12]],
                 faces = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]]);
  }
  translate([4, 8, 4]) rotate([0, 90, 0]) cylinder(h = 40, r = 2, center = true, $fn = 24);
}
