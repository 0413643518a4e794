//! Lexical scoping where the evaluator's remembered lookups (`VarCache`) could go wrong: the
//! same expression evaluated under frames that hold different names. Expected lines are what
//! OpenSCAD 2021.01 prints for the same model (`openscad x.scad -o x.echo`).

use scadbeam::eval::{Program, evaluate};

fn echo(src: &str) -> Vec<String> {
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/scoping.scad"),
        "scoping.scad",
        src.into(),
    )
    .expect("parses");
    let ev = evaluate(&prog);
    assert!(!ev.aborted);
    ev.log
        .into_iter()
        .filter(|l| l.starts_with("ECHO"))
        .collect()
}

#[test]
fn an_argument_that_is_not_a_parameter_shadows_only_in_its_call() {
    let src = "x = 1;\nfunction f() = x;\necho(f(), f(x = 2), f(), f(x = 3));\n\
               module m() echo(x);\nm(); m(x = 5); m();";
    assert_eq!(
        echo(src),
        ["ECHO: 1, 2, 1, 3", "ECHO: 1", "ECHO: 5", "ECHO: 1"]
    );
}

#[test]
fn a_global_assigned_later_is_seen_once_assigned() {
    // `g()` first finds the built-in PI, then the file's own.
    let src = "function g() = PI;\na = g();\nPI = 3;\nb = g();\necho(a, b);";
    assert_eq!(echo(src), ["ECHO: 3.14159, 3"]);
}

#[test]
fn loop_frames_reused_or_captured_keep_their_own_values() {
    let src = "echo([for (i = [0:3]) let(j = i * 2) [for (k = [0:i]) j + k]]);\n\
               fs = [for (i = [0:2]) function() i];\necho([for (h = fs) h()]);";
    // The second line is scadbeam's documented deviation (2021.01 prints [2, 2, 2]).
    assert_eq!(
        echo(src),
        [
            "ECHO: [[0], [2, 3], [4, 5, 6], [6, 7, 8, 9]]",
            "ECHO: [0, 1, 2]"
        ]
    );
}

#[test]
fn a_file_included_in_two_scopes_sees_each_scope() {
    let dir = std::env::temp_dir().join(format!("scadbeam-scoping-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("sub/inc.scad"), "function h() = y;\n").unwrap();
    let main = dir.join("main.scad");
    std::fs::write(
        &main,
        "module p() { y = 1; include <sub/inc.scad> echo(h()); }\n\
         module q() { y = 2; include <sub/inc.scad> echo(h()); }\np(); q(); p(); q();\n",
    )
    .unwrap();
    let prog = Program::load(&main).expect("loads");
    let ev = evaluate(&prog);
    let lines: Vec<_> = ev.log.iter().filter(|l| l.starts_with("ECHO")).collect();
    assert_eq!(lines, ["ECHO: 1", "ECHO: 2", "ECHO: 1", "ECHO: 2"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn children_see_their_callers_scope_under_different_modules() {
    let src = "module a() { v = 10; children(); }\nmodule b() { w = 20; children(); }\n\
               v = 1;\nmodule show() echo(v);\na() show(); b() show(); a() show();";
    assert_eq!(echo(src), ["ECHO: 1", "ECHO: 1", "ECHO: 1"]);
}

#[test]
fn dynamic_fragment_settings_follow_every_binding() {
    // Primitives reuse the last dynamic $fn/$fa/$fs until a `$` binding changes or a frame with
    // one enters or leaves the stack: every such case below. The expected $fn/$fa per sphere is
    // what `openscad -o x.csg` (2021.01) writes for the same model.
    let src = "sphere(1);\nmodule m() { $fn = 5; sphere(1); children(); }\nm() sphere(2);\n\
               sphere(3);\nfor ($fn = [3, 4]) sphere(4);\nsphere(5);\n\
               let ($fn = 7) { sphere(6); m() sphere(7); }\n\
               translate([1, 0, 0], $fn = 9) { sphere(8); cylinder(r = 1, h = 1); }\nsphere(9);\n\
               module n($fn = 11) { sphere(10); m(); }\nn(); n($fn = 12); sphere(11);\n\
               for (i = [0:2]) let ($fa = 5 + i) sphere(12);";
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/fn.scad"),
        "fn.scad",
        src.into(),
    )
    .unwrap();
    let ev = evaluate(&prog);
    let csg = scadbeam::eval::node::dump_csg(&ev.top);
    let settings: Vec<String> = csg
        .lines()
        .filter(|l| l.contains("sphere(") || l.contains("cylinder("))
        .map(|l| {
            let fn_ = l.split("$fn = ").nth(1).unwrap().split(',').next().unwrap();
            let fa = l.split("$fa = ").nth(1).unwrap().split(',').next().unwrap();
            format!("{fn_}/{fa}")
        })
        .collect();
    assert_eq!(
        settings,
        [
            "0/12", "5/12", "5/12", "0/12", "3/12", "4/12", "0/12", "7/12", "5/12", "5/12", "9/12",
            "9/12", "0/12", "11/12", "5/12", "12/12", "5/12", "0/12", "0/5", "0/6", "0/7"
        ]
    );
}

#[test]
fn a_dollar_argument_does_not_stand_in_for_a_remembered_variable() {
    // `x` is remembered at slot 1 of m's frame (an argument that is not a parameter); in the
    // next call slot 1 holds `$fn` instead. Found by tests/eval_fuzz.rs.
    let src = "module m(y = 2) echo(x);\nm(x = 5);\nm($fn = 7);\nm(x = 6);";
    assert_eq!(echo(src), ["ECHO: 5", "ECHO: undef", "ECHO: 6"]);
}

#[test]
fn call_arguments_are_checked_then_evaluated_as_2021_01() {
    // Names first, in the order written; then values in libstdc++'s unordered_map order; a
    // value given twice is never evaluated. Expected lines: `openscad -o x.echo`.
    let src = "module m(y) echo(y);\nm(x = b, y = c);\nfunction f(y) = y;\necho(f(x = d, y = e));\n\
               m(y = g, y = h, q = i);\necho(f(5, 6, 7, z = k));\n\
               hh = function (n) $fn;\necho(hh(n = 0 + $fn, $fn = 3));";
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/ord.scad"),
        "ord.scad",
        src.into(),
    )
    .unwrap();
    assert_eq!(
        evaluate(&prog).log,
        [
            "WARNING: variable x not specified as parameter in file ord.scad, line 2",
            "WARNING: Ignoring unknown variable 'c' in file ord.scad, line 2",
            "WARNING: Ignoring unknown variable 'b' in file ord.scad, line 2",
            "ECHO: undef",
            "WARNING: variable x not specified as parameter in file ord.scad, line 4",
            "WARNING: Ignoring unknown variable 'e' in file ord.scad, line 4",
            "WARNING: Ignoring unknown variable 'd' in file ord.scad, line 4",
            "ECHO: undef",
            "WARNING: argument y supplied more than once in file ord.scad, line 5",
            "WARNING: variable q not specified as parameter in file ord.scad, line 5",
            "WARNING: Ignoring unknown variable 'i' in file ord.scad, line 5",
            "WARNING: Ignoring unknown variable 'h' in file ord.scad, line 5",
            "ECHO: undef",
            "WARNING: Too many unnamed arguments supplied in file ord.scad, line 6",
            "WARNING: variable z not specified as parameter in file ord.scad, line 6",
            "WARNING: Ignoring unknown variable 'k' in file ord.scad, line 6",
            "ECHO: 5",
            "ECHO: 3",
        ]
    );
}

#[test]
fn a_calls_child_block_is_evaluated_once_before_the_arguments() {
    // 2021.01's UserModule::instantiate applies the child block's assignments first: the
    // arguments see them, children() does not evaluate them again, and their `$` variables are
    // seen by the module's body. A built-in evaluates them after its arguments, before it
    // warns about them. Expected lines: `openscad -o x.echo`.
    let src = "module m() { children(); children(); }\nm() { a = echo(\"A\") 1; cube(a); }\n\
               module k(p) { echo(p = p); }\nk(q) { q = 3; }\n\
               module z() children(0);\nz() { b = echo(\"B\") 2; sphere(b); cube(b); }\n\
               module d() { echo($fn); children(); }\nd() { d() { $fn = 1; } }\n\
               translate([u, 0, 0]) { w = q; }";
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/ch.scad"),
        "ch.scad",
        src.into(),
    )
    .unwrap();
    assert_eq!(
        evaluate(&prog).log,
        [
            "ECHO: \"A\"",
            "ECHO: p = 3",
            "ECHO: \"B\"",
            "ECHO: 0",
            "ECHO: 1",
            "WARNING: Ignoring unknown variable 'u' in file ch.scad, line 9",
            "WARNING: Ignoring unknown variable 'q' in file ch.scad, line 9",
            "WARNING: Unable to convert translate([undef, 0, 0]) parameter to a vec3 or vec2 of numbers in file ch.scad, line 9",
        ]
    );
}
