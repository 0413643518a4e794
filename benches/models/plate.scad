// A name plate: a rounded outline with holes and a gear, extruded, with raised letters of
// 2D shapes (no font needed). For benches/extrude.rs (issue 18).
$fn = 64;
module gear(n, r) {
  difference() {
    union() {
      circle(r);
      for (i = [0:n-1]) rotate(360 * i / n) translate([r, 0]) square([3, 2.5], center = true);
    }
    circle(r / 3);
  }
}
linear_extrude(4) difference() {
  offset(r = 4) square([80, 40]);
  for (x = [5, 75], y = [5, 35]) translate([x, y]) circle(2.5);
  translate([60, 20]) gear(24, 12);
}
translate([0, 0, 4]) linear_extrude(2, scale = 0.96) for (i = [0:5])
  translate([8 + 8 * i, 12]) difference() {
    square([6, 16]);
    translate([1.5, 1.5]) square([3, 13 - 2 * i]);
  }
translate([100, 20, 0]) linear_extrude(height = 30, twist = 120, scale = 0.5) gear(12, 8);
