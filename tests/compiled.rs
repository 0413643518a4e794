//! Compiled functions (`eval::compiled`) give exactly what the interpreter gives: the same log
//! (echo lines, warnings, errors and their order), node tree and abort, on every corpus file,
//! on random function-heavy programs, and on programs made to bail (warnings inside functions,
//! recursion near the limits, function literals, `$` variables). The fast path is checked to
//! be taken where it should be.

mod common;

use proptest::prelude::*;
use scadbeam::eval::node::dump_csg;
use scadbeam::eval::{Evaluated, Limits, Program, evaluate_interpreted, evaluate_with};

fn program(src: &str) -> Program {
    common::program("compiled.scad", src)
}

/// Evaluates `prog` both ways and checks that the results are equal; returns the compiled one.
fn both(prog: &Program, limits: Limits, what: &str) -> Evaluated {
    let fast = evaluate_with(prog, limits);
    let slow = evaluate_interpreted(prog, limits);
    assert_eq!(fast.log, slow.log, "{what}: the log differs");
    assert_eq!(
        dump_csg(&fast.top),
        dump_csg(&slow.top),
        "{what}: the node tree differs"
    );
    assert_eq!(fast.aborted, slow.aborted, "{what}: abort differs");
    assert_eq!(
        slow.compiled_runs,
        (0, 0),
        "{what}: interpreted run compiled"
    );
    fast
}

fn run(src: &str) -> Evaluated {
    both(&program(src), Limits::default(), src)
}

#[test]
fn every_corpus_file_gives_the_same_compiled_and_interpreted() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let limits = Limits {
        max_echo_bytes: 8 << 20,
        max_steps: 20_000_000,
        ..Limits::default()
    };
    let (mut checked, mut runs, mut bails) = (0, 0, 0);
    for path in common::scad_files(&dir) {
        let Ok(prog) = Program::load(&path) else {
            continue;
        };
        let ev = both(&prog, limits, &common::relative(&dir, &path));
        runs += ev.compiled_runs.0;
        bails += ev.compiled_runs.1;
        checked += 1;
    }
    println!("{checked} corpus files: {runs} compiled calls, {bails} bailed; same results");
    assert!(checked > 500, "only {checked} files loaded");
    assert!(runs > 1000, "the corpus ran only {runs} calls compiled");
}

#[test]
fn quicksort_and_fibonacci_run_compiled() {
    let ev = run(
        "function qs(v) = len(v) <= 1 ? v : let(p = v[floor(len(v) / 2)], \
         l = [for (x = v) if (x < p) x], e = [for (x = v) if (x == p) x], \
         g = [for (x = v) if (x > p) x]) concat(qs(l), e, qs(g));\n\
         function fib(n) = n < 2 ? n : fib(n - 1) + fib(n - 2);\n\
         echo(qs(rands(0, 100, 200, 1))[0], fib(15));\n\
         echo(qs([3, 1, 2, 3, -1]), fib(10));",
    );
    assert_eq!(ev.log.last().unwrap(), "ECHO: [-1, 1, 2, 3, 3], 55");
    // Each top-level call enters compiled code once; nothing bails.
    assert_eq!(ev.compiled_runs, (4, 0));
}

#[test]
fn a_warning_inside_a_compiled_function_is_the_interpreters() {
    // OpenSCAD 2021.01's output (checked with `openscad -o x.echo`).
    let ev = run(
        "function f(v) = [for (x = v) y];\nfunction g(n) = f([n, n]);\n\
                  echo(g(1));\necho(g(2));",
    );
    let w = "WARNING: Ignoring unknown variable 'y' in file compiled.scad, line 1";
    assert_eq!(
        ev.log,
        [w, w, "ECHO: [undef, undef]", w, w, "ECHO: [undef, undef]"]
    );
    // `f` bailed once (inside `g`) and is interpreted from then on; `g` then bails once for
    // calling it, and the comprehension in `f`'s interpreted body once on its own.
    assert_eq!(ev.compiled_runs.0, 0);
    assert!(ev.compiled_runs.1 <= 3, "{:?}", ev.compiled_runs);
}

#[test]
fn comprehensions_outside_functions_run_compiled() {
    let ev = run("n = 4;
pts = [for (i = [0 : n - 1]) let (a = i * 90) [cos(a), sin(a)]];
                  echo(pts);
module m(k) { q = [for (p = pts) if (p[0] >= 0) p * k]; echo(q); }
                  m(2);
m(3);
echo([for (s = \"ab\") s, each [1, 2], zz]);");
    assert_eq!(ev.log[0], "ECHO: [[1, 0], [0, 1], [-1, 0], [0, -1]]");
    // Three comprehensions ran compiled; the last one bailed on `zz` and was interpreted.
    assert_eq!(ev.compiled_runs, (3, 1));
}

#[test]
fn module_loops_run_compiled_and_give_the_interpreters_tree() {
    let ev = run("for (i = [0 : 3], j = [0 : 2]) translate([j, i, 0])\n\
                  if ((i + j) % 2 == 0) sphere(0.4); else cube(0.6, center = true);");
    assert_eq!(ev.compiled_runs, (1, 0));
    for body in [
        "#translate([i, 0, 0]) %cube(i + 1); *sphere(2);",
        "intersection_for (k = [0 : i]) rotate([0, 0, k * 10]) square([k + 1, 1]);",
        "color(\"red\") { cylinder(h = i, r1 = 1, r2 = 2); circle(i + 1); }",
        "color(\"nosuchcolour\") sphere(i);",
        "cube(\"x\"); sphere(r = i, d = 2);",
        "cube(size = [i, 2], center = i > 1);",
        "for (k = \"ab\", m = undef) cube(1); for (q = 5) sphere(q);",
        "for (k = [0 : 20000]) cube(k);",
        "for () cube(1);",
        "polyhedron(points = [[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces = [[0, 1, 7]]);",
        "if (i > 1) { translate([i, 0]) circle(1); } else if (i == 0) square(2);",
        "multmatrix([[1, 0, 0, i], [0, 1, 0, 0], [0, 0, 1, 0]]) mirror([1, 0, 0]) scale(i) cube();",
        "m(i);",
        "echo(i); cube(i);",
        "sphere(zz + i);",
        "translate([i, 0, 0], $fn = 3) sphere(1);",
        "let (k = i) cube(k);",
        "!cube(i);",
        "render() union() { cube(i); difference() { sphere(2); hull() cube(1); } }",
        "offset(r = i) square(2); projection(cut = true) cube(3);",
        "linear_extrude(height = i) square(1);",
        "cube(sizee = i); translate(v = [1, 0, 0], v = [2, 0, 0]) cube(1, true, 3);",
        "sphere(i, r = 2); cylinder(1, 2, 3, true, 5); circle(r = 1, $fn = 4);",
        "color(\"blue\", 0.5, 3) square(1); rotate(a = 30, v = [0, 0, 1], z = 2) cube(1);",
    ] {
        let ev = run(&format!(
            "module m(k) cube(k);\n$fn = 6;\nfor (i = [0 : 3]) {{ {body} }}\n\
             for (i = [0 : 3]) {{ {body} }}"
        ));
        assert!(ev.compiled_runs.0 + ev.compiled_runs.1 <= 4, "{body}");
    }
    // Past the node limit the interpreter reports it.
    let prog = program("for (i = [0 : 99], j = [0 : 99]) cube(1);");
    let limits = Limits {
        max_nodes: 5_000,
        ..Limits::default()
    };
    assert!(both(&prog, limits, "nodes").aborted);
}

#[test]
fn user_modules_run_compiled_and_give_the_interpreters_tree() {
    let tree = "module branch(depth, len) {\n  cylinder(h = len, r1 = len / 10, r2 = len / 14);\n\
                if (depth > 0) translate([0, 0, len]) for (a = [0 : 120 : 240])\n\
                rotate([0, 35, a]) branch(depth - 1, len * 0.7);\n}\nbranch(3, 20);";
    let ev = run(tree);
    // The outer call enters compiled code once; the recursion runs inside it.
    assert_eq!(ev.compiled_runs, (1, 0));
    for (module, call) in [
        // Assignments: later ones see earlier ones; a forward reference finds the parameter.
        (
            "module m(a, b = 2) { c = a + b + d; d = c * 2; a2 = a; cube([a2, c, d]); }",
            "m(1);",
        ),
        (
            "module m(a, b = 2) { cube(a); }",
            "m(1, 2, 3); m(z = 1); m(a = 1, a = 2); m(b = 5);",
        ),
        ("module m(a) { a = 3; cube(a); }", "m(1);"),
        ("module m(a) { echo(a); cube(a); }", "m(1);"),
        ("module m(a) { cube($children + a); }", "m(1);"),
        ("module m(a) { children(); cube(a); }", "m(1) sphere(1);"),
        ("module m(a) { module inner() cube(a); inner(); }", "m(1);"),
        (
            "module m(a) { n(a); }\nmodule n(k) sphere(k);",
            "m(1); m(2);",
        ),
        (
            "module m(a) { n(a) cube(1); }\nmodule n(k) { children(); sphere(k); }",
            "m(1);",
        ),
        (
            "module m(a) { sphere(a, $fn = 5); n($fa = 3); }\nmodule n() sphere(1);",
            "m(1);",
        ),
        ("module m(a) { cube(zz + a); }", "m(1); m(2);"),
        (
            "module m(a) { cube(a); }",
            "for (i = [0 : 3]) m(i); for (i = [0 : 3]) m(i) sphere(1);",
        ),
        (
            "module m(a) { #cube(a); %sphere(a); *cylinder(a); }",
            "m(1); !m(2);",
        ),
        ("module r(n) { if (n > 0) r(n - 1); cube(n); }", "r(3000);"),
        ("module r(n) { if (n > 0) r(n - 1); cube(n); }", "r(6000);"),
    ] {
        run(&format!("{module}\n$fn = 8;\n{call}\n{call}"));
    }
    // Past the node limit and the step limit the interpreter reports it.
    let prog = program(&format!("{tree}\nbranch(8, 20);"));
    for limits in [
        Limits {
            max_nodes: 20_000,
            ..Limits::default()
        },
        Limits {
            max_steps: 5_000,
            ..Limits::default()
        },
    ] {
        assert!(both(&prog, limits, "limits").aborted);
    }
}

#[test]
fn arguments_the_interpreter_warns_about_bail() {
    for call in [
        "f(1, 2, 3)",
        "f(z = 1)",
        "f(1, a = 2)",
        "f($fn = 3)",
        "f(b = 1, b = 2)",
        "f(a = [1, 2] + \"x\")",
    ] {
        run(&format!(
            "function f(a, b = 2) = [a, b, $fn];\nfunction g() = {call};\necho(g());\necho(g());"
        ));
    }
}

#[test]
fn what_compiled_code_does_not_do_stays_interpreted() {
    for body in [
        "echo(n) n",
        "assert(n < 3, \"big\") n",
        "assert(message = str(n), condition = n != 1) [n]",
        "assert(n) assert(n + 1 > 0) n",
        "assert() n",
        "let (a = assert(n == 3)) a",
        "assert(zz) n",
        "(function (y) y + n)(1)",
        "let($fn = 7) $fn + n",
        "[for ($i = [0 : n]) $i]",
        "[for (i = 0; i < n; i = i + 1) i]",
        "rands(0, 1, n, 3)",
        "parent_module(0)",
        "[for (i = [n : 0]) i]",
        "[for (i = [0 : -1 : n]) i]",
        "[for (i = [0 : 2e6]) i][n]",
        "is_undef(zz) ? n : 0",
        "str(n, \"x\", [n])",
        "chr(n + 64)",
        "concat([n], \"ab\", [[n]])",
        "[each [n, n], each \"ab\", each [0 : n]]",
        "search(n, [1, 2, 3])",
        "n.x",
        "[n, n, n].y",
        "lookup(n, [[0, 1], [5, 6]])",
        "$fn + $fa + n",
    ] {
        for n in ["3", "-1", "undef", "\"s\"", "[1, 2]"] {
            run(&format!(
                "function f(n) = {body};\nfunction g(n) = f(n);\necho(g({n}));\necho(g({n}));\n\
                 module m() echo(g({n}));\nm($fn = 5);"
            ));
        }
    }
}

#[test]
fn recursion_near_the_limits_is_the_interpreters() {
    // Non-tail recursion below, near and past the depth limit; tail recursion far deeper.
    for n in [100, 4_000, 6_000, 9_990, 10_010, 20_000] {
        let ev = run(&format!(
            "function r(n) = n <= 0 ? 0 : 1 + r(n - 1);\necho(r({n}));"
        ));
        if n <= 4_000 {
            assert_eq!(ev.compiled_runs, (1, 0), "r({n})");
        }
    }
    for n in [10, 300_000, 600_000, 1_000_010] {
        run(&format!(
            "function t(n, acc = 0) = n <= 0 ? acc : t(n - 1, acc + 1);\necho(t({n}));"
        ));
    }
    // Mutual recursion nests.
    run(
        "function ev(n) = n == 0 ? true : od(n - 1);\nfunction od(n) = n == 0 ? false : ev(n - 1);\n\
         echo(ev(3000), od(7), ev(12000));",
    );
}

#[test]
fn the_step_limit_stops_compiled_code_where_it_stops_the_interpreter() {
    let prog = program(
        "function s(n) = [for (i = [0 : n]) [for (j = [0 : n]) i * j]];\necho(len(s(3)));\n\
         echo(len(s(5000)));",
    );
    let limits = Limits {
        max_steps: 1_000_000,
        ..Limits::default()
    };
    let ev = both(&prog, limits, "steps");
    assert!(ev.aborted);
}

#[test]
fn scopes_that_compiled_code_resolves_statically() {
    run(
        "a = 1;\nfunction f(x, a = a) = let(a = a + x, b = a * 2, a = b + 1) \
         [a, b, [for (a = [a : a + 2], b = [a : a + 1]) [a, b]], [for (x = [1, 2]) let(x = x * 10) x]];\n\
         echo(f(1), f(1, 5), f(a = 3, x = 2));\n\
         module m(a = 10) { function g(y) = [a, y, f(y)]; echo(g(2)); }\nm();\nm(4);\n\
         b = 5;\nfunction h(x) = x + b;\nc = h(1);\necho(c);",
    );
    // A variable that holds a function is called instead of the function of the same name.
    run("function k(x) = x + 1;\nfunction w(k) = k(2);\necho(w(5), w(function (z) z * 3));");
    run("function k(x) = x + 1;\nk = function (x) x * 100;\nfunction u() = k(2);\necho(u());");
    run("function len(x) = 42;\nfunction u(v) = len(v);\necho(u([1, 2]));");
}

#[test]
fn used_and_included_functions() {
    let dir = std::env::temp_dir().join(format!("scadbeam-compiled-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("lib.scad"),
        "k = 3;\nfunction lf(x) = [for (i = [0 : x]) i * k];\nfunction lg(x) = lf(x)[x];\n\
         module lm(x) { cube(x * k); ln(x); }\nmodule ln(x) sphere(lg(x));\n",
    )
    .unwrap();
    let main = dir.join("main.scad");
    std::fs::write(
        &main,
        "use <lib.scad>\nfunction mine(x) = lg(x) + lf(1)[1];\necho(mine(2), lg(3));\n\
         module mm(x) { lm(x); translate([x, 0, 0]) lm(x + 1); }\nmm(1);\nfor (i = [0 : 2]) lm(i);\n\
         include <lib.scad>\necho(mine(4));\nmm(2);\n",
    )
    .unwrap();
    let prog = Program::load(&main).expect("loads");
    both(&prog, Limits::default(), "use/include");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A random expression over the prelude's functions and values.
fn expr() -> BoxedStrategy<String> {
    let leaf = prop::sample::select(vec![
        "0",
        "1",
        "2",
        "-3",
        "2.5",
        "undef",
        "true",
        "\"ab\"",
        "[]",
        "[3, 1, 2]",
        "[[1, 2], [3]]",
        "[0 : 3]",
        "[4 : -1 : 0]",
        "a0",
        "$fn",
        "PI",
        "zz",
    ])
    .prop_map(str::to_string);
    leaf.prop_recursive(3, 16, 3, |inner| {
        let fname = prop::sample::select(vec![
            "sq", "sum", "qs", "fl", "pairs", "dflt", "dyn", "warn", "rec", "lit", "ec", "as",
            "cnt", "rng", "tl", "pick", "len", "concat", "min", "norm", "str",
        ]);
        prop_oneof![
            (fname.clone(), inner.clone()).prop_map(|(f, a)| format!("{f}({a})")),
            (fname.clone(), inner.clone(), inner.clone())
                .prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
            (fname.clone(), inner.clone()).prop_map(|(f, a)| format!("{f}(b = {a})")),
            (fname, inner.clone()).prop_map(|(f, a)| format!("{f}(v = {a}, x = 1)")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} + {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} < {b} ? {a} : {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("{a}[{b}]")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("[{a}, {b}]")),
            inner
                .clone()
                .prop_map(|a| format!("[for (q = {a}) if (q != 1) q * 2]")),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| format!("(let (w = {b}) [for (q = {a}) if (q < w) q])")),
            inner.clone().prop_map(|a| format!(
                "[for (q = {a}) if (1 >= q) q, for (q = {a}) if (q == q) a0]"
            )),
            inner.clone().prop_map(|a| format!(
                "[for (q = {a}) if (q < a0) q, for (q = {a}) if ($fn != q) q, for (q = {a}) if (q > zz) q]"
            )),
            inner.prop_map(|a| format!("(let (t = {a}, u = t) [t, u])")),
        ]
    })
    .boxed()
}

/// Functions over every compiled construct and several that bail or stay interpreted.
const PRELUDE: &str = "a0 = 7;\n\
    function sq(x) = x * x;\n\
    function sum(v, i = 0, acc = 0) = i >= len(v) ? acc : sum(v, i + 1, acc + v[i]);\n\
    function qs(v) = !is_list(v) || len(v) <= 1 ? v : let(p = v[floor(len(v) / 2)]) \
        concat(qs([for (x = v) if (x < p) x]), [for (x = v) if (x == p) x], qs([for (x = v) if (x > p) x]));\n\
    function fl(v) = [for (a = v) each a];\n\
    function pairs(n) = is_num(n) && n < 6 ? [for (i = [0 : n], j = [i : n]) if ((i + j) % 2 == 0) [i, j]] : n;\n\
    function dflt(a, b = a0, c = [1, 2]) = [a, b, c];\n\
    function dyn(n) = n + $fn;\n\
    function warn(n) = n + zz;\n\
    function rec(n) = is_num(n) && n > 0 && n < 50 ? 1 + rec(n - 1) : 0;\n\
    function lit(n) = (function (y) y + n)(1);\n\
    function ec(n) = echo(n) n;\n\
    function as(n) = assert(n != 2) n;\n\
    function cnt(s) = [for (c = s) c];\n\
    function rng(a, b) = is_num(a) && is_num(b) && abs(b - a) < 20 ? [for (i = [a : b]) i] : [a, b];\n\
    function tl(v, n = 3) = n <= 0 ? v : tl(concat(v, [n]), n - 1);\n\
    function pick(v, i = 1) = [for (k = [0 : 1]) v[k + i]];\n";

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn random_function_programs_give_the_same_compiled_and_interpreted(
        body in prop::collection::vec(expr(), 1..5),
        fn_value in prop::sample::select(vec!["", "$fn = 4;", "sq = function (x) x;"]),
    ) {
        let mut src = format!("{PRELUDE}{fn_value}\n");
        for (i, e) in body.iter().enumerate() {
            src.push_str(&format!("echo({e});\nmodule m{i}() echo({e});\nm{i}($fn = {i});\n"));
        }
        let prog = program(&src);
        let limits = Limits {
            max_steps: 200_000,
            max_nodes: 20_000,
            max_vector_len: 10_000,
            max_echo_bytes: 1 << 20,
        };
        let fast = evaluate_with(&prog, limits);
        let slow = evaluate_interpreted(&prog, limits);
        prop_assert_eq!(&fast.log, &slow.log, "{}", src);
        prop_assert_eq!(dump_csg(&fast.top), dump_csg(&slow.top), "{}", src);
        prop_assert_eq!(fast.aborted, slow.aborted, "{}", src);
    }
}
