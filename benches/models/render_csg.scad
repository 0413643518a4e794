// The renderer benchmark scene (benches/render.rs): 28 primitives under unions, differences and
// intersections; a plate with posts, a hollow dome and holes, rounded cubes, cones.
difference() {
  union() {
    cube([40, 40, 4], center=true);
    for (i = [0:3]) rotate([0, 0, 90*i]) translate([14, 0, 2]) cylinder(r=4, h=12);
    translate([0, 0, 2]) sphere(9);
  }
  for (i = [0:3]) rotate([0, 0, 90*i + 45]) translate([18, 0, -5]) cylinder(r=2, h=10);
  translate([0, 0, 10]) cube(8, center=true);
}
for (i = [0:5]) translate([-25 + 10*i, 28, 0]) intersection() { sphere(5); cube(8, center=true); }
for (i = [0:3]) translate([-15 + 10*i, -28, 0]) cylinder(r1=4, r2=0, h=8);
translate([30, 0, 0]) rotate([20, 30, 0]) cube(6);
