//! Diagnostics as data: a severity, a span where one is known, a message, an optional label and
//! hints.
//!
//! Every stage reports problems as [`Diagnostic`] values; nothing prints while parsing or evaluating.
//! [`SourceMap`] owns the text of every loaded file so that a diagnostic can be rendered the way rustc
//! renders one (`file:line:col`, the source line, a caret under the span) with [`render`].

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Identifies one loaded source file inside a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct FileId(pub u32);

/// A byte range inside one source file. Small and `Copy`, so every AST node carries one.
///
/// Offsets are `u32`: a single source file is limited to 4 GiB.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// The file the range is in.
    pub file: FileId,
    /// First byte of the range.
    pub start: u32,
    /// One past the last byte of the range.
    pub end: u32,
}

impl Span {
    /// A span from byte `start` to byte `end` of `file`.
    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        Span {
            file,
            start: start as u32,
            end: end as u32,
        }
    }

    /// The smallest span covering both `self` and `other` (which must be in the same file).
    pub fn join(self, other: Span) -> Span {
        Span {
            file: self.file,
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// The byte range as a `Range<usize>`.
    pub fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }
}

impl fmt::Debug for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}..{}", self.file.0, self.start, self.end)
    }
}

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The input is rejected (or, in evaluation, the run stops: OpenSCAD's `ERROR:`).
    Error,
    /// The input is accepted, but something is probably wrong (`WARNING:`).
    Warning,
    /// The input uses something OpenSCAD will drop (`DEPRECATED:`); counts as a warning.
    Deprecation,
}

impl Severity {
    /// Whether `--hardwarnings` stops on it: warnings and deprecations.
    pub fn is_warning(self) -> bool {
        matches!(self, Severity::Warning | Severity::Deprecation)
    }

    /// OpenSCAD's word for it at the start of a message line (`WARNING`, ...).
    pub fn openscad_word(self) -> &'static str {
        match self {
            Severity::Error => "ERROR",
            Severity::Warning => "WARNING",
            Severity::Deprecation => "DEPRECATED",
        }
    }
}

/// One problem found in the input, with where it is and what might fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error, warning or deprecation.
    pub severity: Severity,
    /// Where the problem is, if it has a place in the source (some of OpenSCAD's messages and
    /// the later stages' have none).
    pub span: Option<Span>,
    /// The headline, e.g. "expected `;`, found `}`".
    pub message: String,
    /// A short text shown at the span itself.
    pub label: Option<String>,
    /// Suggestions shown below the snippet.
    pub hints: Vec<String>,
}

impl Diagnostic {
    /// An error at `span`.
    pub fn error(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            span: Some(span),
            message: message.into(),
            label: None,
            hints: Vec::new(),
        }
    }

    /// A warning at `span`.
    pub fn warning(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(span, message)
        }
    }

    /// A diagnostic at `span`, of any severity.
    pub fn at(severity: Severity, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity,
            ..Diagnostic::error(span, message)
        }
    }

    /// A diagnostic with no place in the source.
    pub fn unlocated(severity: Severity, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            span: None,
            ..Diagnostic::at(severity, Span::default(), message)
        }
    }

    /// The line OpenSCAD prints for it without a place: `WARNING: message`.
    pub fn openscad_line(&self) -> String {
        format!("{}: {}", self.severity.openscad_word(), self.message)
    }

    /// Sets the label shown at the span.
    pub fn with_label(mut self, label: impl Into<String>) -> Diagnostic {
        self.label = Some(label.into());
        self
    }

    /// Adds a hint.
    pub fn with_hint(mut self, hint: impl Into<String>) -> Diagnostic {
        self.hints.push(hint.into());
        self
    }
}

/// One loaded file: its name as shown in diagnostics, and its text.
#[derive(Clone, Debug)]
pub struct SourceFile {
    /// The path as given by the user (shown in diagnostics).
    pub path: PathBuf,
    /// The whole text.
    pub text: String,
    /// Byte offset of the start of each line.
    line_starts: Vec<usize>,
}

impl SourceFile {
    /// 1-based line and column (in characters) of byte offset `pos`.
    pub fn line_col(&self, pos: usize) -> (usize, usize) {
        let pos = pos.min(self.text.len());
        let line = match self.line_starts.binary_search(&pos) {
            Ok(l) => l,
            Err(l) => l - 1,
        };
        let start = self.line_starts[line];
        let mut p = pos;
        while !self.text.is_char_boundary(p) {
            p -= 1;
        }
        let col = self.text[start..p].chars().count() + 1;
        (line + 1, col)
    }
}

/// Owns the text of every loaded source file.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl SourceMap {
    /// An empty map.
    pub fn new() -> SourceMap {
        SourceMap::default()
    }

    /// Adds a file and returns its id.
    pub fn add(&mut self, path: impl Into<PathBuf>, text: String) -> FileId {
        let mut line_starts = vec![0];
        line_starts.extend(memchr_iter(b'\n', text.as_bytes()).map(|i| i + 1));
        self.files.push(SourceFile {
            path: path.into(),
            text,
            line_starts,
        });
        FileId(self.files.len() as u32 - 1)
    }

    /// The file with id `id`.
    ///
    /// # Panics
    /// If `id` was not returned by [`SourceMap::add`] on this map.
    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    /// The text of file `id`.
    pub fn text(&self, id: FileId) -> &str {
        &self.get(id).text
    }

    /// The path of file `id`.
    pub fn path(&self, id: FileId) -> &Path {
        &self.get(id).path
    }

    /// `path:line:col` of the start of `span`.
    pub fn location(&self, span: Span) -> String {
        let f = self.get(span.file);
        let (l, c) = f.line_col(span.start as usize);
        format!("{}:{}:{}", f.path.display(), l, c)
    }
}

fn memchr_iter(needle: u8, hay: &[u8]) -> impl Iterator<Item = usize> + '_ {
    hay.iter()
        .enumerate()
        .filter(move |(_, b)| **b == needle)
        .map(|(i, _)| i)
}

/// How [`render`] draws.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderOptions {
    /// ANSI colours.
    pub color: bool,
    /// ASCII-only box drawing (for snapshots and dumb terminals).
    pub ascii: bool,
}

/// Renders diagnostics like rustc: headline, `file:line:col`, the source line and a caret.
pub fn render(diags: &[Diagnostic], sources: &SourceMap, opts: RenderOptions) -> String {
    use ariadne::{CharSet, Config, IndexType, Label, Report, ReportKind, Source};
    let mut out = Vec::new();
    for d in diags {
        let Some(span) = d.span else {
            // No place to show: OpenSCAD's own line.
            out.extend_from_slice(d.openscad_line().as_bytes());
            out.push(b'\n');
            continue;
        };
        let file = sources.get(span.file);
        let name = file.path.display().to_string();
        let kind = match d.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning | Severity::Deprecation => ReportKind::Warning,
        };
        let config = Config::default()
            .with_color(opts.color)
            .with_index_type(IndexType::Byte)
            .with_char_set(if opts.ascii {
                CharSet::Ascii
            } else {
                CharSet::Unicode
            });
        // ariadne shows an empty span as nothing: widen it to the character at the position.
        let mut range = span.range();
        range.start = range.start.min(file.text.len());
        range.end = range.end.clamp(range.start, file.text.len());
        if range.is_empty() {
            let rest = &file.text[range.start..];
            range.end = range.start + rest.chars().next().map_or(0, char::len_utf8);
        }
        let mut report = Report::build(kind, (name.clone(), range.clone()))
            .with_config(config)
            .with_message(&d.message);
        // ariadne draws the underline only for a label with a message.
        let label =
            Label::new((name.clone(), range)).with_message(d.label.as_deref().unwrap_or("here"));
        report.add_label(label);
        for h in &d.hints {
            report.add_help(h);
        }
        let _ = report
            .finish()
            .write((name, Source::from(file.text.as_str())), &mut out);
    }
    String::from_utf8_lossy(&out).into_owned()
}
