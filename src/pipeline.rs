//! The pipeline: the one way the stages are run, for the binary, the snapshot API, the tests
//! and the benchmarks alike.
//!
//! ```text
//! Job ──load──▶ Loaded ──evaluate──▶ Evaluated ──lower──▶ Lowered ──prepare──▶ Ready ──render──▶ Image
//!                                                            └──camera──▶ Camera
//! ```
//!
//! Each stage takes the one before by value and keeps it, so a later stage can still answer for
//! the earlier ones (the program's sources for diagnostics, the evaluation's log, the scene);
//! each records its own time in [`Timings`] and its own diagnostics ([`Loaded::diagnostics`],
//! [`Evaluated::diagnostics`], [`Lowered::diagnostics`], [`Ready::diagnostics`]). Nothing here
//! prints: what a stage says is data ([`crate::diag::Diagnostic`]), and the caller renders it
//! in one place (the binary's `cli/report.rs`, with [`crate::diag::render`]).
//!
//! ```
//! use scadbeam::pipeline::Job;
//! use scadbeam::render::camera::CameraSpec;
//! use scadbeam::render::{Facets, RenderSettings};
//!
//! let lowered = Job::from_source("cube(10);").load().expect("parses").evaluate().lower();
//! let spec = CameraSpec { width: 64, height: 48, ..CameraSpec::default() };
//! let camera = lowered.camera(&spec);
//! let ready = lowered.prepare(Facets::Auto);
//! let (image, stats) = ready.render(&camera, &RenderSettings::default());
//! assert_eq!((image.width, image.height), (64, 48));
//! assert!(stats.primary_rays > 0);
//! assert!(ready.timings().render >= 0.0);
//! ```

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::csg::{self, Aabb, Scene};
use crate::diag::{Diagnostic, FileId, SourceMap};
use crate::eval::{self, LoadError, Program, Specials};
use crate::render::camera::{Camera, CameraSpec, ViewportVars};
use crate::render::{self, Facets, Image, RenderSettings, RenderStats};
use crate::syntax;

/// Where a job's model comes from.
#[derive(Clone, Debug)]
enum Source {
    /// A file on disk.
    Path(PathBuf),
    /// Text, as if it were the file `path` (which need not exist; includes resolve relative
    /// to its folder), shown as `display` in messages.
    Text {
        path: PathBuf,
        display: String,
        text: String,
    },
}

/// A model to run through the stages, and what the command line says about it before any
/// stage runs (`-D` assignments, `$t`, `$preview`).
#[derive(Clone, Debug)]
pub struct Job {
    source: Source,
    defines: Vec<String>,
    specials: Specials,
}

/// Seconds each stage took (0 for stages not run).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Reading and parsing the model and every file it includes or uses.
    pub load: f64,
    /// Evaluating the program to nodes.
    pub eval: f64,
    /// Lowering the nodes to the CSG tree.
    pub lower: f64,
    /// Preparing the tree for tracing (BVHs, leaf bounds).
    pub prepare: f64,
    /// The last render.
    pub render: f64,
}

impl Job {
    /// The model in the file `path`.
    pub fn from_path(path: impl AsRef<Path>) -> Job {
        Job::new(Source::Path(path.as_ref().to_path_buf()))
    }

    /// A model given as text, as if it were a file `model.scad` in a folder that does not
    /// exist (so includes of relative paths find nothing).
    pub fn from_source(text: impl Into<String>) -> Job {
        Job::from_text("/nonexistent/model.scad", "model.scad", text)
    }

    /// A model given as text, as if it were the file `path` (which need not exist: includes
    /// resolve relative to its folder), named `display` in messages.
    pub fn from_text(path: impl AsRef<Path>, display: &str, text: impl Into<String>) -> Job {
        Job::new(Source::Text {
            path: path.as_ref().to_path_buf(),
            display: display.to_string(),
            text: text.into(),
        })
    }

    fn new(source: Source) -> Job {
        Job {
            source,
            defines: Vec::new(),
            specials: Specials::default(),
        }
    }

    /// The command line's `-D name=value` assignments, appended to the main file as OpenSCAD
    /// appends them (they override the file's own, silently). Only for a job from a path.
    pub fn defines(mut self, defines: &[String]) -> Job {
        self.defines = defines.to_vec();
        self
    }

    /// `$t` (the animation time) and `$preview`.
    pub fn specials(mut self, specials: Specials) -> Job {
        self.specials = specials;
        self
    }

    /// The main file alone, parsed (what `-o x.ast` dumps): no include or use is followed.
    pub fn parse(&self) -> Result<Parsed, LoadError> {
        let (path, mut text, latin1) = match &self.source {
            Source::Path(p) => {
                let (text, latin1) = eval::load::read_source(p)?;
                (p.clone(), text, latin1)
            }
            Source::Text { display, text, .. } => (PathBuf::from(display), text.clone(), false),
        };
        if !self.defines.is_empty() {
            eval::append_defines(&mut text, &self.defines);
        }
        let mut sources = SourceMap::new();
        let file = sources.add(path.clone(), text);
        match syntax::parse(sources.text(file), file) {
            Ok(parsed) => Ok(Parsed {
                path,
                latin1,
                sources,
                file,
                parsed,
            }),
            Err(d) => Err(LoadError::Syntax(d, Box::new(sources))),
        }
    }

    /// Stage 1: reads and parses the model and every file it includes or uses.
    pub fn load(&self) -> Result<Loaded, LoadError> {
        let start = Instant::now();
        let mut program = match &self.source {
            Source::Path(p) => Program::load_with_defines(p, &self.defines)?,
            Source::Text {
                path,
                display,
                text,
            } => Program::from_text(path, display, text.clone())?,
        };
        program.specials = self.specials;
        Ok(Loaded {
            program,
            timings: Timings {
                load: start.elapsed().as_secs_f64(),
                ..Timings::default()
            },
        })
    }

    /// All stages, for one picture: load, evaluate, lower, frame with `spec`, prepare with
    /// `facets` and render with `settings`. A model whose evaluation stopped at an error still
    /// renders what it has; [`Evaluated::aborted`] tells.
    ///
    /// ```
    /// use scadbeam::pipeline::Job;
    /// use scadbeam::render::camera::CameraSpec;
    /// use scadbeam::render::{Facets, RenderSettings};
    ///
    /// let spec = CameraSpec { width: 32, height: 24, ..CameraSpec::default() };
    /// let (image, ready) = Job::from_source("sphere(3);")
    ///     .render(&spec, &RenderSettings::default(), Facets::Auto)
    ///     .expect("parses");
    /// assert_eq!((image.width, image.height), (32, 24));
    /// assert_eq!(ready.prepared().leaf_count(), 1);
    /// ```
    pub fn render(
        &self,
        spec: &CameraSpec,
        settings: &RenderSettings,
        facets: Facets,
    ) -> Result<(Image, Ready), LoadError> {
        let lowered = self.load()?.evaluate().lower();
        let camera = lowered.camera(spec);
        let mut ready = lowered.prepare(facets);
        let ((image, _), _) = ready.render_timed(&camera, settings, Render::Plain);
        Ok((image, ready))
    }
}

/// The main file alone, parsed ([`Job::parse`]).
#[derive(Debug)]
pub struct Parsed {
    path: PathBuf,
    latin1: bool,
    sources: SourceMap,
    file: FileId,
    parsed: syntax::Parsed,
}

impl Parsed {
    /// The file's path, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the file is not valid UTF-8 (its invalid bytes are kept as raw bytes).
    pub fn latin1(&self) -> bool {
        self.latin1
    }

    /// The file's text, for rendering diagnostics.
    pub fn sources(&self) -> &SourceMap {
        &self.sources
    }

    /// The syntax tree.
    pub fn ast(&self) -> &syntax::ast::File {
        &self.parsed.ast
    }

    /// The parser's warnings.
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.parsed.warnings
    }

    /// The syntax tree as `-o x.ast` writes it.
    pub fn dump(&self) -> String {
        syntax::dump::dump(&self.parsed.ast, self.sources.text(self.file))
    }
}

/// Stage 1's result: the program, parsed.
#[derive(Debug)]
pub struct Loaded {
    program: Program,
    timings: Timings,
}

impl Loaded {
    /// The program: every file's syntax tree and text.
    pub fn program(&self) -> &Program {
        &self.program
    }

    /// The text of every file loaded, for rendering diagnostics.
    pub fn sources(&self) -> &SourceMap {
        &self.program.sources
    }

    /// The files read (the model first, then what it includes or uses), for a watcher: the
    /// paths the loader resolved them to, canonical for a job from a path.
    pub fn files(&self) -> Vec<PathBuf> {
        self.program.files.iter().map(|f| f.path.clone()).collect()
    }

    /// What loading said: the parser's warnings.
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.program.warnings
    }

    /// The stages' times so far.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Stage 2: runs the program.
    pub fn evaluate(self) -> Evaluated {
        let start = Instant::now();
        let result = eval::evaluate(&self.program);
        let mut timings = self.timings;
        timings.eval = start.elapsed().as_secs_f64();
        Evaluated {
            loaded: self,
            result,
            timings,
        }
    }
}

/// Stage 2's result: the evaluated nodes, the log and the viewport variables.
#[derive(Debug)]
pub struct Evaluated {
    loaded: Loaded,
    result: eval::Evaluated,
    timings: Timings,
}

impl Evaluated {
    /// The program run.
    pub fn program(&self) -> &Program {
        &self.loaded.program
    }

    /// The evaluation's result: nodes, log, viewport.
    pub fn result(&self) -> &eval::Evaluated {
        &self.result
    }

    /// The log as `openscad -o x.echo` writes it (the loader's warnings first): one line
    /// each, each ending in a newline.
    pub fn echo(&self) -> String {
        let mut out = String::new();
        for line in &self.result.log {
            out.push_str(line);
            out.push('\n');
        }
        out
    }

    /// Whether evaluation stopped at an error (a failed assertion, recursion too deep).
    pub fn aborted(&self) -> bool {
        self.result.aborted
    }

    /// The evaluation's located messages (`(index into the log, diagnostic)`).
    pub fn diagnostics(&self) -> &[(usize, Diagnostic)] {
        &self.result.diagnostics
    }

    /// The stages' times so far.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Stage 3: lowers the nodes to the normalised CSG tree.
    pub fn lower(self) -> Lowered {
        let start = Instant::now();
        let fonts = crate::geom2d::text::Fonts::new(&self.loaded.program.fonts);
        let scene = csg::lower_with_fonts(&self.result.top, &fonts);
        let bounds = csg::preview_bounds(&scene);
        let mut timings = self.timings;
        timings.lower = start.elapsed().as_secs_f64();
        Lowered {
            evaluated: self,
            scene,
            bounds,
            timings,
        }
    }
}

/// Stage 3's result: the CSG tree and its preview bounds.
#[derive(Debug)]
pub struct Lowered {
    evaluated: Evaluated,
    scene: Scene,
    bounds: Aabb,
    timings: Timings,
}

impl Lowered {
    /// The evaluation this tree came from.
    pub fn evaluated(&self) -> &Evaluated {
        &self.evaluated
    }

    /// The CSG tree.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The box OpenSCAD's preview frames (model, `#` and `%` parts).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Drops the `%` and `#` overlays (which no mesh export holds), keeping the framing.
    pub fn without_overlays(mut self) -> Lowered {
        self.scene.background.clear();
        self.scene.highlight.clear();
        self
    }

    /// The CSG tree, given up (for callers that prepare or write it themselves).
    pub fn into_scene(self) -> Scene {
        self.scene
    }

    /// What lowering said (at the node that said it).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.scene.warnings
    }

    /// The stages' times so far.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// The camera `spec` gives for this model: the model's `$vpt`/`$vpr`/`$vpd`/`$vpf` where
    /// `spec` sets no view, fitted to the preview bounds where it asks.
    pub fn camera(&self, spec: &CameraSpec) -> Camera {
        let mut spec = *spec;
        spec.vars = ViewportVars::of(&self.evaluated.result.viewport);
        Camera::resolve(&spec, Some(self.bounds))
    }

    /// Stage 4 without giving up the tree: the prepared scene alone, for callers that render
    /// one tree in several ways (the snapshot API).
    pub fn prepared(&self, facets: Facets) -> render::Prepared {
        render::Prepared::new(&self.scene, facets)
    }

    /// Stage 4: prepares the tree for tracing, round primitives drawn as `facets` says.
    pub fn prepare(self, facets: Facets) -> Ready {
        let start = Instant::now();
        let prepared = render::Prepared::new(&self.scene, facets);
        let mut timings = self.timings;
        timings.prepare = start.elapsed().as_secs_f64();
        Ready {
            lowered: self,
            prepared,
            timings,
        }
    }
}

/// How [`Ready::render_timed`] renders.
#[derive(Clone, Copy)]
pub enum Render<'a> {
    /// The picture alone.
    Plain,
    /// Reporting `(tiles done, tiles)` as tiles finish.
    Progress(&'a (dyn Fn(usize, usize) + Sync)),
    /// With the beam tracer's region tree drawn over the picture (`--debug-subdivision`).
    Subdivision,
}

/// Stage 4's result: the scene ready to render, any number of times.
pub struct Ready {
    lowered: Lowered,
    prepared: render::Prepared,
    timings: Timings,
}

impl Ready {
    /// The tree and what came before it.
    pub fn lowered(&self) -> &Lowered {
        &self.lowered
    }

    /// The prepared scene.
    pub fn prepared(&self) -> &render::Prepared {
        &self.prepared
    }

    /// What preparing said (at the leaf that said it).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        self.prepared.warnings()
    }

    /// The stages' times so far (`render`: the last [`Ready::render_timed`]).
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Stage 5: renders a picture.
    pub fn render(&self, camera: &Camera, settings: &RenderSettings) -> (Image, RenderStats) {
        render::render(&self.prepared, camera, settings)
    }

    /// Stage 5, timed (into [`Ready::timings`]) and in one of the [`Render`] ways; the region
    /// picture is `Some` only for [`Render::Subdivision`] under the beam tracer.
    pub fn render_timed(
        &mut self,
        camera: &Camera,
        settings: &RenderSettings,
        how: Render<'_>,
    ) -> ((Image, RenderStats), Option<Image>) {
        let start = Instant::now();
        let out = match how {
            Render::Plain => (render::render(&self.prepared, camera, settings), None),
            Render::Progress(p) => (
                render::render_with_progress(&self.prepared, camera, settings, p),
                None,
            ),
            Render::Subdivision => {
                let (i, s, d) =
                    render::raster::render_with_subdivision(&self.prepared, camera, settings);
                ((i, s), d)
            }
        };
        self.timings.render = start.elapsed().as_secs_f64();
        out
    }
}
