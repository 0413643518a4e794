//! The grammar: statements ([`stmt`]) and expressions ([`expr`]) over the lexemes of
//! [`super::lexer`]; this file holds the parser's state, its error helpers and the file rule.
//!
//! Recursive descent with nom's result type. Every decision needs at most a few bytes of lookahead,
//! so a syntax error is committed where it is found (`nom::Err::Failure`) and reported with what was
//! expected there. Expressions use precedence climbing with OpenSCAD's table (`grammar/openscad.ebnf`).
//! Recursion is bounded by [`MAX_DEPTH`]: deeper input gets a "nesting too deep" error instead of a
//! stack overflow.

use std::cell::{Cell, RefCell};

use smallvec::SmallVec;

use super::ast::*;
use super::lexer::{self, LResult, PErr, Word, fail};
use crate::diag::{Diagnostic, FileId, Span};

mod expr;
mod stmt;

/// The deepest nesting the parser accepts, in levels: each nested statement, expression,
/// parenthesis, comprehension generator, prefix operator or operand of `^` is one level, and so
/// is each operator of a chain of binary or postfix operators. A vector inside a vector costs one
/// level, so about 1000 nested brackets are accepted. Deeper input gets "nesting too deep".
pub const MAX_DEPTH: u32 = 1000;

/// Stack kept free before recursing; below it [`stacker`] continues on a new segment.
const STACK_RED_ZONE: usize = 256 * 1024;
/// The stack is checked every this many levels: far fewer levels than fit in the red zone.
const STACK_CHECK_EVERY: u32 = 8;
/// Size of each stack segment [`stacker`] allocates.
const STACK_SEGMENT: usize = 2 * 1024 * 1024;

const KEYWORDS: &[&str] = &[
    "module", "function", "if", "else", "let", "assert", "echo", "for", "each", "true", "false",
    "undef",
];

fn is_keyword(s: &str) -> bool {
    KEYWORDS.contains(&s)
}

/// Where a statement stands, which decides what it may be.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ctx {
    /// File level: everything, including `use`.
    File,
    /// A module body or a file-level block: definitions allowed.
    Body,
    /// Inside the braces of a child block: assignments and instances, no definitions.
    Child,
    /// The child statement itself, after a module call or `if`/`else`: `;`, a block, an
    /// instance or an include; no assignment, no definition.
    Direct,
}

type R<'a, T> = LResult<'a, T>;

/// Collects a list on the stack while it is short, so that the tree gets each list in a single
/// allocation of its exact length.
type Acc<T> = SmallVec<[T; 4]>;

fn list<T>(acc: Acc<T>) -> List<T> {
    acc.into_vec().into_boxed_slice()
}

/// Parser state for one file.
pub(crate) struct Parser<'s> {
    src: &'s str,
    file: FileId,
    depth: Cell<u32>,
    last_end: Cell<usize>,
    warnings: RefCell<Vec<Diagnostic>>,
}

impl<'s> Parser<'s> {
    pub(crate) fn new(src: &'s str, file: FileId) -> Self {
        Parser {
            src,
            file,
            depth: Cell::new(0),
            last_end: Cell::new(0),
            warnings: RefCell::new(Vec::new()),
        }
    }

    pub(crate) fn take_warnings(&self) -> Vec<Diagnostic> {
        std::mem::take(&mut self.warnings.borrow_mut())
    }

    fn off(&self, i: &str) -> usize {
        i.as_ptr() as usize - self.src.as_ptr() as usize
    }

    /// Converts an internal error into a diagnostic.
    pub(crate) fn diagnostic(&self, e: PErr) -> Diagnostic {
        let base = self.src.as_ptr() as usize;
        let e = e.0;
        let start = e.at.saturating_sub(base).min(self.src.len());
        let end = (start + e.len).min(self.src.len());
        let mut d = Diagnostic::error(Span::new(self.file, start, end), e.message);
        d.label = e.label;
        d.hints = e.hints;
        d
    }

    fn span_from(&self, start: usize) -> Span {
        Span::new(self.file, start, self.last_end.get().max(start))
    }

    /// Marks the end of a token at `rest` and skips the whitespace after it.
    fn after<'a>(&self, rest: &'a str) -> R<'a, ()> {
        self.last_end.set(self.off(rest));
        lexer::ws(rest)
    }

    /// Consumes `t` if the input starts with it.
    fn eat<'a>(&self, i: &'a str, t: &str) -> Result<Option<&'a str>, nom::Err<PErr>> {
        match i.strip_prefix(t) {
            Some(rest) => Ok(Some(self.after(rest)?.0)),
            None => Ok(None),
        }
    }

    /// Consumes `t` or fails with "expected `t` <context>, found ...".
    fn expect<'a>(&self, i: &'a str, t: &str, context: &str) -> R<'a, ()> {
        match self.eat(i, t)? {
            Some(rest) => Ok((rest, ())),
            None => fail(self.expected(i, &format!("`{t}`{context}"))),
        }
    }

    /// Describes the token at `i` for a message, and its length.
    #[cold]
    #[inline(never)]
    fn found(&self, i: &str) -> (String, usize) {
        if i.is_empty() {
            return ("end of file".into(), 0);
        }
        if let Some((rest, w)) = lexer::word(i) {
            let len = i.len() - rest.len();
            return match w {
                Word::Ident(s) if is_keyword(s) => (format!("keyword `{s}`"), len),
                Word::Ident(s) => (format!("`{s}`"), len),
                Word::Number(s) => (format!("number `{s}`"), len),
            };
        }
        if i.starts_with('"') {
            return ("a string".into(), 1);
        }
        for op in ["<=", ">=", "==", "!=", "&&", "||", "<<", ">>"] {
            if i.starts_with(op) {
                return (format!("`{op}`"), 2);
            }
        }
        let c = i.chars().next().unwrap_or(' ');
        (format!("`{}`", c.escape_debug()), c.len_utf8())
    }

    #[cold]
    #[inline(never)]
    fn expected(&self, i: &str, what: &str) -> PErr {
        let (found, len) = self.found(i);
        let label = if i.is_empty() {
            "the file ends here".to_string()
        } else {
            format!("unexpected {found}")
        };
        let mut e = PErr::new(i, len, format!("expected {what}, found {found}")).label(label);
        if let Some(c) = i.chars().next()
            && !c.is_ascii()
        {
            e = e.hint("characters outside ASCII are allowed only in strings and comments");
        }
        e
    }

    /// Runs `f` one nesting level deeper, or fails when that is deeper than [`MAX_DEPTH`].
    fn nested<'a, T>(&self, i: &'a str, f: impl FnOnce(&'a str) -> R<'a, T>) -> R<'a, T> {
        let d = self.depth.get();
        if d >= MAX_DEPTH {
            return fail(
                PErr::new(i, 1, "nesting too deep")
                    .label("the parser gives up here")
                    .hint(format!(
                        "scadbeam accepts at most {MAX_DEPTH} nested levels of brackets, \
                         statements and operators"
                    )),
            );
        }
        self.depth.set(d + 1);
        let r = if d.is_multiple_of(STACK_CHECK_EVERY) {
            stacker::maybe_grow(STACK_RED_ZONE, STACK_SEGMENT, || f(i))
        } else {
            f(i)
        };
        self.depth.set(d);
        r
    }

    fn ident_node<'a>(&self, i: &'a str, rest: &'a str, name: &str) -> R<'a, Ident> {
        let start = self.off(i);
        let (rest, ()) = self.after(rest)?;
        Ok((
            rest,
            Ident {
                name: name.into(),
                span: self.span_from(start),
            },
        ))
    }

    /// A non-keyword identifier, or an error saying `what` was expected.
    fn name<'a>(&self, i: &'a str, what: &str) -> R<'a, Ident> {
        match lexer::ident(i) {
            Some((rest, n)) if !is_keyword(n) => self.ident_node(i, rest, n),
            Some((_, n)) => fail(
                self.expected(i, what)
                    .hint(format!("`{n}` is a keyword and cannot be used as a name")),
            ),
            None => fail(self.expected(i, what)),
        }
    }

    // ----------------------------------------------------------------------------- statements

    /// A whole file.
    pub(crate) fn file(&self) -> Result<File, nom::Err<PErr>> {
        let (mut i, ()) = lexer::ws(self.src)?;
        let mut stmts = Acc::new();
        while !i.is_empty() {
            let (rest, s) = self.statement(i, Ctx::File)?;
            stmts.push(s);
            i = rest;
        }
        Ok(File {
            stmts: list(stmts),
            span: Span::new(self.file, 0, self.src.len()),
        })
    }

    /// `include <...>` or `use <...>` if `i` starts with one (keyword, optional space, `<`).
    fn path_stmt<'a>(&self, i: &'a str, kw: &str) -> R<'a, Option<PathRef>> {
        let Some(rest) = i.strip_prefix(kw) else {
            return Ok((i, None));
        };
        let after_kw = rest.trim_start_matches([' ', '\t', '\r', '\n']);
        let Some(p) = after_kw.strip_prefix('<') else {
            return Ok((i, None));
        };
        if rest
            .as_bytes()
            .first()
            .is_some_and(|&b| lexer::is_word_byte(b))
        {
            return Ok((i, None));
        }
        let (after_path, raw) = lexer::angle_path(p)?;
        let path_span = Span::new(self.file, self.off(p), self.off(after_path));
        let Some(after_gt) = after_path.strip_prefix('>') else {
            return fail(
                PErr::new(i, kw.len(), format!("unterminated `{kw} <...>` path"))
                    .label("this path has no closing `>`")
                    .hint("end the path with `>`"),
            );
        };
        let path: String = raw
            .chars()
            .filter(|c| !matches!(c, '\t' | '\r' | '\n'))
            .collect();
        if path.len() != raw.len() {
            self.warnings.borrow_mut().push(
                Diagnostic::warning(path_span, format!("line break or tab inside a `{kw}` path"))
                    .with_label("this path spans several lines")
                    .with_hint("OpenSCAD drops them; write the path on one line"),
            );
        }
        let (rest, ()) = self.after(after_gt)?;
        Ok((rest, Some(PathRef { path, path_span })))
    }
}

/// Whether the next token surely ends the expression before it (no operator, call, index or
/// member can follow): a fast exit for the common case of a value followed by `,` `]` `)` `;`.
#[inline]
fn ends_expression(i: &str) -> bool {
    matches!(
        i.as_bytes().first(),
        Some(b',' | b']' | b')' | b';' | b':' | b'}') | None
    )
}

/// 1-based line and column (characters) of byte `off` in `src`.
pub(crate) fn line_col(src: &str, off: usize) -> (usize, usize) {
    let before = &src[..off.min(src.len())];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |p| p + 1);
    (line, before[line_start..].chars().count() + 1)
}
