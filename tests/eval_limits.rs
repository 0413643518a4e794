//! Hostile models: evaluation limits end in OpenSCAD's errors, never in a crash or a hang.

use scadbeam::eval::{Program, evaluate};

fn run(src: &str) -> scadbeam::eval::Evaluated {
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/limits.scad"),
        "limits.scad",
        src.into(),
    )
    .expect("parses");
    evaluate(&prog)
}

#[test]
fn a_vector_nested_200000_deep_prints_and_drops() {
    // Tail recursion may build it (up to a million iterations).
    let ev = run("function f(n, acc = []) = n == 0 ? acc : f(n - 1, [acc]);\necho(f(200000));");
    assert!(!ev.aborted);
    assert!(ev.log[0].starts_with("ECHO: [[[[["));
    assert_eq!(ev.log[0].len(), "ECHO: ".len() + 2 * 200_000 + 2);
}

#[test]
fn deep_non_tail_recursion_is_an_error() {
    let ev = run("function f(n) = n == 0 ? 0 : 1 + f(n - 1);\necho(f(1000000));");
    assert!(ev.aborted);
    assert!(
        ev.log[0].starts_with("ERROR: Recursion detected calling function 'f'"),
        "{:?}",
        &ev.log[..1]
    );
}

#[test]
fn infinite_tail_recursion_is_an_error() {
    let ev = run("function f(n) = f(n + 1);\necho(f(0));");
    assert!(ev.aborted);
    assert!(ev.log[0].starts_with("ERROR: Recursion detected calling function 'f'"));
}

#[test]
fn deep_module_recursion_is_an_error() {
    let ev = run("module m(n) { m(n + 1); }\nm(0);");
    assert!(ev.aborted);
    assert!(ev.log[0].starts_with("ERROR: Recursion detected calling module 'm'"));
    // At most five TRACE lines, as OpenSCAD.
    assert!(ev.log.iter().filter(|l| l.starts_with("TRACE:")).count() <= 5);
}

#[test]
fn endless_c_style_loop_stops() {
    let ev = run("x = [for (i = 0; true; i = i + 1) i];");
    assert!(ev.aborted);
    assert!(ev.log[0].starts_with("ERROR: For loop counter exceeded limit"));
}

#[test]
fn huge_ranges_are_refused() {
    let ev = run("for (i = [0 : 1e9]) cube(); x = [for (i = [0 : 1e9]) i];");
    assert!(!ev.aborted);
    assert_eq!(ev.log.len(), 2);
    assert!(ev.log.iter().all(|l| l.contains("Bad range parameter")));
}

#[test]
fn function_literals_made_in_a_loop_keep_their_iteration() {
    // Loop frames are reused between iterations unless something captured them. OpenSCAD
    // 2021.01 prints [2, 2, 2] here (its closures see the loop variable's last value); scadbeam
    // keeps each iteration's value, as a user expects.
    let ev = run("fs = [for (i = [0:2]) function() i];\necho([for (f = fs) f()]);");
    assert_eq!(ev.log, ["ECHO: [0, 1, 2]"]);
}

#[test]
fn unseeded_rands_do_not_depend_on_earlier_evaluations() {
    // Each evaluation starts the shared generator afresh (watch mode evaluates many times).
    let a = run("echo(rands(0, 1, 3));");
    let b = run("echo(rands(0, 1, 3));");
    assert_eq!(a.log, b.log);
}

#[test]
fn mutual_tail_recursion_nests_as_in_2021_01() {
    // 2021.01 iterates only a function's tail calls to itself: `a` and `b` calling each other
    // recurse and hit the depth limit (this file's first lines are what `openscad` prints).
    let ev = run("function a(x) = x <= 0 ? 0 : b(x - 1);\n\
                  function b(x) = x <= 0 ? 0 : a(x - 1);\necho(named = a(500000));");
    assert!(ev.aborted);
    assert_eq!(
        &ev.log[..3],
        [
            "ERROR: Recursion detected calling function 'b' in file limits.scad, line 1",
            "TRACE: called by 'a' in file limits.scad, line 2",
            "TRACE: called by 'b' in file limits.scad, line 1",
        ]
    );
    assert_eq!(ev.log.iter().filter(|l| l.starts_with("TRACE")).count(), 12);
    let ev = run("s = function(x) x <= 0 ? 0 : s(x - 1);\necho(self = s(500000));");
    assert_eq!(ev.log, ["ECHO: self = 0"]);
}

#[test]
fn a_failed_assertion_traces_through_if_and_modules() {
    let ev = run("module m(n) { if (n > 0) m(n - 1); else assert(false); }\nm(20);");
    assert!(ev.aborted);
    let traces: Vec<_> = ev.log.iter().filter(|l| l.starts_with("TRACE")).collect();
    // 2021.01: assert, then if and m alternating, twelve lines in all.
    assert_eq!(traces.len(), 12);
    assert_eq!(
        traces[0],
        "TRACE: called by 'assert' in file limits.scad, line 1"
    );
    assert_eq!(
        traces[1],
        "TRACE: called by 'if' in file limits.scad, line 1"
    );
    assert_eq!(
        traces[2],
        "TRACE: called by 'm' in file limits.scad, line 1"
    );
}

fn run_limited(src: &str, limits: scadbeam::eval::Limits) -> scadbeam::eval::Evaluated {
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/limits.scad"),
        "limits.scad",
        src.into(),
    )
    .expect("parses");
    scadbeam::eval::evaluate_with(&prog, limits)
}

#[test]
fn the_step_limit_stops_endless_work() {
    let limits = scadbeam::eval::Limits {
        max_steps: 10_000,
        ..Default::default()
    };
    // A loop that makes nothing still counts its iterations.
    let ev = run_limited(
        "x = [for (i = [0:99999]) for (j = [0:99999]) if (false) 1];\necho(len(x));",
        limits,
    );
    assert!(ev.aborted);
    assert_eq!(
        ev.log[0],
        "ERROR: Evaluation stopped after 10000 steps (function calls, loop iterations, copied elements) in file limits.scad, line 1"
    );
    // Function calls count too.
    let ev = run_limited(
        "function f(n) = n == 0 ? 0 : f(n - 1);\necho(f(50000));",
        limits,
    );
    assert!(ev.aborted);
    assert!(ev.log[0].starts_with("ERROR: Evaluation stopped after 10000 steps"));
    // Within the limit nothing changes.
    let ev = run_limited(
        "function f(n) = n == 0 ? 0 : f(n - 1);\necho(f(5000));",
        limits,
    );
    assert_eq!(ev.log, ["ECHO: 0"]);
}

#[test]
fn quadratic_concat_stops_under_the_default_limit() {
    // 1,000,000 tail iterations copying a growing list would copy 5e11 elements; the copies
    // count as steps, so this stops after about 20,000 iterations.
    let ev = run(
        "function g(n, acc = []) = n == 0 ? len(acc) : g(n - 1, concat(acc, [n]));\necho(g(1000000));",
    );
    assert!(ev.aborted);
    assert!(
        ev.log[0].starts_with("ERROR: Evaluation stopped after 200000000 steps"),
        "{:?}",
        ev.log
    );
}

#[test]
fn vectors_longer_than_the_limit_are_an_error() {
    let limits = scadbeam::eval::Limits {
        max_vector_len: 1000,
        ..Default::default()
    };
    let ev = run_limited(
        "v = [for (i = [0:99]) for (j = [0:99]) 0];\necho(len(v));",
        limits,
    );
    assert!(ev.aborted);
    assert_eq!(
        ev.log[0],
        "ERROR: Vector too long: more than 1000 elements in file limits.scad, line 1"
    );
    let ev = run_limited(
        "v = [for (i = [0:9]) for (j = [0:99]) 0];\necho(len(v));",
        limits,
    );
    assert_eq!(ev.log, ["ECHO: 1000"]);
    let ev = run_limited(
        "a = [for (i = [0:999]) 0];\necho(len(concat(a, a)));",
        limits,
    );
    assert!(ev.aborted);
    assert!(ev.log[0].starts_with("ERROR: Vector too long: more than 1000 elements"));
}

#[test]
fn the_node_limit_bounds_the_primitive_count() {
    let limits = scadbeam::eval::Limits {
        max_nodes: 50,
        ..Default::default()
    };
    let ev = run_limited("for (i = [0:99]) translate([i, 0, 0]) cube(1);", limits);
    assert!(ev.aborted);
    assert_eq!(
        ev.log[0],
        "ERROR: More than 50 nodes: the model is too large (primitive count limit) in file limits.scad, line 1"
    );
    let ev = run_limited("for (i = [0:9]) translate([i, 0, 0]) cube(1);", limits);
    assert!(!ev.aborted);
    assert_eq!(ev.top.len(), 1);
}

#[test]
fn echo_output_is_bounded() {
    let limits = scadbeam::eval::Limits {
        max_echo_bytes: 10_000,
        ..Default::default()
    };
    // Each call echoes a vector nested deeper (as OpenSCAD's issue 4172 does).
    let ev = run_limited(
        "module rec(a = 1) { echo(a); rec([[[[[[[[[[a]]]]]]]]]]); }\nrec();",
        limits,
    );
    assert!(ev.aborted);
    let last = ev.log.iter().find(|l| l.starts_with("ERROR")).unwrap();
    assert_eq!(
        last,
        "ERROR: Echo output exceeded 10000 bytes in file limits.scad, line 1"
    );
    let printed: usize = ev
        .log
        .iter()
        .filter(|l| l.starts_with("ECHO"))
        .map(String::len)
        .sum();
    assert!(printed <= 10_000);
}
