// A (3, 2) torus knot drawn the way such models are: a for loop of 720 overlapping spheres
// along the curve ($fn = 16), unioned, on a drilled stand.
$fn = 16;
function knot(t) = let(p = 2, q = 3, r = 20 + 8 * cos(q * t))
  [r * cos(p * t), r * sin(p * t), 8 * sin(q * t)];
union() {
  for (i = [0 : 719]) translate(knot(i / 2) + [0, 0, 24]) sphere(r = 4);
  difference() {
    cylinder(r = 22, h = 6, $fn = 80);
    for (a = [0 : 30 : 330]) rotate([0, 0, a]) translate([16, 0, -1]) cylinder(r = 2, h = 8, $fn = 40);
  }
  cylinder(r = 3, h = 16, $fn = 40);
}
