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

#[derive(Parser, Debug)]
#[command(
    name = "scadbeam",
    version,
    about = "Render OpenSCAD models from their CSG tree"
)]
struct Cli {
    /// The model to read (`.scad`).
    model: PathBuf,
    /// The output file; the format comes from its extension. `-` writes to stdout.
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// The output format, overriding the extension (needed with `-o -`): ast.
    #[arg(long = "export-format")]
    export_format: Option<String>,
    /// Print nothing but errors.
    #[arg(short = 'q', long = "quiet")]
    quiet: bool,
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
    run(&cli)
}

fn usage_error(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("scadbeam: {msg}");
    ExitCode::from(EXIT_USAGE)
}

fn format_of(cli: &Cli) -> Result<String, String> {
    if let Some(f) = &cli.export_format {
        return Ok(f.to_ascii_lowercase());
    }
    if cli.output.as_os_str() == "-" {
        return Err("`-o -` needs `--export-format FORMAT`".into());
    }
    match cli.output.extension() {
        Some(ext) => Ok(ext.to_string_lossy().to_ascii_lowercase()),
        None => Err(format!(
            "cannot tell the output format of `{}`: give it an extension or use --export-format",
            cli.output.display()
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
    let e = scadbeam::output::write_output(&cli.output, &bytes).err()?;
    eprintln!("scadbeam: cannot write `{}`: {e}", cli.output.display());
    Some(ExitCode::from(EXIT_USAGE))
}

fn run(cli: &Cli) -> ExitCode {
    let format = match format_of(cli) {
        Ok(f) => f,
        Err(e) => return usage_error(e),
    };
    match format.as_str() {
        "ast" => {}
        "csg" | "echo" => return run_eval(cli, &format),
        _ => {
            return usage_error(format!(
                "output format `{format}` is not supported yet (supported: ast, csg, echo)"
            ));
        }
    }
    let text = match read_model(&cli.model, cli.quiet) {
        Ok(t) => t,
        Err(e) => return usage_error(e),
    };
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
    let out = scadbeam::syntax::dump::dump(&parsed.ast, sources.text(file));
    write(cli, &out).unwrap_or(ExitCode::SUCCESS)
}

/// `-o x.csg` / `-o x.echo`: evaluate the model.
fn run_eval(cli: &Cli, format: &str) -> ExitCode {
    use scadbeam::eval::{LoadError, Program, evaluate, node::dump_csg};
    let opts = stderr_options();
    let prog = match Program::load(&cli.model) {
        Ok(p) => p,
        Err(LoadError::Io(e)) => return usage_error(e),
        Err(LoadError::Syntax(diags, sources)) => {
            eprint!("{}", diag::render(&diags, &sources, opts));
            return ExitCode::from(EXIT_MODEL_ERROR);
        }
    };
    if !cli.quiet && !prog.warnings.is_empty() {
        eprint!("{}", diag::render(&prog.warnings, &prog.sources, opts));
    }
    let result = evaluate(&prog);
    let mut log = String::new();
    for line in &result.log {
        log.push_str(line);
        log.push('\n');
    }
    if !cli.quiet {
        // On stderr, lines with a place in the source are shown as diagnostics with a snippet;
        // the others (ECHO, TRACE, ...) as OpenSCAD prints them.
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
    // The process ends here (this runs once per process): its memory goes back to the system
    // at exit, which is faster than freeing a large tree node by node (4 ms of 38 for the
    // 300,000 nodes of benches/models/loop.scad).
    std::mem::forget(result);
    std::mem::forget(prog);
    code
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
