//! The cross-check against an independent renderer and two mesh boolean engines
//! (docs/crosscheck.md): every model of `tests/reference/crosscheck/models.tsv` is rendered here
//! and compared with the committed images that `tests/reference/regenerate` made with the
//! oracles, so these tests need no oracle (only the corpus, for its models); with `SCADBEAM_REQUIRE_ORACLE=1` (CI) a few of those
//! images are also regenerated live and compared with the committed ones, to catch drift.
//!
//! - Geometry: `--facets exact --aa none` against POV-Ray's renders (no antialiasing) of
//!   OpenSCAD 2021.01's `-o x.stl` mesh and of manifold3d's mesh of our `-o x.json`, with our
//!   camera: silhouette IoU (pixel centres, object = alpha above 0) at least [`GEOMETRY_IOU`].
//! - The analytic scene: `--facets smooth --aa beam:16` ([`ANALYTIC_AA`]) against POV-Ray's
//!   render of our `-o x.pov` at full antialiasing (`+A0.0 +AM2 +R5`): silhouette IoU (object =
//!   more than half covered) at least [`ANALYTIC_IOU`], and the mean absolute colour error over
//!   the scheme's background at most [`ANALYTIC_MAE`]. The coverage estimator, sampled edge
//!   pixels and the contrast stop are off here (`--beam-coverage off --beam-samples 0
//!   --beam-refine 0 --beam-contrast 0`), so that both sample on the same lattice; coverage is
//!   checked against
//!   exact areas by `tests/render_beam_coverage.rs` (on the corpus's `functions.scad` it is
//!   nearer the exact areas than either lattice, and moved pixels by up to 0.027 across the
//!   silhouette's half-covered threshold).
//!
//! A failure writes the three panels (ours, theirs, difference) to
//! `target/tmp/crosscheck/<name>.<oracle>.diff.png`. Exceptions, each with its reason, are in
//! [`EXCEPTIONS`].

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::compare::{self, Background};
use common::oracle::say;
use image::RgbaImage;
use scadbeam::render::camera::Projection;
use scadbeam::render::{Antialias, Facets, RenderSettings};
use scadbeam::snapshot::View;

const W: u32 = 320;
const H: u32 = 240;
/// Silhouette IoU against the mesh engines' renders.
const GEOMETRY_IOU: f64 = 0.995;
/// Silhouette IoU against POV-Ray's render of our scene.
const ANALYTIC_IOU: f64 = 0.998;
/// Mean absolute colour error (0..1) against POV-Ray's render of our scene.
const ANALYTIC_MAE: f64 = 2.0 / 255.0;
/// Our antialiasing for the analytic check: the beam tracer down to 1/16 pixel, whose corner
/// lattice is POV-Ray's `+R5` grid (17 × 17 points a pixel, shared along its edges), so that
/// the two pictures sample alike and their difference is the renderers', not the sampling's.
const ANALYTIC_AA: Antialias = Antialias::Beam(16);

/// Models and checks that are known not to meet a threshold, with the reason: (model, check,
/// why), the check being `geometry-iou` or `analytic-iou`. None at present.
const EXCEPTIONS: &[(&str, &str, &str)] = &[];

/// Models whose analytic check is not run, with the reason; their geometry is still checked
/// against both mesh engines. Measured 2026-12-18 (release, 2 threads, 320×240): their
/// `--facets smooth --aa beam:16` render alone takes 26 s to over 2 minutes (twisted extrusions
/// drawn from a finer mesh of up to 10⁶ triangles, long texts), more than the CI budget allows
/// for one check; the beam tracer's cost below the pixel is issue 19. Their analytic
/// references were made (and agreed: IoU 1.00000) when they were added.
const ANALYTIC_SKIPPED: &[(&str, &str)] = &[
    (
        "example020",
        "beam:16 render over 120 s (twisted extrusions, finer meshes)",
    ),
    ("sign", "beam:16 render 83 s (long text)"),
    (
        "example009",
        "beam:16 render 54 s (a twisted DXF extrusion)",
    ),
    ("candleStand", "beam:16 render 46 s"),
    (
        "text_on_cube",
        "beam:16 render 26 s (large glyphs cut into a cube)",
    ),
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn reference_dir() -> PathBuf {
    root().join("tests/reference/crosscheck")
}

struct Model {
    name: String,
    path: PathBuf,
    projection: Projection,
}

/// The models of `models.tsv`; `None` when the corpus is absent (and not required).
fn models() -> Option<Vec<Model>> {
    let text = std::fs::read_to_string(reference_dir().join("models.tsv")).unwrap();
    let corpus = common::corpus_dir()?;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split('\t').collect();
        assert!(cols.len() >= 2, "models.tsv: {line:?}");
        let path = match cols[1].strip_prefix("corpus:") {
            Some(rel) => corpus.join(rel),
            None => root().join(cols[1]),
        };
        let flags: Vec<&str> = cols
            .get(2)
            .map_or(vec![], |f| f.split_whitespace().collect());
        let projection = match flags.as_slice() {
            [] => Projection::Perspective,
            ["--projection", p] => scadbeam::render::camera::parse_projection(p).unwrap(),
            other => panic!("models.tsv: flags this test does not know: {other:?}"),
        };
        out.push(Model {
            name: cols[0].to_string(),
            path,
            projection,
        });
    }
    assert!(out.len() >= 20, "models.tsv lists {} models", out.len());
    Some(out)
}

/// Our render of `m` as `scadbeam -o x.png --imgsize 320,240 --transparent` with these facets
/// and antialiasing (default look, shadows on).
fn ours(m: &Model, facets: Facets, aa: Antialias) -> RgbaImage {
    render_model(m, facets, aa, false)
}

/// [`ours`] without the `%` and `#` overlays: the model alone, as a mesh export holds it (a
/// `#` subtree stays in the model; only its translucent second drawing goes).
fn ours_model_only(m: &Model, facets: Facets, aa: Antialias) -> RgbaImage {
    render_model(m, facets, aa, true)
}

fn render_model(m: &Model, facets: Facets, aa: Antialias, model_only: bool) -> RgbaImage {
    let model = scadbeam::snapshot::Model::from_path(&m.path)
        .unwrap_or_else(|e| panic!("{} loads: {e}", m.path.display()));
    let model = if model_only {
        model.without_overlays()
    } else {
        model
    };
    let mut view = View::default_view(W, H);
    view.spec.projection = m.projection;
    let settings = RenderSettings {
        aa,
        transparent: true,
        // The coverage estimator computes an edge pixel's area instead of sampling it on the
        // corner lattice, so it would not sample as POV-Ray does (docs/beam-tracing.md, "Coverage
        // on simple edges"; tests/render_beam_coverage.rs checks it against exact areas); nor
        // do sampled edge pixels and the contrast stop ("Sampled edge pixels"): the paper's
        // subdivision with corners alone.
        beam_coverage: false,
        beam_samples: 0,
        beam_refine: 0.0,
        beam_contrast: 0.0,
        ..RenderSettings::default()
    };
    let img = model.render(&view, &settings, facets);
    RgbaImage::from_raw(W, H, img.pixels.into_iter().flatten().collect()).unwrap()
}

fn load(path: &Path) -> RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (tests/reference/regenerate makes it)",
                path.display()
            )
        })
        .to_rgba8()
}

/// `img` over the default scheme's background, opaque.
fn over_background(img: &RgbaImage) -> RgbaImage {
    let bg = scadbeam::render::shade::ColorScheme::CORNFIELD
        .background
        .map(|c| c * 255.0);
    let mut out = img.clone();
    for p in out.pixels_mut() {
        let a = f64::from(p.0[3]) / 255.0;
        for (ch, b) in p.0.iter_mut().zip(bg).take(3) {
            *ch = (f64::from(*ch) * a + b * (1.0 - a)).round() as u8;
        }
        p.0[3] = 255;
    }
    out
}

fn excepted(name: &str, check: &str) -> Option<&'static str> {
    EXCEPTIONS
        .iter()
        .find(|(n, c, _)| *n == name && *c == check)
        .map(|e| e.2)
}

fn failure_dir() -> PathBuf {
    root().join("target/tmp/crosscheck")
}

/// Checks every model against the committed images of `oracles` with `check`, which returns
/// a failure message or `None`; collects failures and the figures.
fn check_all(
    what: &str,
    oracles: &[&str],
    facets: Facets,
    aa: Antialias,
    check: impl Fn(&RgbaImage, &RgbaImage) -> (String, Option<String>),
) {
    let Some(models) = models() else { return };
    let mut failures = Vec::new();
    for m in &models {
        let our = ours_model_only(m, facets, aa);
        for oracle in oracles {
            let theirs = load(&reference_dir().join(format!("{}.{oracle}.png", m.name)));
            let (figures, failed) = check(&our, &theirs);
            say(&format!("{what} {:22} {oracle:9} {figures}", m.name));
            let why = excepted(&m.name, what);
            let Some(msg) = failed else {
                if why.is_some() {
                    failures.push(format!("{}: a listed exception that now passes", m.name));
                }
                continue;
            };
            if let Some(why) = why {
                say(&format!("  (known exception: {why})"));
                continue;
            }
            let path = compare::write_failure(
                &failure_dir(),
                &format!("{}.{oracle}", m.name),
                &our,
                &theirs,
            );
            failures.push(format!(
                "{} against {oracle}: {msg}; see {}",
                m.name,
                path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn mesh_engines_agree_with_our_geometry() {
    check_all(
        "geometry-iou",
        &["openscad", "manifold"],
        Facets::Exact,
        Antialias::None,
        |our, theirs| {
            let iou = compare::iou(
                &compare::silhouette(our, Background::Alpha),
                &compare::silhouette(theirs, Background::Alpha),
            );
            let failed = (iou < GEOMETRY_IOU).then(|| format!("IoU {iou:.5} < {GEOMETRY_IOU}"));
            (format!("IoU {iou:.5}"), failed)
        },
    );
}

/// The analytic check's figures: silhouette IoU (more than half covered) and the mean
/// absolute colour error over the background.
fn analytic(our: &RgbaImage, theirs: &RgbaImage) -> (f64, f64) {
    let half = Background::AlphaAtLeast(128);
    let iou = compare::iou(
        &compare::silhouette(our, half),
        &compare::silhouette(theirs, half),
    );
    let stats =
        compare::compare_images(&over_background(our), &over_background(theirs), half).unwrap();
    (iou, stats.mae)
}

#[test]
fn povray_agrees_with_our_analytic_render() {
    let Some(models) = models() else { return };
    let mut failures = Vec::new();
    for m in &models {
        if let Some((_, why)) = ANALYTIC_SKIPPED.iter().find(|(n, _)| *n == m.name) {
            say(&format!("analytic {:22} not run: {why}", m.name));
            continue;
        }
        let our = ours(m, Facets::Smooth, ANALYTIC_AA);
        let theirs = load(&reference_dir().join(format!("{}.povray.png", m.name)));
        let (iou, mae) = analytic(&our, &theirs);
        say(&format!(
            "analytic {:22} IoU {iou:.5} MAE {mae:.6} ({:.3} levels)",
            m.name,
            mae * 255.0
        ));
        let mut msgs = Vec::new();
        if iou < ANALYTIC_IOU {
            match excepted(&m.name, "analytic-iou") {
                Some(why) => say(&format!("  (known exception: {why})")),
                None => msgs.push(format!("IoU {iou:.5} < {ANALYTIC_IOU}")),
            }
        } else {
            assert!(
                excepted(&m.name, "analytic-iou").is_none(),
                "{}: a listed exception that now passes (IoU {iou:.5})",
                m.name
            );
        }
        if mae > ANALYTIC_MAE {
            msgs.push(format!("MAE {mae:.6} > {ANALYTIC_MAE:.6}"));
        }
        if !msgs.is_empty() {
            let path = compare::write_failure(
                &failure_dir(),
                &format!("{}.povray", m.name),
                &our,
                &theirs,
            );
            failures.push(format!(
                "{}: {}; see {}",
                m.name,
                msgs.join(", "),
                path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The checks can fail: another model's reference fails both.
#[test]
fn a_wrong_reference_fails_the_checks() {
    let Some(models) = models() else { return };
    let find = |n: &str| models.iter().find(|m| m.name == n).unwrap();
    let our = ours(find("project-csg"), Facets::Smooth, Antialias::default());
    let theirs = load(&reference_dir().join("project-modules.povray.png"));
    let (iou, mae) = analytic(&our, &theirs);
    assert!(
        iou < ANALYTIC_IOU && mae > ANALYTIC_MAE,
        "IoU {iou}, MAE {mae}"
    );
    let our = ours_model_only(find("project-csg"), Facets::Exact, Antialias::None);
    let theirs = load(&reference_dir().join("CSG.openscad.png"));
    let iou = compare::iou(
        &compare::silhouette(&our, Background::Alpha),
        &compare::silhouette(&theirs, Background::Alpha),
    );
    assert!(iou < GEOMETRY_IOU, "IoU {iou}");
}

/// Whether the oracles of the cross-check run (POV-Ray, OpenSCAD, python3 with manifold3d);
/// without them the live check is skipped, unless `SCADBEAM_REQUIRE_ORACLE=1` makes that a
/// failure.
fn have_crosscheck_oracles() -> bool {
    let runs = |cmd: &str, args: &[&str]| {
        Command::new(cmd)
            .args(args)
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let missing: Vec<&str> = [
        ("povray", runs("povray", &["--version"])),
        ("openscad", runs("openscad", &["--version"])),
        (
            "python3 with manifold3d and numpy",
            runs("python3", &["-c", "import manifold3d, numpy"]),
        ),
    ]
    .into_iter()
    .filter(|(_, ok)| !ok)
    .map(|(n, _)| n)
    .collect();
    if missing.is_empty() {
        return true;
    }
    if common::oracle::env_is("SCADBEAM_REQUIRE_ORACLE", "1") {
        panic!("SCADBEAM_REQUIRE_ORACLE=1 but these are missing: {missing:?}");
    }
    say(&format!("SKIPPED: live cross-check, missing {missing:?}"));
    false
}

/// Regenerates a few references with the oracles and compares them with the committed ones:
/// the same up to the rounding of another machine (IoU at least 0.999, MAE at most 1/255).
#[test]
fn live_oracles_match_the_committed_references() {
    if !have_crosscheck_oracles() || common::corpus_dir().is_none() {
        return;
    }
    let names = ["CSG", "project-csg", "nested-cuts", "polyhedra"];
    let out = root().join("target/tmp/crosscheck-live");
    let st = Command::new(root().join("tests/reference/regenerate"))
        .arg("--out")
        .arg(&out)
        .args(names)
        .env("SCADBEAM", env!("CARGO_BIN_EXE_scadbeam"))
        .status()
        .unwrap();
    assert!(st.success(), "tests/reference/regenerate failed: {st}");
    let mut failures = Vec::new();
    for n in names {
        for oracle in ["povray", "openscad", "manifold"] {
            let file = format!("{n}.{oracle}.png");
            let live = load(&out.join(&file));
            let committed = load(&reference_dir().join(&file));
            let bg = if oracle == "povray" {
                Background::AlphaAtLeast(128)
            } else {
                Background::Alpha
            };
            let iou = compare::iou(
                &compare::silhouette(&live, bg),
                &compare::silhouette(&committed, bg),
            );
            let s =
                compare::compare_images(&over_background(&live), &over_background(&committed), bg)
                    .unwrap();
            say(&format!("live {file:28} IoU {iou:.5} MAE {:.6}", s.mae));
            if iou < 0.999 || s.mae > 1.0 / 255.0 {
                let p = compare::write_failure(
                    &failure_dir(),
                    &format!("live.{n}.{oracle}"),
                    &live,
                    &committed,
                );
                failures.push(format!(
                    "{file}: IoU {iou:.5}, MAE {:.6}; see {}",
                    s.mae,
                    p.display()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The models of the gallery in docs/crosscheck.md.
const GALLERY: &[&str] = &[
    "project-csg",
    "project-modules",
    "project-polyhedron",
    "project-small-things",
    "floor-shadows",
    "nested-cuts",
    "polyhedra",
    "example024",
];
const GALLERY_BEGIN: &str =
    "<!-- gallery:begin (SCADBEAM_GALLERY=1 cargo test --release --test crosscheck gallery) -->";
const GALLERY_END: &str = "<!-- gallery:end -->";

/// `SCADBEAM_GALLERY=1 cargo test --release --test crosscheck gallery` redraws the gallery of
/// docs/crosscheck.md from the committed references: per model one picture of four panels
/// (ours with `--aa beam --facets smooth` | POV-Ray native at +R5 | OpenSCAD's mesh in POV-Ray
/// | the difference of the first two, ×4), all over the scheme's background, and the table of
/// figures between the gallery markers. Without the variable it only checks that the markers
/// and every picture are there.
#[test]
fn gallery() {
    let doc_path = root().join("docs/crosscheck.md");
    let doc = std::fs::read_to_string(&doc_path).unwrap();
    let (Some(a), Some(b)) = (doc.find(GALLERY_BEGIN), doc.find(GALLERY_END)) else {
        panic!("docs/crosscheck.md has no gallery markers");
    };
    let img_dir = root().join("docs/img/crosscheck");
    if !common::oracle::env_is("SCADBEAM_GALLERY", "1") {
        for n in GALLERY {
            let p = img_dir.join(format!("{n}.png"));
            assert!(p.is_file(), "{} is missing", p.display());
            assert!(doc[a..b].contains(&format!("img/crosscheck/{n}.png")));
        }
        return;
    }
    let Some(models) = models() else { return };
    std::fs::create_dir_all(&img_dir).unwrap();
    let mut table = String::from(
        "| model | ours \\| POV-Ray native \\| OpenSCAD mesh \\| difference ×4 | IoU (POV-Ray) | MAE (POV-Ray) | IoU (OpenSCAD mesh, exact facets) |\n|---|---|---|---|---|\n",
    );
    for n in GALLERY {
        let m = models.iter().find(|m| m.name == *n).unwrap();
        let our = ours(m, Facets::Smooth, Antialias::default());
        let pov = load(&reference_dir().join(format!("{n}.povray.png")));
        let mesh = load(&reference_dir().join(format!("{n}.openscad.png")));
        let (iou, mae) = analytic(&our, &pov);
        let exact = ours_model_only(m, Facets::Exact, Antialias::None);
        let miou = compare::iou(
            &compare::silhouette(&exact, Background::Alpha),
            &compare::silhouette(&mesh, Background::Alpha),
        );
        let (o, p, s) = (
            over_background(&our),
            over_background(&pov),
            over_background(&mesh),
        );
        let diff = compare::three_panel(&o, &p);
        let mut pic = RgbaImage::new(4 * W, H);
        image::imageops::replace(&mut pic, &o, 0, 0);
        image::imageops::replace(&mut pic, &p, i64::from(W), 0);
        image::imageops::replace(&mut pic, &s, 2 * i64::from(W), 0);
        let third = image::imageops::crop_imm(&diff, 2 * W, 0, W, H).to_image();
        image::imageops::replace(&mut pic, &third, 3 * i64::from(W), 0);
        let file = format!("{n}.png");
        image::DynamicImage::ImageRgba8(pic)
            .to_rgb8()
            .save(img_dir.join(&file))
            .unwrap();
        table.push_str(&format!(
            "| `{n}` | ![{n}](img/crosscheck/{file}) | {iou:.5} | {:.3}/255 | {miou:.5} |\n",
            mae * 255.0
        ));
    }
    let new = format!("{}{GALLERY_BEGIN}\n\n{table}\n{}", &doc[..a], &doc[b..]);
    std::fs::write(&doc_path, new).unwrap();
}
