//! Cross-check of evaluation against OpenSCAD 2021.01: `-o x.csg` and `-o x.echo` for every corpus
//! file, compared with what the real `openscad` writes for the same file.
//!
//! The oracle's outputs come from `tests/oracle/generate` (run here, cached under
//! `target/oracle/`, re-run only for files that changed). Both programs are run the same way:
//! from the model's own folder, with its base name as the argument and an absolute output path,
//! `PROGRAM -o OUT.csg MODEL.scad`, with `LC_ALL=C.UTF-8` and without `OPENSCADPATH`. OpenSCAD
//! prints file names in messages relative to the main file's folder (included files) or to the
//! working folder (the main file), so this is what makes the two texts comparable.
//!
//! A file matches when both programs wrote byte-identical files (or both wrote none) and ours did
//! not time out. Nothing is normalised, not even a missing or extra newline at the end: that is a
//! real difference in what we write, and it is reported as "differs only in trailing newlines" so
//! it is easy to spot. Exit codes are not part of the match (`scadbeam` may exit 1 on a run-time
//! error where OpenSCAD 2021.01 exits 0); equal pairs whose exit codes differ are counted and
//! listed apart.
//!
//! `tests/oracle/known-differences.tsv` lists the (file, kind) pairs known to differ, with a
//! reason. The test fails on any other difference and on any listed pair that now matches, so the
//! list stays true. `MIN_CORE_PASS` is the floor for the core-only pass counts.
//!
//! Environment:
//! - `SCADBEAM_REQUIRE_CORPUS=1` / `SCADBEAM_REQUIRE_ORACLE=1`: fail instead of skipping when the
//!   corpus / `openscad` is missing.
//! - `SCADBEAM_ORACLE_DIFFS=DIR`: write both sides of every difference to
//!   `DIR/<core|accepted>/{ours,theirs}/<file>.<csg|echo>` and a `differences.tsv`.
//! - `SCADBEAM_ORACLE_SELFTEST=1`: use `openscad` itself as "ours" (and ignore the list): every
//!   file must then match, which checks the harness.
//! - `SCADBEAM_ORACLE_OURS=PROG`: run PROG as "ours" instead of this build's `scadbeam` (a
//!   release build, a wrapper); the list applies as usual.
//! - `OPENSCAD=PROG`: the oracle binary (default `openscad`).
//!
//! While `scadbeam` cannot write a format yet (it exits with 2, a usage error, on `cube(1);`), the
//! comparison of that format is skipped with a message.

mod common;

use common::oracle::{Exit, env_is, oracle_program, run_generator, run_model, say};

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Every core-only file that must match, per output kind. Raise it as the evaluator grows.
const MIN_CORE_PASS: usize = 250;
/// How long one run of ours may take before it is killed and counted as a difference.
const TIMEOUT: Duration = Duration::from_secs(20);
/// Parallel runs of ours (and of the oracle in `generate`).
const THREADS: usize = 2;
const KNOWN: &str = "tests/oracle/known-differences.tsv";

/// The two test functions run one after the other, each on `THREADS` threads.
static SERIAL: Mutex<()> = Mutex::new(());

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Kind {
    Csg,
    Echo,
}

const KINDS: [Kind; 2] = [Kind::Csg, Kind::Echo];

impl Kind {
    fn ext(self) -> &'static str {
        match self {
            Kind::Csg => "csg",
            Kind::Echo => "echo",
        }
    }
    fn parse(s: &str) -> Option<Kind> {
        KINDS.into_iter().find(|k| k.ext() == s)
    }
}

/// What one program did for one file and kind: its exit and the file it wrote, if any.
#[derive(PartialEq, Debug)]
struct Outcome {
    exit: Exit,
    text: Option<Vec<u8>>,
}

#[derive(Clone, Copy)]
enum Selection {
    Core,
    Accepted,
}

impl Selection {
    fn name(self) -> &'static str {
        match self {
            Selection::Core => "core",
            Selection::Accepted => "accepted",
        }
    }
    fn label(self) -> &'static str {
        match self {
            Selection::Core => "core-only",
            Selection::Accepted => "accepted",
        }
    }
}

fn have_openscad() -> bool {
    let ok = Command::new(oracle_program())
        .arg("--version")
        .stdin(Stdio::null())
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok && env_is("SCADBEAM_REQUIRE_ORACLE", "1") {
        panic!(
            "SCADBEAM_REQUIRE_ORACLE=1 but `{}` cannot be run",
            oracle_program()
        );
    }
    ok
}

/// Runs `program -o OUT BASENAME` in the model's folder, as `generate` runs the oracle, with
/// stdout and stderr to `OUT.stdout` / `OUT.stderr`; kills it after `TIMEOUT`.
fn run(program: &Path, model: &Path, out: &Path) -> Exit {
    run_model(program, &[], model, out, TIMEOUT, |_| {})
}

/// The corpus files of a selection, relative to the corpus folder.
fn selected_files(corpus: &Path, sel: Selection) -> Vec<String> {
    let files: Vec<String> = match sel {
        Selection::Core => fs::read_to_string(corpus.join("core-only-2021.01-ok.txt"))
            .expect("core-only-2021.01-ok.txt")
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(String::from)
            .collect(),
        Selection::Accepted => accepted_files(corpus),
    };
    assert!(!files.is_empty(), "no {} files listed", sel.label());
    files
}

/// The files that OpenSCAD 2021.01 accepts (exit code 0 in the status list).
fn accepted_files(corpus: &Path) -> Vec<String> {
    let status = fs::read_to_string(corpus.join("openscad-2021.01-status.tsv"))
        .expect("openscad-2021.01-status.tsv");
    let files: Vec<String> = status
        .lines()
        .skip(1)
        .filter_map(|l| {
            let mut f = l.split('\t');
            let (file, code) = (f.next()?, f.next()?);
            (code == "0").then(|| file.to_string())
        })
        .collect();
    assert!(
        files.len() >= 560,
        "status list has only {} accepted files",
        files.len()
    );
    files
}

/// Runs `tests/oracle/generate` on `files` into `cache` and prints its summary.
fn generate(corpus: &Path, cache: &Path, files: &[String]) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/generate");
    let out = run_generator(&script, corpus, cache, THREADS, &[], files);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "tests/oracle/generate failed ({}; its errors are above):\n{stdout}",
        out.status
    );
    print!("{stdout}");
}

/// The oracle's outcome for a file, from its cache entry.
fn oracle_outcome(cache: &Path, rel: &str, kind: Kind) -> Outcome {
    let entry = cache.join("out").join(rel);
    let rc = fs::read_to_string(entry.join(format!("{}.rc", kind.ext())))
        .unwrap_or_else(|e| panic!("{rel}: no oracle entry in {}: {e}", entry.display()));
    let code = rc
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("{rel}: bad exit code {rc:?}"));
    Outcome {
        exit: Exit::Code(code),
        text: fs::read(entry.join(format!("out.{}", kind.ext()))).ok(),
    }
}

/// Runs ours on a file for one kind; outputs go to `dir` (emptied first).
fn our_outcome(program: &Path, model: &Path, dir: &Path, kind: Kind) -> Outcome {
    let out = dir.join(format!("out.{}", kind.ext()));
    let _ = fs::remove_file(&out);
    let exit = run(program, model, &out);
    Outcome {
        exit,
        text: fs::read(&out).ok(),
    }
}

/// A line for a message: lossy UTF-8, quoted, cut at 300 characters.
fn show(line: Option<&[u8]>) -> String {
    match line {
        None => "<end of file>".into(),
        Some(l) => {
            let s = String::from_utf8_lossy(l);
            if s.chars().count() > 300 {
                format!("{:?}...", s.chars().take(300).collect::<String>())
            } else {
                format!("{s:?}")
            }
        }
    }
}

/// How two outcomes differ, in a few lines; `None` when they are equal: both wrote the same bytes
/// or both wrote nothing, and ours did not time out. A different exit code alone is not a
/// difference (the test counts it apart), but it is mentioned when the texts differ.
fn describe(ours: &Outcome, theirs: &Outcome) -> Option<String> {
    let text = text_difference(ours.text.as_deref(), theirs.text.as_deref());
    if text.is_none() && !matches!(ours.exit, Exit::Timeout(_)) {
        return None;
    }
    let mut parts = Vec::new();
    if ours.exit != theirs.exit {
        parts.push(format!(
            "exit code: ours {}, theirs {}",
            ours.exit, theirs.exit
        ));
    }
    parts.extend(text);
    Some(parts.join("; "))
}

/// How two written files differ: one not written, only trailing newlines, or the first
/// differing line. Nothing is normalised.
fn text_difference(ours: Option<&[u8]>, theirs: Option<&[u8]>) -> Option<String> {
    let (a, b) = match (ours, theirs) {
        (None, None) => return None,
        (None, Some(_)) => return Some("ours wrote no file, theirs did".into()),
        (Some(_), None) => return Some("ours wrote a file, theirs did not".into()),
        (Some(a), Some(b)) if a == b => return None,
        (Some(a), Some(b)) => (a, b),
    };
    let nl = |t: &[u8]| t.iter().rev().take_while(|&&c| c == b'\n').count();
    if a[..a.len() - nl(a)] == b[..b.len() - nl(b)] {
        return Some(format!(
            "differs only in trailing newlines: ours ends with {}, theirs with {}",
            nl(a),
            nl(b)
        ));
    }
    fn lines(t: &[u8]) -> Vec<&[u8]> {
        let mut v: Vec<&[u8]> = t.split(|&c| c == b'\n').collect();
        if v.last().is_some_and(|l| l.is_empty()) {
            v.pop(); // after the final newline
        }
        v
    }
    let (la, lb) = (lines(a), lines(b));
    let i = (0..la.len().max(lb.len()))
        .find(|&i| la.get(i) != lb.get(i))
        .unwrap_or(0);
    Some(format!(
        "first difference at line {}:\n      ours:   {}\n      theirs: {}",
        i + 1,
        show(la.get(i).copied()),
        show(lb.get(i).copied())
    ))
}

/// `tests/oracle/known-differences.tsv`: (file, kind) -> reason.
fn known_differences(accepted: &BTreeSet<&str>) -> BTreeMap<(String, Kind), String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(KNOWN);
    let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{KNOWN}: {e}"));
    let mut known = BTreeMap::new();
    let mut errors = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let n = n + 1;
        if line.trim().is_empty() || line.starts_with('#') || line.starts_with("file\t") {
            continue;
        }
        let f: Vec<&str> = line.splitn(3, '\t').collect();
        let (Some(file), Some(kind), Some(reason)) = (f.first(), f.get(1), f.get(2)) else {
            errors.push(format!(
                "line {n}: want `file<TAB>kind<TAB>reason`: {line:?}"
            ));
            continue;
        };
        let Some(kind) = Kind::parse(kind) else {
            errors.push(format!("line {n}: kind must be csg or echo, not {kind:?}"));
            continue;
        };
        if reason.trim().is_empty() {
            errors.push(format!("line {n}: {file} {}: give a reason", kind.ext()));
        }
        if !accepted.contains(file) {
            errors.push(format!(
                "line {n}: {file} is not a corpus file that 2021.01 accepts"
            ));
        }
        if known
            .insert((file.to_string(), kind), reason.to_string())
            .is_some()
        {
            errors.push(format!("line {n}: {file} {} listed twice", kind.ext()));
        }
    }
    assert!(errors.is_empty(), "{KNOWN}:\n{}", errors.join("\n"));
    known
}

/// A differing pair: file, kind, ours, theirs, description.
type Diff<'a> = (&'a str, Kind, &'a Outcome, &'a Outcome, &'a str);

/// Writes both sides of every difference, a TSV of them (`differences.tsv`, in the format of
/// the known-differences list) and the equal pairs whose exit codes differ (`exit-codes.tsv`)
/// under `dir`.
fn write_diffs(dir: &Path, diffs: &[Diff], exit_only: &[String]) {
    let _ = fs::remove_dir_all(dir);
    let mut tsv = String::from("file\tkind\treason\n");
    for (rel, kind, ours, theirs, why) in diffs {
        for (side, o) in [("ours", ours), ("theirs", theirs)] {
            if let Some(t) = &o.text {
                let p = dir.join(side).join(format!("{rel}.{}", kind.ext()));
                fs::create_dir_all(p.parent().unwrap()).unwrap();
                fs::write(p, t).unwrap();
            }
        }
        let first = why.lines().next().unwrap_or("");
        tsv.push_str(&format!("{rel}\t{}\t{first}\n", kind.ext()));
    }
    fs::create_dir_all(dir).unwrap();
    fs::write(dir.join("differences.tsv"), tsv).unwrap();
    let mut codes = String::from("file\tkind\texit codes\n");
    for l in exit_only {
        codes.push_str(l);
        codes.push('\n');
    }
    fs::write(dir.join("exit-codes.tsv"), codes).unwrap();
}

fn check(sel: Selection) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    if !have_openscad() {
        say(&format!("SKIPPED: `{}` not found", oracle_program()));
        return;
    }
    let selftest = env_is("SCADBEAM_ORACLE_SELFTEST", "1");
    let ours_prog = PathBuf::from(if selftest {
        oracle_program()
    } else if let Ok(p) = std::env::var("SCADBEAM_ORACLE_OURS") {
        p
    } else {
        env!("CARGO_BIN_EXE_scadbeam").to_string()
    });
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("oracle-ours");
    let work = tmp.join(sel.name());

    // Which kinds can ours write? Exit code 2 (usage error) on `cube(1);` means not yet.
    let probe = tmp.join(format!("probe-{}", sel.name()));
    let _ = fs::remove_dir_all(&probe);
    fs::create_dir_all(&probe).unwrap();
    fs::write(probe.join("probe.scad"), "cube(1);\n").unwrap();
    let mut kinds = Vec::new();
    for kind in KINDS {
        let o = our_outcome(&ours_prog, &probe.join("probe.scad"), &probe, kind);
        if o.exit == Exit::Code(2) {
            let msg = format!(
                "SKIPPED: scadbeam cannot write .{} yet (exit code 2 on `cube(1);`)",
                kind.ext()
            );
            say(&msg);
        } else {
            kinds.push(kind);
        }
    }
    if kinds.is_empty() {
        return;
    }

    let files = selected_files(&corpus, sel);
    let all_accepted = accepted_files(&corpus);
    let accepted: BTreeSet<&str> = all_accepted.iter().map(String::as_str).collect();
    let known = if selftest {
        BTreeMap::new()
    } else {
        known_differences(&accepted)
    };

    // The oracle, shared with manual runs of `tests/oracle/generate` (target/oracle).
    let target = Path::new(env!("CARGO_TARGET_TMPDIR")).parent().unwrap();
    let cache = target.join("oracle");
    let started = Instant::now();
    generate(&corpus, &cache, &files);
    let oracle_time = started.elapsed();

    // Ours, on THREADS threads.
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Kind, Outcome, Duration)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..THREADS {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(rel) = files.get(i) else { break };
                    let dir = work.join(rel);
                    let _ = fs::remove_dir_all(&dir);
                    fs::create_dir_all(&dir).unwrap();
                    for &kind in &kinds {
                        let t = Instant::now();
                        let o = our_outcome(&ours_prog, &corpus.join(rel), &dir, kind);
                        let t = t.elapsed();
                        results.lock().unwrap().push((i, kind, o, t));
                    }
                }
            });
        }
    });
    let ours_time = started.elapsed();
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| std::cmp::Reverse(r.3));
    let slowest: Vec<String> = results
        .iter()
        .take(5)
        .map(|(i, k, _, t)| format!("{} [{}] {:.2}s", files[*i], k.ext(), t.as_secs_f64()))
        .collect();
    println!("slowest runs of ours: {}", slowest.join(", "));
    results.sort_by_key(|r| (r.0, r.1));

    // Compare.
    let theirs: Vec<Outcome> = results
        .iter()
        .map(|(i, k, ..)| oracle_outcome(&cache, &files[*i], *k))
        .collect();
    let mut pass: BTreeMap<Kind, usize> = BTreeMap::new();
    let mut diffs = Vec::new();
    let mut exit_only = Vec::new(); // equal texts, different exit codes
    for ((i, kind, ours, _), theirs) in results.iter().zip(&theirs) {
        match describe(ours, theirs) {
            None => {
                *pass.entry(*kind).or_default() += 1;
                if ours.exit != theirs.exit {
                    exit_only.push(format!(
                        "{}\t{}\tours {}, theirs {}",
                        files[*i],
                        kind.ext(),
                        ours.exit,
                        theirs.exit
                    ));
                }
            }
            Some(why) => diffs.push((files[*i].as_str(), *kind, ours, theirs, why)),
        }
    }
    let diff_rows: Vec<_> = diffs
        .iter()
        .map(|(r, k, o, t, w)| (*r, *k, *o, *t, w.as_str()))
        .collect();
    write_diffs(&work.join("differences"), &diff_rows, &exit_only);
    if let Ok(dir) = std::env::var("SCADBEAM_ORACLE_DIFFS") {
        let dir = Path::new(&dir).join(sel.name());
        write_diffs(&dir, &diff_rows, &exit_only);
        say(&format!(
            "wrote {} differing pairs to {}/{{ours,theirs}}",
            diffs.len(),
            dir.display()
        ));
    }

    // Report.
    let n = files.len();
    let count = |k: Kind| {
        if kinds.contains(&k) {
            format!("{}/{n}", pass.get(&k).copied().unwrap_or(0))
        } else {
            "skipped".into()
        }
    };
    let summary = format!(
        "{}csg: {} {} files equal, echo: {} (oracle {:.1}s, ours {:.1}s)",
        if selftest {
            "SELF-TEST (ours = openscad): "
        } else {
            ""
        },
        count(Kind::Csg),
        sel.label(),
        count(Kind::Echo),
        oracle_time.as_secs_f64(),
        ours_time.as_secs_f64()
    );
    say(&summary);
    if !exit_only.is_empty() {
        say(&format!(
            "  ({} equal pairs exit with another code than OpenSCAD: {})",
            exit_only.len(),
            work.join("differences/exit-codes.tsv").display()
        ));
        println!(
            "equal texts, other exit code:\n  {}",
            exit_only.join("\n  ")
        );
    }

    // Check against the list of known differences.
    let in_selection: BTreeSet<&str> = files.iter().map(String::as_str).collect();
    let differing: BTreeSet<(&str, Kind)> = diffs.iter().map(|(r, k, ..)| (*r, *k)).collect();
    let mut problems = Vec::new();
    for (rel, kind, _, _, why) in &diffs {
        if !known.contains_key(&(rel.to_string(), *kind)) {
            problems.push(format!("{rel} [{}]: {why}", kind.ext()));
        }
    }
    let unexpected = problems.len();
    for ((rel, kind), reason) in &known {
        if kinds.contains(kind)
            && in_selection.contains(rel.as_str())
            && !differing.contains(&(rel.as_str(), *kind))
        {
            problems.push(format!(
                "{rel} [{}] now matches OpenSCAD (listed: {reason}): remove it from {KNOWN}",
                kind.ext()
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "{summary}\n{unexpected} unexpected differences, {} listed pairs that now match:\n  {}\n\
         Both sides of every difference: SCADBEAM_ORACLE_DIFFS=DIR; all of them as TSV: {}",
        problems.len() - unexpected,
        problems.join("\n  "),
        work.join("differences/differences.tsv").display()
    );
    if let Selection::Core = sel {
        for &k in &kinds {
            let p = pass.get(&k).copied().unwrap_or(0);
            let enough = p >= MIN_CORE_PASS;
            assert!(
                enough,
                "only {p} core-only files match for .{}, MIN_CORE_PASS is {MIN_CORE_PASS}",
                k.ext()
            );
        }
    }
}

#[test]
fn core_only_files_match_openscad_csg_and_echo() {
    check(Selection::Core);
}

#[test]
fn accepted_files_match_openscad_csg_and_echo() {
    check(Selection::Accepted);
}

#[test]
fn describe_reports_the_first_difference() {
    let o = |code, t: Option<&str>| Outcome {
        exit: Exit::Code(code),
        text: t.map(|t| t.as_bytes().to_vec()),
    };
    assert_eq!(describe(&o(0, Some("a\nb\n")), &o(0, Some("a\nb\n"))), None);
    assert_eq!(describe(&o(1, None), &o(1, None)), None);
    assert_eq!(
        describe(&o(0, Some("a\nb\n")), &o(0, Some("a\nc\n"))).unwrap(),
        "first difference at line 2:\n      ours:   \"b\"\n      theirs: \"c\""
    );
    assert_eq!(
        describe(&o(0, Some("a\n")), &o(0, Some("a\nb\n"))).unwrap(),
        "first difference at line 2:\n      ours:   <end of file>\n      theirs: \"b\""
    );
    assert_eq!(
        describe(&o(0, Some("a")), &o(0, Some("a\n\n"))).unwrap(),
        "differs only in trailing newlines: ours ends with 0, theirs with 2"
    );
    assert_eq!(
        describe(&o(0, Some("a \n")), &o(0, Some("a\n"))).unwrap(),
        "first difference at line 1:\n      ours:   \"a \"\n      theirs: \"a\""
    );
    assert_eq!(
        describe(&o(2, None), &o(0, Some(""))).unwrap(),
        "exit code: ours 2, theirs 0; ours wrote no file, theirs did"
    );
    // Same text, other exit code: equal (counted apart by the test).
    assert_eq!(describe(&o(1, Some("a\n")), &o(0, Some("a\n"))), None);
    let timeout = Outcome {
        exit: Exit::Timeout(TIMEOUT.as_secs()),
        text: None,
    };
    assert_eq!(
        describe(&timeout, &o(0, None)).unwrap(),
        "exit code: ours timeout (20s), theirs 0"
    );
}
