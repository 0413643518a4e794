//! The `scadbeam` command line: `scadbeam MODEL.scad -o OUT.ext`, as `openscad -o` is used.
//!
//! The stages run through the library's pipeline ([`scadbeam::pipeline`]); this file picks the
//! output format and writes the result. What only a process needs lives in [`cli`]: the flags,
//! `--watch`, the progress bar, the terminal preview, the `--stats` file and the printing of
//! diagnostics.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use scadbeam::pipeline::{Job, Loaded, Ready, Render};

mod cli;

use cli::args::{Cli, check_usage, format_of, png_options};
use cli::report;

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

/// Exit code for an error in the model (syntax, evaluation).
const EXIT_MODEL_ERROR: u8 = 1;
/// Exit code for a usage error (bad flags, unreadable input, unknown format).
const EXIT_USAGE: u8 = 2;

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
        return cli::watch::run_watch(&cli);
    }
    match cli.animate {
        Some(n) => run_frames(&cli, n),
        None => {
            run(&Cli {
                only_run: true,
                ..cli
            })
            .code
        }
    }
}

/// What one run did: its exit code, and the files its model's load read (the model and what
/// it includes or uses, canonical), which `--watch` watches.
pub struct Outcome {
    /// The process's exit code for this run.
    pub code: ExitCode,
    /// The files read (empty if loading failed before reading any).
    pub files: Vec<PathBuf>,
}

impl From<ExitCode> for Outcome {
    fn from(code: ExitCode) -> Outcome {
        Outcome {
            code,
            files: Vec::new(),
        }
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
        let code = run(&frame).code;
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

/// Says what is wrong with the command line; the usage error's exit code.
fn usage_error(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("scadbeam: {msg}");
    ExitCode::from(EXIT_USAGE)
}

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

/// One run: the format from the flags, then the stages it needs.
fn run(cli: &Cli) -> Outcome {
    let format = match format_of(cli) {
        Ok(f) => f,
        Err(e) => return usage_error(e).into(),
    };
    if cli.term.is_some()
        && let Err(e) = check_usage(cli)
    {
        return usage_error(e).into();
    }
    match format.as_str() {
        "ast" => run_ast(cli).into(),
        "csg" | "echo" => run_eval(cli, &format),
        "png" | "pov" | "json" => run_png(cli, &format),
        _ => usage_error(format!(
            "output format `{format}` is not supported yet (supported: {})",
            cli::args::FORMATS
        ))
        .into(),
    }
}

/// The job the flags describe.
fn job(cli: &Cli) -> Job {
    Job::from_path(&cli.model)
        .defines(&cli.defines)
        .specials(scadbeam::eval::Specials {
            t: cli.time,
            preview: cli.render.is_none(),
        })
}

/// `-o x.ast`: the main file alone, parsed.
fn run_ast(cli: &Cli) -> ExitCode {
    let parsed = match job(cli).parse() {
        Ok(p) => p,
        Err(e) => return report::load_failed(e),
    };
    if !cli.quiet {
        report::parsed(&parsed);
    }
    if cli.hardwarnings && !parsed.diagnostics().is_empty() {
        return report::hard_stop(cli, None, &[]);
    }
    write(cli, &parsed.dump()).unwrap_or(ExitCode::SUCCESS)
}

/// Stage 1 for the evaluating formats: the program, its files and the parser's warnings
/// printed; on failure the exit code (after printing why).
fn load(cli: &Cli) -> Result<Loaded, ExitCode> {
    let loaded = job(cli).load().map_err(report::load_failed)?;
    if !cli.quiet {
        report::loaded(&loaded);
    }
    Ok(loaded)
}

/// `-o x.csg` / `-o x.echo`: evaluate the model.
fn run_eval(cli: &Cli, format: &str) -> Outcome {
    let loaded = match load(cli) {
        Ok(l) => l,
        Err(code) => return code.into(),
    };
    let files = loaded.files();
    let evaluated = loaded.evaluate();
    if !cli.quiet {
        report::evaluated(&evaluated);
    }
    let outcome = |code| Outcome {
        code,
        files: files.clone(),
    };
    if cli.hardwarnings && report::warned(&evaluated, &[]) {
        return outcome(report::hard_stop(cli, None, &[]));
    }
    // Like OpenSCAD, a model whose evaluation stopped (failed assertion, recursion) still has a
    // complete `.csg` (the empty tree) and `.echo` (ending with the error); the exit code says
    // it failed.
    let text = match format {
        "csg" => scadbeam::eval::node::dump_csg(&evaluated.result().top),
        _ => evaluated.echo(),
    };
    let code = match write(cli, &text) {
        Some(failed) => failed,
        None if evaluated.aborted() => ExitCode::from(EXIT_MODEL_ERROR),
        None => ExitCode::SUCCESS,
    };
    release(cli, evaluated);
    outcome(code)
}

/// `-o x.png`: evaluate, lower, prepare, render, encode, write. `-o x.pov` and `-o x.json`
/// stop after the camera (POV-Ray scene) or after lowering (the tree as JSON).
fn run_png(cli: &Cli, format: &str) -> Outcome {
    let opts = match png_options(cli) {
        Ok(o) => o,
        Err(e) => return usage_error(e).into(),
    };
    let loaded = match load(cli) {
        Ok(l) => l,
        Err(code) => return code.into(),
    };
    let files = loaded.files();
    let outcome = |code| Outcome {
        code,
        files: files.clone(),
    };
    let evaluated = loaded.evaluate();
    if !cli.quiet {
        report::evaluated(&evaluated);
    }
    if evaluated.aborted() {
        // A picture (or scene) of a half-evaluated model is not the model: nothing is written,
        // and an existing output stays as it was.
        eprintln!("scadbeam: evaluation stopped at an error; nothing written");
        return outcome(ExitCode::from(EXIT_MODEL_ERROR));
    }
    let lowered = evaluated.lower();
    if cli.hardwarnings && report::warned(lowered.evaluated(), lowered.diagnostics()) {
        let e = lowered.evaluated();
        return outcome(report::hard_stop(cli, Some(e), lowered.diagnostics()));
    }
    if format == "json" || format == "pov" {
        if !cli.quiet {
            report::later(lowered.evaluated(), lowered.diagnostics());
        }
        let text = if format == "json" {
            scadbeam::output::tree_json::to_json(lowered.scene())
        } else {
            // The scene is written from the tree; nothing needs preparing for tracing.
            let camera = lowered.camera(&opts.spec);
            let title = cli.model.display().to_string();
            let (scene, settings) = (lowered.scene(), &opts.settings);
            scadbeam::output::pov::to_pov(scene, &camera, settings, opts.facets, &title)
        };
        return outcome(write(cli, &text).unwrap_or(ExitCode::SUCCESS));
    }
    let camera = lowered.camera(&opts.spec);
    let mut ready = lowered.prepare(opts.facets);
    if cli.hardwarnings && report::warned(ready.lowered().evaluated(), ready.diagnostics()) {
        let e = ready.lowered().evaluated();
        return outcome(report::hard_stop(cli, Some(e), ready.diagnostics()));
    }
    if !cli.quiet {
        let e = ready.lowered().evaluated();
        report::later(e, ready.lowered().diagnostics());
        report::later(e, ready.diagnostics());
    }
    let ((image, stats), debug) = if cli.debug_subdivision.is_some() {
        ready.render_timed(&camera, &opts.settings, Render::Subdivision)
    } else {
        cli::progress::render_with_bar(cli, &mut ready, &camera, &opts.settings)
    };
    let code = finish_png(cli, &opts, &ready, &image, &stats, debug.as_ref());
    release(cli, ready);
    outcome(code.unwrap_or(ExitCode::SUCCESS))
}

/// After a render: the PNG written, the picture shown in the terminal, the region picture and
/// the statistics written; `Some(exit code)` if one of them failed.
fn finish_png(
    cli: &Cli,
    opts: &cli::args::PngOptions,
    ready: &Ready,
    image: &scadbeam::render::Image,
    stats: &scadbeam::render::RenderStats,
    debug: Option<&scadbeam::render::Image>,
) -> Option<ExitCode> {
    let t = std::time::Instant::now();
    // The PNG is encoded only for a file to write (`--term` alone encodes what it shows).
    if cli.output.is_some() {
        let png = match image.to_png(opts.settings.transparent) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("scadbeam: cannot encode the PNG: {e}");
                return Some(ExitCode::from(EXIT_USAGE));
            }
        };
        if let Some(failed) = write_bytes(cli, &png) {
            return Some(failed);
        }
    }
    let t_encode = t.elapsed().as_secs_f64();
    if let Some(t) = &cli.term {
        let bg = opts.settings.scheme.background;
        let bg = bg.map(scadbeam::render::shade::unit_to_u8);
        if let Err(e) = cli::show::show_in_terminal(image, t, [bg[0], bg[1], bg[2]]) {
            eprintln!("scadbeam: cannot show the picture: {e}");
            return Some(ExitCode::from(EXIT_USAGE));
        }
    }
    if let (Some(path), Some(img)) = (&cli.debug_subdivision, debug) {
        let written = img
            .to_png(false)
            .map_err(|e| e.to_string())
            .and_then(|b| scadbeam::output::write_output(path, &b).map_err(|e| e.to_string()));
        if let Err(e) = written {
            eprintln!("scadbeam: cannot write `{}`: {e}", path.display());
            return Some(ExitCode::from(EXIT_USAGE));
        }
    }
    if let Some(path) = &cli.stats {
        let text = cli::stats::to_json(cli, &opts.settings, ready, image, stats, t_encode);
        if let Err(e) = scadbeam::output::write_output(path, text.as_bytes()) {
            eprintln!("scadbeam: cannot write `{}`: {e}", path.display());
            return Some(ExitCode::from(EXIT_USAGE));
        }
    }
    None
}
