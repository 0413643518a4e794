//! `-o x.pov` and `-o x.json` (src/output): what they say of a small tree, read back.

mod common;

use glam::DVec3;
use scadbeam::csg::{Csg, Scene};
use scadbeam::output::{pov, tree_json};
use scadbeam::render::camera::{Camera, CameraSpec, Projection};
use scadbeam::render::{Facets, Look, RenderSettings};

const MODEL: &str = "
difference() {
  color([0.2, 0.4, 0.6]) cube([4, 5, 6]);
  translate([1, 1, -1]) difference() {
    cylinder(h = 8, r = 1, $fn = 6);
    cylinder(h = 9, r = 0.5, $fn = 30);
  }
}
translate([10, 0, 0]) sphere(2, $fn = 8);
%translate([0, 10, 0]) cube(1);
";

fn camera(scene: &Scene, projection: Projection) -> Camera {
    let spec = CameraSpec {
        width: 64,
        height: 48,
        projection,
        ..CameraSpec::default()
    };
    Camera::resolve(&spec, Some(scadbeam::csg::preview_bounds(scene)))
}

#[test]
fn the_pov_scene_of_a_small_tree() {
    let scene = common::scene(MODEL);
    let cam = camera(&scene, Projection::Perspective);
    let text = pov::to_pov(
        &scene,
        &cam,
        &RenderSettings::default(),
        Facets::Auto,
        "test.scad",
    );
    insta::assert_snapshot!(text);
}

/// The camera lines give POV-Ray the rays of [`Camera::ray`]: direction plus offsets along
/// `right` and `up` at the image's edges.
#[test]
fn the_pov_camera_has_our_rays() {
    for projection in [Projection::Perspective, Projection::Orthogonal] {
        let scene = common::scene(MODEL);
        let cam = camera(&scene, projection);
        let text = pov::to_pov(
            &scene,
            &cam,
            &RenderSettings::default(),
            Facets::Smooth,
            "t",
        );
        let line = text.lines().find(|l| l.starts_with("camera {")).unwrap();
        let vec_after = |key: &str| -> DVec3 {
            let rest = &line[line.find(&format!(" {key} <")).unwrap() + key.len() + 3..];
            let inner = &rest[..rest.find('>').unwrap()];
            let v: Vec<f64> = inner
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            DVec3::new(v[0], v[1], v[2])
        };
        let (loc, dir, right, up) = (
            vec_after("location"),
            vec_after("direction"),
            vec_after("right"),
            vec_after("up"),
        );
        // Pixel (i, j): POV-Ray's ray is dir + ((i+0.5)/W − 0.5)·right + (0.5 − (j+0.5)/H)·up.
        for (i, j) in [(0u32, 0u32), (63, 0), (10, 40), (63, 47)] {
            let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
            let u = px / 64.0 - 0.5;
            let v = 0.5 - py / 48.0;
            let ours = cam.ray(px, py);
            match projection {
                Projection::Perspective => {
                    assert!((loc - ours.origin).length() < 1e-9);
                    let d = dir + right * u + up * v;
                    assert!(
                        (d - ours.dir).length() < 1e-9 * ours.dir.length(),
                        "{d} vs {}",
                        ours.dir
                    );
                }
                Projection::Orthogonal => {
                    let o = loc + right * u + up * v;
                    // The same line, started further back.
                    let back = o - ours.origin;
                    assert!(back.cross(ours.dir).length() < 1e-9 * back.length().max(1.0));
                    assert!(back.dot(ours.dir) < 0.0);
                    assert!((dir.normalize() - ours.dir.normalize()).length() < 1e-12);
                }
            }
        }
        assert!(text.contains(if projection == Projection::Perspective {
            "camera { perspective"
        } else {
            "camera { orthographic"
        }));
    }
}

#[test]
fn pov_lights_follow_the_look_and_the_shadows_flag() {
    let scene = common::scene(MODEL);
    let cam = camera(&scene, Projection::Perspective);
    let lights = |settings: RenderSettings| -> Vec<String> {
        pov::to_pov(&scene, &cam, &settings, Facets::Smooth, "t")
            .lines()
            .filter(|l| l.starts_with("light_source"))
            .map(str::to_string)
            .collect()
    };
    let shaded = lights(RenderSettings::default());
    assert_eq!(shaded.len(), 2);
    assert!(!shaded[0].contains("shadowless") && shaded[1].contains("shadowless"));
    let no_shadows = lights(RenderSettings {
        shadows: false,
        ..RenderSettings::default()
    });
    assert!(no_shadows.iter().all(|l| l.contains("shadowless")));
    let openscad = lights(RenderSettings {
        look: Look::OpenScad,
        ..RenderSettings::default()
    });
    assert_eq!(openscad.len(), 2);
    assert!(openscad.iter().all(|l| l.contains("shadowless")));
}

fn leaves(v: &serde_json::Value, out: &mut Vec<serde_json::Value>) {
    for key in ["union", "difference", "intersection"] {
        if let Some(kids) = v.get(key) {
            for k in kids.as_array().unwrap() {
                leaves(k, out);
            }
            return;
        }
    }
    out.push(v.clone());
}

fn tree_leaves(c: &Csg, out: &mut Vec<scadbeam::csg::Leaf>) {
    match c {
        Csg::Leaf(l) => out.push((**l).clone()),
        Csg::Union(k, _) | Csg::Difference(k, _) | Csg::Intersection(k, _) => {
            k.iter().for_each(|k| tree_leaves(k, out))
        }
    }
}

/// The JSON holds the tree's leaves in order with their matrices, colours, cut flags and
/// closed, outward meshes.
#[test]
fn the_json_tree_holds_every_leaf() {
    let scene = common::scene(MODEL);
    let doc: serde_json::Value = serde_json::from_str(&tree_json::to_json(&scene)).unwrap();
    assert_eq!(doc["format"], "scadbeam-csg-tree");
    assert_eq!(doc["version"], 1);
    assert_eq!(doc["background"].as_array().unwrap().len(), 1);
    let mut js = Vec::new();
    leaves(&doc["root"], &mut js);
    let mut ls = Vec::new();
    tree_leaves(scene.root.as_ref().unwrap(), &mut ls);
    assert_eq!(js.len(), ls.len());
    let cuts: Vec<bool> = js.iter().map(|j| j["cut"].as_bool().unwrap()).collect();
    // cube, the subtracted cylinder, the cylinder subtracted from it (material again), sphere.
    assert_eq!(cuts, [false, true, false, false]);
    for (j, l) in js.iter().zip(&ls) {
        let m: Vec<Vec<f64>> = serde_json::from_value(j["matrix"].clone()).unwrap();
        for (r, row) in m.iter().enumerate() {
            let t = &l.transform;
            assert_eq!(
                row.as_slice(),
                [
                    t.matrix3.x_axis[r],
                    t.matrix3.y_axis[r],
                    t.matrix3.z_axis[r],
                    t.translation[r]
                ]
            );
        }
        let pts: Vec<[f64; 3]> = serde_json::from_value(j["mesh"]["points"].clone()).unwrap();
        let tris: Vec<[usize; 3]> = serde_json::from_value(j["mesh"]["triangles"].clone()).unwrap();
        // Closed: every directed edge has its reverse; outward: positive volume.
        let mut edges = std::collections::HashMap::new();
        let mut volume = 0.0;
        for t in &tris {
            let [a, b, c] = t.map(|i| DVec3::from_array(pts[i]));
            volume += a.dot(b.cross(c)) / 6.0;
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), n) in &edges {
            assert_eq!(edges.get(&(b, a)), Some(n), "edge {a}-{b}");
        }
        assert!(volume > 0.0, "{}: volume {volume}", j["primitive"]);
    }
    assert!((js[0]["color"][2].as_f64().unwrap() - 0.6).abs() < 1e-6);
    assert!(js[1]["color"].is_null());
    // A hexagonal prism: 12 points, 8 faces as 20 triangles.
    assert_eq!(js[1]["fragments"], 6);
    assert_eq!(js[1]["mesh"]["points"].as_array().unwrap().len(), 12);
    assert_eq!(js[1]["mesh"]["triangles"].as_array().unwrap().len(), 20);
}

/// A tree thousands of levels deep is written whole, without overflowing the stack, in time
/// linear in its size (bad input never crashes an output writer).
#[test]
fn deep_trees_are_written_whole() {
    let n = 3000;
    let src = format!(
        "module m(n) {{ if (n > 0) intersection() {{ cube(100, center = true); \
         union() {{ m(n - 1); translate([0.001 * n, 0, 0]) sphere(1); }} }} \
         else color([1, 0, 0, 0.5]) sphere(2); }}\nm({n});\n"
    );
    let scene = common::scene(&src);
    let json = tree_json::to_json(&scene);
    assert_eq!(json.matches("{\"intersection\":[").count(), n);
    assert!(
        json.ends_with("]}\n") || json.ends_with("[]}\n"),
        "{}",
        &json[json.len() - 40..]
    );
    let cam = camera(&scene, Projection::Perspective);
    let pov = pov::to_pov(
        &scene,
        &cam,
        &RenderSettings::default(),
        Facets::Smooth,
        "deep",
    );
    assert_eq!(pov.matches("intersection {").count(), n);
    // The leaf at the bottom is translucent: every union is a merge.
    assert_eq!(pov.matches("merge {").count(), n);
    assert_eq!(pov.matches("union {").count(), 0);
    // Indentation stops growing: no line starts with more than 40 spaces.
    assert!(pov.lines().all(|l| l.len() - l.trim_start().len() <= 40));
}
