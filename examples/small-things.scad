// Small objects and small shadows, after the paper's Image 3: a CSG block on a floor, a row of
// tiny spheres and a row of thin poles. At 512x512 with the default camera the spheres are
// 0.3 to 0.8 px across and the poles about 0.3 px wide, and so are their shadows: a ray per
// pixel misses most of them; the beam tracer (issue 5) must find them all.
$fn = 48;

// The floor that catches the shadows.
color([0.85, 0.85, 0.8]) translate([-50, -50, -1]) cube([100, 100, 1]);

// A block with a spherical cavity and a drilled hole.
translate([0, 0, 15]) difference() {
  cube(24, center = true);
  sphere(15);
  rotate([0, 90, 0]) cylinder(r = 4, h = 40, center = true);
}

// Tiny spheres, raised a little so that each casts its own shadow.
for (i = [0 : 19])
  translate([-45 + i * 4.7, -38, 3]) sphere(r = 0.04 + 0.0035 * i, $fn = 12);

// Thin poles.
for (i = [0 : 9])
  translate([-40 + i * 9, 36, 0]) cylinder(r = 0.045, h = 16, $fn = 8);

// A small ball high above the floor, and its small shadow.
translate([30, -18, 22]) sphere(r = 0.15, $fn = 12);
