//! Random programs: evaluation never panics, stays within its limits, evaluating the same loaded
//! program twice gives the same result (the evaluator keeps caches in the syntax tree), and the
//! `.echo` and `.csg` text equal OpenSCAD 2021.01's (`openscad`, when installed; required with
//! `SCADBEAM_REQUIRE_ORACLE=1`).
//!
//! Programs are built from fragments that exercise what the caches depend on: variables found at
//! different depths, `$` variables set by assignments, arguments, loops and `let`, arguments that
//! are not parameters, function literals, recursion, `children()`, and scopes made again and
//! again by loops.

use proptest::prelude::*;
use scadbeam::eval::{Limits, Program, evaluate_with, node::dump_csg};

/// One statement of a random program; `d` bounds the nesting.
fn stmt(d: u32) -> BoxedStrategy<String> {
    let names = prop::sample::select(vec!["a", "b", "x", "$fn", "$fa", "v", "i"]);
    let leaf = prop_oneof![
        (names.clone(), expr()).prop_map(|(n, e)| format!("{n} = {e};")),
        expr().prop_map(|e| format!("echo({e});")),
        expr().prop_map(|e| format!("sphere({e});")),
        expr().prop_map(|e| format!("cube({e}, center = true);")),
        Just("m();".to_string()),
        expr().prop_map(|e| format!("m(x = {e});")),
        expr().prop_map(|e| format!("m($fn = {e});")),
        Just("children();".to_string()),
        expr().prop_map(|e| format!("echo(f({e}), g({e}), h({e}));")),
        expr().prop_map(|e| format!("echo(f(n = {e}, x = 2), h(n = {e}, $fn = 3));")),
        expr().prop_map(|e| format!("for ($fn = [3 : {e}]) sphere(1);")),
        expr().prop_map(|e| format!("n(); n($fn = {e}); n(z = {e});")),
        expr().prop_map(|e| format!("echo([for ($x = [0 : 2]) $x + {e}]);")),
    ];
    if d == 0 {
        return leaf.boxed();
    }
    let inner = prop::collection::vec(stmt(d - 1), 1..4).prop_map(|v| v.join(" "));
    prop_oneof![
        3 => leaf,
        1 => (expr(), inner.clone()).prop_map(|(e, b)| format!("for (i = [0 : {e}]) {{ {b} }}")),
        1 => (expr(), inner.clone()).prop_map(|(e, b)| format!("let (x = {e}, $fa = 7) {{ {b} }}")),
        1 => (expr(), inner.clone(), inner.clone())
            .prop_map(|(e, t, o)| format!("if ({e}) {{ {t} }} else {{ {o} }}")),
        1 => (expr(), inner.clone()).prop_map(|(e, b)| format!("translate([{e}, 0, 0], $fs = 1) {{ {b} }}")),
        1 => inner.clone().prop_map(|b| format!("m() {{ {b} }}")),
        1 => inner.prop_map(|b| format!("{{ {b} }}")),
    ]
    .boxed()
}

/// A small expression over the variables the statements bind.
fn expr() -> BoxedStrategy<String> {
    let leaf = prop_oneof![
        (0..4i32).prop_map(|n| n.to_string()),
        prop::sample::select(vec!["a", "b", "x", "i", "$fn", "$fa", "v", "PI", "undef"])
            .prop_map(str::to_string),
    ];
    leaf.prop_recursive(3, 12, 3, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} + {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} < {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("[{a}, {b}]")),
            inner
                .clone()
                .prop_map(|a| format!("[for (i = [0 : 2]) if (i < {a}) i + {a}]")),
            inner
                .clone()
                .prop_map(|a| format!("(let (x = {a}) (function (y) x + y)(1))")),
            inner.prop_map(|a| format!("f({a})")),
        ]
    })
    .boxed()
}

/// Definitions every program starts with.
const PRELUDE: &str = "a = 1;\nfunction f(n) = n == undef ? 0 : is_num(n) && n > 0 && n < 20 ? f(n - 1) + 1 : n;\n\
    function g(n, acc = 0) = !is_num(n) || n <= 0 || n > 50 ? acc : g(n - 1, acc + x);\n\
    h = function (n) is_num(n) && n > 0 && n < 20 ? h(n - 1) : $fn;\n\
    module m(y = 2) { b = y + 1; echo(b, x, $fn, $children); children(); sphere(b); }\n\
    module n($fn = 5) { echo(z, $fn); sphere(1); m(); }\n";

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn random_programs_evaluate_the_same_twice(body in prop::collection::vec(stmt(3), 1..6)) {
        let src = format!("{PRELUDE}{}\n", body.join("\n"));
        let prog = Program::from_text(
            std::path::Path::new("/nonexistent/fuzz.scad"),
            "fuzz.scad",
            src.clone(),
        )
        .expect("the generated program parses");
        let limits = Limits {
            max_steps: 200_000,
            max_nodes: 20_000,
            max_vector_len: 10_000,
            max_echo_bytes: 1 << 20,
        };
        let first = evaluate_with(&prog, limits);
        let second = evaluate_with(&prog, limits);
        prop_assert_eq!(&first.log, &second.log, "{}", src);
        prop_assert_eq!(dump_csg(&first.top), dump_csg(&second.top), "{}", src);
        prop_assert_eq!(first.aborted, second.aborted);
    }
}

mod common;

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// The same random programs against OpenSCAD 2021.01 itself: `.echo` and `.csg` text equal.
    #[test]
    fn random_programs_match_openscad(body in prop::collection::vec(stmt(2), 1..5)) {
        if !common::have_openscad() {
            return Ok(());
        }
        let src = format!("{PRELUDE}{}\n", body.join("\n"));
        let dir = std::env::temp_dir().join(format!("scadbeam-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = dir.join("fuzz.scad");
        std::fs::write(&model, &src).unwrap();
        let theirs = |ext: &str| {
            let out = dir.join(format!("fuzz.{ext}"));
            let _ = std::fs::remove_file(&out);
            std::process::Command::new("openscad")
                .arg("-o")
                .arg(&out)
                .arg("fuzz.scad")
                .current_dir(&dir)
                .output()
                .expect("openscad runs");
            std::fs::read_to_string(&out).unwrap_or_default()
        };
        let (echo, csg) = (theirs("echo"), theirs("csg"));
        let prog = Program::load(&model).expect("parses");
        let ev = scadbeam::eval::evaluate(&prog);
        let mut ours_echo = String::new();
        for l in &ev.log {
            ours_echo.push_str(l);
            ours_echo.push('\n');
        }
prop_assert_eq!(&ours_echo, &echo, "echo of:\n{}", src);
        let ours_csg = if ev.aborted { String::new() } else { dump_csg(&ev.top) };
        if !ev.aborted {
            prop_assert_eq!(&ours_csg, &csg, "csg of:\n{}", src);
        }
    }
}
