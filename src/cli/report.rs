//! What the stages said, printed on stderr in one place: diagnostics with a snippet where they
//! have a place in the source, OpenSCAD's own lines otherwise.

use std::io::IsTerminal;
use std::process::ExitCode;

use scadbeam::diag::{self, Diagnostic, RenderOptions};
use scadbeam::eval::LoadError;
use scadbeam::pipeline::{Evaluated, Loaded, Parsed};

use super::args::Cli;
use crate::{EXIT_MODEL_ERROR, usage_error};

/// How diagnostics are drawn on stderr: in colour on a terminal.
fn stderr_options() -> RenderOptions {
    RenderOptions {
        color: std::io::stderr().is_terminal(),
        ascii: false,
    }
}

/// A load that failed: an unreadable main file is a usage error, a syntax error the model's.
pub fn load_failed(e: LoadError) -> ExitCode {
    match e {
        LoadError::Io(e) => usage_error(e),
        LoadError::Syntax(diags, sources) => {
            eprint!("{}", diag::render(&diags, &sources, stderr_options()));
            ExitCode::from(EXIT_MODEL_ERROR)
        }
    }
}

/// `-o x.ast`'s parse: the decoding warning and the parser's warnings.
pub fn parsed(p: &Parsed) {
    if p.latin1() {
        eprintln!(
            "warning: `{}` is not valid UTF-8; its invalid bytes are kept as raw bytes",
            p.path().display()
        );
    }
    if !p.diagnostics().is_empty() {
        eprint!(
            "{}",
            diag::render(p.diagnostics(), p.sources(), stderr_options())
        );
    }
}

/// The load's warnings: the parser's, over every file.
pub fn loaded(l: &Loaded) {
    if !l.diagnostics().is_empty() {
        eprint!(
            "{}",
            diag::render(l.diagnostics(), l.sources(), stderr_options())
        );
    }
}

/// The evaluation's messages: lines with a place in the source as diagnostics with a snippet,
/// the others (ECHO, TRACE, ...) as OpenSCAD prints them.
pub fn evaluated(e: &Evaluated) {
    let opts = stderr_options();
    let mut located = e.diagnostics().iter().peekable();
    for (i, line) in e.result().log.iter().enumerate() {
        match located.peek() {
            Some((at, d)) if *at == i => {
                let sources = &e.program().sources;
                eprint!("{}", diag::render(std::slice::from_ref(d), sources, opts));
                located.next();
            }
            _ => eprintln!("{line}"),
        }
    }
}

/// What a later stage (lowering, preparing) said, at the nodes that said it.
pub fn later(e: &Evaluated, ds: &[Diagnostic]) {
    if !ds.is_empty() {
        let sources = &e.program().sources;
        eprint!("{}", diag::render(ds, sources, stderr_options()));
    }
}

/// Whether the run warned so far, by severity: the parser's warnings, the loader's and the
/// evaluation's warnings and deprecations, and those of a later stage (`more`).
pub fn warned(e: &Evaluated, more: &[Diagnostic]) -> bool {
    !e.program().warnings.is_empty()
        || e.diagnostics()
            .iter()
            .map(|(_, d)| d)
            .chain(more)
            .any(|d| d.severity.is_warning())
}

/// `--hardwarnings` stops the run: the later stage's warnings `more` (not printed yet) and
/// why nothing is written; the model's exit code.
pub fn hard_stop(cli: &Cli, e: Option<&Evaluated>, more: &[Diagnostic]) -> ExitCode {
    if !cli.quiet
        && let Some(e) = e
    {
        later(e, more);
    }
    eprintln!("scadbeam: stopping on warnings (--hardwarnings); nothing written");
    ExitCode::from(EXIT_MODEL_ERROR)
}
