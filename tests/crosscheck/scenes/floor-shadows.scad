// Cross-check scene: a floor with objects standing on it and above it, so that the key light's
// shadows fall on the floor and on each other.
$fn = 36;
translate([-30, -30, -1]) cube([60, 60, 1]);
translate([-10, 0, 10]) sphere(6);
translate([12, -6, 0]) cylinder(h = 18, r = 1.5);
translate([6, 10, 0]) cube([8, 8, 8]);
translate([6, 10, 8]) rotate([0, 0, 45]) cylinder(h = 6, r1 = 5, r2 = 0);
