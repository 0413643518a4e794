//! Statements: assignments, module and function definitions, parameters and arguments,
//! `include`/`use` paths and module instances with their children.

use super::*;

impl<'s> Parser<'s> {
    pub(super) fn statement<'a>(&self, i: &'a str, ctx: Ctx) -> R<'a, Stmt> {
        self.nested(i, |i| self.statement_inner(i, ctx))
    }

    pub(super) fn statement_inner<'a>(&self, i: &'a str, ctx: Ctx) -> R<'a, Stmt> {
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

    pub(super) fn assignment<'a>(&self, i: &'a str, start: usize) -> R<'a, Stmt> {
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

    pub(super) fn expect_semicolon<'a>(&self, i: &'a str, context: &str) -> R<'a, ()> {
        match self.eat(i, ";")? {
            Some(r) => Ok((r, ())),
            None => fail(self.missing_after_previous(i, &format!("`;` {context}"))),
        }
    }

    /// "expected X, found Y", pointing at the last character of the previous token (where the
    /// missing text belongs) rather than at the next token, which may be lines away.
    #[cold]
    #[inline(never)]
    pub(super) fn missing_after_previous(&self, i: &str, what: &str) -> PErr {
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

    pub(super) fn module_def<'a>(
        &self,
        _i: &'a str,
        kw_rest: &'a str,
        start: usize,
    ) -> R<'a, Stmt> {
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

    pub(super) fn function_def<'a>(
        &self,
        _i: &'a str,
        kw_rest: &'a str,
        start: usize,
    ) -> R<'a, Stmt> {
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
    pub(super) fn params<'a>(&self, mut i: &'a str) -> R<'a, List<Param>> {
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
    pub(super) fn only_commas<'a>(&self, i: &'a str) -> Result<Option<&'a str>, nom::Err<PErr>> {
        if !i.starts_with(',') {
            return Ok(None);
        }
        let r = self.commas(i)?;
        self.eat(r, ")")
    }

    /// Extra commas (OpenSCAD 2021.01 accepted `f(1,,2)` and `[1,,2]`).
    pub(super) fn commas<'a>(&self, mut i: &'a str) -> Result<&'a str, nom::Err<PErr>> {
        while let Some(r) = self.eat(i, ",")? {
            i = r;
        }
        Ok(i)
    }

    /// `=` but not `==`.
    pub(super) fn eat_assign<'a>(&self, i: &'a str) -> Result<Option<&'a str>, nom::Err<PErr>> {
        if i.starts_with('=') && !i.starts_with("==") {
            self.eat(i, "=")
        } else {
            Ok(None)
        }
    }

    /// Arguments after `(`, through `)`.
    pub(super) fn args<'a>(&self, mut i: &'a str) -> R<'a, List<Argument>> {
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

    pub(super) fn argument<'a>(&self, i: &'a str) -> R<'a, Argument> {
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
    pub(super) fn instance<'a>(&self, i: &'a str, ctx: Ctx) -> R<'a, Instance> {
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
}
