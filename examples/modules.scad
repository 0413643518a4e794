// Modules, loops, colours and modifiers: a small rack of coloured pegs.
$fa = 6;
$fs = 0.5;

module peg(h = 10, r = 1.5) {
  cylinder(h = h, r1 = r, r2 = r * 0.6);
  translate([0, 0, h]) sphere(r * 0.6);
}

color("tan") cube([34, 8, 2]);
for (i = [0 : 4]) {
  color([i / 4, 0.3, 1 - i / 4])
    translate([4 + i * 6.5, 4, 2]) peg(h = 6 + i * 2);
}
%translate([0, 12, 0]) cube([34, 1, 12]);
