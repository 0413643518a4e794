// A spiral cup: a union of 480 overlapping rotated cubes stacked into a twisted wall (the
// "union of hundreds of overlapping primitives" idiom), a solid base and a rim torus.
$fn = 64;
R = 30; H = 70; steps = 40; ribs = 12;
union() {
  cylinder(r = R + 2, h = 3);
  for (s = [0 : steps - 1], k = [0 : ribs - 1])
    rotate([0, 0, k * 360 / ribs + s * 3])
      translate([R, 0, 3 + s * H / steps]) rotate([0, 0, 30]) cube([4, 10, H / steps + 1], center = true);
  translate([0, 0, H + 3]) rotate_extrude() translate([R, 0]) circle(r = 3, $fn = 24);
}
