// A perforated mounting plate: a rounded plate, a 12 x 8 grid of $fn = 80 holes with
// counterbores, four corner screw holes and a slot.
$fn = 80;
w = 120; d = 80; t = 4; r = 6;
difference() {
  union() {
    translate([r, r, 0]) cube([w - 2 * r, d - 2 * r, t]);
    translate([r, 0, 0]) cube([w - 2 * r, d, t]);
    translate([0, r, 0]) cube([w, d - 2 * r, t]);
    for (x = [r, w - r], y = [r, d - r]) translate([x, y, 0]) cylinder(r = r, h = t);
  }
  for (i = [0 : 11], j = [0 : 7])
    translate([15 + i * 8, 12 + j * 8, -1]) {
      cylinder(d = 3.4, h = t + 2);
      translate([0, 0, t - 1]) cylinder(d = 6, h = 2);
    }
  for (x = [5, w - 5], y = [5, d - 5]) translate([x, y, -1]) cylinder(d = 4.5, h = t + 2);
  translate([w / 2 - 20, d - 6, -1]) cube([40, 3, t + 2]);
}
