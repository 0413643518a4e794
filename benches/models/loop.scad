// For-loops making 100,000 primitives (OpenSCAD 2021.01 refuses one range of 10,000 or more).
for (i = [0 : 99], j = [0 : 999])
  translate([j, i, 0])
    if ((i + j) % 2 == 0) sphere(0.4); else cube(0.6, center = true);
