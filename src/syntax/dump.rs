//! A deterministic, readable dump of the syntax tree (`-o file.ast`).
//!
//! One node a line, indented two spaces a level, each with its span as `@line:col-line:col`
//! (1-based, columns in characters, end exclusive). The same tree always gives the same text.

use std::fmt::Write;

use super::ast::*;
use crate::diag::Span;

/// Dumps `file`; `src` is its text (for line and column numbers).
pub fn dump(file: &File, src: &str) -> String {
    let mut d = Dumper {
        out: String::new(),
        lines: line_starts(src),
        src,
        depth: 0,
    };
    d.line("file", file.span);
    d.depth += 1;
    for s in &file.stmts {
        d.stmt(s);
    }
    d.out
}

/// Dumps `file` without spans: handy for comparing trees of differently formatted sources.
pub fn dump_without_spans(file: &File) -> String {
    let text = dump(file, "");
    text.lines()
        .map(|l| l.rsplit_once("  @").map_or(l, |(a, _)| a))
        .fold(String::new(), |mut acc, l| {
            acc.push_str(l);
            acc.push('\n');
            acc
        })
}

fn line_starts(src: &str) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            src.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        )
        .collect()
}

struct Dumper<'a> {
    out: String,
    lines: Vec<usize>,
    src: &'a str,
    depth: usize,
}

/// Formats a number so that it reads back to the same value.
pub fn number(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-6..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Dumper<'_> {
    fn pos(&self, off: usize) -> (usize, usize) {
        let line = match self.lines.binary_search(&off) {
            Ok(l) => l,
            Err(l) => l - 1,
        };
        let start = self.lines[line];
        let col = self
            .src
            .get(start..off)
            .map_or(off - start, |s| s.chars().count());
        (line + 1, col + 1)
    }

    fn line(&mut self, text: &str, span: Span) {
        for _ in 0..self.depth {
            self.out.push_str("  ");
        }
        let (l1, c1) = self.pos(span.start as usize);
        let (l2, c2) = self.pos(span.end as usize);
        let _ = writeln!(self.out, "{text}  @{l1}:{c1}-{l2}:{c2}");
    }

    fn nest(&mut self, f: impl FnOnce(&mut Self)) {
        self.depth += 1;
        f(self);
        self.depth -= 1;
    }

    fn label(&mut self, text: &str, f: impl FnOnce(&mut Self)) {
        for _ in 0..self.depth {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
        self.nest(f);
    }

    fn stmt(&mut self, s: &Stmt) {
        match &s.kind {
            StmtKind::Empty => self.line("empty", s.span),
            StmtKind::Block(b) => {
                self.line("block", s.span);
                self.nest(|d| b.iter().for_each(|s| d.stmt(s)));
            }
            StmtKind::Assign(a) => {
                self.line(&format!("assign {}", a.name.name), s.span);
                self.nest(|d| d.expr(&a.value));
            }
            StmtKind::ModuleDef(m) => {
                self.line(&format!("module {}", m.name.name), s.span);
                self.nest(|d| {
                    d.params(&m.params);
                    d.stmt(&m.body);
                });
            }
            StmtKind::FunctionDef(f) => {
                self.line(&format!("function {}", f.name.name), s.span);
                self.nest(|d| {
                    d.params(&f.params);
                    d.expr(&f.body);
                });
            }
            StmtKind::Instance(inst) => {
                let mods: String = inst.modifiers.iter().map(|m| m.symbol()).collect();
                let mods = if mods.is_empty() {
                    String::new()
                } else {
                    format!(" modifiers {mods}")
                };
                match &inst.kind {
                    InstanceKind::Call { name, args, child } => {
                        self.line(&format!("call {}{mods}", name.name), s.span);
                        self.nest(|d| {
                            d.args(args);
                            d.stmt(child);
                        });
                    }
                    InstanceKind::If {
                        cond,
                        then,
                        otherwise,
                    } => {
                        self.line(&format!("if{mods}"), s.span);
                        self.nest(|d| {
                            d.expr(cond);
                            d.label("then", |d| d.stmt(then));
                            if let Some(o) = otherwise {
                                d.label("else", |d| d.stmt(o));
                            }
                        });
                    }
                }
            }
            StmtKind::Include(p) => self.line(&format!("include <{}>", p.path), s.span),
            StmtKind::Use(p) => self.line(&format!("use <{}>", p.path), s.span),
        }
    }

    fn params(&mut self, ps: &[Param]) {
        for p in ps {
            self.line(&format!("param {}", p.name.name), p.span());
            if let Some(e) = &p.default {
                self.nest(|d| d.expr(e));
            }
        }
    }

    fn args(&mut self, args: &[Argument]) {
        for a in args {
            match &a.name {
                Some(n) => self.line(&format!("arg {}", n.name), a.span()),
                None => self.line("arg", a.span()),
            }
            self.nest(|d| d.expr(&a.value));
        }
    }

    fn expr(&mut self, e: &Expr) {
        let sp = e.span;
        match &e.kind {
            ExprKind::Undef => self.line("undef", sp),
            ExprKind::Bool(b) => self.line(&format!("{b}"), sp),
            ExprKind::Number(v) => self.line(&format!("number {}", number(*v)), sp),
            ExprKind::String(s) => self.line(&format!("string \"{}\"", s.escape_debug()), sp),
            ExprKind::Var(n, _) => self.line(&format!("var {n}"), sp),
            ExprKind::Range { start, step, end } => {
                self.line("range", sp);
                self.nest(|d| {
                    d.expr(start);
                    if let Some(s) = step {
                        d.label("step", |d| d.expr(s));
                    }
                    d.expr(end);
                });
            }
            ExprKind::Vector(elems) => {
                self.line("vector", sp);
                self.nest(|d| elems.iter().for_each(|el| d.element(el)));
            }
            ExprKind::Unary(op, a) => {
                self.line(&format!("unary {}", op.symbol()), sp);
                self.nest(|d| d.expr(a));
            }
            ExprKind::Binary(op, a, b) => {
                self.line(&format!("binary {}", op.symbol()), sp);
                self.nest(|d| {
                    d.expr(a);
                    d.expr(b);
                });
            }
            ExprKind::Ternary(c, a, b) => {
                self.line("ternary", sp);
                self.nest(|d| {
                    d.expr(c);
                    d.expr(a);
                    d.expr(b);
                });
            }
            ExprKind::Call(f, args) => {
                self.line("call", sp);
                self.nest(|d| {
                    d.expr(f);
                    d.args(args);
                });
            }
            ExprKind::Index(v, i) => {
                self.line("index", sp);
                self.nest(|d| {
                    d.expr(v);
                    d.expr(i);
                });
            }
            ExprKind::Member(v, m) => {
                self.line(&format!("member .{m}"), sp);
                self.nest(|d| d.expr(v));
            }
            ExprKind::Let(args, body) => {
                self.line("let", sp);
                self.nest(|d| {
                    d.args(args);
                    d.expr(body);
                });
            }
            ExprKind::Assert(args, body) | ExprKind::Echo(args, body) => {
                let kw = if matches!(e.kind, ExprKind::Assert(..)) {
                    "assert"
                } else {
                    "echo"
                };
                self.line(kw, sp);
                self.nest(|d| {
                    d.args(args);
                    if let Some(b) = body {
                        d.expr(b);
                    }
                });
            }
            ExprKind::Function(params, body) => {
                self.line("function-literal", sp);
                self.nest(|d| {
                    d.params(params);
                    d.expr(body);
                });
            }
        }
    }

    fn element(&mut self, el: &Element) {
        let c = match el {
            Element::Expr(e) => return self.expr(e),
            Element::Comp(c) => c,
        };
        let sp = c.span;
        match &c.kind {
            CompKind::For(args, body) => {
                self.line("lc-for", sp);
                self.nest(|d| {
                    d.args(args);
                    d.element(body);
                });
            }
            CompKind::ForC {
                init,
                cond,
                update,
                body,
            } => {
                self.line("lc-for-c", sp);
                self.nest(|d| {
                    d.label("init", |d| d.args(init));
                    d.label("cond", |d| d.expr(cond));
                    d.label("update", |d| d.args(update));
                    d.element(body);
                });
            }
            CompKind::Each(body) => {
                self.line("lc-each", sp);
                self.nest(|d| d.element(body));
            }
            CompKind::If {
                cond,
                then,
                otherwise,
            } => {
                self.line("lc-if", sp);
                self.nest(|d| {
                    d.expr(cond);
                    d.label("then", |d| d.element(then));
                    if let Some(o) = otherwise {
                        d.label("else", |d| d.element(o));
                    }
                });
            }
            CompKind::Let(args, body) => {
                self.line("lc-let", sp);
                self.nest(|d| {
                    d.args(args);
                    d.element(body);
                });
            }
        }
    }
}
