//! Snapshot tests of rendered syntax diagnostics: one per kind of error (and the lexer warnings).
//!
//! Each case also asserts the line the diagnostic points at, so a snapshot cannot drift to a
//! wrong place unnoticed.

use scadbeam::diag::{self, RenderOptions, Severity, SourceMap};
use scadbeam::syntax;

/// Parses `src` as `input.scad`; returns the rendered diagnostics and the line of the last one.
fn diagnose(src: &str) -> (String, usize, Severity) {
    let mut map = SourceMap::new();
    let id = map.add("input.scad", src.to_string());
    let diags = match syntax::parse(map.text(id), id) {
        Ok(p) => p.warnings,
        Err(d) => d,
    };
    let last = diags.last().expect("a diagnostic");
    let (line, _) = map
        .get(id)
        .line_col(last.span.expect("a syntax diagnostic has a place").start as usize);
    let opts = RenderOptions {
        color: false,
        ascii: true,
    };
    (diag::render(&diags, &map, opts), line, last.severity)
}

macro_rules! case {
    ($name:ident, $line:expr, $src:expr) => {
        case!($name, $line, Severity::Error, $src);
    };
    ($name:ident, $line:expr, $sev:expr, $src:expr) => {
        #[test]
        fn $name() {
            let src: &str = &$src;
            let (text, line, sev) = diagnose(src);
            assert_eq!(line, $line, "diagnostic on the wrong line:\n{text}");
            assert_eq!(sev, $sev);
            insta::assert_snapshot!(stringify!($name), text, src);
        }
    };
}

case!(unterminated_string, 2, "x = 1;\ns = \"abc;\ncube(1);\n");
case!(
    unterminated_block_comment,
    2,
    "cube(1);\n/* a comment\n that never ends\n"
);
case!(missing_semicolon_after_assignment, 1, "x = 1\ny = 2;\n");
case!(missing_semicolon_at_end_of_file, 1, "cube(1)");
case!(unclosed_parenthesis, 1, "x = (1 + 2;\n");
case!(unclosed_vector, 1, "x = [1, 2;\n");
case!(unclosed_block, 1, "module m() {\n  cube();\n");
case!(unmatched_closing_brace, 1, "cube(); }\n");
case!(unmatched_closing_bracket, 1, "x = 1];\n");
case!(
    unknown_escape_is_a_warning,
    1,
    Severity::Warning,
    "s = \"a\\qb\";\n"
);
case!(missing_expression, 1, "x = ;\n");
case!(missing_operand, 1, "x = 1 + ;\n");
case!(keyword_as_name, 1, "function if() = 1;\n");
case!(
    definition_in_child_block,
    2,
    "translate([1, 0, 0]) {\n  function f() = 3;\n}\n"
);
case!(use_not_at_top_level, 2, "module m() {\n  use <x.scad>\n}\n");
case!(else_without_if, 2, "cube();\nelse sphere();\n");
case!(missing_parenthesis_after_module_name, 1, "cube;\n");
case!(comparison_as_statement, 1, "x == 1;\n");
case!(missing_colon_in_ternary, 1, "x = a ? b;\n");
case!(
    unterminated_include_path,
    1,
    "include <file.scad\n\ncube();\n"
);
case!(non_ascii_outside_string, 1, "x = é;\n");
case!(missing_comma_in_vector, 1, "x = [1 2];\n");
case!(missing_comma_in_arguments, 1, "cube(1 2);\n");
case!(leading_comma_in_arguments, 1, "cube(, 1);\n");
case!(function_without_equals, 1, "function f(x) x;\n");
case!(parameter_not_a_name, 1, "module m(1) {}\n");
case!(modifier_without_instantiation, 1, "#;\n");
case!(unclosed_range, 1, "x = [1 : 2;\n");
case!(
    c_style_for_missing_semicolon,
    1,
    "x = [for (i = 0; i < 3) i];\n"
);
case!(let_expression_as_operand, 1, "x = 1 + let (a = 1) a;\n");
case!(missing_closing_parenthesis_of_call, 1, "x = max(1, 2;\n");
case!(
    missing_semicolon_before_comment,
    1,
    "x = 1 // one\n\n// two\ny = 2;\n"
);
case!(
    missing_semicolon_after_function,
    1,
    "function f() = 1\nmodule m() {}\n"
);
case!(
    assignment_as_child_statement,
    2,
    "translate([1, 0, 0])\n  x = 2;\n"
);
case!(include_inside_expression, 1, "x = include <a.scad>;\n");
case!(
    nesting_too_deep,
    1000,
    format!("x = {}1;\n", "[\n".repeat(1200))
);

#[test]
fn errors_carry_file_line_and_column() {
    let (text, _, _) = diagnose("a = 1;\nb = 2 3;\n");
    assert!(text.contains("input.scad:2:5"), "{text}");
}

#[test]
fn warnings_before_an_error_are_kept() {
    let mut map = SourceMap::new();
    let id = map.add("w.scad", "s = \"\\q\";\nx = ;".to_string());
    let diags = syntax::parse(map.text(id), id).unwrap_err();
    let sev: Vec<_> = diags.iter().map(|d| d.severity).collect();
    assert_eq!(sev, [Severity::Warning, Severity::Error]);
}
