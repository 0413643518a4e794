// A bearing bracket: an L-shaped base plate with fillet ribs, two pillow blocks with 22 mm
// bearing bores and countersunk screw holes, mirrored.
$fn = 90;
module pillow() {
  difference() {
    union() {
      translate([-18, -8, 0]) cube([36, 16, 20]);
      translate([0, 8, 24]) rotate([90, 0, 0]) cylinder(r = 18, h = 16);
    }
    translate([0, 10, 24]) rotate([90, 0, 0]) cylinder(d = 22, h = 20);
    translate([0, 9, 24]) rotate([90, 0, 0]) cylinder(d = 25, h = 3);
    for (x = [-12, 12]) translate([x, 0, -1]) cylinder(d = 5.5, h = 30);
  }
}
module side() {
  difference() {
    union() {
      translate([0, -30, 0]) cube([80, 60, 6]);
      translate([0, -30, 0]) cube([6, 60, 60]);
      for (y = [-28, 24]) translate([6, y + 4, 6]) rotate([90, 0, 0])
        linear_extrude(height = 4) polygon([[0, 0], [50, 0], [0, 50]]);
    }
    for (y = [-18, 0, 18]) translate([-1, y, 40]) rotate([0, 90, 0]) {
      cylinder(d = 6, h = 10);
      cylinder(d1 = 12, d2 = 6, h = 3);
    }
    for (x = [20, 40, 60], y = [-20, 20]) translate([x, y, -1]) cylinder(d = 4, h = 10);
  }
  translate([50, 0, 6]) pillow();
}
side();
mirror([1, 0, 0]) translate([10, 0, 0]) side();
