//! Cross-check of the parser against OpenSCAD 2021.01's own view of each corpus file.
//!
//! `openscad -o x.ast` prints the parsed file, scope by scope (functions, modules, assignments,
//! instantiations), with every expression fully parenthesised. This test prints our AST the same
//! way and compares the whole text for every corpus file that 2021.01 accepts (except those that
//! `include` another file, which OpenSCAD pastes in). That checks statement structure, scopes,
//! precedence, associativity, literals, escapes and comprehensions against the real parser.
//!
//! Oracle outputs are produced by running `openscad` here and cached under the test's target
//! temporary folder. Without `openscad` the test says so and passes, unless
//! `SCADBEAM_REQUIRE_ORACLE=1` (CI) makes that a failure.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use scadbeam::diag::FileId;
use scadbeam::syntax::print::{args, expr, number, params};
use scadbeam::syntax::{self, ast::*};

/// One scope as OpenSCAD 2021.01 stores it: functions, modules, assignments (first position,
/// last value) and module instantiations, each in source order. Nested plain blocks share it.
#[derive(Default)]
struct Scope<'a> {
    functions: Vec<&'a FunctionDef>,
    modules: Vec<&'a ModuleDef>,
    assignments: Vec<(&'a str, &'a Expr)>,
    instances: Vec<&'a Instance>,
}

impl<'a> Scope<'a> {
    fn of(stmts: impl IntoIterator<Item = &'a Stmt>) -> Scope<'a> {
        let mut s = Scope::default();
        for st in stmts {
            s.add(st);
        }
        s
    }

    fn add(&mut self, st: &'a Stmt) {
        match &st.kind {
            StmtKind::Assign(a) => {
                match self
                    .assignments
                    .iter_mut()
                    .find(|(n, _)| *n == &*a.name.name)
                {
                    Some(slot) => slot.1 = &a.value,
                    None => self.assignments.push((&a.name.name, &a.value)),
                }
            }
            StmtKind::FunctionDef(f) => self.functions.push(f),
            StmtKind::ModuleDef(m) => self.modules.push(m),
            StmtKind::Block(b) => b.iter().for_each(|s| self.add(s)),
            // `*` removes the subtree while parsing.
            StmtKind::Instance(i) if i.modifiers.contains(&Modifier::Disable) => {}
            StmtKind::Instance(i) => self.instances.push(i),
            StmtKind::Empty | StmtKind::Include(_) | StmtKind::Use(_) => {}
        }
    }

    fn is_empty(&self) -> bool {
        self.functions.is_empty()
            && self.modules.is_empty()
            && self.assignments.is_empty()
            && self.instances.is_empty()
    }
}

fn indent(n: usize) -> String {
    "\t".repeat(n)
}

fn print_scope(s: &Scope, ind: usize, out: &mut String) {
    let pad = indent(ind);
    for f in &s.functions {
        out.push_str(&format!(
            "{pad}function {}({}) = {};\n",
            f.name.name,
            params(&f.params),
            expr(&f.body)
        ));
    }
    for m in &s.modules {
        out.push_str(&format!(
            "{pad}module {}({}) {{\n",
            m.name.name,
            params(&m.params)
        ));
        print_scope(&Scope::of([&*m.body]), ind + 1, out);
        out.push_str(&format!("{pad}}}\n"));
    }
    for (n, e) in &s.assignments {
        out.push_str(&format!("{pad}{n} = {};\n", expr(e)));
    }
    for i in &s.instances {
        out.push_str(&pad);
        print_instance(i, ind, out);
    }
}

fn print_instance(i: &Instance, ind: usize, out: &mut String) {
    match &i.kind {
        InstanceKind::Call {
            name,
            args: a,
            child,
        } => {
            out.push_str(&format!("{}({})", name.name, args(a)));
            print_child(&Scope::of([&**child]), ind, out, true);
        }
        InstanceKind::If {
            cond,
            then,
            otherwise,
        } => {
            out.push_str(&format!("if({})", expr(cond)));
            print_child(&Scope::of([&**then]), ind, out, true);
            if let Some(o) = otherwise {
                out.push_str(&format!("{}else", indent(ind)));
                // 2021.01 writes no line break after an empty `else;`.
                print_child(&Scope::of([&**o]), ind, out, false);
            }
        }
    }
}

fn print_child(s: &Scope, ind: usize, out: &mut String, newline_if_empty: bool) {
    if s.is_empty() {
        out.push(';');
        if newline_if_empty {
            out.push('\n');
        }
    } else if s.instances.len() == 1
        && s.assignments.is_empty()
        && s.functions.is_empty()
        && s.modules.is_empty()
    {
        out.push(' ');
        print_instance(s.instances[0], ind, out);
    } else {
        out.push_str(" {\n");
        print_scope(s, ind + 1, out);
        out.push_str(&format!("{}}}\n", indent(ind)));
    }
}

fn has_include(stmts: &[Stmt]) -> bool {
    stmts.iter().any(|s| match &s.kind {
        StmtKind::Include(_) => true,
        StmtKind::Block(b) => has_include(b),
        StmtKind::ModuleDef(m) => has_include(std::slice::from_ref(&m.body)),
        StmtKind::Instance(i) => match &i.kind {
            InstanceKind::Call { child, .. } => has_include(std::slice::from_ref(child)),
            InstanceKind::If {
                then, otherwise, ..
            } => {
                has_include(std::slice::from_ref(then))
                    || otherwise
                        .as_ref()
                        .is_some_and(|o| has_include(std::slice::from_ref(o)))
            }
        },
        _ => false,
    })
}

/// The oracle's dump without customizer annotations (`//Parameter(...)` and the like).
fn strip_comments(ast: &str) -> String {
    let mut out = String::new();
    for l in ast.split_inclusive('\n') {
        if !l.trim_start_matches('\t').starts_with("//") {
            out.push_str(l);
        }
    }
    out
}

/// `openscad -o out.ast file`, cached by file content.
fn oracle_ast(file: &Path, text: &[u8], cache: &Path) -> Option<String> {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut h);
    let cached = cache.join(format!("{:016x}.ast", h.finish()));
    let failed = cached.with_extension("failed");
    if let Ok(s) = std::fs::read_to_string(&cached) {
        return Some(s);
    }
    if failed.exists() {
        return None;
    }
    let tmp = cache.join(format!(
        "{:016x}.{}.tmp.ast",
        h.finish(),
        std::process::id()
    ));
    let st = Command::new("openscad")
        .arg("-o")
        .arg(&tmp)
        .arg(file)
        .current_dir(file.parent().unwrap())
        .output()
        .expect("openscad runs");
    match std::fs::read_to_string(&tmp) {
        Ok(s) if st.status.success() => {
            std::fs::rename(&tmp, &cached).unwrap();
            Some(s)
        }
        _ => {
            let _ = std::fs::remove_file(&tmp);
            std::fs::write(&failed, "").unwrap();
            None
        }
    }
}

#[test]
fn number_format_matches_openscad() {
    for (v, s) in [
        (1.0 / 3.0, "0.333333"),
        (100000.0, "100000"),
        (1e6, "1e+6"),
        (999999.5, "1e+6"),
        (123456.7, "123457"),
        (123456789.0, "1.23457e+8"),
        (1e-5, "0.00001"),
        (1e-6, "1e-6"),
        (1.5e-7, "1.5e-7"),
        (0.1 + 0.2, "0.3"),
        (-2.5, "-2.5"),
        (1e300, "1e+300"),
    ] {
        assert_eq!(number(v), s, "{v}");
    }
}

#[test]
fn expressions_match_openscad_2021_ast_dump() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    if !common::have_openscad() {
        common::oracle::say("SKIPPED: openscad not found (openscad_ast)");
        return;
    }
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("oracle-ast");
    std::fs::create_dir_all(&cache).unwrap();
    let status = std::fs::read_to_string(dir.join("openscad-2021.01-status.tsv")).unwrap();
    let accepted: Vec<&str> = status
        .lines()
        .skip(1)
        .filter_map(|l| {
            let mut f = l.split('\t');
            let (file, code) = (f.next()?, f.next()?);
            (code == "0").then_some(file)
        })
        .collect();
    assert!(
        accepted.len() >= 560,
        "status list has {} accepted files",
        accepted.len()
    );

    let (mut compared, mut lines) = (0, 0);
    let mut skipped: BTreeMap<&str, usize> = BTreeMap::new();
    let mut mismatches = Vec::new();
    for rel in &accepted {
        let path = dir.join(rel);
        let bytes = std::fs::read(&path).unwrap();
        let (text, _) = syntax::decode_source(&bytes);
        let ours = syntax::parse(&text, FileId(0)).unwrap_or_else(|d| panic!("{rel}: {d:?}"));
        if has_include(&ours.ast.stmts) {
            *skipped
                .entry("include (OpenSCAD pastes the file)")
                .or_default() += 1;
            continue;
        }
        let mut mine = String::new();
        print_scope(&Scope::of(&ours.ast.stmts), 0, &mut mine);
        let Some(theirs) = oracle_ast(&path, &bytes, &cache) else {
            *skipped.entry("openscad -o x.ast failed").or_default() += 1;
            continue;
        };
        let theirs = strip_comments(&theirs);
        compared += 1;
        lines += mine.lines().count();
        if mine != theirs {
            let first = mine
                .lines()
                .zip(theirs.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(mine.lines().count().min(theirs.lines().count()));
            mismatches.push(format!(
                "{rel}: first difference at dump line {}:\n  ours:   {:?}\n  theirs: {:?}",
                first + 1,
                mine.lines().nth(first),
                theirs.lines().nth(first)
            ));
        }
    }
    println!("openscad ast: {compared} files, {lines} lines compared; skipped {skipped:?}");
    assert!(
        mismatches.is_empty(),
        "{} files differ:\n{}",
        mismatches.len(),
        mismatches.join("\n")
    );
    assert!(compared >= 500, "only {compared} files compared");
}
