//! What evaluation prints: warnings, `DEPRECATED:` lines, errors, `ECHO:` and `TRACE:` lines,
//! each added to the log (`Interp::log`, OpenSCAD's words and its " in file F, line N") and,
//! where it has a place in the source, as a diagnostic beside it. Every line of the log is
//! pushed here, and the limits of [`Limits`](super::Limits) are checked here too (their errors
//! stop evaluation).

use super::interp::{Abort, Interp, Res};
use super::limits::MAX_TRACE_LINES;
use crate::diag::{Diagnostic, Severity, Span};

/// How long the log and the diagnostics were at some point (see [`Interp::report_mark`]).
#[derive(Clone, Copy)]
pub(crate) struct ReportMark {
    log: usize,
    diagnostics: usize,
}

impl Interp<'_> {
    /// The line of `span` in `file`.
    pub(crate) fn line(&self, file: usize, span: Span) -> usize {
        let f = &self.prog.files[file];
        self.prog.sources.get(f.id).line_col(span.start as usize).0
    }

    /// OpenSCAD's `in file F, line N` of `span` in `file`.
    fn location(&self, file: usize, span: Span) -> String {
        let f = &self.prog.files[file];
        let (line, _) = self.prog.sources.get(f.id).line_col(span.start as usize);
        format!("in file {}, line {line}", f.display)
    }

    /// The program's file that `span` is in.
    pub(crate) fn file_of(&self, span: Span) -> usize {
        self.prog
            .files
            .iter()
            .position(|f| f.id == span.file)
            .unwrap_or(0)
    }

    /// A `WARNING:` line at `span`.
    pub(crate) fn warn(&mut self, msg: impl AsRef<str>, span: Span) {
        let loc = self.location(self.file_of(span), span);
        self.diagnostics
            .push((self.log.len(), Diagnostic::warning(span, msg.as_ref())));
        self.log.push(format!("WARNING: {} {loc}", msg.as_ref()));
    }

    /// A `DEPRECATED:` line (a warning on the terminal).
    pub(crate) fn deprecated(&mut self, msg: &str, span: Span) {
        let loc = self.location(self.file_of(span), span);
        let d = Diagnostic::at(Severity::Deprecation, span, msg);
        self.diagnostics.push((self.log.len(), d));
        self.log.push(format!("DEPRECATED: {msg} {loc}"));
    }

    /// A `WARNING:` line without a place (OpenSCAD prints some so).
    pub(crate) fn warn_plain(&mut self, msg: impl AsRef<str>) {
        let d = Diagnostic::unlocated(Severity::Warning, msg.as_ref());
        self.log.push(d.openscad_line());
        self.diagnostics.push((self.log.len() - 1, d));
    }

    /// An `ERROR:` line at `span`; the caller stops evaluation with the [`Abort`].
    pub(crate) fn error(&mut self, msg: impl AsRef<str>, span: Span) -> Abort {
        self.traces = 0;
        let loc = self.location(self.file_of(span), span);
        self.diagnostics
            .push((self.log.len(), Diagnostic::error(span, msg.as_ref())));
        self.log.push(format!("ERROR: {} {loc}", msg.as_ref()));
        Abort
    }

    /// A `DEPRECATED:` line without a place.
    pub(crate) fn deprecated_plain(&mut self, msg: &str) {
        let d = Diagnostic::unlocated(Severity::Deprecation, msg);
        self.log.push(d.openscad_line());
        self.diagnostics.push((self.log.len() - 1, d));
    }

    /// A line of its own after a warning (OpenSCAD's hint below some warnings).
    pub(crate) fn note_plain(&mut self, line: &str) {
        self.log.push(line.to_string());
    }

    /// Adds OpenSCAD's `TRACE: called by 'name'` line while an error unwinds through a call.
    pub(crate) fn trace(&mut self, name: &str, span: Span) {
        // OpenSCAD prints at most twelve frames of the call stack (and, like any message, no
        // more than five equal ones in a row: `messages`).
        if self.traces >= MAX_TRACE_LINES {
            return;
        }
        self.traces += 1;
        let loc = self.location(self.file_of(span), span);
        self.log.push(format!("TRACE: called by '{name}' {loc}"));
    }

    // ------------------------------------------------------------------------------- limits

    /// Counts `n` steps; past the limit, evaluation stops with an error at `span`.
    #[inline]
    pub(crate) fn step(&mut self, n: u64, span: Span) -> Res<()> {
        self.steps += n;
        if self.steps > self.limits.max_steps {
            return Err(self.limit_error(span));
        }
        Ok(())
    }

    /// The error past [`Limits::max_steps`](super::Limits::max_steps).
    #[cold]
    fn limit_error(&mut self, span: Span) -> Abort {
        let msg = self.limits.steps_message();
        self.error(msg, span)
    }

    /// Checks a vector being built against the length limit.
    #[inline]
    pub(crate) fn check_len(&mut self, len: usize, span: Span) -> Res<()> {
        if len > self.limits.max_vector_len {
            let msg = self.limits.vector_len_message();
            return Err(self.error(msg, span));
        }
        Ok(())
    }

    /// Adds an `ECHO:` line to the log, counting its bytes against the limit.
    pub(crate) fn push_echo(&mut self, line: String, span: Span) -> Res<()> {
        self.echo_bytes += line.len();
        if self.echo_bytes > self.limits.max_echo_bytes {
            let msg = self.limits.echo_message();
            return Err(self.error(msg, span));
        }
        self.log.push(line);
        Ok(())
    }

    /// Counts one more node; past the limit, evaluation stops with an error at `span`.
    #[inline]
    pub(crate) fn count_node(&mut self, span: Span) -> Res<()> {
        self.nodes += 1;
        if self.nodes > self.limits.max_nodes {
            let msg = self.limits.nodes_message();
            return Err(self.error(msg, span));
        }
        Ok(())
    }

    /// Where the log and the diagnostics end now: compiled code takes back what the
    /// interpreter's helpers it runs report ([`Interp::take_back_reports`]).
    pub(crate) fn report_mark(&self) -> ReportMark {
        ReportMark {
            log: self.log.len(),
            diagnostics: self.diagnostics.len(),
        }
    }

    /// Removes what was reported since `mark`; whether there was anything.
    pub(crate) fn take_back_reports(&mut self, mark: ReportMark) -> bool {
        if self.log.len() != mark.log || self.diagnostics.len() != mark.diagnostics {
            self.log.truncate(mark.log);
            self.diagnostics.truncate(mark.diagnostics);
            return true;
        }
        false
    }
}
