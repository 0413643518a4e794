// The classic CSG example: a cube with a sphere cut away and three cylinders drilled through.
$fn = 48;

module drill(h = 30, r = 2.2) {
  cylinder(h = h, r = r, center = true);
}

difference() {
  intersection() {
    cube(15, center = true);
    sphere(10);
  }
  drill();
  rotate([90, 0, 0]) drill();
  rotate([0, 90, 0]) drill();
}
