// A ball maze: a box with a floor, walls from a grid and rows of cylindrical holes
// (written the way printable models are: for loops, $fn = 60 holes, a hollowed box).
$fn = 60;
cell = 12; n = 7; wall = 2; h = 10;
walls = [[0,1],[1,3],[2,0],[2,4],[3,2],[4,1],[4,5],[5,3],[6,0],[1,5],[3,6],[5,6]];
difference() {
  union() {
    difference() {
      cube([n * cell + wall, n * cell + wall, h + 3]);
      translate([wall, wall, 3]) cube([n * cell - wall, n * cell - wall, h + 1]);
    }
    for (w = walls)
      translate([w[0] * cell + wall, w[1] * cell, 0]) cube([wall, cell + wall, h + 3]);
    for (i = [1 : n - 1], j = [1 : 2 : n - 1])
      translate([i * cell, j * cell, 0]) cylinder(r = 1.6, h = h + 3);
  }
  // Ball traps: rows of holes through the floor.
  for (i = [0 : n - 1], j = [0 : 2 : n - 1])
    translate([i * cell + cell / 2 + wall / 2, j * cell + cell / 2 + wall / 2, -1])
      cylinder(r = 3.2, h = 5);
  // Start and finish openings.
  translate([-1, cell / 2, 5]) rotate([0, 90, 0]) cylinder(r = 4, h = wall + 2);
  translate([n * cell - 1, n * cell - cell / 2, 5]) rotate([0, 90, 0]) cylinder(r = 4, h = wall + 2);
}
