//! Parses every `.scad` file of the shared corpus (OpenSCAD's examples and regression inputs).
//!
//! The corpus lives outside the repository (`../shared/corpus/`). Without it the test says so and
//! passes, unless `SCADBEAM_REQUIRE_CORPUS=1` (CI) makes a missing corpus a failure.

mod common;

use std::path::Path;

use common::{corpus_dir, relative, scad_files};
use scadbeam::diag::FileId;
use scadbeam::syntax::{self, dump};

/// The deliberately broken files, the line their error must be reported at, and the message.
/// Each is missing a closing delimiter (OpenSCAD issue #1890); the error points at the construct
/// that is never closed, which is on line 1 in all four.
const BROKEN: &[(&str, usize, &str)] = &[
    (
        "tests/data/scad/issues/issue1890-comment.scad",
        1,
        "unterminated block comment",
    ),
    (
        "tests/data/scad/issues/issue1890-include.scad",
        1,
        "unterminated `include <...>` path",
    ),
    (
        "tests/data/scad/issues/issue1890-string.scad",
        1,
        "unterminated string",
    ),
    (
        "tests/data/scad/issues/issue1890-use.scad",
        1,
        "unterminated `use <...>` path",
    ),
];

/// Checks that every span in a dump lies inside the span of the node above it.
fn check_span_nesting(dump: &str, file: &Path) {
    type Pos = (usize, usize);
    let mut stack: Vec<(usize, Pos, Pos)> = Vec::new();
    let parse_pos = |s: &str| -> (usize, usize) {
        let (l, c) = s.split_once(':').expect("line:col");
        (l.parse().unwrap(), c.parse().unwrap())
    };
    for line in dump.lines() {
        let indent = line.len() - line.trim_start().len();
        while stack.last().is_some_and(|(i, _, _)| *i >= indent) {
            stack.pop();
        }
        // Lines without a span (`then`, `step`, ...) only group their children.
        let Some((_, span)) = line.rsplit_once("  @") else {
            continue;
        };
        let (a, b) = span.split_once('-').expect("start-end");
        let (start, end) = (parse_pos(a), parse_pos(b));
        assert!(
            start <= end,
            "{}: reversed span in `{line}`",
            file.display()
        );
        if let Some((_, ps, pe)) = stack.last() {
            assert!(
                *ps <= start && end <= *pe,
                "{}: span of `{}` is outside its parent's {ps:?}-{pe:?}",
                file.display(),
                line.trim()
            );
        }
        stack.push((indent, start, end));
    }
}

#[test]
fn every_corpus_file_parses() {
    let Some(dir) = corpus_dir() else { return };
    let files = scad_files(&dir);
    assert!(files.len() >= 576, "found only {} .scad files", files.len());
    let mut parsed = 0;
    let mut failures = Vec::new();
    for path in &files {
        let rel = relative(&dir, path);
        let (text, _) = syntax::decode_source(&std::fs::read(path).unwrap());
        let expected = BROKEN.iter().find(|(f, _, _)| *f == rel);
        match (syntax::parse(&text, FileId(0)), expected) {
            (Ok(p), None) => {
                let d = dump::dump(&p.ast, &text);
                check_span_nesting(&d, path);
                parsed += 1;
            }
            (Ok(_), Some(_)) => failures.push(format!("{rel}: parsed, but it is broken")),
            (Err(d), None) => failures.push(format!("{rel}: {:?}", d.last().unwrap())),
            (Err(d), Some((_, line, msg))) => {
                let e = d.last().unwrap();
                let got_line = text[..e.span.expect("located").start as usize]
                    .matches('\n')
                    .count()
                    + 1;
                if got_line != *line || e.message != *msg {
                    failures.push(format!(
                        "{rel}: expected `{msg}` at line {line}, got `{}` at line {got_line}",
                        e.message
                    ));
                }
            }
        }
    }
    println!(
        "corpus: {parsed} of {} files parsed, {} broken files rejected as expected",
        files.len(),
        BROKEN.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(parsed + BROKEN.len(), files.len());
}
