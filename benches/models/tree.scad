// A fractal tree of modules: three branches per level, 8 levels (9,841 branches).
module branch(depth, len) {
  cylinder(h = len, r1 = len / 10, r2 = len / 14);
  if (depth > 0)
    translate([0, 0, len])
      for (a = [0 : 120 : 240])
        rotate([0, 35, a]) branch(depth - 1, len * 0.7);
}
branch(8, 20);
