// Cross-check scene: nested differences (a cut inside a cut is material again), a cone with
// an apex, a frustum, colours on material and on cut walls, and a shear. Rendered
// orthographically (see tests/reference/crosscheck/models.tsv).
$fn = 40;
difference() {
  color("SteelBlue") cube([40, 30, 12], center = true);
  translate([-8, 0, 0]) difference() {
    cylinder(h = 20, r = 10, center = true);
    color("Tomato") cylinder(h = 30, r = 4, center = true);
  }
  translate([12, 0, 6]) sphere(7);
}
translate([0, 0, 6]) cylinder(h = 16, r1 = 5, r2 = 0);
translate([14, -10, 6]) cylinder(h = 8, r1 = 4, r2 = 2);
multmatrix([[1, 0.4, 0, -18], [0, 1, 0, -10], [0, 0, 1, 6], [0, 0, 0, 1]]) cube([6, 6, 10]);
