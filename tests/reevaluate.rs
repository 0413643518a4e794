//! Evaluating a program twice in one process gives the same result: the evaluator keeps caches
//! in the syntax tree (remembered variable lookups, what a call site's name is), and watch mode
//! evaluates the same loaded program again and again. Every corpus file is evaluated twice,
//! its log and `.csg` dump compared.

mod common;

use scadbeam::eval::{Limits, Program, evaluate_with, node::dump_csg};

#[test]
fn every_corpus_file_evaluates_the_same_twice() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let mut checked = 0;
    for path in common::scad_files(&dir) {
        let Ok(prog) = Program::load(&path) else {
            continue;
        };
        let name = common::relative(&dir, &path);
        let t = std::time::Instant::now();
        // Smaller limits than the defaults keep the hostile files quick (issue4172 prints
        // vectors nested deeper at each of thousands of levels).
        let limits = Limits {
            max_echo_bytes: 8 << 20,
            max_steps: 20_000_000,
            ..Limits::default()
        };
        let first = evaluate_with(&prog, limits);
        let second = evaluate_with(&prog, limits);
        if t.elapsed().as_secs_f64() > 1.0 {
            println!("slow: {name} {:.1}s", t.elapsed().as_secs_f64());
        }
        assert_eq!(first.log, second.log, "{name}: the log differs");
        assert_eq!(
            dump_csg(&first.top),
            dump_csg(&second.top),
            "{name}: the node tree differs"
        );
        assert_eq!(first.aborted, second.aborted, "{name}");
        checked += 1;
    }
    println!("{checked} corpus files evaluated twice, same results");
    assert!(checked > 500, "only {checked} files loaded");
}
