//! The `scadbeam` command line: `scadbeam MODEL.scad -o OUT.ext`, as `openscad -o` is used.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use scadbeam::diag::{self, RenderOptions, SourceMap};

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

/// Exit code for an error in the model (syntax, evaluation).
const EXIT_MODEL_ERROR: u8 = 1;
/// Exit code for a usage error (bad flags, unreadable input, unknown format).
const EXIT_USAGE: u8 = 2;

#[derive(Parser, Debug, Clone)]
#[command(
    name = "scadbeam",
    version,
    about = "Render OpenSCAD models from their CSG tree"
)]
struct Cli {
    /// The model to read (`.scad`).
    model: PathBuf,
    /// The output file; the format comes from its extension. `-` writes to stdout. Optional
    /// with `--term`.
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// The output format, overriding the extension (needed with `-o -`): ast.
    #[arg(long = "export-format")]
    export_format: Option<String>,
    /// Print nothing but errors.
    #[arg(short = 'q', long = "quiet")]
    quiet: bool,
    /// Set a top-level variable, as OpenSCAD's `-D name=value`: the value is an OpenSCAD
    /// expression, and the assignment is appended to the model, so it overrides the model's own
    /// (silently). May be repeated.
    #[arg(short = 'D', value_name = "NAME=VALUE", allow_hyphen_values = true)]
    defines: Vec<String>,
    /// Accepted as OpenSCAD's `--preview[=MODE]` is: a preview is what scadbeam always draws.
    #[arg(long, num_args = 0..=1, default_missing_value = "opencsg", value_name = "MODE")]
    preview: Option<String>,
    /// As OpenSCAD's `--render[=MODE]`: `$preview` is false. (The picture is still drawn from the
    /// CSG tree, in the preview's colours.)
    #[arg(long, num_args = 0..=1, default_missing_value = "cgal", value_name = "MODE")]
    render: Option<String>,
    /// Fail on warnings: a run that warns writes nothing and exits 1. (OpenSCAD 2021.01 stops
    /// evaluating at the first warning, writes what it has and exits 0.)
    #[arg(long)]
    hardwarnings: bool,
    /// Write N frames with `$t` = 0, 1/N, ... (N-1)/N, named as OpenSCAD names them:
    /// `-o x.png` gives `x00000.png`, `x00001.png`, ... (`.echo` is one file, as in OpenSCAD:
    /// each frame replaces it).
    #[arg(long, value_name = "N")]
    animate: Option<u32>,
    /// Render again whenever the model or a file it includes or uses changes (until Ctrl-C):
    /// diagnostics and the time of each run on stderr; a model with errors leaves the last
    /// good output in place. With `--term`, a live preview.
    #[arg(long)]
    watch: bool,
    /// `$t` of this run (set by `--animate`).
    #[arg(skip)]
    time: f64,
    /// Whether this is the process's only run (not a frame of `--animate` nor a run of
    /// `--watch`): then its large values are left for the process's exit to free.
    #[arg(skip)]
    only_run: bool,
    /// PNG: the camera, as OpenSCAD's: `tx,ty,tz,rx,ry,rz,dist` (gimbal) or
    /// `ex,ey,ez,cx,cy,cz` (eye and centre). Without it the view is fitted to the model.
    #[arg(long, allow_hyphen_values = true, value_name = "NUMBERS")]
    camera: Option<String>,
    /// PNG: fit the distance to the model's bounding box (implied without `--camera`).
    #[arg(long)]
    viewall: bool,
    /// PNG: look at the centre of the model's bounding box (implied without `--camera`; only
    /// together with viewall, as in OpenSCAD 2021.01).
    #[arg(long)]
    autocenter: bool,
    /// PNG: the image size in pixels (default 512,512; with `--term` alone, the terminal's
    /// width).
    #[arg(long, value_name = "W,H")]
    imgsize: Option<String>,
    /// Show the picture in the terminal: `auto` (the default: kitty graphics, iTerm2 images or
    /// sixel where the terminal has them, truecolor half-blocks otherwise and under tmux),
    /// `kitty`, `iterm`, `sixel` or `blocks`.
    #[arg(long, num_args = 0..=1, default_missing_value = "auto", value_name = "PROTOCOL")]
    term: Option<String>,
    /// PNG: `p` (perspective, the default) or `o` (orthogonal).
    #[arg(long, value_name = "o|p", default_value = "p")]
    projection: String,
    /// PNG: `default` (key light, shadows, soft ambient) or `openscad` (OpenSCAD's preview
    /// lighting, no shadows).
    #[arg(long, value_name = "LOOK", default_value = "default")]
    look: String,
    /// PNG: antialiasing: `beam` (the beam tracer, regions split down to 1/8 pixel), `beam:D`
    /// (down to 1/D pixel, D = 1, 2, 4, 8 or 16), `none` (one ray per pixel centre) or `ss:N`
    /// (N×N stratified samples).
    #[arg(long, value_name = "MODE", default_value = "beam")]
    aa: String,
    /// PNG, `--aa beam`: also write the region tree over the image (4× larger) to this PNG,
    /// each split region outlined by why it was split: red an edge, green a small object,
    /// blue a shadow.
    #[arg(long = "debug-subdivision", value_name = "FILE.png")]
    debug_subdivision: Option<PathBuf>,
    /// PNG, `--aa beam`: drop candidates hidden behind an opaque face (`on`, the default) or
    /// keep them (`off`, to measure what it saves).
    #[arg(long = "beam-occlusion", value_name = "on|off", default_value = "on")]
    beam_occlusion: String,
    /// PNG: round primitives as `exact` (OpenSCAD's polygons), `smooth` (true shapes) or `auto`
    /// (polygons of at most 8 fragments, true shapes otherwise).
    #[arg(long, value_name = "MODE", default_value = "auto")]
    facets: String,
    /// PNG: the colour scheme (Cornfield, Metallic, Sunset, Starnight, BeforeDawn, Nature,
    /// DeepOcean, Solarized, Tomorrow, Tomorrow Night, Monotone).
    #[arg(long, value_name = "NAME", default_value = "Cornfield")]
    colorscheme: String,
    /// PNG: shadows of the default look, `on` or `off`.
    #[arg(long, value_name = "on|off", default_value = "on")]
    shadows: String,
    /// PNG: worker threads (0: one per core). The image is the same for any number.
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
    /// PNG: write render statistics (rays, primitives, seconds per stage) to this JSON file.
    #[arg(long, value_name = "FILE.json")]
    stats: Option<PathBuf>,
    /// PNG: a transparent background (RGBA) instead of the scheme's (RGB).
    #[arg(long)]
    transparent: bool,
}

fn main() -> ExitCode {
    #[cfg(feature = "mimalloc")]
    scadbeam::alloc::Allocator::keep_memory();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_USAGE } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    if cli.watch {
        return run_watch(&cli);
    }
    match cli.animate {
        Some(n) => run_frames(&cli, n),
        None => run(&Cli {
            only_run: true,
            ..cli
        }),
    }
}

/// Frees `v`, or, on the process's only run, leaves it to the process's exit: the memory goes
/// back to the system at exit, which is faster than freeing a large tree node by node (4 ms of
/// 38 for the 300,000 nodes of benches/models/loop.scad).
fn release<T>(cli: &Cli, v: T) {
    if cli.only_run {
        std::mem::forget(v);
    } else {
        drop(v);
    }
}

/// What wakes the watch loop.
enum Wake {
    /// Something changed in a watched folder.
    Changed(Vec<PathBuf>),
    /// Ctrl-C or SIGTERM.
    Stop,
}

/// The files the last successful load read (canonical paths: the model and what it includes
/// or uses), for `--watch`.
static LOADED_FILES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The usage checks a run makes before any work, so that `--watch` can refuse bad flags at
/// once instead of reporting them on every change.
fn check_usage(cli: &Cli) -> Result<(), String> {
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

/// Watches the folders of `files` not watched yet.
fn watch_dirs(files: &[PathBuf], dirs: &mut Vec<PathBuf>, w: &mut notify::RecommendedWatcher) {
    use notify::{RecursiveMode, Watcher};
    for d in files.iter().filter_map(|f| f.parent()) {
        if !dirs.iter().any(|x| x == d) && w.watch(d, RecursiveMode::NonRecursive).is_ok() {
            dirs.push(d.to_path_buf());
        }
    }
}

/// `--watch`: a run now, and again after every change to the files it read, until stopped.
fn run_watch(cli: &Cli) -> ExitCode {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::mpsc;
    use std::time::{Duration, Instant};
    if cli.animate.is_some() {
        return usage_error("--watch and --animate do not go together");
    }
    if let Err(e) = check_usage(cli) {
        return usage_error(e);
    }
    let (tx, rx) = mpsc::channel::<Wake>();
    let stop = tx.clone();
    let signals = AtomicUsize::new(0);
    // The first Ctrl-C stops after the run in progress (outputs are written whole or not at
    // all); a second one stops at once.
    if let Err(e) = ctrlc::set_handler(move || {
        if signals.fetch_add(1, Ordering::Relaxed) > 0 {
            std::process::exit(130);
        }
        let _ = stop.send(Wake::Stop);
    }) {
        return usage_error(format!("--watch cannot catch Ctrl-C: {e}"));
    }
    let mut watcher = match notify::recommended_watcher(move |ev: notify::Result<notify::Event>| {
        if let Ok(ev) = ev
            && !ev.kind.is_access()
        {
            let _ = tx.send(Wake::Changed(ev.paths));
        }
    }) {
        Ok(w) => w,
        Err(e) => return usage_error(format!("--watch cannot watch files: {e}")),
    };
    // Folders, not files: editors save by writing a new file over the old one. A file that
    // stops loading (a syntax error in an included file) stays watched, so fixing it counts.
    // The model's folder is watched before the first run, so a save during it is seen.
    let mut files = vec![canonical(&cli.model)];
    let mut dirs: Vec<PathBuf> = Vec::new();
    watch_dirs(&files, &mut dirs, &mut watcher);
    let what = cli
        .output
        .as_ref()
        .map_or("the preview".to_string(), |o| format!("`{}`", o.display()));
    let once = |files: &mut Vec<PathBuf>| {
        let start = Instant::now();
        let code = run(cli);
        let secs = start.elapsed().as_secs_f64();
        if code == ExitCode::SUCCESS {
            if !cli.quiet {
                eprintln!(
                    "scadbeam: {what} done in {secs:.2} s; watching for changes (Ctrl-C stops)"
                );
            }
        } else if code == ExitCode::from(EXIT_USAGE) {
            eprintln!("scadbeam: the run failed; {what} is left as it was; watching for changes");
        } else {
            eprintln!(
                "scadbeam: the model has errors; {what} is left as it was; watching for changes"
            );
        }
        let loaded = std::mem::take(&mut *LOADED_FILES.lock().unwrap_or_else(|e| e.into_inner()));
        for f in loaded {
            if !files.contains(&f) {
                files.push(f);
            }
        }
    };
    once(&mut files);
    watch_dirs(&files, &mut dirs, &mut watcher);
    let is_ours = |paths: &[PathBuf], files: &[PathBuf]| {
        paths
            .iter()
            .any(|p| files.contains(p) || files.contains(&canonical(p)))
    };
    let debounce = Duration::from_millis(150);
    'watch: loop {
        match rx.recv() {
            Err(_) | Ok(Wake::Stop) => break,
            Ok(Wake::Changed(paths)) if is_ours(&paths, &files) => {
                // Debounce: an editor's save is several events; wait until ours stop.
                let mut until = Instant::now() + debounce;
                loop {
                    let left = until.saturating_duration_since(Instant::now());
                    match rx.recv_timeout(left) {
                        Ok(Wake::Stop) => break 'watch,
                        Ok(Wake::Changed(p)) if is_ours(&p, &files) => {
                            until = Instant::now() + debounce;
                        }
                        Ok(Wake::Changed(_)) => {}
                        Err(_) => break,
                    }
                }
                if cli.term.is_some() && std::io::stdout().is_terminal() {
                    print!("\x1b[2J\x1b[H");
                }
                once(&mut files);
                watch_dirs(&files, &mut dirs, &mut watcher);
            }
            Ok(Wake::Changed(_)) => {}
        }
    }
    if !cli.quiet {
        eprintln!("scadbeam: stopped watching");
    }
    ExitCode::SUCCESS
}

/// The most frames `--animate` writes.
const MAX_FRAMES: u32 = 100_000;

/// `--animate N`: every frame in turn; the first that fails ends the run with its code.
fn run_frames(cli: &Cli, n: u32) -> ExitCode {
    if n == 0 || n > MAX_FRAMES {
        return usage_error(format!("--animate takes 1 to {MAX_FRAMES} frames, not {n}"));
    }
    let format = match format_of(cli) {
        Ok(f) => f,
        Err(e) => return usage_error(e),
    };
    for i in 0..n {
        let mut frame = cli.clone();
        frame.time = f64::from(i) / f64::from(n);
        frame.export_format = Some(format.clone());
        if let Some(out) = &cli.output
            && format != "echo"
            && out.as_os_str() != "-"
        {
            frame.output = Some(frame_path(out, i));
        }
        let code = run(&frame);
        if code != ExitCode::SUCCESS {
            return code;
        }
    }
    ExitCode::SUCCESS
}

/// OpenSCAD's frame file name: `dir/x.png` → `dir/x00003.png`.
fn frame_path(out: &Path, i: u32) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match out.extension() {
        Some(e) => format!("{stem}{i:05}.{}", e.to_string_lossy()),
        None => format!("{stem}{i:05}"),
    };
    out.with_file_name(name)
}

fn usage_error(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("scadbeam: {msg}");
    ExitCode::from(EXIT_USAGE)
}

fn format_of(cli: &Cli) -> Result<String, String> {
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

/// How diagnostics are drawn on stderr: in colour on a terminal.
fn stderr_options() -> RenderOptions {
    RenderOptions {
        color: std::io::stderr().is_terminal(),
        ascii: false,
    }
}

/// Writes the output; `Some(exit code)` if that failed.
/// Writes an output text; its raw bytes (see `syntax::decode_source`) go out as the bytes they are.
fn write(cli: &Cli, text: &str) -> Option<ExitCode> {
    let bytes = scadbeam::syntax::encode_raw(text);
    write_bytes(cli, &bytes)
}

/// Writes `bytes` to the output, if there is one; `Some(exit code)` if that failed.
fn write_bytes(cli: &Cli, bytes: &[u8]) -> Option<ExitCode> {
    let out = cli.output.as_ref()?;
    let e = scadbeam::output::write_output(out, bytes).err()?;
    eprintln!("scadbeam: cannot write `{}`: {e}", out.display());
    Some(ExitCode::from(EXIT_USAGE))
}

fn run(cli: &Cli) -> ExitCode {
    let format = match format_of(cli) {
        Ok(f) => f,
        Err(e) => return usage_error(e),
    };
    if cli.term.is_some()
        && let Err(e) = check_usage(cli)
    {
        return usage_error(e);
    }
    match format.as_str() {
        "ast" => {}
        "csg" | "echo" => return run_eval(cli, &format),
        "png" | "pov" | "json" => return run_png(cli, &format),
        _ => {
            return usage_error(format!(
                "output format `{format}` is not supported yet (supported: ast, csg, echo, json, png, pov)"
            ));
        }
    }
    let mut text = match read_model(&cli.model, cli.quiet) {
        Ok(t) => t,
        Err(e) => return usage_error(e),
    };
    if !cli.defines.is_empty() {
        scadbeam::eval::append_defines(&mut text, &cli.defines);
    }
    let mut sources = SourceMap::new();
    let file = sources.add(cli.model.clone(), text);
    let opts = stderr_options();
    let parsed = match scadbeam::syntax::parse(sources.text(file), file) {
        Ok(p) => p,
        Err(diags) => {
            eprint!("{}", diag::render(&diags, &sources, opts));
            return ExitCode::from(EXIT_MODEL_ERROR);
        }
    };
    if !cli.quiet && !parsed.warnings.is_empty() {
        eprint!("{}", diag::render(&parsed.warnings, &sources, opts));
    }
    if cli.hardwarnings && !parsed.warnings.is_empty() {
        eprintln!("scadbeam: stopping on warnings (--hardwarnings); nothing written");
        return ExitCode::from(EXIT_MODEL_ERROR);
    }
    let out = scadbeam::syntax::dump::dump(&parsed.ast, sources.text(file));
    write(cli, &out).unwrap_or(ExitCode::SUCCESS)
}

/// Loads the model and everything it includes or uses, printing the parser's warnings; on
/// failure the exit code (after printing why).
fn load_program(cli: &Cli) -> Result<scadbeam::eval::Program, ExitCode> {
    use scadbeam::eval::{LoadError, Program};
    let opts = stderr_options();
    match Program::load_with_defines(&cli.model, &cli.defines) {
        Ok(mut prog) => {
            prog.specials.t = cli.time;
            prog.specials.preview = cli.render.is_none();
            if cli.watch {
                let mut loaded = LOADED_FILES.lock().unwrap_or_else(|e| e.into_inner());
                *loaded = prog.files.iter().map(|f| canonical(&f.path)).collect();
            }
            if !cli.quiet && !prog.warnings.is_empty() {
                eprint!("{}", diag::render(&prog.warnings, &prog.sources, opts));
            }
            Ok(prog)
        }
        Err(LoadError::Io(e)) => Err(usage_error(e)),
        Err(LoadError::Syntax(diags, sources)) => {
            eprint!("{}", diag::render(&diags, &sources, opts));
            Err(ExitCode::from(EXIT_MODEL_ERROR))
        }
    }
}

/// Prints the evaluation's messages on stderr: lines with a place in the source as
/// diagnostics with a snippet, the others (ECHO, TRACE, ...) as OpenSCAD prints them.
fn print_log(result: &scadbeam::eval::Evaluated, prog: &scadbeam::eval::Program) {
    let opts = stderr_options();
    let mut located = result.diagnostics.iter().peekable();
    for (i, line) in result.log.iter().enumerate() {
        match located.peek() {
            Some((at, d)) if *at == i => {
                eprint!(
                    "{}",
                    diag::render(std::slice::from_ref(d), &prog.sources, opts)
                );
                located.next();
            }
            _ => eprintln!("{line}"),
        }
    }
}

/// `--hardwarnings`: whether the run warned (parser, loader or evaluation); then says so and
/// the run stops before writing anything.
fn hard_warned(
    cli: &Cli,
    prog: &scadbeam::eval::Program,
    result: &scadbeam::eval::Evaluated,
    more: &[String],
) -> bool {
    if !cli.hardwarnings {
        return false;
    }
    let warned = !prog.warnings.is_empty()
        || prog
            .log
            .iter()
            .chain(&result.log)
            .any(|l| l.starts_with("WARNING:") || l.starts_with("DEPRECATED:"))
        || !more.is_empty();
    if warned {
        if !cli.quiet {
            for w in more {
                eprintln!("WARNING: {w}");
            }
        }
        eprintln!("scadbeam: stopping on warnings (--hardwarnings); nothing written");
    }
    warned
}

/// `-o x.csg` / `-o x.echo`: evaluate the model.
fn run_eval(cli: &Cli, format: &str) -> ExitCode {
    use scadbeam::eval::{evaluate, node::dump_csg};
    let prog = match load_program(cli) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let result = evaluate(&prog);
    let mut log = String::new();
    for line in &result.log {
        log.push_str(line);
        log.push('\n');
    }
    if !cli.quiet {
        print_log(&result, &prog);
    }
    if hard_warned(cli, &prog, &result, &[]) {
        return ExitCode::from(EXIT_MODEL_ERROR);
    }
    // Like OpenSCAD, a model whose evaluation stopped (failed assertion, recursion) still has a
    // complete `.csg` (the empty tree) and `.echo` (ending with the error); the exit code says
    // it failed.
    let bytes = match format {
        "csg" => dump_csg(&result.top),
        _ => log,
    };
    let code = match write(cli, &bytes) {
        Some(failed) => failed,
        None if result.aborted => ExitCode::from(EXIT_MODEL_ERROR),
        None => ExitCode::SUCCESS,
    };
    release(cli, result);
    release(cli, prog);
    code
}

/// Everything the PNG flags say, checked before any work is done.
struct PngOptions {
    spec: scadbeam::render::camera::CameraSpec,
    settings: scadbeam::render::RenderSettings,
    facets: scadbeam::render::Facets,
}

fn png_options(cli: &Cli) -> Result<PngOptions, String> {
    use scadbeam::render::camera::{self, CameraSpec};
    use scadbeam::render::raster::{MAX_IMAGE_SIDE, MAX_SAMPLES, MAX_THREADS};
    use scadbeam::render::shade::ColorScheme;
    use scadbeam::render::{Antialias, Facets, Look, RenderSettings};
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
        },
        facets,
    })
}

/// `-o x.png`: evaluate, lower, prepare, render, encode, write. `-o x.pov` and `-o x.json`
/// stop after the camera (POV-Ray scene) or after lowering (the tree as JSON).
fn run_png(cli: &Cli, format: &str) -> ExitCode {
    use scadbeam::eval::evaluate;
    use scadbeam::render::Prepared;
    use scadbeam::render::camera::{Camera, ViewportVars};
    use scadbeam::render::raster::render_with_subdivision;
    use std::time::Instant;
    let opts = match png_options(cli) {
        Ok(o) => o,
        Err(e) => return usage_error(e),
    };
    let t_start = Instant::now();
    let prog = match load_program(cli) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let t_parse = t_start.elapsed().as_secs_f64();
    let t = Instant::now();
    let result = evaluate(&prog);
    if !cli.quiet {
        print_log(&result, &prog);
    }
    if result.aborted {
        // A picture (or scene) of a half-evaluated model is not the model: nothing is written,
        // and an existing output stays as it was.
        eprintln!("scadbeam: evaluation stopped at an error; nothing written");
        return ExitCode::from(EXIT_MODEL_ERROR);
    }
    let scene = scadbeam::csg::lower(&result.top);
    let t_eval = t.elapsed().as_secs_f64();
    if hard_warned(cli, &prog, &result, &scene.warnings) {
        return ExitCode::from(EXIT_MODEL_ERROR);
    }
    if format == "json" {
        if !cli.quiet {
            for w in &scene.warnings {
                eprintln!("WARNING: {w}");
            }
        }
        let text = scadbeam::output::tree_json::to_json(&scene);
        return write(cli, &text).unwrap_or(ExitCode::SUCCESS);
    }
    let t = Instant::now();
    let mut spec = opts.spec;
    spec.vars = ViewportVars::of(&result.viewport);
    let bbox = scadbeam::csg::preview_bounds(&scene);
    let camera = Camera::resolve(&spec, Some(bbox));
    if format == "pov" {
        // The scene is written from the tree; nothing needs preparing for tracing.
        if !cli.quiet {
            for w in &scene.warnings {
                eprintln!("WARNING: {w}");
            }
        }
        let title = cli.model.display().to_string();
        let text =
            scadbeam::output::pov::to_pov(&scene, &camera, &opts.settings, opts.facets, &title);
        return write(cli, &text).unwrap_or(ExitCode::SUCCESS);
    }
    let prepared = Prepared::new(&scene, opts.facets);
    let prepare_warnings = prepared.warnings().to_vec();
    if hard_warned(cli, &prog, &result, &prepare_warnings) {
        return ExitCode::from(EXIT_MODEL_ERROR);
    }
    if !cli.quiet {
        for w in scene.warnings.iter().chain(prepared.warnings()) {
            eprintln!("WARNING: {w}");
        }
    }
    let t_prepare = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (image, stats, debug) = if cli.debug_subdivision.is_some() {
        render_with_subdivision(&prepared, &camera, &opts.settings)
    } else {
        let (i, s) = render_with_bar(cli, &prepared, &camera, &opts.settings);
        (i, s, None)
    };
    let t_render = t.elapsed().as_secs_f64();
    let t = Instant::now();
    // The PNG is encoded only for a file to write (`--term` alone encodes what it shows).
    if cli.output.is_some() {
        let png = match image.to_png(opts.settings.transparent) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("scadbeam: cannot encode the PNG: {e}");
                return ExitCode::from(EXIT_USAGE);
            }
        };
        if let Some(code) = write_bytes(cli, &png) {
            return code;
        }
    }
    let t_encode = t.elapsed().as_secs_f64();
    if let Some(t) = &cli.term {
        let bg = opts
            .settings
            .scheme
            .background
            .map(scadbeam::render::shade::unit_to_u8);
        if let Err(e) = show_in_terminal(&image, t, [bg[0], bg[1], bg[2]]) {
            eprintln!("scadbeam: cannot show the picture: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    }
    if let (Some(path), Some(img)) = (&cli.debug_subdivision, &debug) {
        let written = img
            .to_png(false)
            .map_err(|e| e.to_string())
            .and_then(|b| scadbeam::output::write_output(path, &b).map_err(|e| e.to_string()));
        if let Err(e) = written {
            eprintln!("scadbeam: cannot write `{}`: {e}", path.display());
            return ExitCode::from(EXIT_USAGE);
        }
    }
    if let Some(path) = &cli.stats {
        let pixels = u64::from(image.width) * u64::from(image.height);
        let seconds = serde_json::json!({
            "parse": t_parse,
            "eval": t_eval,
            "prepare": t_prepare,
            "render": t_render,
            "encode": t_encode,
        });
        let json = serde_json::json!({
            "width": image.width,
            "height": image.height,
            "primary_rays": stats.primary_rays,
            "shadow_rays": stats.shadow_rays,
            "rays_per_pixel": stats.primary_rays as f64 / pixels as f64,
            "shadow_rays_per_pixel": stats.shadow_rays as f64 / pixels as f64,
            "all_rays_per_pixel": (stats.primary_rays + stats.shadow_rays) as f64 / pixels as f64,
            "primitives": prepared.leaf_count(),
            "parse": t_parse,
            "eval": t_eval,
            "prepare": t_prepare,
            "render": t_render,
            "seconds": seconds,
            "threads": if cli.threads == 0 { rayon::current_num_threads() } else { cli.threads },
            "look": cli.look.to_ascii_lowercase(),
            "aa": cli.aa.to_ascii_lowercase(),
        });
        let mut json = json;
        if matches!(opts.settings.aa, scadbeam::render::Antialias::Beam(_)) {
            let b = &stats.beam;
            let regions = b.regions().max(1) as f64;
            json["beam"] = serde_json::json!({
                "regions": b.regions(),
                "regions_per_depth": b.regions_per_depth.to_vec(),
                "uniform": b.uniform,
                "ambiguous": b.ambiguous,
                "finest_ambiguous": b.finest_ambiguous,
                "split_edge": b.split_edge,
                "split_small_object": b.split_small,
                "split_shadow": b.split_shadow,
                "candidates_per_beam": b.candidates as f64 / regions,
                "light_beams": b.light_beams,
                "candidates_per_light_beam": b.light_candidates as f64 / (b.light_beams.max(1) as f64),
                "extra_rays": b.extra_rays,
                "extra_shadow_rays": b.extra_shadow_rays,
                "occluded_candidates": b.occluded,
                "occlusion": opts.settings.beam_occlusion,
            });
        }
        let mut text = serde_json::to_string_pretty(&json).unwrap_or_default();
        text.push('\n');
        if let Err(e) = scadbeam::output::write_output(path, text.as_bytes()) {
            eprintln!("scadbeam: cannot write `{}`: {e}", path.display());
            return ExitCode::from(EXIT_USAGE);
        }
    }
    release(cli, prepared);
    release(cli, scene);
    release(cli, result);
    release(cli, prog);
    ExitCode::SUCCESS
}

/// How long a render runs before the progress bar shows.
const BAR_AFTER: std::time::Duration = std::time::Duration::from_millis(500);

/// Renders, with a progress bar (indicatif) on stderr once the render has taken
/// [`BAR_AFTER`], if stderr is a terminal and `-q` is not given; nothing otherwise.
fn render_with_bar(
    cli: &Cli,
    prepared: &scadbeam::render::Prepared,
    camera: &scadbeam::render::camera::Camera,
    settings: &scadbeam::render::RenderSettings,
) -> (scadbeam::render::Image, scadbeam::render::RenderStats) {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    if cli.quiet || !std::io::stderr().is_terminal() {
        return scadbeam::render::render(prepared, camera, settings);
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
    if let Ok(style) =
        ProgressStyle::with_template("rendering {bar:40} {pos}/{len} tiles, {elapsed}")
    {
        bar.set_style(style);
    }
    let start = std::time::Instant::now();
    let shown = std::sync::atomic::AtomicBool::new(false);
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        if start.elapsed() >= BAR_AFTER && !shown.swap(true, std::sync::atomic::Ordering::Relaxed) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    };
    let out = scadbeam::render::render_with_progress(prepared, camera, settings, &progress);
    bar.finish_and_clear();
    out
}

/// The terminal's size in cells: stdout's, else `COLUMNS`/`LINES`, else 80 × 24.
fn terminal_cells() -> (u32, u32) {
    if let Some((w, h)) = terminal_size::terminal_size() {
        return (u32::from(w.0), u32::from(h.0));
    }
    let env = |k: &str, d: u32| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    (env("COLUMNS", 80), env("LINES", 24))
}

/// `--term`'s protocol: the one named, or the one the environment says the terminal has.
fn term_protocol(name: &str) -> Result<scadbeam::output::term::Protocol, String> {
    use scadbeam::output::term::{Protocol, detect};
    Ok(Protocol::parse(name)?.unwrap_or_else(|| detect(|k| std::env::var(k).ok())))
}

/// `--term`: the picture on stdout, scaled down to the terminal's width if it is wider.
fn show_in_terminal(
    image: &scadbeam::render::Image,
    name: &str,
    background: [u8; 3],
) -> Result<(), String> {
    use scadbeam::output::term;
    use std::io::Write;
    let protocol = term_protocol(name)?;
    let (cols, rows) = terminal_cells();
    let (mw, mh) = term::picture_size(protocol, cols, rows);
    let scale = (f64::from(mw) / f64::from(image.width))
        .min(f64::from(mh) / f64::from(image.height))
        .min(1.0);
    let shown = if scale < 1.0 {
        let w = ((f64::from(image.width) * scale).round() as u32).max(1);
        let h = ((f64::from(image.height) * scale).round() as u32).max(1);
        let src = image::RgbaImage::from_raw(
            image.width,
            image.height,
            image.pixels.iter().flatten().copied().collect(),
        )
        .ok_or("bad image")?;
        let small = image::imageops::resize(&src, w, h, image::imageops::FilterType::Triangle);
        std::borrow::Cow::Owned(scadbeam::render::Image {
            width: w,
            height: h,
            pixels: small.pixels().map(|p| p.0).collect(),
        })
    } else {
        std::borrow::Cow::Borrowed(image)
    };
    let columns = if protocol.has_pixels() {
        shown.width.div_ceil(8).min(cols).max(1)
    } else {
        shown.width
    };
    let text = term::encode(&shown, protocol, columns, background)?;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| e.to_string())
}

fn read_model(path: &Path, quiet: bool) -> Result<String, String> {
    let bytes =
        std::fs::read(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let (text, latin1) = scadbeam::syntax::decode_source(&bytes);
    if latin1 && !quiet {
        eprintln!(
            "warning: `{}` is not valid UTF-8; its invalid bytes are kept as raw bytes",
            path.display()
        );
    }
    Ok(text)
}
