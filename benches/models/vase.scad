// A turned vase: a smooth profile (a polyline of 120 points) swept a full turn, hollowed by a
// second revolution, on a plinth. For benches/extrude.rs (issue 18).
$fn = 96;
function r(z) = 14 + 6 * sin(z * 4) + 3 * cos(z * 9);
profile = concat([[0, 0]], [for (i = [0:119]) [r(i / 2), i / 2]], [[0, 59.5]]);
inner = concat([[0, 2]], [for (i = [4:119]) [r(i / 2) - 1.5, i / 2]], [[r(59.5) - 1.5, 61], [0, 61]]);
difference() {
  rotate_extrude() polygon(profile);
  rotate_extrude() polygon(inner);
}
translate([0, 0, -3]) rotate_extrude() square([22, 3]);
