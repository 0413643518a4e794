//! The abstract syntax tree of an OpenSCAD file.
//!
//! Every node carries a [`Span`]. `include` and `use` stay nodes here; evaluation resolves them.
//! Nothing in the tree is evaluated: `*` (disable) is kept as a modifier so that a dump shows it.

use crate::diag::Span;

/// A name: an identifier, stored inline when short (no allocation for names of up to 23 bytes).
pub type Name = smol_str::SmolStr;

/// A list in the tree, allocated once at its exact length.
pub type List<T> = Box<[T]>;

/// An identifier with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The name as written (`$fn`, `cube`, `2e`).
    pub name: Name,
    /// Where it is written.
    pub span: Span,
}

/// A parsed file.
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    /// Top-level statements in source order (including `use` and `include`).
    pub stmts: List<Stmt>,
    /// The whole file.
    pub span: Span,
}

/// A statement.
#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    /// What statement it is.
    pub kind: StmtKind,
    /// From its first to its last character.
    pub span: Span,
}

/// The kinds of statement.
#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    /// A lone `;`.
    Empty,
    /// `{ ... }`. At file level a block opens no scope; after a module call it is the child list.
    Block(List<Stmt>),
    /// `name = expr;`
    Assign(Assignment),
    /// `module name(params) body`
    ModuleDef(ModuleDef),
    /// `function name(params) = expr;`
    FunctionDef(Box<FunctionDef>),
    /// A module instantiation or `if`/`else`, with its modifiers.
    Instance(Instance),
    /// `include <path>`: textual inclusion.
    Include(PathRef),
    /// `use <path>`: import the file's modules and functions.
    Use(PathRef),
}

/// `name = expr` (statement, argument or parameter with default).
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// The variable.
    pub name: Ident,
    /// Its value.
    pub value: Expr,
}

/// A module definition.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleDef {
    /// The module's name.
    pub name: Ident,
    /// Its parameters.
    pub params: List<Param>,
    /// Its body (usually a block).
    pub body: Box<Stmt>,
}

/// A function definition.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionDef {
    /// The function's name.
    pub name: Ident,
    /// Its parameters.
    pub params: List<Param>,
    /// Its body.
    pub body: Expr,
}

/// A parameter with an optional default.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The parameter's name.
    pub name: Ident,
    /// The default value, evaluated in the defining scope.
    pub default: Option<Expr>,
}

impl Param {
    /// The whole parameter, from its name to the end of its default.
    pub fn span(&self) -> Span {
        match &self.default {
            Some(d) => self.name.span.join(d.span),
            None => self.name.span,
        }
    }
}

/// A call argument, positional or named.
#[derive(Clone, Debug, PartialEq)]
pub struct Argument {
    /// `Some` for `name = value`.
    pub name: Option<Ident>,
    /// The value.
    pub value: Expr,
}

impl Argument {
    /// The whole argument, from its name (if any) to the end of its value.
    pub fn span(&self) -> Span {
        match &self.name {
            Some(n) => n.span.join(self.value.span),
            None => self.value.span,
        }
    }
}

/// The path of an `include` or `use`, as written between `<` and `>`.
#[derive(Clone, Debug, PartialEq)]
pub struct PathRef {
    /// The path text.
    pub path: String,
    /// The span of the path text (inside the angle brackets).
    pub path_span: Span,
}

/// A modifier character in front of a module instantiation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Modifier {
    /// `!`: show only this subtree.
    Root,
    /// `#`: highlight.
    Highlight,
    /// `%`: background (transparent, not part of the model).
    Background,
    /// `*`: disabled (removed).
    Disable,
}

impl Modifier {
    /// The character that writes the modifier.
    pub fn symbol(self) -> char {
        match self {
            Modifier::Root => '!',
            Modifier::Highlight => '#',
            Modifier::Background => '%',
            Modifier::Disable => '*',
        }
    }
}

/// A module instantiation (or `if`/`else`) with the modifiers written before it.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Modifiers in source order.
    pub modifiers: List<Modifier>,
    /// The call or the conditional.
    pub kind: InstanceKind,
    /// The evaluator's memo of what the program defines of the called name.
    pub cache: EvalCache,
}

/// The evaluator's memo in a syntax node is not syntax: it clones empty, compares equal to any
/// other and prints as `_`.
macro_rules! not_syntax {
    ($t:ident) => {
        impl Clone for $t {
            fn clone(&self) -> Self {
                $t::default()
            }
        }

        impl PartialEq for $t {
            fn eq(&self, _: &Self) -> bool {
                true
            }
        }

        impl std::fmt::Debug for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("_")
            }
        }
    };
}

/// A byte the evaluator keeps in a syntax node (what it found out about the node once). Not
/// part of the syntax: it compares equal to any other, clones empty and prints as nothing.
#[derive(Default)]
pub struct EvalCache(pub std::cell::Cell<u8>);

not_syntax!(EvalCache);

/// Module call or conditional.
#[derive(Clone, Debug, PartialEq)]
pub enum InstanceKind {
    /// `name(args) child`
    Call {
        /// The module name (`for`, `let`, `echo`, `assert`, `each` are valid names too).
        name: Ident,
        /// Arguments.
        args: List<Argument>,
        /// The child statement: `;`, a block or another instance.
        child: Box<Stmt>,
    },
    /// `if (cond) then [else otherwise]`
    If {
        /// The condition.
        cond: Expr,
        /// The statement run when true.
        then: Box<Stmt>,
        /// The statement run when false.
        otherwise: Option<Box<Stmt>>,
    },
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What expression it is.
    pub kind: ExprKind,
    /// From its first to its last character.
    pub span: Span,
}

/// Unary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    /// `-x`
    Neg,
    /// `+x`
    Plus,
    /// `!x`
    Not,
    /// `~x` (bitwise, current OpenSCAD)
    BitNot,
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `||`
    Or,
    /// `&&`
    And,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `|` (bitwise, current OpenSCAD)
    BitOr,
    /// `&` (bitwise, current OpenSCAD)
    BitAnd,
    /// `<<` (current OpenSCAD)
    Shl,
    /// `>>` (current OpenSCAD)
    Shr,
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `%` (C `fmod`)
    Mod,
    /// `^` (power, right-associative)
    Pow,
}

impl BinOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        use BinOp::*;
        match self {
            Or => "||",
            And => "&&",
            Eq => "==",
            Ne => "!=",
            Lt => "<",
            Le => "<=",
            Gt => ">",
            Ge => ">=",
            BitOr => "|",
            BitAnd => "&",
            Shl => "<<",
            Shr => ">>",
            Add => "+",
            Sub => "-",
            Mul => "*",
            Div => "/",
            Mod => "%",
            Pow => "^",
        }
    }
}

impl UnOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            UnOp::Neg => "-",
            UnOp::Plus => "+",
            UnOp::Not => "!",
            UnOp::BitNot => "~",
        }
    }
}

/// Where the evaluator last found a variable: a signature of the chain of scopes it searched and
/// the position of the binding (see `eval::frame`); for the callee of a call also what the
/// program defines of the name. Not part of the syntax: it compares equal to any other, clones
/// empty and prints as nothing. Twelve bytes, so that a variable is no larger than the largest
/// other expression.
#[derive(Default)]
pub struct VarCache {
    /// Signature of the scope chain (0: nothing remembered).
    pub sig: std::cell::Cell<u64>,
    /// Slot in the scope (bits 0–15), scopes up (bits 16–23), and for a callee what the program
    /// defines of the name (bits 24–31, 0: not looked at yet).
    pub pos: std::cell::Cell<u32>,
}

impl VarCache {
    /// The remembered `(scopes up, slot)`.
    #[inline]
    pub fn position(&self) -> (u32, usize) {
        let p = self.pos.get();
        ((p >> 16) & 0xff, (p & 0xffff) as usize)
    }

    /// Remembers `(scopes up, slot)` (`hops` < 256, `slot` < 65,536), keeping the callee bits.
    #[inline]
    pub fn set_position(&self, hops: u32, slot: usize) {
        let p = self.pos.get() & 0xff00_0000;
        self.pos.set(p | (hops << 16) | slot as u32);
    }

    /// The callee bits (0: not looked at yet).
    #[inline]
    pub fn defined(&self) -> u8 {
        (self.pos.get() >> 24) as u8
    }

    /// Sets the callee bits.
    #[inline]
    pub fn set_defined(&self, d: u8) {
        self.pos
            .set((self.pos.get() & 0x00ff_ffff) | (u32::from(d) << 24));
    }
}

not_syntax!(VarCache);

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// `undef`
    Undef,
    /// `true` / `false`
    Bool(bool),
    /// A number literal (decimal, exponent or hex).
    Number(f64),
    /// A string literal, escapes decoded.
    String(String),
    /// A variable, with the evaluator's memo of where it was last found.
    Var(Name, VarCache),
    /// `[start : end]` or `[start : step : end]`.
    Range {
        /// First value.
        start: Box<Expr>,
        /// The step (the middle value of the three-part form).
        step: Option<Box<Expr>>,
        /// Last value.
        end: Box<Expr>,
    },
    /// `[elements]`, possibly with list comprehensions.
    Vector(List<Element>),
    /// Prefix operator.
    Unary(UnOp, Box<Expr>),
    /// Infix operator.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `cond ? then : otherwise`
    Ternary(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `callee(args)`
    Call(Box<Expr>, List<Argument>),
    /// `value[index]`
    Index(Box<Expr>, Box<Expr>),
    /// `value.member`
    Member(Box<Expr>, Name),
    /// `let(args) body`
    Let(List<Argument>, Box<Expr>),
    /// `assert(args) [body]`
    Assert(List<Argument>, Option<Box<Expr>>),
    /// `echo(args) [body]`
    Echo(List<Argument>, Option<Box<Expr>>),
    /// `function(params) body`
    Function(List<Param>, Box<Expr>),
}

/// One element of a vector literal: a value or a list-comprehension generator.
///
/// Plain values are by far the most common element (point lists), so they are stored as bare
/// expressions; the rarer generators are boxed. An element is then no larger than an expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Element {
    /// A plain value.
    Expr(Expr),
    /// A generator.
    Comp(Box<Comprehension>),
}

impl Element {
    /// From the element's first to its last character.
    pub fn span(&self) -> Span {
        match self {
            Element::Expr(e) => e.span,
            Element::Comp(c) => c.span,
        }
    }
}

/// A list-comprehension generator with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Comprehension {
    /// Which generator.
    pub kind: CompKind,
    /// From its first to its last character (including enclosing parentheses).
    pub span: Span,
}

/// The kinds of list-comprehension generator.
#[derive(Clone, Debug, PartialEq)]
pub enum CompKind {
    /// `for (v = ..., w = ...) body`: nested loops, first variable outermost.
    For(List<Argument>, Element),
    /// `for (init; cond; update) body`: C-style loop.
    ForC {
        /// Initial assignments.
        init: List<Argument>,
        /// Loop condition.
        cond: Expr,
        /// Assignments run after each iteration.
        update: List<Argument>,
        /// The generated element.
        body: Element,
    },
    /// `each body`: splice a list.
    Each(Element),
    /// `if (cond) then [else otherwise]`
    If {
        /// The condition.
        cond: Expr,
        /// The element generated when true.
        then: Element,
        /// The element generated when false.
        otherwise: Option<Element>,
    },
    /// `let (args) body`
    Let(List<Argument>, Element),
}
