//! `surface()`: a height map from a `.dat` text file or a PNG image, meshed as OpenSCAD
//! 2021.01 meshes it (`surface.cc`): each grid cell as four triangles fanned about its centre
//! (at the mean of its corners), walls down to a base, and one bottom polygon.

use glam::DVec3;

use super::{Mesh, Welder};

/// The PNG signature: a file starting with it is an image, any other a `.dat` text.
const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

/// The most grid points a height map may have (a 4096 × 4096 image): over it, nothing is
/// meshed and [`heights`] says why.
pub const MAX_POINTS: usize = 1 << 24;

/// A grid of heights: `z[row][col]`, row 0 at y = 0.
pub struct Heights {
    /// The rows, each `cols` long.
    pub z: Vec<Vec<f64>>,
}

/// Reads a height map (`invert` applies to images only, as in 2021.01), with the warning
/// OpenSCAD gives for an illegal value in a text file (reading stops there).
pub fn heights(
    bytes: &[u8],
    invert: bool,
    name: &str,
) -> Result<(Heights, Option<String>), String> {
    if bytes.starts_with(PNG_SIGNATURE) {
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
            .map_err(|e| format!("surface(): can't read the PNG file '{name}': {e}"))?
            .to_rgba8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        if w.saturating_mul(h) > MAX_POINTS {
            return Err(format!(
                "surface(): '{name}' has {w}×{h} points, over the limit of {MAX_POINTS}"
            ));
        }
        // Row 0 of the image (its top) is the largest y.
        let z = (0..h)
            .map(|r| {
                (0..w)
                    .map(|c| {
                        let p = img.get_pixel(c as u32, (h - 1 - r) as u32);
                        let lum =
                            0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
                        // 2021.01 inverts with `1 - lum` on 0..255 luminance (a bug it has).
                        let v = if invert { 1.0 - lum } else { lum };
                        100.0 / 255.0 * v
                    })
                    .collect()
            })
            .collect();
        return Ok((Heights { z }, None));
    }
    let text = String::from_utf8_lossy(bytes);
    let mut z: Vec<Vec<f64>> = Vec::new();
    let mut warning = None;
    let mut count = 0usize;
    'lines: for line in text.lines() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let mut row = Vec::new();
        for tok in l.split([' ', '\t']).filter(|t| !t.is_empty()) {
            match tok.parse::<f64>() {
                Ok(v) => row.push(v),
                Err(_) => {
                    warning = Some(format!("Illegal value in '{name}': {tok}"));
                    if !row.is_empty() {
                        z.push(row);
                    }
                    break 'lines;
                }
            }
        }
        count += row.len();
        if count > MAX_POINTS {
            return Err(format!(
                "surface(): '{name}' has over {MAX_POINTS} points, the limit"
            ));
        }
        z.push(row);
    }
    // Ragged rows are padded with 0.
    let cols = z.iter().map(Vec::len).max().unwrap_or(0);
    for r in &mut z {
        r.resize(cols, 0.0);
    }
    Ok((Heights { z }, warning))
}

/// The solid of a height map: x = column, y = row (centred on the origin with `center`), the
/// base at `min(0, lowest − 1)`. Fewer than two rows or columns: nothing.
pub fn mesh(h: &Heights, center: bool) -> Option<Mesh> {
    let rows = h.z.len();
    let cols = h.z.first().map_or(0, Vec::len);
    if rows < 2 || cols < 2 {
        return None;
    }
    let lowest = h.z.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    let base = (lowest - 1.0).min(0.0);
    let (ox, oy) = if center {
        (-(cols as f64 - 1.0) / 2.0, -(rows as f64 - 1.0) / 2.0)
    } else {
        (0.0, 0.0)
    };
    let at = |r: usize, c: usize| DVec3::new(ox + c as f64, oy + r as f64, h.z[r][c]);
    let mut w = Welder::default();
    for r in 0..rows - 1 {
        for c in 0..cols - 1 {
            let (a, b, cc, d) = (at(r, c), at(r, c + 1), at(r + 1, c + 1), at(r + 1, c));
            let m = DVec3::new(
                ox + c as f64 + 0.5,
                oy + r as f64 + 0.5,
                (a.z + b.z + cc.z + d.z) / 4.0,
            );
            // Counter-clockwise seen from above.
            w.face(&[a, b, m]);
            w.face(&[b, cc, m]);
            w.face(&[cc, d, m]);
            w.face(&[d, a, m]);
        }
    }
    // The boundary, counter-clockwise seen from above: along y = 0, x = max, y = max, x = 0.
    let mut ring: Vec<(usize, usize)> = (0..cols).map(|c| (0, c)).collect();
    ring.extend((1..rows).map(|r| (r, cols - 1)));
    ring.extend((0..cols - 1).rev().map(|c| (rows - 1, c)));
    ring.extend((1..rows - 1).rev().map(|r| (r, 0)));
    let down = |p: DVec3| DVec3::new(p.x, p.y, base);
    for k in 0..ring.len() {
        let (p, q) = (at(ring[k].0, ring[k].1), {
            let n = ring[(k + 1) % ring.len()];
            at(n.0, n.1)
        });
        w.face(&[q, p, down(p), down(q)]);
    }
    let bottom: Vec<DVec3> = ring.iter().rev().map(|&(r, c)| down(at(r, c))).collect();
    w.face(&bottom);
    Some(w.mesh())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_map_is_a_box() {
        // 3 × 2 points, all at height 5: a 2 × 1 box from the base 0 to 5.
        let (h, warn) = heights(b"# a comment\n5 5 5\n\n5 5 5\n", false, "x.dat").expect("read");
        assert!(warn.is_none());
        let m = mesh(&h, false).expect("a solid");
        assert!((m.volume() - 10.0).abs() < 1e-12, "{}", m.volume());
        assert_eq!(m.bounds(), Some((DVec3::ZERO, DVec3::new(2.0, 1.0, 5.0))));
        // Centred, and the base one below a negative lowest point.
        let (h, _) = heights(b"-2 -2\n-2 -2\n", false, "x.dat").expect("read");
        let m = mesh(&h, true).expect("a solid");
        assert_eq!(
            m.bounds(),
            Some((DVec3::new(-0.5, -0.5, -3.0), DVec3::new(0.5, 0.5, -2.0)))
        );
        assert!((m.volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn illegal_values_stop_reading() {
        let (h, warn) = heights(b"1 2\n3 x 4\n5 6\n", false, "x.dat").expect("read");
        assert_eq!(warn.as_deref(), Some("Illegal value in 'x.dat': x"));
        assert_eq!(h.z, vec![vec![1.0, 2.0], vec![3.0, 0.0]]);
    }
}
