// A pencil holder: a thick-walled $fn = 100 cup with a ring of slanted slots, a pattern of
// drilled holes around it and three pencil bores in a raised insert.
$fn = 100;
R = 35; H = 90; wall = 3;
difference() {
  union() {
    cylinder(r = R, h = H);
    translate([0, 0, H]) rotate_extrude() translate([R - 1.5, 0]) circle(r = 1.5, $fn = 24);
  }
  translate([0, 0, 3]) cylinder(r = R - wall, h = H);
  for (k = [0 : 5], i = [0 : 17])
    rotate([0, 0, i * 20 + k * 10]) translate([R - wall - 1, 0, 14 + k * 12])
      rotate([0, 90, 0]) cylinder(r = 3, h = wall + 2, $fn = 60);
}
translate([0, 0, 2]) difference() {
  cylinder(r = R - wall, h = 20);
  for (a = [0 : 120 : 240]) rotate([0, 0, a]) translate([15, 0, 2]) cylinder(r = 5, h = 30, $fn = 60);
  translate([0, 0, 2]) cylinder(r = 7, h = 30, $fn = 60);
}
