//! Expressions: precedence climbing over OpenSCAD's table, unary, `^` and postfix
//! operators, primaries, strings, vectors, ranges and list-comprehension elements.

use super::*;

impl<'s> Parser<'s> {
    /// A full expression (level 1 of the precedence table).
    pub(crate) fn expr<'a>(&self, i: &'a str) -> R<'a, Expr> {
        self.nested(i, |i| self.expr_inner(i))
    }

    pub(super) fn expr_inner<'a>(&self, i: &'a str) -> R<'a, Expr> {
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

    pub(super) fn mk(&self, start: usize, kind: ExprKind) -> Expr {
        Expr {
            kind,
            span: self.span_from(start),
        }
    }

    /// Whether a token that can start an expression is at `i`.
    pub(super) fn starts_expr(&self, i: &str) -> bool {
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

    pub(super) fn ternary_tail<'a>(&self, i: &'a str, cond: Expr) -> R<'a, Expr> {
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

    pub(super) fn peek_binop(i: &str) -> Option<(BinOp, usize)> {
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

    pub(super) fn prec(op: BinOp) -> u8 {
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
    pub(super) fn binary_tail<'a>(
        &self,
        mut i: &'a str,
        mut lhs: Expr,
        min_prec: u8,
    ) -> R<'a, Expr> {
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
    pub(super) fn unary<'a>(&self, i: &'a str) -> R<'a, Expr> {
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
    pub(super) fn pow_tail<'a>(&self, i: &'a str, base: Expr) -> R<'a, Expr> {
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

    pub(super) fn postfix<'a>(&self, i: &'a str) -> R<'a, Expr> {
        let (r, p) = self.primary(i)?;
        if ends_expression(r) {
            return Ok((r, p));
        }
        self.postfix_tail(r, p)
    }

    /// Calls, indexing and member access after a primary.
    pub(super) fn postfix_tail<'a>(&self, mut i: &'a str, mut e: Expr) -> R<'a, Expr> {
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

    pub(super) fn primary<'a>(&self, i: &'a str) -> R<'a, Expr> {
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
    pub(super) fn string_literal<'a>(&self, i: &'a str, start: usize) -> R<'a, Expr> {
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
    pub(super) fn unclosed(&self, at: &str, open: &str, o: &str, c: &str) -> PErr {
        let off = self.off(open);
        let (l, col) = line_col(self.src, off);
        self.expected(at, &format!("`{c}`")).hint(format!(
            "to close the `{o}` opened at line {l}, column {col}"
        ))
    }

    /// `[` ... `]`: a vector, a range or an empty vector.
    pub(super) fn vector<'a>(&self, open: &'a str) -> R<'a, Expr> {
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
    pub(super) fn range_rest<'a>(
        &self,
        r: &'a str,
        open: &'a str,
        start: usize,
        a: Expr,
    ) -> R<'a, Expr> {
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
    pub(super) fn element<'a>(&self, i: &'a str) -> R<'a, Element> {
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

    pub(super) fn element_inner<'a>(&self, i: &'a str) -> R<'a, Element> {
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
    pub(super) fn for_args<'a>(&self, mut i: &'a str) -> R<'a, List<Argument>> {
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
