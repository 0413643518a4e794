// The edge-dense scene of issue 19: 1,000 small spheres filling the view (a 10 x 10 x 10
// lattice with pseudo-random offsets and radii), as a new user would write it.
function rnd(i, k) = (sin(i * 127.1 + k * 311.7) * 43758.5453) % 1;
for (i = [0 : 999])
  let(x = i % 10, y = floor(i / 10) % 10, z = floor(i / 100),
      j = [rnd(i, 1), rnd(i, 2), rnd(i, 3)])
    translate([x * 10 + 4 * j[0], y * 10 + 4 * j[1], z * 10 + 4 * j[2]])
      color([0.3 + 0.7 * abs(j[0]), 0.3 + 0.7 * abs(j[1]), 0.3 + 0.7 * abs(j[2])])
        sphere(r = 1.5 + 1.5 * abs(rnd(i, 4)), $fn = 24);
