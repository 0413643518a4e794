//! The command line's flags (clap), and what they say checked before any work is done.

use std::path::PathBuf;

use clap::Parser;

use super::show::{term_protocol, terminal_cells};

/// The output formats, as `--help` and the unknown-format error list them.
pub const FORMATS: &str = "ast, csg, echo, json, png, pov";

#[derive(Parser, Debug, Clone)]
#[command(
    name = "scadbeam",
    version,
    about = "Render OpenSCAD models from their CSG tree",
    // One usage line for every error: clap's own would name the flag it suggests for a
    // misspelt one (`Usage: scadbeam --look <LOOK> <MODEL>` for `--foo`).
    override_usage = "scadbeam [OPTIONS] <MODEL> [-o <OUTPUT>]"
)]
pub struct Cli {
    /// The model to read (`.scad`).
    pub model: PathBuf,
    /// The output file; the format comes from its extension. `-` writes to stdout. Optional
    /// with `--term`.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// The output format, overriding the extension (needed with `-o -`): ast, csg, echo, json,
    /// png or pov.
    #[arg(long = "export-format")]
    pub export_format: Option<String>,
    /// Print nothing but errors.
    #[arg(short = 'q', long = "quiet")]
    pub quiet: bool,
    /// Set a top-level variable, as OpenSCAD's `-D name=value`: the value is an OpenSCAD
    /// expression, and the assignment is appended to the model, so it overrides the model's own
    /// (silently). May be repeated.
    #[arg(short = 'D', value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub defines: Vec<String>,
    /// Accepted as OpenSCAD's `--preview[=MODE]` is: a preview is what scadbeam always draws.
    #[arg(long, num_args = 0..=1, default_missing_value = "opencsg", value_name = "MODE")]
    pub preview: Option<String>,
    /// As OpenSCAD's `--render[=MODE]`: `$preview` is false. (The picture is still drawn from the
    /// CSG tree, in the preview's colours.)
    #[arg(long, num_args = 0..=1, default_missing_value = "cgal", value_name = "MODE")]
    pub render: Option<String>,
    /// Fail on warnings: a run that warns writes nothing and exits 1. (OpenSCAD 2021.01 stops
    /// evaluating at the first warning, writes what it has and exits 0.)
    #[arg(long)]
    pub hardwarnings: bool,
    /// Write N frames with `$t` = 0, 1/N, ... (N-1)/N, named as OpenSCAD names them:
    /// `-o x.png` gives `x00000.png`, `x00001.png`, ... (`.echo` is one file, as in OpenSCAD:
    /// each frame replaces it).
    #[arg(long, value_name = "N")]
    pub animate: Option<u32>,
    /// Render again whenever the model or a file it includes or uses changes (until Ctrl-C):
    /// diagnostics and the time of each run on stderr; a model with errors leaves the last
    /// good output in place. With `--term`, a live preview.
    #[arg(long)]
    pub watch: bool,
    /// `$t` of this run (set by `--animate`).
    #[arg(skip)]
    pub time: f64,
    /// Whether this is the process's only run (not a frame of `--animate` nor a run of
    /// `--watch`): then its large values are left for the process's exit to free.
    #[arg(skip)]
    pub only_run: bool,
    /// PNG: the camera, as OpenSCAD's: `tx,ty,tz,rx,ry,rz,dist` (gimbal) or
    /// `ex,ey,ez,cx,cy,cz` (eye and centre). Without it the view is fitted to the model.
    #[arg(long, allow_hyphen_values = true, value_name = "NUMBERS")]
    pub camera: Option<String>,
    /// PNG: fit the distance to the model's bounding box (implied without `--camera`).
    #[arg(long)]
    pub viewall: bool,
    /// PNG: look at the centre of the model's bounding box (implied without `--camera`; only
    /// together with viewall, as in OpenSCAD 2021.01).
    #[arg(long)]
    pub autocenter: bool,
    /// PNG: the image size in pixels (default 512,512; with `--term` alone, the terminal's
    /// width).
    #[arg(long, value_name = "W,H")]
    pub imgsize: Option<String>,
    /// Show the picture in the terminal: `auto` (the default: kitty graphics, iTerm2 images or
    /// sixel where the terminal has them, truecolor half-blocks otherwise and under tmux),
    /// `kitty`, `iterm`, `sixel` or `blocks`.
    #[arg(long, num_args = 0..=1, default_missing_value = "auto", value_name = "PROTOCOL")]
    pub term: Option<String>,
    /// PNG: `p` (perspective, the default) or `o` (orthogonal).
    #[arg(long, value_name = "o|p", default_value = "p")]
    pub projection: String,
    /// PNG: `default` (key light, shadows, soft ambient) or `openscad` (OpenSCAD's preview
    /// lighting, no shadows).
    #[arg(long, value_name = "LOOK", default_value = "default")]
    pub look: String,
    /// PNG: antialiasing: `beam` (the beam tracer, regions split down to 1/8 pixel), `beam:D`
    /// (down to 1/D pixel, D = 1, 2, 4, 8 or 16), `none` (one ray per pixel centre) or `ss:N`
    /// (N×N stratified samples).
    #[arg(long, value_name = "MODE", default_value = "beam")]
    pub aa: String,
    /// PNG, `--aa beam`: also write the region tree over the image (4× larger) to this PNG,
    /// each split region outlined by why it was split: red an edge, green a small object,
    /// blue a shadow.
    #[arg(long = "debug-subdivision", value_name = "FILE.png")]
    pub debug_subdivision: Option<PathBuf>,
    /// PNG, `--aa beam`: drop candidates hidden behind an opaque face (`on`, the default) or
    /// keep them (`off`, to measure what it saves).
    #[arg(long = "beam-occlusion", value_name = "on|off", default_value = "on")]
    pub beam_occlusion: String,
    /// PNG, `--aa beam`: colour pixels that show one simple edge between two wide surfaces by
    /// the area each covers (`on`, the default) or subdivide them (`off`, to measure it).
    #[arg(long = "beam-coverage", value_name = "on|off", default_value = "on")]
    pub beam_coverage: String,
    /// PNG, `--aa beam:D` with D > 1: the contrast stop, in 8-bit levels: a sub-pixel region
    /// split for an edge or a shadow among wide shapes only is coloured from its corners when
    /// their colour spread times its share of the pixel is at most this (`0`: never; default 1).
    #[arg(long = "beam-contrast", value_name = "LEVELS")]
    pub beam_contrast: Option<f64>,
    /// PNG, `--aa beam`: rays inside each ambiguous finest region, `N × N` on a grid (`0`: its
    /// corners alone; at most 4; default 2).
    #[arg(long = "beam-samples", value_name = "N")]
    pub beam_samples: Option<u32>,
    /// PNG, `--aa beam`: with `--beam-samples N`, `2N × 2N` rays in a region whose corners'
    /// (or corners' and samples') colours spread over more than this many 8-bit levels (`0`:
    /// never; default 48).
    #[arg(long = "beam-refine", value_name = "LEVELS")]
    pub beam_refine: Option<f64>,
    /// PNG: round primitives as `exact` (OpenSCAD's polygons), `smooth` (true shapes) or `auto`
    /// (polygons of at most 8 fragments, true shapes otherwise).
    #[arg(long, value_name = "MODE", default_value = "auto")]
    pub facets: String,
    /// PNG: the colour scheme (Cornfield, Metallic, Sunset, Starnight, BeforeDawn, Nature,
    /// DeepOcean, Solarized, Tomorrow, Tomorrow Night, Monotone).
    #[arg(long, value_name = "NAME", default_value = "Cornfield")]
    pub colorscheme: String,
    /// PNG: shadows of the default look, `on` or `off`.
    #[arg(long, value_name = "on|off", default_value = "on")]
    pub shadows: String,
    /// PNG: worker threads (0: one per core). The image is the same for any number.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
    /// PNG: write render statistics (rays, primitives, seconds per stage) to this JSON file.
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// PNG: a transparent background (RGBA) instead of the scheme's (RGB).
    #[arg(long)]
    pub transparent: bool,
}

/// The usage checks a run makes before any work, so that `--watch` can refuse bad flags at
/// once instead of reporting them on every change.
pub fn check_usage(cli: &Cli) -> Result<(), String> {
    let format = format_of(cli)?;
    if cli.term.is_some() {
        if format != "png" {
            return Err(format!(
                "--term shows a picture; it cannot go with `{format}`"
            ));
        }
        if cli.output.as_ref().is_some_and(|o| o.as_os_str() == "-") {
            return Err("--term and `-o -` would both write to stdout".into());
        }
    }
    if matches!(format.as_str(), "png" | "pov" | "json") {
        png_options(cli)?;
    }
    Ok(())
}

pub fn format_of(cli: &Cli) -> Result<String, String> {
    if let Some(f) = &cli.export_format {
        return Ok(f.to_ascii_lowercase());
    }
    let Some(out) = &cli.output else {
        return if cli.term.is_some() {
            Ok("png".into())
        } else {
            Err("nothing to write: give `-o FILE` (or `--term` to show the picture)".into())
        };
    };
    if out.as_os_str() == "-" {
        return Err("`-o -` needs `--export-format FORMAT`".into());
    }
    match out.extension() {
        Some(ext) => Ok(ext.to_string_lossy().to_ascii_lowercase()),
        None => Err(format!(
            "cannot tell the output format of `{}`: give it an extension or use --export-format",
            out.display()
        )),
    }
}

/// Everything the PNG flags say, checked before any work is done.
pub struct PngOptions {
    /// The camera and the picture's size.
    pub spec: scadbeam::render::camera::CameraSpec,
    /// Look, antialiasing, shadows, scheme, threads.
    pub settings: scadbeam::render::RenderSettings,
    /// How round primitives are drawn.
    pub facets: scadbeam::render::Facets,
}

pub fn png_options(cli: &Cli) -> Result<PngOptions, String> {
    use scadbeam::render::camera::{self, CameraSpec};
    use scadbeam::render::shade::ColorScheme;
    use scadbeam::render::{Antialias, Facets, Look, MAX_BEAM_SAMPLES, RenderSettings};
    use scadbeam::render::{MAX_IMAGE_SIDE, MAX_SAMPLES, MAX_THREADS};
    let mut spec = match &cli.camera {
        Some(c) => camera::parse_camera(c)?,
        None => CameraSpec::default(),
    };
    spec.viewall = cli.viewall;
    spec.autocenter = cli.autocenter;
    if let Some(t) = &cli.term {
        term_protocol(t)?;
    }
    let (w, h) = match (&cli.imgsize, &cli.term, &cli.output) {
        (Some(s), _, _) => camera::parse_imgsize(s)?,
        (None, Some(t), None) => {
            let (cols, rows) = terminal_cells();
            scadbeam::output::term::picture_size(term_protocol(t)?, cols, rows)
        }
        _ => (512, 512),
    };
    if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(format!(
            "image size {w}x{h} is too large (at most {MAX_IMAGE_SIDE} pixels a side)"
        ));
    }
    spec.width = w;
    spec.height = h;
    spec.projection = camera::parse_projection(&cli.projection)?;
    let look = Look::parse(&cli.look).ok_or_else(|| {
        format!(
            "unknown look `{}` (expected `default` or `openscad`)",
            cli.look
        )
    })?;
    let aa = Antialias::parse(&cli.aa)?;
    if u64::from(w) * u64::from(h) * u64::from(aa.samples()) > MAX_SAMPLES {
        return Err(format!(
            "{w}x{h} pixels with {} samples each is more than {MAX_SAMPLES} samples",
            aa.samples()
        ));
    }
    if cli.threads > MAX_THREADS {
        return Err(format!(
            "--threads {} is too many (at most {MAX_THREADS}; 0 means one per core)",
            cli.threads
        ));
    }
    let facets = Facets::parse(&cli.facets).ok_or_else(|| {
        format!(
            "unknown facets `{}` (expected `exact`, `smooth` or `auto`)",
            cli.facets
        )
    })?;
    let scheme = ColorScheme::by_name(&cli.colorscheme).ok_or_else(|| {
        let names: Vec<&str> = ColorScheme::ALL.iter().map(|s| s.name).collect();
        format!(
            "unknown colour scheme `{}` (known: {})",
            cli.colorscheme,
            names.join(", ")
        )
    })?;
    let on_off = |flag: &str, v: &str| match v.to_ascii_lowercase().as_str() {
        "on" | "true" | "yes" | "1" => Ok(true),
        "off" | "false" | "no" | "0" => Ok(false),
        other => Err(format!("{flag} takes `on` or `off`, not `{other}`")),
    };
    let shadows = on_off("--shadows", &cli.shadows)?;
    let beam_occlusion = on_off("--beam-occlusion", &cli.beam_occlusion)?;
    let beam_coverage = on_off("--beam-coverage", &cli.beam_coverage)?;
    let defaults = RenderSettings::default();
    let levels = |flag: &str, v: Option<f64>, default: f64| match v {
        None => Ok(default),
        Some(v) if v.is_finite() && (0.0..=255.0).contains(&v) => Ok(v),
        Some(v) => Err(format!(
            "{flag} takes a number of 8-bit levels from 0 to 255, not `{v}`"
        )),
    };
    let beam_contrast = levels("--beam-contrast", cli.beam_contrast, defaults.beam_contrast)?;
    let beam_refine = levels("--beam-refine", cli.beam_refine, defaults.beam_refine)?;
    let beam_samples = cli.beam_samples.unwrap_or(defaults.beam_samples);
    if beam_samples > MAX_BEAM_SAMPLES {
        return Err(format!(
            "--beam-samples takes 0 to {MAX_BEAM_SAMPLES} rays a side, not {beam_samples}"
        ));
    }
    if cli.debug_subdivision.is_some() && !matches!(aa, Antialias::Beam(_)) {
        return Err(
            "--debug-subdivision needs `--aa beam` (the region tree is the beam tracer's)".into(),
        );
    }
    Ok(PngOptions {
        spec,
        settings: RenderSettings {
            look,
            aa,
            shadows,
            scheme,
            transparent: cli.transparent,
            threads: cli.threads,
            beam_occlusion,
            beam_coverage,
            beam_contrast,
            beam_samples,
            beam_refine,
            // The default pattern: only the benchmark draws others (a reference's noise).
            ss_seed: 0,
        },
        facets,
    })
}
