//! A small API for snapshot tests of models: load a model from a string or a path, then take
//! what suits `insta::assert_snapshot!` (its echo output, a compact dump of its CSG tree, an
//! ASCII-art mask of its silhouette), or render it and compare the PNG with a reference within
//! a tolerance.
//!
//! ```
//! use scadbeam::snapshot::Model;
//!
//! let model = Model::from_source("echo(len([1, 2, 3])); cube([4, 2, 1]);").unwrap();
//! assert_eq!(model.echo(), "ECHO: 3\n");
//! // The silhouette from above, one character a pixel: `#` model, `.` background.
//! let mask = model.ascii_mask(&scadbeam::snapshot::View::top(12, 6));
//! insta::assert_snapshot!(mask, @r"
//! ............
//! ............
//! ...######...
//! ...######...
//! ............
//! ............
//! ");
//! ```

use std::path::{Path, PathBuf};

use crate::csg::{self, Scene};
use crate::diag::{self, RenderOptions};
use crate::eval;
use crate::pipeline::{Job, Lowered};
use crate::render::camera::{Camera, CameraSpec, CameraView, Projection};
use crate::render::{Antialias, Facets, Image, Look, RenderSettings};

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{0}")]
    Io(String),
    /// A syntax error, drawn as the command line draws it (ASCII, no colour).
    #[error("{0}")]
    Syntax(String),
}

/// A loaded, evaluated model and its normalised CSG tree.
pub struct Model {
    /// The pipeline run up to the CSG tree (its bounds are what the camera frames: the
    /// preview's box of the whole scene, overlays included).
    lowered: Lowered,
}

/// How to look at a model: the camera and the picture's size.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// The camera, as the command line's `--camera`, `--projection` and `--imgsize` give it.
    pub spec: CameraSpec,
}

impl View {
    /// OpenSCAD's default view (`--camera` not given): fitted to the model, perspective.
    pub fn default_view(width: u32, height: u32) -> View {
        View {
            spec: CameraSpec {
                width,
                height,
                ..CameraSpec::default()
            },
        }
    }

    /// Straight down the z axis, orthogonal, fitted to the model (x to the right, y up).
    pub fn top(width: u32, height: u32) -> View {
        View {
            spec: CameraSpec {
                view: CameraView::Gimbal {
                    translate: glam::DVec3::ZERO,
                    rotate: glam::DVec3::ZERO,
                    distance: 1.0,
                },
                viewall: true,
                autocenter: true,
                projection: Projection::Orthogonal,
                width,
                height,
                ..CameraSpec::default()
            },
        }
    }
}

impl Model {
    /// The model of a source text (as a file `model.scad` in a folder that does not exist, so
    /// `include` and `use` find nothing).
    pub fn from_source(src: &str) -> Result<Model, ModelError> {
        Self::from_job(Job::from_source(src))
    }

    /// The model of a file and what it includes or uses.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        Self::from_job(Job::from_path(path))
    }

    fn from_job(job: Job) -> Result<Model, ModelError> {
        let loaded = match job.load() {
            Ok(l) => l,
            Err(eval::LoadError::Io(e)) => return Err(ModelError::Io(e)),
            Err(eval::LoadError::Syntax(d, sources)) => {
                let opts = RenderOptions {
                    color: false,
                    ascii: true,
                };
                return Err(ModelError::Syntax(diag::render(&d, &sources, opts)));
            }
        };
        Ok(Model {
            lowered: loaded.evaluate().lower(),
        })
    }

    /// What `-o x.echo` writes: the `ECHO:`, `WARNING:` and `ERROR:` lines.
    pub fn echo(&self) -> String {
        self.lowered.evaluated().echo()
    }

    /// Whether evaluation stopped at an error (a failed assertion, runaway recursion).
    pub fn aborted(&self) -> bool {
        self.lowered.evaluated().aborted()
    }

    /// The normalised CSG tree.
    pub fn scene(&self) -> &Scene {
        self.lowered.scene()
    }

    /// A compact dump of the normalised CSG tree, one node a line ([`csg::dump`]).
    pub fn csg_tree(&self) -> String {
        csg::dump(self.lowered.scene())
    }

    /// The model without its `%` and `#` overlays, as a mesh export holds it (a `#` subtree
    /// stays in the model; only its translucent second drawing goes). The camera still frames
    /// what the preview frames, overlays included.
    pub fn without_overlays(self) -> Model {
        Model {
            lowered: self.lowered.without_overlays(),
        }
    }

    /// The camera of `view` for this model, as the command line resolves it: the file's
    /// `$vp*` values, framing the preview's box.
    pub fn camera(&self, view: &View) -> Camera {
        self.lowered.camera(&view.spec)
    }

    /// The picture, as `scadbeam -o x.png` draws it with this view and these settings.
    pub fn render(&self, view: &View, settings: &RenderSettings, facets: Facets) -> Image {
        let prepared = self.lowered.prepared(facets);
        crate::render::render(&prepared, &self.camera(view), settings).0
    }

    /// The silhouette as ASCII art, one character a pixel, a line a row: `#` where a ray
    /// through the pixel's centre meets the model (or its `%`/`#` overlays), `.` elsewhere.
    /// Exact primitives (`--facets smooth`), no antialiasing, so small changes of the model
    /// show as changed characters and nothing else does.
    pub fn ascii_mask(&self, view: &View) -> String {
        let settings = RenderSettings {
            aa: Antialias::None,
            look: Look::OpenScad,
            shadows: false,
            transparent: true,
            threads: 1,
            ..RenderSettings::default()
        };
        let img = self.render(view, &settings, Facets::Smooth);
        let mut out = String::with_capacity(((img.width + 1) * img.height) as usize);
        for y in 0..img.height {
            for x in 0..img.width {
                out.push(if img.get(x, y)[3] > 0 { '#' } else { '.' });
            }
            out.push('\n');
        }
        out
    }
}

/// How a picture differs from its reference.
#[derive(Debug, thiserror::Error)]
pub enum PngMismatch {
    /// The reference could not be read (missing or not a PNG).
    #[error("cannot read the reference {path}: {why}")]
    Unreadable {
        /// The reference's path.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The sizes differ.
    #[error("the picture is {actual:?}, the reference {expected:?}")]
    Size {
        /// Ours (width, height).
        actual: (u32, u32),
        /// The reference's.
        expected: (u32, u32),
    },
    /// Too many pixels differ by more than the tolerance.
    #[error(
        "{differing} pixels differ by more than {tolerance} (at most {allowed} may; the largest difference is {worst}); the picture is at {actual}"
    )]
    Pixels {
        /// Pixels with some channel beyond the tolerance.
        differing: usize,
        /// How many may.
        allowed: usize,
        /// The tolerance per channel (0–255).
        tolerance: u8,
        /// The largest channel difference.
        worst: u8,
        /// Where the picture was written to look at.
        actual: PathBuf,
    },
}

/// Compares `img` with the PNG at `reference`: equal when at most `max_share` (0..1) of the
/// pixels have some channel (RGBA) more than `tolerance` (0–255) away. On a mismatch the
/// picture is written beside the reference as `NAME.actual.png`, to look at or to copy over
/// the reference once it is right.
pub fn compare_png(
    img: &Image,
    reference: &Path,
    tolerance: u8,
    max_share: f64,
) -> Result<(), PngMismatch> {
    let unreadable = |why: String| PngMismatch::Unreadable {
        path: reference.to_path_buf(),
        why,
    };
    let bytes = std::fs::read(reference).map_err(|e| unreadable(e.to_string()))?;
    let theirs = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| unreadable(e.to_string()))?
        .to_rgba8();
    if theirs.dimensions() != (img.width, img.height) {
        return Err(PngMismatch::Size {
            actual: (img.width, img.height),
            expected: theirs.dimensions(),
        });
    }
    let mut differing = 0;
    let mut worst = 0u8;
    for (p, q) in img.pixels.iter().zip(theirs.pixels()) {
        let d = (0..4).map(|i| p[i].abs_diff(q.0[i])).max().unwrap_or(0);
        worst = worst.max(d);
        if d > tolerance {
            differing += 1;
        }
    }
    let allowed = (max_share.clamp(0.0, 1.0) * img.pixels.len() as f64) as usize;
    if differing <= allowed {
        return Ok(());
    }
    let stem = reference
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let actual = reference.with_file_name(format!("{stem}.actual.png"));
    if let Ok(png) = img.to_png(true) {
        let _ = crate::output::write_output(&actual, &png);
    }
    Err(PngMismatch::Pixels {
        differing,
        allowed,
        tolerance,
        worst,
        actual,
    })
}
