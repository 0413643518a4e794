//! Keeps `grammar/openscad.ebnf` true: every snippet it quotes as `(* example: ... *)` must parse,
//! and every `(* invalid: ... *)` snippet must be rejected.

use scadbeam::diag::FileId;
use scadbeam::syntax;

fn snippets(kind: &str) -> Vec<String> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/grammar/openscad.ebnf"
    ))
    .expect("grammar/openscad.ebnf exists");
    let open = format!("(* {kind}: ");
    text.lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix(&open)?;
            Some(rest.strip_suffix("*)")?.trim_end().to_string())
        })
        .collect()
}

#[test]
fn every_example_in_the_grammar_parses() {
    let examples = snippets("example");
    assert!(examples.len() >= 40, "only {} examples", examples.len());
    let failures: Vec<_> = examples
        .iter()
        .filter_map(|s| {
            syntax::parse(s, FileId(0))
                .err()
                .map(|d| format!("{s}\n  {:?}", d.last()))
        })
        .collect();
    assert!(
        failures.is_empty(),
        "examples that do not parse:\n{}",
        failures.join("\n")
    );
}

#[test]
fn every_invalid_snippet_in_the_grammar_is_rejected() {
    let invalid = snippets("invalid");
    assert!(
        invalid.len() >= 10,
        "only {} invalid snippets",
        invalid.len()
    );
    let accepted: Vec<_> = invalid
        .iter()
        .filter(|s| syntax::parse(s, FileId(0)).is_ok())
        .collect();
    assert!(
        accepted.is_empty(),
        "invalid snippets that parse: {accepted:?}"
    );
}
