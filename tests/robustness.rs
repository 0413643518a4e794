//! Hostile input: the parser never panics, never overflows the stack and stays linear.
//!
//! proptest feeds random text, token soup and mutated corpus files; deep nesting of every kind
//! must end in a "nesting too deep" diagnostic; a 50 MB file must parse.

mod common;

use proptest::prelude::*;
use scadbeam::diag::{Diagnostic, FileId, Severity};
use scadbeam::syntax;

/// Parses and checks the invariants of the result: spans inside the text, exactly one error last.
fn parse_checked(src: &str) -> Result<(), Diagnostic> {
    match syntax::parse(src, FileId(0)) {
        Ok(p) => {
            assert!(p.ast.span.end as usize == src.len());
            for w in &p.warnings {
                assert_eq!(w.severity, Severity::Warning);
                let span = w.span.expect("a parser warning has a place");
                assert!(span.end as usize <= src.len());
            }
            Ok(())
        }
        Err(diags) => {
            let e = diags.last().expect("an error").clone();
            assert_eq!(e.severity, Severity::Error);
            let span = e.span.expect("a syntax error has a place");
            assert!(span.start <= span.end && span.end as usize <= src.len());
            assert!(src.is_char_boundary(span.start as usize));
            assert!(src.is_char_boundary(span.end as usize));
            Err(e)
        }
    }
}

const TOKENS: &[&str] = &[
    "module",
    "function",
    "if",
    "else",
    "for",
    "each",
    "let",
    "assert",
    "echo",
    "true",
    "false",
    "undef",
    "include <a.scad>",
    "use <b.scad>",
    "include",
    "use",
    "cube",
    "x",
    "$fn",
    "2e",
    "1a",
    "1",
    "1.5",
    ".5",
    "1e3",
    "0x1F",
    "\"s\"",
    "\"\\x41\\u263A\"",
    "\"",
    "\\",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ",,",
    ";",
    ":",
    "?",
    "=",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "&&",
    "||",
    "|",
    "&",
    "<<",
    ">>",
    "+",
    "-",
    "*",
    "/",
    "%",
    "^",
    "!",
    "~",
    "#",
    ".",
    " ",
    "\n",
    "// c\n",
    "/* c */",
    "/*",
    "\u{a0}",
    "\u{feff}",
    "é",
    "\t",
    "<",
    ">",
];

fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(TOKENS), 0..60).prop_map(|v| v.join(" "))
}

const SEEDS: &[&str] = &[
    "module m(a = 1, b) { for (i = [0 : 2 : 10]) translate([i, 0, 0]) cube([a, b, 1]); }\nm(2, b = 3);",
    "function f(n) = n <= 1 ? 1 : n * f(n - 1);\nv = [for (i = [1 : 5]) if (i % 2 == 0) f(i) else -i, each [1, 2]];",
    "difference() { sphere(r = 10, $fn = 32); #cylinder(h = 30, r1 = 2, r2 = 0, center = true); }",
    "x = let (a = 1, b = a ^ -2) assert(a > 0, \"bad\") echo(a) [a : b : 10];\ng = function(x) x * 2;",
    "c = [for (i = 0, j = 1; i < 10; i = i + 1, j = j * 2) [i, j]]; s = \"tab\\tq\\\"\"; use <x.scad>",
];

/// Applies `edits` (position, kind, token) to `src` at char boundaries.
fn mutate(src: &str, edits: &[(usize, u8, usize)]) -> String {
    let mut s = src.to_string();
    for &(pos, kind, tok) in edits {
        let mut p = if s.is_empty() { 0 } else { pos % (s.len() + 1) };
        while !s.is_char_boundary(p) {
            p -= 1;
        }
        match kind % 4 {
            0 => s.insert_str(p, TOKENS[tok % TOKENS.len()]),
            1 => {
                let mut e = (p + 1 + tok % 8).min(s.len());
                while !s.is_char_boundary(e) {
                    e += 1;
                }
                s.replace_range(p..e, "");
            }
            2 => s.truncate(p),
            _ => {
                let piece: String = s[p..].chars().take(1 + tok % 12).collect();
                s.insert_str(p, &piece);
            }
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(s in "\\PC{0,200}") {
        let _ = parse_checked(&s);
    }

    #[test]
    fn token_soup_never_panics(s in token_soup()) {
        let _ = parse_checked(&s);
    }

    #[test]
    fn mutated_programs_never_panic(
        seed in any::<usize>(),
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<usize>()), 1..6),
    ) {
        // The seeds above, then every corpus file (when the corpus is there).
        let corpus = corpus_texts();
        let text = match seed % (SEEDS.len() + corpus.len()) {
            i if i < SEEDS.len() => SEEDS[i],
            i => corpus[i - SEEDS.len()].as_str(),
        };
        let s = mutate(text, &edits);
        let _ = parse_checked(&s);
    }
}

/// All corpus `.scad` files, read once (empty without the corpus).
fn corpus_texts() -> &'static [String] {
    static TEXTS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    TEXTS.get_or_init(|| {
        let Some(dir) = common::corpus_dir() else {
            return Vec::new();
        };
        common::scad_files(&dir)
            .iter()
            .map(|p| syntax::decode_source(&std::fs::read(p).unwrap()).0)
            .collect()
    })
}

#[test]
fn mutated_corpus_files_never_panic() {
    let texts = corpus_texts();
    if texts.is_empty() {
        return;
    }
    // A fixed LCG: the same mutations on every run.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize
    };
    let mut cases = 0;
    for text in texts {
        for _ in 0..10 {
            let edits: Vec<_> = (0..1 + next() % 4)
                .map(|_| (next(), next() as u8, next()))
                .collect();
            let _ = parse_checked(&mutate(text, &edits));
            cases += 1;
        }
    }
    println!("mutated corpus cases: {cases}");
}

#[test]
fn every_prefix_of_a_program_is_handled() {
    let src = SEEDS.join("\n");
    let mut errors = 0;
    for (i, _) in src.char_indices() {
        if parse_checked(&src[..i]).is_err() {
            errors += 1;
        }
    }
    assert!(errors > 0);
    assert!(parse_checked(&src).is_ok());
}

#[track_caller]
fn assert_too_deep(src: &str) {
    let e = parse_checked(src).expect_err("must be rejected");
    assert_eq!(e.message, "nesting too deep", "{e:?}");
}

const N: usize = 100_000;

#[test]
fn deep_brackets_are_rejected_not_overflowing() {
    assert_too_deep(&format!("x = {}1{};", "[".repeat(N), "]".repeat(N)));
    assert_too_deep(&format!("x = {}1{};", "(".repeat(N), ")".repeat(N)));
    assert_too_deep(&format!("{}{}", "{".repeat(N), "}".repeat(N)));
    assert_too_deep(&format!("x = {}", "[".repeat(N)));
    assert_too_deep(&format!("x = {}", "(".repeat(N)));
}

#[test]
fn deep_operators_and_statements_are_rejected() {
    assert_too_deep(&format!("x = {}1;", "-".repeat(N)));
    assert_too_deep(&format!("x = {}1;", "!".repeat(N)));
    assert_too_deep(&format!("x = 2{};", "^2".repeat(N)));
    assert_too_deep(&format!("x = {}1;", "1 + ".repeat(N)));
    assert_too_deep(&format!("x = {}0;", "a ? 1 : ".repeat(N)));
    assert_too_deep(&format!("x = {}1;", "let (a = 1) ".repeat(N)));
    assert_too_deep(&format!("x = {}1;", "function (a) ".repeat(N)));
    assert_too_deep(&format!("x = [{}1];", "for (i = v) ".repeat(N)));
    assert_too_deep(&format!("x = [{}1];", "each ".repeat(N)));
    assert_too_deep(&format!("{}cube();", "translate([1, 0, 0]) ".repeat(N)));
    assert_too_deep(&format!("{}cube();", "if (a) ".repeat(N)));
    assert_too_deep(&format!("cube(); {}", "if (a) cube(); else ".repeat(N)));
    assert_too_deep(&format!("{}cube();", "module m() ".repeat(N)));
    assert_too_deep(&format!("x = v{};", "[0]".repeat(N)));
    assert_too_deep(&format!("x = f{};", "(1)".repeat(N)));
}

#[test]
fn moderate_nesting_is_accepted() {
    // Modifiers are a flat list, not nesting.
    assert!(parse_checked(&format!("{}cube();", "#".repeat(N))).is_ok());
    // OpenSCAD's own regression suite nests vectors 144 deep (issue4172).
    let src = format!("x = {}1{};", "[".repeat(900), "]".repeat(900));
    assert!(parse_checked(&src).is_ok());
    let src = format!("x = {}1{};", "(".repeat(800), ")".repeat(800));
    assert!(parse_checked(&src).is_ok());
    let src = format!("x = {}1;", "1 + ".repeat(900));
    assert!(parse_checked(&src).is_ok());
}

/// About 50 MB of ordinary code: linear time, no trouble.
#[test]
fn fifty_megabytes_parse() {
    let unit = "module part(i, size = [1, 2, 3]) {\n  translate([i * 2, sin(i * 10) * 5, 0])\n    \
                rotate([0, 0, i * 15]) difference() {\n      cube(size, center = true);\n      \
                cylinder(h = 4, r = 0.4, center = true, $fn = 16);\n    }\n}\n\
                pts = [for (k = [0 : 31]) [cos(k * 11.25), sin(k * 11.25), k % 2 == 0 ? 1 : -1]];\n\
                s = \"label\\t#\"; // a comment\n/* block\n comment */ part(3, [1, 1, 1]);\n";
    let copies = 50_000_000 / unit.len() + 1;
    let src = unit.repeat(copies);
    assert!(src.len() >= 50_000_000);
    let p = syntax::parse(&src, FileId(0)).expect("parses");
    assert_eq!(p.ast.stmts.len(), copies * 4);
}
