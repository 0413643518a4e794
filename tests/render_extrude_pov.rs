//! `-o x.pov` of the exact extruded shapes: POV-Ray's `prism` (linear and conic sweeps) and
//! `lathe` (a partial one cut by its wedge) draw the silhouettes our renderer draws. Skipped
//! when `povray` is not installed.

mod common;

use std::process::Command;
use std::sync::Arc;

use glam::DVec2;
use scadbeam::csg::{Aabb, Csg, Extrusion, Primitive, Revolution, Scene};
use scadbeam::geom2d::Region;
use scadbeam::output::pov;
use scadbeam::render::camera::{Camera, CameraSpec, Projection};
use scadbeam::render::extruded::extruded_box;
use scadbeam::render::{Antialias, Facets, Prepared, RenderSettings, render};

fn region(outlines: &[&[(f64, f64)]]) -> Region {
    Region {
        outlines: outlines
            .iter()
            .map(|o| o.iter().map(|&(x, y)| DVec2::new(x, y)).collect())
            .collect(),
    }
}

/// `model`'s leaves (one placeholder cube each, in order) with their primitives replaced.
fn scene_with(model: &str, prims: Vec<Primitive>) -> Scene {
    let mut scene = common::scene(model);
    let mut prims = prims.into_iter();
    fn walk(c: &mut Csg, prims: &mut dyn Iterator<Item = Primitive>) -> Aabb {
        match c {
            Csg::Leaf(l) => {
                l.primitive = prims.next().expect("a primitive per leaf");
                l.bounds = extruded_box(&l.primitive)
                    .unwrap()
                    .transformed(&l.transform);
                l.bounds
            }
            Csg::Union(k, b) | Csg::Difference(k, b) | Csg::Intersection(k, b) => {
                *b = k
                    .iter_mut()
                    .map(|x| walk(x, prims))
                    .fold(Aabb::EMPTY, Aabb::union);
                *b
            }
        }
    }
    walk(scene.root.as_mut().unwrap(), &mut prims);
    scene
}

fn silhouette_iou(name: &str, scene: &Scene) {
    if Command::new("povray").arg("--version").output().is_err() {
        common::oracle::say("SKIPPED: povray not found");
        return;
    }
    let (w, h) = (160u32, 120u32);
    let spec = CameraSpec {
        width: w,
        height: h,
        projection: Projection::Perspective,
        ..CameraSpec::default()
    };
    let cam = Camera::resolve(&spec, Some(scadbeam::csg::preview_bounds(scene)));
    let settings = RenderSettings {
        aa: Antialias::None,
        transparent: true,
        ..RenderSettings::default()
    };
    let prepared = Prepared::new(scene, Facets::Smooth);
    let (ours, _) = render(&prepared, &cam, &settings);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tmp/extrude-pov");
    std::fs::create_dir_all(&dir).unwrap();
    let pov_path = dir.join(format!("{name}.pov"));
    let png_path = dir.join(format!("{name}.povray.png"));
    std::fs::write(
        &pov_path,
        pov::to_pov(scene, &cam, &settings, Facets::Smooth, name),
    )
    .unwrap();
    std::fs::write(
        dir.join(format!("{name}.ours.png")),
        ours.to_png(true).unwrap(),
    )
    .unwrap();
    let status = Command::new("povray")
        .args([
            "-D",
            "+WT2",
            &format!("+W{w}"),
            &format!("+H{h}"),
            "+FN8",
            "+UA",
            "-A",
            "-J",
        ])
        .arg(format!("+I{}", pov_path.display()))
        .arg(format!("+O{}", png_path.display()))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "povray: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let theirs = image::open(&png_path).unwrap().to_rgba8();
    let (mut both, mut either) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let a = ours.get(x, y)[3] > 0;
            let b = theirs.get_pixel(x, y).0[3] > 0;
            both += usize::from(a && b);
            either += usize::from(a || b);
        }
    }
    let iou = both as f64 / either.max(1) as f64;
    common::oracle::say(&format!(
        "{name}: silhouette IoU {iou:.5} over {either} pixels"
    ));
    assert!(either > 500, "{name}: the model shows");
    assert!(iou > 0.99, "{name}: IoU {iou} (see {})", dir.display());
}

#[test]
fn prisms_and_frusta_as_povray_prisms() {
    let outer: &[(f64, f64)] = &[
        (-2.0, -2.0),
        (2.0, -2.0),
        (2.0, 2.0),
        (0.0, 3.0),
        (-2.0, 2.0),
    ];
    let hole: &[(f64, f64)] = &[(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)];
    let model = "rotate([10, 20, 30]) scale([1, 1, 2]) cube(1);\n\
                 translate([6, 0, 0]) scale([1, 1, 3]) cube(1);\n\
                 translate([-6, 0, 0]) scale([1, 1, 3]) cube(1);";
    let prims = vec![
        Primitive::Extrusion(Arc::new(Extrusion::new(
            region(&[outer, hole]),
            DVec2::ONE,
            0.0,
            1,
        ))),
        Primitive::Extrusion(Arc::new(Extrusion::new(
            region(&[outer]),
            DVec2::splat(0.4),
            0.0,
            1,
        ))),
        Primitive::Extrusion(Arc::new(Extrusion::new(
            region(&[outer, hole]),
            DVec2::ZERO,
            0.0,
            1,
        ))),
    ];
    silhouette_iou("prisms", &scene_with(model, prims));
}

#[test]
fn revolutions_as_povray_lathes() {
    let tube: &[(f64, f64)] = &[(1.0, 0.0), (2.0, 0.0), (2.5, 1.0), (1.0, 2.0)];
    let hole: &[(f64, f64)] = &[(1.4, 0.6), (1.4, 1.2), (1.8, 0.8)];
    let model = "rotate([30, 0, 0]) cube(1);\ntranslate([6, 0, 0]) cube(1);";
    let prims = vec![
        Primitive::Revolution(Arc::new(Revolution::new(region(&[tube, hole]), 360.0, 64))),
        Primitive::Revolution(Arc::new(Revolution::new(region(&[tube]), 250.0, 64))),
    ];
    silhouette_iou("lathes", &scene_with(model, prims));
}
