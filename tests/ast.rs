//! Snapshot tests of the syntax tree for every construct of the language.
//!
//! Most snapshots leave spans out so that the tree shape (precedence, associativity, nesting) is
//! easy to read; `spans_*` tests keep them.

use scadbeam::diag::FileId;
use scadbeam::syntax::{self, dump};

fn tree(src: &str) -> String {
    match syntax::parse(src, FileId(0)) {
        Ok(p) => dump::dump_without_spans(&p.ast),
        Err(d) => panic!("parse failed: {d:?}"),
    }
}

fn tree_with_spans(src: &str) -> String {
    let p = syntax::parse(src, FileId(0)).expect("parses");
    dump::dump(&p.ast, src)
}

macro_rules! snap {
    ($name:ident, $src:expr) => {
        #[test]
        fn $name() {
            let src: &str = $src;
            insta::assert_snapshot!(stringify!($name), tree(src), src);
        }
    };
}

// ------------------------------------------------------------------------------- statements
snap!(stmt_empty_and_blocks, "; {} { ; x = 1; { y = 2; } }");
snap!(stmt_assignment, "x = 1; $fn = 32; 3d_part = x;");
snap!(
    stmt_module_def,
    "module box(size = [1, 2, 3], center) { cube(size, center = center); children(); }"
);
snap!(stmt_module_def_single_statement, "module m() cube(1);");
snap!(stmt_function_def, "function f(a, b = 2) = a + b;");
snap!(
    stmt_nested_defs_in_module,
    "module outer() { module inner() sphere(); function g() = 1; inner(); }"
);
snap!(
    stmt_instantiation_chain,
    "translate([1, 0, 0]) rotate(45) cube(2);"
);
snap!(
    stmt_instantiation_children,
    "union() { cube(); sphere(r = 2); }"
);
snap!(
    stmt_modifiers,
    "!cube(); #sphere(); %cylinder(); *cube(2); #!%translate([0,0,1]) cube();"
);
snap!(
    stmt_if_else_chain,
    "if (a) cube(); else if (b) sphere(); else { cylinder(); }"
);
snap!(
    stmt_dangling_else_binds_inner,
    "if (a) if (b) cube(); else sphere();"
);
snap!(stmt_modifier_on_if, "#if (a) cube();");
snap!(
    stmt_keyword_module_names,
    "for (i = [0:3]) let (x = i) echo(x) assert(x >= 0) each() cube(x);"
);
snap!(
    stmt_include_use,
    "use <MCAD/gears.scad>\ninclude <lib/parts.scad>\nuse<a b.scad>; include<x>"
);
snap!(
    stmt_include_use_are_identifiers_without_angle,
    "include = 1; use = include + 1; f(use);"
);
snap!(
    stmt_child_block_assignment,
    "translate([1, 2, 3]) { a = 2; cube(a); }"
);

// ------------------------------------------------------------------------------ expressions
snap!(expr_precedence_arith, "x = 1 + 2 * 3 - 4 / 5 % 6;");
snap!(
    expr_precedence_logic,
    "x = a || b && c == d != e < f <= g > h >= i;"
);
snap!(
    expr_precedence_bitwise,
    "x = a | b & c << 1 >> 2 + 3 == ~d;"
);
snap!(expr_power_right_assoc, "x = 2 ^ 3 ^ 2;");
snap!(
    expr_power_binds_tighter_than_unary_minus,
    "x = -2 ^ 2; y = 2 ^ -1; z = -a ^ -b ^ c;"
);
snap!(
    expr_negative_literals_fold,
    "x = [-1, - 2.5, -(3), --4, -x, -2 ^ 2, -0];"
);
snap!(expr_unary_chain, "x = - + ! ~ -a; y = !!b;");
snap!(
    expr_ternary_right_assoc,
    "x = a ? b : c ? d : e; y = (a ? b : c) ? d : e;"
);
snap!(
    expr_ternary_condition_is_logic_or,
    "x = a || b ? c + 1 : d;"
);
snap!(expr_postfix, "x = v[0][1].x(3)(4).y; y = f(a, b = 2)[2];");
snap!(
    expr_let_prefix,
    "x = let (a = 1, b = a + 1) a * b; y = 1 + (let (q = 2) q);"
);
snap!(
    expr_assert_echo_prefix,
    "x = assert(a > 0, \"bad\") echo(\"a is\", a) a; y = echo(1); z = assert(true);"
);
snap!(
    expr_function_literal,
    "f = function (x, y = 2) x + y; g = function() function(a) a; h = f(1)(2);"
);
snap!(
    expr_prefix_extends_right,
    "x = let (a = 1) a ? b : c + 1; y = function(x) x == 1 ? 2 : 3;"
);
snap!(expr_parentheses, "x = (1 + 2) * 3; y = ((((a))));");
snap!(expr_literals, "x = [true, false, undef, 1, \"s\", name];");

// ---------------------------------------------------------------------------------- numbers
snap!(
    number_forms,
    "x = [1, 1., .5, 1.5, 1e3, 1E+3, 2.5e-3, .5e1, 007, 0x1F, 0xff, 1e300, 1e-10];"
);
snap!(
    number_vs_identifier_longest_match,
    "x = [2e, 1a, 1e3, 1e3x, 0x, 0x1Fg, 3d, 1.5, 1_0];"
);

// ---------------------------------------------------------------------------------- strings
snap!(
    string_escapes,
    r#"s = ["plain", "tab\tnl\ncr\rbs\\q\"", "\x41\x7f\x00", "\u263A\U01F600", "\u0000", "é☺", "multi
line"];"#
);

// --------------------------------------------------------------------- comments, whitespace
snap!(
    comments_and_whitespace,
    "// line comment\nx = /* inline */ 1; /* multi\nline */ y = 2; // end"
);
snap!(
    nbsp_and_bom_whitespace,
    "\u{feff}x\u{a0}=\u{a0}1;\u{feff}y = 2;"
);

// ------------------------------------------------------------------------ ranges and vectors
snap!(
    ranges,
    "a = [0 : 10]; b = [0 : 2 : 10]; c = [-1 : 0.5 : a + 1]; d = [a ? 1 : 2 : 3];"
);
snap!(
    vectors_and_commas,
    "a = []; b = [,]; c = [1,,2]; d = [1, 2,]; e = [[1, 2], [3, [4]]];"
);
snap!(
    comma_only_lists_are_empty,
    "cube(,); module m(,) cube(); function f(,) = 1;"
);
snap!(
    trailing_and_double_commas_in_calls,
    "cube(1,); max(1,,3); f(a, b,); function g(a, b,) = a;"
);

// --------------------------------------------------------------------- list comprehensions
snap!(lc_for, "x = [for (i = [0 : 3]) i * i];");
snap!(
    lc_for_multiple_variables,
    "x = [for (i = [0 : 1], j = [0 : 1]) [i, j]];"
);
snap!(
    lc_for_c_style,
    "x = [for (i = 0, j = 1; i < 5; i = i + 1, j = j * 2) [i, j]];"
);
snap!(lc_each, "x = [each [1, 2], each v, 3];");
snap!(
    lc_if_else,
    "x = [for (i = v) if (i > 0) i else if (i < 0) -i else 0];"
);
snap!(lc_if_without_else, "x = [if (a) 1, 2];");
snap!(
    lc_let,
    "x = [let (a = 1) for (i = [0 : a]) i]; y = [let (a = 1) a];"
);
snap!(
    lc_nested,
    "x = [for (i = [0 : 2]) for (j = [0 : i]) if (i != j) let (s = i + j) each [s, -s]];"
);
snap!(
    lc_parenthesised,
    "x = [(for (i = v) i), (if (a) 1 else 2), ((each v)), (1 + 2) * 3, let (a = 1) (for (i = [a]) i)];"
);
snap!(lc_mixed_with_values, "x = [1, for (i = v) i, 2, each w];");
snap!(
    lc_in_for_body_expression_body,
    "x = [for (i = v) (i + 1), for (i = v) [i]];"
);

// ------------------------------------------------------------------------------------- spans
#[test]
fn spans_statements_and_expressions() {
    let src = "x = 1 + 2;\nmodule m(a = 1) {\n  cube([a, 2]);\n}\n#m();\n";
    insta::assert_snapshot!(
        "spans_statements_and_expressions",
        tree_with_spans(src),
        src
    );
}

#[test]
fn spans_count_characters_not_bytes() {
    let src = "s = \"é☺\"; t = 1;";
    insta::assert_snapshot!(
        "spans_count_characters_not_bytes",
        tree_with_spans(src),
        src
    );
}

#[test]
fn spans_cover_exactly_the_node_text() {
    let src = "  foo ( 1 , b = [ 2 : 3 ] ) ;  // trailing\n";
    let p = syntax::parse(src, FileId(0)).unwrap();
    let stmt = &p.ast.stmts[0];
    assert_eq!(&src[stmt.span.range()], "foo ( 1 , b = [ 2 : 3 ] ) ;");
    let syntax::ast::StmtKind::Instance(inst) = &stmt.kind else {
        panic!("not an instance")
    };
    let syntax::ast::InstanceKind::Call { name, args, .. } = &inst.kind else {
        panic!("not a call")
    };
    assert_eq!(&src[name.span.range()], "foo");
    assert_eq!(&src[args[0].span().range()], "1");
    assert_eq!(&src[args[1].span().range()], "b = [ 2 : 3 ]");
    assert_eq!(&src[args[1].value.span.range()], "[ 2 : 3 ]");
}

#[test]
fn warnings_for_unknown_escapes_and_path_line_breaks() {
    let p = syntax::parse("s = \"a\\qb\"; include <a\nb>", FileId(0)).unwrap();
    let msgs: Vec<_> = p.warnings.iter().map(|w| w.message.as_str()).collect();
    assert_eq!(
        msgs,
        [
            "unknown escape sequence `\\q`: the backslash is dropped",
            "line break or tab inside a `include` path"
        ]
    );
    let syntax::ast::StmtKind::Include(path) = &p.ast.stmts[1].kind else {
        panic!()
    };
    assert_eq!(path.path, "ab");
}

#[test]
fn string_values_are_decoded() {
    let p = syntax::parse(r#"s = "a\tb\x41\x00\u263A\U01F600\q";"#, FileId(0)).unwrap();
    let syntax::ast::StmtKind::Assign(a) = &p.ast.stmts[0].kind else {
        panic!()
    };
    assert_eq!(
        a.value.kind,
        syntax::ast::ExprKind::String("a\tbA ☺😀q".into())
    );
}

#[test]
fn decode_source_keeps_invalid_bytes_raw() {
    let (text, raw) = syntax::decode_source(b"a\xa0=\xa01; s=\"\xc4\xd6\";");
    assert!(raw);
    assert_eq!(text, "a\u{10fea0}=\u{10fea0}1; s=\"\u{10fec4}\u{10fed6}\";");
    // A raw no-break space is whitespace, as it is to OpenSCAD.
    assert!(syntax::parse(&text, FileId(0)).is_ok());
    assert_eq!(&*syntax::encode_raw(&text), b"a\xa0=\xa01; s=\"\xc4\xd6\";");
    let (text, latin1) = syntax::decode_source("é".as_bytes());
    assert!(!latin1);
    assert_eq!(text, "é");
}
