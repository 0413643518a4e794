//! The grammar: statements and expressions over the lexemes of [`super::lexer`].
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

    fn statement<'a>(&self, i: &'a str, ctx: Ctx) -> R<'a, Stmt> {
        self.nested(i, |i| self.statement_inner(i, ctx))
    }

    fn statement_inner<'a>(&self, i: &'a str, ctx: Ctx) -> R<'a, Stmt> {
        let start = self.off(i);
        let done = |rest: &'a str, kind: StmtKind| -> R<'a, Stmt> {
            Ok((
                rest,
                Stmt {
                    kind,
                    span: self.span_from(start),
                },
            ))
        };
        if let Some(rest) = self.eat(i, ";")? {
            return done(rest, StmtKind::Empty);
        }
        if let Some(mut rest) = self.eat(i, "{")? {
            let inner = match ctx {
                Ctx::Child | Ctx::Direct => Ctx::Child,
                Ctx::File | Ctx::Body => Ctx::Body,
            };
            let mut stmts = Acc::new();
            loop {
                if let Some(r) = self.eat(rest, "}")? {
                    return done(r, StmtKind::Block(list(stmts)));
                }
                if rest.is_empty() {
                    return fail(
                        PErr::new(i, 1, "unclosed `{`")
                            .label("this block is never closed")
                            .hint("add the matching `}`"),
                    );
                }
                let (r, s) = self.statement(rest, inner)?;
                stmts.push(s);
                rest = r;
            }
        }
        let (r, inc) = self.path_stmt(i, "include")?;
        if let Some(p) = inc {
            return done(r, StmtKind::Include(p));
        }
        let (r, u) = self.path_stmt(i, "use")?;
        if let Some(p) = u {
            if ctx != Ctx::File {
                return fail(
                    PErr::new(i, 3, "`use` is only allowed at the top level of a file")
                        .label("inside a block or module")
                        .hint("move this `use <...>` to file level"),
                );
            }
            return done(r, StmtKind::Use(p));
        }
        if let Some((rest, n)) = lexer::ident(i) {
            match n {
                "module" | "function" if matches!(ctx, Ctx::Child | Ctx::Direct) => {
                    return fail(
                        PErr::new(i, n.len(), format!("{n} definitions are not allowed here"))
                            .label("inside the children of a module call or an `if`")
                            .hint(format!(
                                "define the {n} at file level or directly in a module body"
                            )),
                    );
                }
                "module" => return self.module_def(i, rest, start),
                "function" => return self.function_def(i, rest, start),
                "else" => {
                    return fail(
                        PErr::new(i, 4, "`else` without a matching `if`")
                            .label("no `if` statement ends right before this")
                            .hint("an `else` must directly follow the statement of an `if`"),
                    );
                }
                _ if !is_keyword(n) => {
                    let (after_id, ()) = lexer::ws(rest)?;
                    if after_id.starts_with('=') && !after_id.starts_with("==") {
                        if ctx == Ctx::Direct {
                            return fail(
                                PErr::new(i, n.len(), "an assignment cannot be a child statement")
                                    .label(
                                        "the child of a module call or `if` must be a module call",
                                    )
                                    .hint(format!("put it in a block: `{{ {n} = ...; ... }}`")),
                            );
                        }
                        return self.assignment(i, start);
                    }
                }
                _ => {}
            }
        }
        let (rest, inst) = self.instance(i, ctx)?;
        done(rest, StmtKind::Instance(inst))
    }

    fn assignment<'a>(&self, i: &'a str, start: usize) -> R<'a, Stmt> {
        let (i, name) = self.name(i, "a variable name")?;
        let (i, ()) = self.expect(i, "=", "")?;
        let (i, value) = self.expr(i)?;
        let (i, ()) = self.expect_semicolon(i, "after the assignment")?;
        Ok((
            i,
            Stmt {
                kind: StmtKind::Assign(Assignment { name, value }),
                span: self.span_from(start),
            },
        ))
    }

    fn expect_semicolon<'a>(&self, i: &'a str, context: &str) -> R<'a, ()> {
        match self.eat(i, ";")? {
            Some(r) => Ok((r, ())),
            None => fail(self.missing_after_previous(i, &format!("`;` {context}"))),
        }
    }

    /// "expected X, found Y", pointing at the last character of the previous token (where the
    /// missing text belongs) rather than at the next token, which may be lines away.
    #[cold]
    #[inline(never)]
    fn missing_after_previous(&self, i: &str, what: &str) -> PErr {
        let (found, _) = self.found(i);
        let end = self.last_end.get();
        let mut start = end.saturating_sub(1);
        while !self.src.is_char_boundary(start) {
            start -= 1;
        }
        let at = &self.src[start..];
        let mut e =
            PErr::new(at, end - start, format!("expected {what}, found {found}")).label(format!(
                "expected {} after this",
                what.split(' ').next().unwrap_or(what)
            ));
        if let Some(c @ (')' | ']' | '}')) = i.chars().next() {
            e = e.hint(format!(
                "the `{c}` that follows has no matching opening bracket"
            ));
        }
        e
    }

    fn module_def<'a>(&self, _i: &'a str, kw_rest: &'a str, start: usize) -> R<'a, Stmt> {
        let (i, ()) = self.after(kw_rest)?;
        let (i, name) = self.name(i, "a module name after `module`")?;
        let (i, ()) = self.expect(i, "(", " after the module name")?;
        let (i, params) = self.params(i)?;
        let (i, body) = self.statement(i, Ctx::Body)?;
        Ok((
            i,
            Stmt {
                kind: StmtKind::ModuleDef(ModuleDef {
                    name,
                    params,
                    body: Box::new(body),
                }),
                span: self.span_from(start),
            },
        ))
    }

    fn function_def<'a>(&self, _i: &'a str, kw_rest: &'a str, start: usize) -> R<'a, Stmt> {
        let (i, ()) = self.after(kw_rest)?;
        let (i, name) = self.name(i, "a function name after `function`")?;
        let (i, ()) = self.expect(i, "(", " after the function name")?;
        let (i, params) = self.params(i)?;
        let i = match self.eat(i, "=")? {
            Some(r) => r,
            None => {
                return fail(
                    self.expected(i, "`=` after the function's parameters")
                        .hint("a function is defined as `function name(params) = expression;`"),
                );
            }
        };
        let (i, body) = self.expr(i)?;
        let (i, ()) = self.expect_semicolon(i, "after the function definition")?;
        Ok((
            i,
            Stmt {
                kind: StmtKind::FunctionDef(Box::new(FunctionDef { name, params, body })),
                span: self.span_from(start),
            },
        ))
    }

    /// Parameters after `(`, through `)`.
    fn params<'a>(&self, mut i: &'a str) -> R<'a, List<Param>> {
        let mut out = Acc::new();
        if let Some(r) = self.only_commas(i)? {
            return Ok((r, list(out)));
        }
        loop {
            if let Some(r) = self.eat(i, ")")? {
                return Ok((r, list(out)));
            }
            if !out.is_empty() {
                match self.eat(i, ",")? {
                    Some(r) => i = self.commas(r)?,
                    None => return fail(self.expected(i, "`,` or `)` in the parameter list")),
                }
                if let Some(r) = self.eat(i, ")")? {
                    return Ok((r, list(out)));
                }
            }
            let (r, name) = self.name(i, "a parameter name")?;
            let (r, default) = match self.eat_assign(r)? {
                Some(r) => {
                    let (r, e) = self.expr(r)?;
                    (r, Some(e))
                }
                None => (r, None),
            };
            out.push(Param { name, default });
            i = r;
        }
    }

    /// A list of nothing but commas and its `)`: `f(,)` is `f()` in OpenSCAD 2021.01.
    fn only_commas<'a>(&self, i: &'a str) -> Result<Option<&'a str>, nom::Err<PErr>> {
        if !i.starts_with(',') {
            return Ok(None);
        }
        let r = self.commas(i)?;
        self.eat(r, ")")
    }

    /// Extra commas (OpenSCAD 2021.01 accepted `f(1,,2)` and `[1,,2]`).
    fn commas<'a>(&self, mut i: &'a str) -> Result<&'a str, nom::Err<PErr>> {
        while let Some(r) = self.eat(i, ",")? {
            i = r;
        }
        Ok(i)
    }

    /// `=` but not `==`.
    fn eat_assign<'a>(&self, i: &'a str) -> Result<Option<&'a str>, nom::Err<PErr>> {
        if i.starts_with('=') && !i.starts_with("==") {
            self.eat(i, "=")
        } else {
            Ok(None)
        }
    }

    /// Arguments after `(`, through `)`.
    fn args<'a>(&self, mut i: &'a str) -> R<'a, List<Argument>> {
        let mut out = Acc::new();
        if let Some(r) = self.only_commas(i)? {
            return Ok((r, list(out)));
        }
        loop {
            if let Some(r) = self.eat(i, ")")? {
                return Ok((r, list(out)));
            }
            if !out.is_empty() {
                match self.eat(i, ",")? {
                    Some(r) => i = self.commas(r)?,
                    None => return fail(self.expected(i, "`,` or `)` in the argument list")),
                }
                if let Some(r) = self.eat(i, ")")? {
                    return Ok((r, list(out)));
                }
            } else if i.starts_with(',') {
                return fail(self.expected(i, "an argument or `)`"));
            }
            if i.is_empty() {
                return fail(self.expected(i, "an argument or `)`"));
            }
            let (r, a) = self.argument(i)?;
            out.push(a);
            i = r;
        }
    }

    fn argument<'a>(&self, i: &'a str) -> R<'a, Argument> {
        if let Some((rest, Word::Ident(n))) = lexer::word(i)
            && !is_keyword(n)
            && let (after_id, ()) = lexer::ws(rest)?
            && after_id.starts_with('=')
            && !after_id.starts_with("==")
        {
            let (r, name) = self.ident_node(i, rest, n)?;
            let (r, ()) = self.expect(r, "=", "")?;
            let (r, value) = self.expr(r)?;
            return Ok((
                r,
                Argument {
                    name: Some(name),
                    value,
                },
            ));
        }
        let (r, value) = self.expr(i)?;
        Ok((r, Argument { name: None, value }))
    }

    /// A module instantiation (with modifiers) or an `if`/`else`.
    fn instance<'a>(&self, i: &'a str, ctx: Ctx) -> R<'a, Instance> {
        let mut modifiers = Acc::new();
        let mut i = i;
        loop {
            let m = match i.as_bytes().first() {
                Some(b'!') => Modifier::Root,
                Some(b'#') => Modifier::Highlight,
                Some(b'%') => Modifier::Background,
                Some(b'*') => Modifier::Disable,
                _ => break,
            };
            modifiers.push(m);
            i = self.after(&i[1..])?.0;
        }
        if let Some("if") = lexer::alpha_word(i) {
            let (r, ()) = self.after(&i[2..])?;
            let (r, ()) = self.expect(r, "(", " after `if`")?;
            let (r, cond) = self.expr(r)?;
            let (r, ()) = self.expect(r, ")", " to close the condition")?;
            let (r, then) = self.statement(r, Ctx::Direct)?;
            let (r, otherwise) = match lexer::alpha_word(r) {
                Some("else") => {
                    let (r2, ()) = self.after(&r[4..])?;
                    let (r2, s) = self.statement(r2, Ctx::Direct)?;
                    (r2, Some(Box::new(s)))
                }
                _ => (r, None),
            };
            return Ok((
                r,
                Instance {
                    modifiers: list(modifiers),
                    kind: InstanceKind::If {
                        cond,
                        then: Box::new(then),
                        otherwise,
                    },
                    cache: EvalCache::default(),
                },
            ));
        }
        let name = match lexer::ident(i) {
            Some((rest, n))
                if !is_keyword(n) || matches!(n, "for" | "let" | "assert" | "echo" | "each") =>
            {
                self.ident_node(i, rest, n)?
            }
            _ => {
                let what = if modifiers.is_empty() {
                    "a statement"
                } else {
                    "a module instantiation after the modifier"
                };
                let mut e = self.expected(i, what);
                if i.starts_with('}') && ctx == Ctx::File {
                    e = e.hint("this `}` has no matching `{`");
                } else if i.starts_with(')') || i.starts_with(']') {
                    e = e.hint("this bracket has no matching opening bracket");
                }
                return fail(e);
            }
        };
        let (r, name) = name;
        let r = match self.eat(r, "(")? {
            Some(r) => r,
            None => {
                let mut e = self.expected(r, &format!("`(` after module name `{}`", name.name));
                if r.starts_with('=') {
                    e = e.hint("`==` compares; to assign a variable write `name = value;`");
                } else {
                    e = e.hint(format!(
                        "a module is called as `{}(...);`, a variable is set as `{} = value;`",
                        name.name, name.name
                    ));
                }
                return fail(e);
            }
        };
        let (r, args) = self.args(r)?;
        let (r, child) = match r.is_empty() {
            true => {
                return fail(
                    self.missing_after_previous(r, &format!("`;` after `{}(...)`", name.name))
                        .hint("end the module instantiation with `;` or give it children"),
                );
            }
            false => self.statement(r, Ctx::Direct)?,
        };
        Ok((
            r,
            Instance {
                modifiers: list(modifiers),
                kind: InstanceKind::Call {
                    name,
                    args,
                    child: Box::new(child),
                },
                cache: EvalCache::default(),
            },
        ))
    }

    // ---------------------------------------------------------------------------- expressions

    /// A full expression (level 1 of the precedence table).
    pub(crate) fn expr<'a>(&self, i: &'a str) -> R<'a, Expr> {
        self.nested(i, |i| self.expr_inner(i))
    }

    fn expr_inner<'a>(&self, i: &'a str) -> R<'a, Expr> {
        let start = self.off(i);
        if let Some(kw @ ("function" | "let" | "assert" | "echo")) = lexer::alpha_word(i) {
            let (r, ()) = self.after(&i[kw.len()..])?;
            let (r, ()) = self.expect(r, "(", &format!(" after `{kw}`"))?;
            if kw == "function" {
                let (r, params) = self.params(r)?;
                let (r, body) = self.expr(r)?;
                return Ok((
                    r,
                    self.mk(start, ExprKind::Function(params, Box::new(body))),
                ));
            }
            let (r, args) = self.args(r)?;
            if kw == "let" {
                let (r, body) = self.expr(r)?;
                return Ok((r, self.mk(start, ExprKind::Let(args, Box::new(body)))));
            }
            let (r, body) = if self.starts_expr(r) {
                let (r, b) = self.expr(r)?;
                (r, Some(Box::new(b)))
            } else {
                (r, None)
            };
            let kind = if kw == "assert" {
                ExprKind::Assert(args, body)
            } else {
                ExprKind::Echo(args, body)
            };
            return Ok((r, self.mk(start, kind)));
        }
        let (r, lhs) = self.unary(i)?;
        if ends_expression(r) {
            return Ok((r, lhs));
        }
        let (r, e) = self.binary_tail(r, lhs, 0)?;
        self.ternary_tail(r, e)
    }

    fn mk(&self, start: usize, kind: ExprKind) -> Expr {
        Expr {
            kind,
            span: self.span_from(start),
        }
    }

    /// Whether a token that can start an expression is at `i`.
    fn starts_expr(&self, i: &str) -> bool {
        match i.as_bytes().first() {
            None => false,
            Some(b'(' | b'[' | b'!' | b'+' | b'-' | b'~' | b'"' | b'.') => {
                !i.starts_with("!=") && (!i.starts_with('.') || lexer::word(i).is_some())
            }
            Some(_) => match lexer::word(i) {
                Some((_, Word::Number(_))) => true,
                Some((_, Word::Ident(n))) => {
                    !is_keyword(n)
                        || matches!(
                            n,
                            "true" | "false" | "undef" | "let" | "assert" | "echo" | "function"
                        )
                }
                None => false,
            },
        }
    }

    fn ternary_tail<'a>(&self, i: &'a str, cond: Expr) -> R<'a, Expr> {
        let Some(r) = self.eat(i, "?")? else {
            return Ok((i, cond));
        };
        let start = cond.span.start as usize;
        let (r, a) = self.expr(r)?;
        let (r, ()) = self.expect(r, ":", " in the conditional expression `c ? a : b`")?;
        let (r, b) = self.expr(r)?;
        Ok((
            r,
            self.mk(
                start,
                ExprKind::Ternary(Box::new(cond), Box::new(a), Box::new(b)),
            ),
        ))
    }

    fn peek_binop(i: &str) -> Option<(BinOp, usize)> {
        use BinOp::*;
        let b = i.as_bytes();
        let two = |c: u8| b.get(1) == Some(&c);
        Some(match *b.first()? {
            b'|' if two(b'|') => (Or, 2),
            b'|' => (BitOr, 1),
            b'&' if two(b'&') => (And, 2),
            b'&' => (BitAnd, 1),
            b'=' if two(b'=') => (Eq, 2),
            b'!' if two(b'=') => (Ne, 2),
            b'<' if two(b'=') => (Le, 2),
            b'<' if two(b'<') => (Shl, 2),
            b'<' => (Lt, 1),
            b'>' if two(b'=') => (Ge, 2),
            b'>' if two(b'>') => (Shr, 2),
            b'>' => (Gt, 1),
            b'+' => (Add, 1),
            b'-' => (Sub, 1),
            b'*' => (Mul, 1),
            b'/' => (Div, 1),
            b'%' => (Mod, 1),
            _ => return None,
        })
    }

    fn prec(op: BinOp) -> u8 {
        use BinOp::*;
        match op {
            Or => 1,
            And => 2,
            Eq | Ne => 3,
            Lt | Le | Gt | Ge => 4,
            BitOr => 5,
            BitAnd => 6,
            Shl | Shr => 7,
            Add | Sub => 8,
            Mul | Div | Mod => 9,
            Pow => 10,
        }
    }

    /// Precedence climbing over the left-associative binary levels, starting from `lhs`.
    fn binary_tail<'a>(&self, mut i: &'a str, mut lhs: Expr, min_prec: u8) -> R<'a, Expr> {
        let mut chained = 0u32;
        while let Some((op, len)) = Self::peek_binop(i) {
            let p = Self::prec(op);
            if p < min_prec {
                break;
            }
            chained += 1;
            if self.depth.get() + chained >= MAX_DEPTH {
                return fail(
                    PErr::new(i, len, "nesting too deep")
                        .label("too many chained operators")
                        .hint(format!(
                            "scadbeam accepts at most {MAX_DEPTH} nested levels; split the \
                             expression into several assignments"
                        )),
                );
            }
            let (r, ()) = self.after(&i[len..])?;
            let (r, first) = self.unary(r)?;
            // Bind tighter operators on the right first.
            let (r, rhs) = self.nested(r, |r| self.binary_tail(r, first, p + 1))?;
            let start = lhs.span.start as usize;
            lhs = self.mk(start, ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)));
            i = r;
        }
        Ok((i, lhs))
    }

    /// Prefix `+ - ! ~`, then an exponent.
    fn unary<'a>(&self, i: &'a str) -> R<'a, Expr> {
        let start = self.off(i);
        let op = match i.as_bytes().first() {
            Some(b'-') => UnOp::Neg,
            Some(b'+') => UnOp::Plus,
            Some(b'!') if !i.starts_with("!=") => UnOp::Not,
            Some(b'~') => UnOp::BitNot,
            _ => {
                let (r, base) = self.postfix(i)?;
                if ends_expression(r) {
                    return Ok((r, base));
                }
                return self.pow_tail(r, base);
            }
        };
        let (r, ()) = self.after(&i[1..])?;
        let (r, e) = self.nested(r, |r| self.unary(r))?;
        // `-` on a number as written is a negative literal, as OpenSCAD folds it (and it saves
        // a node for every negative coordinate). `--2` stays a negation of `-2`.
        if let (UnOp::Neg, ExprKind::Number(v)) = (op, &e.kind)
            && self.src.as_bytes()[e.span.start as usize] != b'-'
        {
            return Ok((r, self.mk(start, ExprKind::Number(-v))));
        }
        Ok((r, self.mk(start, ExprKind::Unary(op, Box::new(e)))))
    }

    /// `base ^ unary` (right-associative through the unary operand).
    fn pow_tail<'a>(&self, i: &'a str, base: Expr) -> R<'a, Expr> {
        let Some(r) = self.eat(i, "^")? else {
            return Ok((i, base));
        };
        let (r, exp) = self.nested(r, |r| self.unary(r))?;
        let start = base.span.start as usize;
        Ok((
            r,
            self.mk(
                start,
                ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(exp)),
            ),
        ))
    }

    fn postfix<'a>(&self, i: &'a str) -> R<'a, Expr> {
        let (r, p) = self.primary(i)?;
        if ends_expression(r) {
            return Ok((r, p));
        }
        self.postfix_tail(r, p)
    }

    /// Calls, indexing and member access after a primary.
    fn postfix_tail<'a>(&self, mut i: &'a str, mut e: Expr) -> R<'a, Expr> {
        let start = e.span.start as usize;
        let mut chained = 0u32;
        loop {
            // Each postfix operator nests the tree one level deeper.
            chained += 1;
            if self.depth.get() + chained >= MAX_DEPTH {
                return fail(
                    PErr::new(i, 1, "nesting too deep")
                        .label("too many chained calls, indexes or members")
                        .hint(format!(
                            "scadbeam accepts at most {MAX_DEPTH} nested levels; split the \
                             expression into several assignments"
                        )),
                );
            }
            if let Some(r) = self.eat(i, "(")? {
                let (r, args) = self.nested(r, |r| self.args(r))?;
                e = self.mk(start, ExprKind::Call(Box::new(e), args));
                i = r;
            } else if let Some(r) = self.eat(i, "[")? {
                let (r, idx) = self.expr(r)?;
                let (r, ()) = self.expect(r, "]", " to close the index")?;
                e = self.mk(start, ExprKind::Index(Box::new(e), Box::new(idx)));
                i = r;
            } else if i.starts_with('.')
                && !lexer::word(i).is_some_and(|(_, w)| matches!(w, Word::Number(_)))
            {
                let (r, ()) = self.after(&i[1..])?;
                let (r, m) = self.name(r, "a member name after `.`")?;
                e = self.mk(start, ExprKind::Member(Box::new(e), m.name));
                i = r;
            } else {
                return Ok((i, e));
            }
        }
    }

    fn primary<'a>(&self, i: &'a str) -> R<'a, Expr> {
        let start = self.off(i);
        if let Some((rest, w)) = lexer::word(i) {
            let kind = match w {
                Word::Number(text) => ExprKind::Number(lexer::number_value(text)),
                Word::Ident("true") => ExprKind::Bool(true),
                Word::Ident("false") => ExprKind::Bool(false),
                Word::Ident("undef") => ExprKind::Undef,
                Word::Ident(n) if is_keyword(n) => {
                    let mut e = self.expected(i, "an expression");
                    if matches!(n, "let" | "assert" | "echo" | "function") {
                        e = e.hint(format!(
                            "`{n}(...)` extends to the end of the expression; wrap it in parentheses here"
                        ));
                    }
                    return fail(e);
                }
                Word::Ident(n @ ("include" | "use"))
                    if rest
                        .trim_start_matches([' ', '\t', '\r', '\n'])
                        .starts_with('<') =>
                {
                    // OpenSCAD's lexer takes `include <` and `use <` anywhere as the start of
                    // a path, so they cannot be a variable compared with `<`.
                    return fail(
                        PErr::new(i, n.len(), format!("`{n} <...>` inside an expression"))
                            .label(format!("`{n}` followed by `<` starts a file path"))
                            .hint(format!(
                                "`{n} <file>` is a statement; to compare a variable named \
                                 `{n}`, rename it"
                            )),
                    );
                }
                Word::Ident(n) => ExprKind::Var(n.into(), VarCache::default()),
            };
            let (r, ()) = self.after(rest)?;
            return Ok((r, self.mk(start, kind)));
        }
        match i.as_bytes().first() {
            Some(b'"') => self.string_literal(i, start),
            Some(b'(') => {
                let (r, ()) = self.after(&i[1..])?;
                let (r, e) = self.expr(r)?;
                match self.eat(r, ")")? {
                    Some(r) => Ok((
                        r,
                        Expr {
                            span: self.span_from(start),
                            ..e
                        },
                    )),
                    None => fail(self.unclosed(r, i, "(", ")")),
                }
            }
            Some(b'[') => self.vector(i),
            _ => {
                let mut e = self.expected(i, "an expression");
                if i.starts_with(';') || i.starts_with(')') || i.starts_with(',') {
                    e = e.label("a value is missing here");
                }
                fail(e)
            }
        }
    }

    /// A string literal (kept out of line: `primary` is hot and strings are not).
    #[inline(never)]
    fn string_literal<'a>(&self, i: &'a str, start: usize) -> R<'a, Expr> {
        let mut ws = Vec::new();
        let (rest, s) = lexer::string(i, &mut ws)?;
        for w in ws {
            let off = w.at - self.src.as_ptr() as usize;
            self.warnings.borrow_mut().push(
                Diagnostic::warning(Span::new(self.file, off, off + w.len), w.message)
                    .with_label("unknown escape")
                    .with_hint("valid escapes are \\n \\t \\r \\\\ \\\" \\xHH \\uHHHH \\UHHHHHH"),
            );
        }
        let (r, ()) = self.after(rest)?;
        Ok((r, self.mk(start, ExprKind::String(s))))
    }

    #[cold]
    #[inline(never)]
    fn unclosed(&self, at: &str, open: &str, o: &str, c: &str) -> PErr {
        let off = self.off(open);
        let (l, col) = line_col(self.src, off);
        self.expected(at, &format!("`{c}`")).hint(format!(
            "to close the `{o}` opened at line {l}, column {col}"
        ))
    }

    /// `[` ... `]`: a vector, a range or an empty vector.
    fn vector<'a>(&self, open: &'a str) -> R<'a, Expr> {
        let start = self.off(open);
        let (mut i, ()) = self.after(&open[1..])?;
        let mut elems = Acc::new();
        if i.starts_with(',') {
            i = self.commas(i)?;
            return match self.eat(i, "]")? {
                Some(r) => Ok((r, self.mk(start, ExprKind::Vector(list(elems))))),
                None => fail(self.expected(i, "`]` after the commas of an empty vector")),
            };
        }
        if let Some(r) = self.eat(i, "]")? {
            return Ok((r, self.mk(start, ExprKind::Vector(list(elems)))));
        }
        let (r, first) = self.element(i)?;
        i = r;
        let first = match first {
            Element::Expr(a) if i.starts_with(':') => {
                let (r, ()) = self.after(&i[1..])?;
                return self.range_rest(r, open, start, a);
            }
            el => el,
        };
        elems.push(first);
        loop {
            if let Some(r) = self.eat(i, "]")? {
                return Ok((r, self.mk(start, ExprKind::Vector(list(elems)))));
            }
            match self.eat(i, ",")? {
                Some(r) => i = self.commas(r)?,
                None => {
                    let e = self.expected(i, "`,` or `]`");
                    let (l, col) = line_col(self.src, start);
                    return fail(e.hint(format!(
                        "inside the vector opened at line {l}, column {col}"
                    )));
                }
            }
            if let Some(r) = self.eat(i, "]")? {
                return Ok((r, self.mk(start, ExprKind::Vector(list(elems)))));
            }
            let (r, e) = self.element(i)?;
            elems.push(e);
            i = r;
        }
    }

    /// The rest of a range after `[start :`.
    fn range_rest<'a>(&self, r: &'a str, open: &'a str, start: usize, a: Expr) -> R<'a, Expr> {
        let (r, b) = self.expr(r)?;
        let (r, kind) = match self.eat(r, ":")? {
            Some(r2) => {
                let (r2, c) = self.expr(r2)?;
                (
                    r2,
                    ExprKind::Range {
                        start: Box::new(a),
                        step: Some(Box::new(b)),
                        end: Box::new(c),
                    },
                )
            }
            None => (
                r,
                ExprKind::Range {
                    start: Box::new(a),
                    step: None,
                    end: Box::new(b),
                },
            ),
        };
        match self.eat(r, "]")? {
            Some(r) => Ok((r, self.mk(start, kind))),
            None => fail(self.unclosed(r, open, "[", "]")),
        }
    }

    /// A vector element: an expression or a list-comprehension generator.
    fn element<'a>(&self, i: &'a str) -> R<'a, Element> {
        // A plain value (the common case) nests through `expr` alone; only generators and
        // parentheses add a level of their own.
        let generator = i.starts_with('(')
            || matches!(lexer::alpha_word(i), Some("for" | "each" | "if" | "let"));
        if !generator {
            let (r, e) = self.expr(i)?;
            return Ok((r, Element::Expr(e)));
        }
        self.nested(i, |i| self.element_inner(i))
    }

    fn element_inner<'a>(&self, i: &'a str) -> R<'a, Element> {
        let start = self.off(i);
        let comp = |r: &'a str, kind: CompKind| -> R<'a, Element> {
            Ok((
                r,
                Element::Comp(Box::new(Comprehension {
                    kind,
                    span: self.span_from(start),
                })),
            ))
        };
        match lexer::alpha_word(i).map(|w| (&i[w.len()..], w)) {
            Some((rest, "for")) => {
                let (r, ()) = self.after(rest)?;
                let (r, ()) = self.expect(r, "(", " after `for`")?;
                let (r, init) = self.for_args(r)?;
                if let Some(r) = self.eat(r, ";")? {
                    let (r, cond) = self.expr(r)?;
                    let (r, ()) = self.expect(r, ";", " after the loop condition")?;
                    let (r, update) = self.args(r)?;
                    let (r, body) = self.element(r)?;
                    return comp(
                        r,
                        CompKind::ForC {
                            init,
                            cond,
                            update,
                            body,
                        },
                    );
                }
                let (r, ()) = self.expect(r, ")", " to close `for (...)`")?;
                let (r, body) = self.element(r)?;
                return comp(r, CompKind::For(init, body));
            }
            Some((rest, "each")) => {
                let (r, ()) = self.after(rest)?;
                let (r, body) = self.element(r)?;
                return comp(r, CompKind::Each(body));
            }
            Some((rest, "if")) => {
                let (r, ()) = self.after(rest)?;
                let (r, ()) = self.expect(r, "(", " after `if`")?;
                let (r, cond) = self.expr(r)?;
                let (r, ()) = self.expect(r, ")", " to close the condition")?;
                let (r, then) = self.element(r)?;
                let (r, otherwise) = match lexer::alpha_word(r) {
                    Some("else") => {
                        let (r2, ()) = self.after(&r[4..])?;
                        let (r2, e) = self.element(r2)?;
                        (r2, Some(e))
                    }
                    _ => (r, None),
                };
                return comp(
                    r,
                    CompKind::If {
                        cond,
                        then,
                        otherwise,
                    },
                );
            }
            Some((rest, "let")) => {
                let (r, ()) = self.after(rest)?;
                let (r, ()) = self.expect(r, "(", " after `let`")?;
                let (r, args) = self.args(r)?;
                let (r, body) = self.element(r)?;
                // `let (...) expr` is the let-expression; the value is the same either way.
                return match body {
                    Element::Expr(e) => {
                        let e = self.mk(start, ExprKind::Let(args, Box::new(e)));
                        Ok((r, Element::Expr(e)))
                    }
                    body => comp(r, CompKind::Let(args, body)),
                };
            }
            _ => {}
        }
        if let Some(after_paren) = i.strip_prefix('(') {
            let (r, ()) = self.after(after_paren)?;
            let (r, inner) = self.element(r)?;
            let Some(r) = self.eat(r, ")")? else {
                return fail(self.unclosed(r, i, "(", ")"));
            };
            return match inner {
                Element::Expr(e) => {
                    // A parenthesised expression: continue it as an expression.
                    let p = Expr {
                        span: self.span_from(start),
                        ..e
                    };
                    let (r, p) = self.postfix_tail(r, p)?;
                    let (r, p) = self.pow_tail(r, p)?;
                    let (r, p) = self.binary_tail(r, p, 0)?;
                    let (r, p) = self.ternary_tail(r, p)?;
                    Ok((r, Element::Expr(p)))
                }
                Element::Comp(mut c) => {
                    c.span = self.span_from(start);
                    Ok((r, Element::Comp(c)))
                }
            };
        }
        let (r, e) = self.expr(i)?;
        Ok((r, Element::Expr(e)))
    }

    /// The arguments of a `for (` in a comprehension: up to `)` or `;` (not consumed).
    fn for_args<'a>(&self, mut i: &'a str) -> R<'a, List<Argument>> {
        let mut out = Acc::new();
        loop {
            if i.starts_with(')') || i.starts_with(';') {
                return Ok((i, list(out)));
            }
            if !out.is_empty() {
                match self.eat(i, ",")? {
                    Some(r) => i = self.commas(r)?,
                    None => return fail(self.expected(i, "`,`, `;` or `)` in `for (...)`")),
                }
                if i.starts_with(')') || i.starts_with(';') {
                    return Ok((i, list(out)));
                }
            }
            if i.is_empty() {
                return fail(self.expected(i, "a loop variable or `)`"));
            }
            let (r, a) = self.argument(i)?;
            out.push(a);
            i = r;
        }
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
