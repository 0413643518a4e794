//! Readers of mesh files for `import()`: STL (ASCII and binary, by OpenSCAD 2021.01's rules in
//! `import_stl.cc`), OFF, OBJ and AMF. Each gives a polygon mesh with points shared between
//! faces (equal coordinates welded), faces counter-clockwise seen from outside as the files
//! store them, or an error in OpenSCAD's words where it has them.

use std::path::Path;

use glam::DVec3;

use crate::mesh::{Mesh, Welder};

/// Why a mesh file gave no mesh.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeshFileError {
    /// The file cannot be read (OpenSCAD warns and imports nothing).
    #[error("Can't open import file '{0}'")]
    Open(String),
    /// The file is not of its kind or is malformed (OpenSCAD's message where it has one).
    #[error("{0}")]
    Malformed(String),
    /// The extension is none of the mesh files read here (OpenSCAD names the file then).
    #[error("unsupported file format")]
    Unsupported,
}

/// Reads the mesh of `path`, its kind given by its lower-cased extension `ext`: `stl`, `off`,
/// `obj` or `amf` (any other is [`MeshFileError::Unsupported`], and the file is not read).
pub fn read(path: &Path, ext: &str) -> Result<Mesh, MeshFileError> {
    let parse: fn(&[u8]) -> Result<Mesh, MeshFileError> = match ext {
        "stl" => stl,
        "off" => |b| off(&String::from_utf8_lossy(b)),
        "obj" => |b| obj(&String::from_utf8_lossy(b)),
        "amf" => |b| amf(&String::from_utf8_lossy(b)),
        _ => return Err(MeshFileError::Unsupported),
    };
    let bytes =
        std::fs::read(path).map_err(|_| MeshFileError::Open(path.display().to_string()))?;
    parse(&bytes)
}

/// STL: binary exactly when the size is `84 + 50 N` for the count N at byte 80 (even when it
/// starts with "solid"), else ASCII when it starts with "solid", else nothing.
pub fn stl(bytes: &[u8]) -> Result<Mesh, MeshFileError> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() as u64 == 84 + 50 * n as u64 {
            let mut w = Welder::default();
            for t in bytes[84..].chunks_exact(50) {
                let f = |o: usize| f32::from_le_bytes([t[o], t[o + 1], t[o + 2], t[o + 3]]) as f64;
                let v = |k: usize| DVec3::new(f(12 + 12 * k), f(16 + 12 * k), f(20 + 12 * k));
                w.face(&[v(0), v(1), v(2)]);
            }
            return Ok(w.mesh());
        }
    }
    if !bytes.starts_with(b"solid") {
        return Ok(Mesh::empty());
    }
    let text = String::from_utf8_lossy(bytes);
    let mut w = Welder::default();
    let mut tri: Vec<DVec3> = Vec::with_capacity(3);
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.contains("solid") || l.contains("facet") || l.contains("endloop") {
            continue;
        }
        if l.contains("outer loop") {
            tri.clear();
            continue;
        }
        let Some(rest) = l.strip_prefix("vertex") else {
            continue;
        };
        let nums: Vec<f64> = rest
            .split_whitespace()
            .map(str::parse::<f64>)
            .collect::<Result<_, _>>()
            .map_err(|_| {
                MeshFileError::Malformed(format!("Can't parse vertex line '{l}' (line {}).", i + 1))
            })?;
        if nums.len() != 3 {
            return Err(MeshFileError::Malformed(format!(
                "Can't parse vertex line '{l}' (line {}).",
                i + 1
            )));
        }
        if tri.len() == 3 {
            return Err(MeshFileError::Malformed(format!(
                "STL line {}, extra vertex line '{l}'.",
                i + 1
            )));
        }
        tri.push(DVec3::new(nums[0], nums[1], nums[2]));
        if tri.len() == 3 {
            w.face(&tri);
        }
    }
    Ok(w.mesh())
}

/// OFF (`OFF`, counts, points, faces as `n i0 .. in-1`; colours after a face are ignored).
pub fn off(text: &str) -> Result<Mesh, MeshFileError> {
    let bad = |what: &str| MeshFileError::Malformed(format!("OFF file: {what}"));
    let mut lines = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty());
    let head = lines.next().ok_or_else(|| bad("empty"))?;
    let mut counts: Vec<&str> = Vec::new();
    let kw = head.split_whitespace().next().unwrap_or("");
    if !kw.ends_with("OFF") {
        return Err(bad("no OFF header"));
    }
    counts.extend(head.split_whitespace().skip(1));
    while counts.len() < 3 {
        let l = lines.next().ok_or_else(|| bad("no counts"))?;
        counts.extend(l.split_whitespace());
    }
    let num = |s: &str| s.parse::<usize>().map_err(|_| bad("bad count"));
    let (np, nf) = (num(counts[0])?, num(counts[1])?);
    let mut pts = Vec::with_capacity(np.min(1 << 24));
    for _ in 0..np {
        let l = lines.next().ok_or_else(|| bad("too few points"))?;
        let v: Vec<f64> = l
            .split_whitespace()
            .take(3)
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|_| bad("bad point"))?;
        if v.len() < 3 {
            return Err(bad("bad point"));
        }
        pts.push(DVec3::new(v[0], v[1], v[2]));
    }
    let mut faces = Vec::with_capacity(nf.min(1 << 24));
    for _ in 0..nf {
        let l = lines.next().ok_or_else(|| bad("too few faces"))?;
        let mut it = l.split_whitespace();
        let n = num(it.next().ok_or_else(|| bad("empty face"))?)?;
        let f: Vec<u32> = it
            .take(n)
            .map(|s| s.parse::<u32>().ok().filter(|&i| (i as usize) < pts.len()))
            .collect::<Option<_>>()
            .ok_or_else(|| bad("bad face index"))?;
        if f.len() != n {
            return Err(bad("short face"));
        }
        if n >= 3 {
            faces.push(f);
        }
    }
    Ok(Mesh { points: pts, faces })
}

/// OBJ: `v x y z` points and `f a b c ...` faces (1-based or negative, `a/t/n` forms), other
/// statements ignored.
pub fn obj(text: &str) -> Result<Mesh, MeshFileError> {
    let bad = |l: usize| MeshFileError::Malformed(format!("OBJ file: bad line {l}"));
    let mut points = Vec::new();
    let mut faces = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut it = line.split('#').next().unwrap_or("").split_whitespace();
        match it.next() {
            Some("v") => {
                let v: Vec<f64> = it
                    .take(3)
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(i + 1))?;
                if v.len() < 3 {
                    return Err(bad(i + 1));
                }
                points.push(DVec3::new(v[0], v[1], v[2]));
            }
            Some("f") => {
                let f: Vec<u32> = it
                    .map(|s| {
                        let k: i64 = s.split('/').next()?.parse().ok()?;
                        let n = points.len() as i64;
                        let k = if k < 0 { n + k } else { k - 1 };
                        (0..n).contains(&k).then_some(k as u32)
                    })
                    .collect::<Option<_>>()
                    .ok_or_else(|| bad(i + 1))?;
                if f.len() >= 3 {
                    faces.push(f);
                }
            }
            _ => {}
        }
    }
    Ok(Mesh { points, faces })
}

/// AMF (uncompressed XML): every object's vertices and its volumes' triangles, units ignored
/// (as 2021.01's reader ignores them).
pub fn amf(text: &str) -> Result<Mesh, MeshFileError> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| MeshFileError::Malformed(format!("AMF file: {e}")))?;
    let mut w = Welder::default();
    let child_num = |n: roxmltree::Node, tag: &str| -> Option<f64> {
        n.children()
            .find(|c| c.has_tag_name(tag))?
            .text()?
            .trim()
            .parse()
            .ok()
    };
    for object in doc.descendants().filter(|n| n.has_tag_name("object")) {
        let verts: Vec<DVec3> = object
            .descendants()
            .filter(|n| n.has_tag_name("coordinates"))
            .map(|c| {
                let g = |t| child_num(c, t).unwrap_or(0.0);
                DVec3::new(g("x"), g("y"), g("z"))
            })
            .collect();
        for t in object.descendants().filter(|n| n.has_tag_name("triangle")) {
            let idx: Option<Vec<DVec3>> = ["v1", "v2", "v3"]
                .iter()
                .map(|v| verts.get(child_num(t, v)? as usize).copied())
                .collect();
            let idx = idx.ok_or_else(|| {
                MeshFileError::Malformed("AMF file: bad triangle index".to_string())
            })?;
            w.face(&idx);
        }
    }
    Ok(w.mesh())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_stl_ascii() -> String {
        let m = crate::mesh::facets::cube_mesh();
        let mut s = String::from("solid t\n");
        for (_, t) in crate::mesh::triangulate(&m) {
            s.push_str(" facet normal 0 0 0\n  outer loop\n");
            for i in t {
                let p = m.points[i as usize];
                s.push_str(&format!("   vertex {} {} {}\n", p.x, p.y, p.z));
            }
            s.push_str("  endloop\n endfacet\n");
        }
        s.push_str("endsolid t\n");
        s
    }

    #[test]
    fn stl_ascii_and_binary_give_the_cube() {
        let a = stl(cube_stl_ascii().as_bytes()).expect("ascii");
        assert_eq!((a.points.len(), a.faces.len()), (8, 12));
        assert!((a.volume() - 1.0).abs() < 1e-12);
        // The same triangles as binary, with a header that starts with "solid".
        let mut b = b"solid but binary".to_vec();
        b.resize(80, 0);
        b.extend(12u32.to_le_bytes());
        for f in &a.faces {
            b.extend([0u8; 12]);
            for &i in f {
                for c in a.points[i as usize].to_array() {
                    b.extend((c as f32).to_le_bytes());
                }
            }
            b.extend([0u8; 2]);
        }
        let m = stl(&b).expect("binary");
        assert_eq!(m, a);
        // Not "solid" and not the binary size: nothing.
        assert!(stl(b" solid x").expect("empty").faces.is_empty());
    }

    #[test]
    fn stl_errors_are_openscads() {
        let four = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid\n";
        assert!(matches!(stl(four.as_bytes()), Err(MeshFileError::Malformed(m)) if m.contains("extra vertex line")));
        let bad = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n";
        assert!(matches!(stl(bad.as_bytes()), Err(MeshFileError::Malformed(m)) if m.contains("Can't parse vertex line")));
    }

    #[test]
    fn off_obj_and_amf_give_a_tetrahedron() {
        let off_text = "OFF\n# a tetrahedron\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
        let m = off(off_text).expect("off");
        assert!((m.volume() - 1.0 / 6.0).abs() < 1e-12);
        let obj_text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1/1 2/2 4/4\nf -4 -1 -2\nf 2 3 4\n";
        let o = obj(obj_text).expect("obj");
        assert!((o.volume() - 1.0 / 6.0).abs() < 1e-12);
        let amf_text = r#"<?xml version="1.0"?><amf><object id="0"><mesh><vertices>
            <vertex><coordinates><x>0</x><y>0</y><z>0</z></coordinates></vertex>
            <vertex><coordinates><x>1</x><y>0</y><z>0</z></coordinates></vertex>
            <vertex><coordinates><x>0</x><y>1</y><z>0</z></coordinates></vertex>
            <vertex><coordinates><x>0</x><y>0</y><z>1</z></coordinates></vertex>
            </vertices><volume>
            <triangle><v1>0</v1><v2>2</v2><v3>1</v3></triangle>
            <triangle><v1>0</v1><v2>1</v2><v3>3</v3></triangle>
            <triangle><v1>0</v1><v2>3</v2><v3>2</v3></triangle>
            <triangle><v1>1</v1><v2>2</v2><v3>3</v3></triangle>
            </volume></mesh></object></amf>"#;
        let a = amf(amf_text).expect("amf");
        assert!((a.volume() - 1.0 / 6.0).abs() < 1e-12);
        assert!(off("OFF\n4 1 0\n0 0 0\n").is_err());
    }
}
