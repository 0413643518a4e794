//! `include` as OpenSCAD 2021.01 expands it: recursion cut one level below the main file, and
//! the overwritten-assignment warnings across included files. Expected lines are what
//! `openscad x.scad -o x.echo` (2021.01) prints for the same files.

use std::path::PathBuf;

use scadbeam::eval::{Program, evaluate};

/// Writes `files` (name, text) into a fresh folder and evaluates the first one.
fn run(tag: &str, files: &[(&str, &str)]) -> Vec<String> {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("scadbeam-includes-{tag}-{}", std::process::id()));
    for (name, text) in files {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
    }
    let prog = Program::load(&dir.join(files[0].0)).expect("loads");
    let log = evaluate(&prog).log;
    std::fs::remove_dir_all(&dir).ok();
    log
}

#[test]
fn a_file_may_include_itself_once() {
    let log = run("self", &[("self.scad", "include <self.scad>\necho(1);\n")]);
    assert_eq!(
        log,
        [
            "WARNING: Can't open include file 'self.scad'.",
            "ECHO: 1",
            "ECHO: 1"
        ]
    );
}

#[test]
fn mutual_includes_stop_at_the_file_already_open() {
    let log = run(
        "mutual",
        &[
            ("a.scad", "include <c.scad>\necho(0);\n"),
            ("c.scad", "include <a.scad>\necho(1);\n"),
        ],
    );
    assert_eq!(
        log,
        [
            "WARNING: Can't open include file 'c.scad'.",
            "ECHO: 0",
            "ECHO: 1",
            "ECHO: 0"
        ]
    );
}

#[test]
fn overwrite_warnings_across_included_files() {
    let log = run(
        "overwrite",
        &[
            ("main.scad", "a = 1;\ninclude <b.scad>\na = 3;\necho(a);\n"),
            ("b.scad", "a = 2;\nb = 1;\nb = 2;\n"),
        ],
    );
    assert_eq!(
        log,
        [
            "WARNING: a was assigned on line 1 of \"main.scad\" but was overwritten in file b.scad, line 1",
            "WARNING: b was assigned on line 2 of \"b.scad\" but was overwritten in file b.scad, line 3",
            "ECHO: 3"
        ]
    );
}

#[test]
fn no_warning_when_an_included_assignment_is_overwritten_elsewhere() {
    // From an included file to the main file, or to another included file: 2021.01 is silent.
    let log = run(
        "silent",
        &[
            (
                "main.scad",
                "include <e.scad>\ninclude <f.scad>\nc = 5;\necho(c);\n",
            ),
            ("e.scad", "c = 0;\n"),
            ("f.scad", "c = 1;\n"),
        ],
    );
    assert_eq!(log, ["ECHO: 5"]);
}

#[test]
fn a_file_included_twice_does_not_warn_about_itself() {
    let log = run(
        "twice",
        &[
            (
                "main.scad",
                "include <k.scad>\ninclude <m.scad>\necho(k);\n",
            ),
            ("k.scad", "k = 1;\n"),
            ("m.scad", "include <k.scad>\n"),
        ],
    );
    assert_eq!(log, ["ECHO: 1"]);
}

#[test]
fn includes_in_a_module_body_join_its_scope() {
    let log = run(
        "module",
        &[
            (
                "t5.scad",
                "module m() { c = 7; include <e.scad> echo(c); }\nm();\n",
            ),
            ("e.scad", "c = 0;\n"),
        ],
    );
    assert_eq!(
        log,
        [
            "WARNING: c was assigned on line 1 of \"t5.scad\" but was overwritten in file e.scad, line 1",
            "ECHO: 0"
        ]
    );
}

#[test]
fn a_used_library_reports_its_own_overwritten_assignments() {
    // 2021.01 parses a used file after the main file, with its warnings.
    let log = run(
        "use",
        &[
            ("main.scad", "use <lib.scad>\na = 1;\na = 2;\necho(f());\n"),
            ("lib.scad", "v = 1;\nv = 2;\nfunction f() = v;\n"),
        ],
    );
    assert_eq!(
        log,
        [
            "WARNING: a was assigned on line 2 but was overwritten in file main.scad, line 3",
            "WARNING: v was assigned on line 1 of \"lib.scad\" but was overwritten in file lib.scad, line 2",
            "ECHO: 2"
        ]
    );
}

/// `use <file.ttf>` registers a font, as 2021.01's `FileModule::registerUse` does: the file is
/// not read as a model (a font is no OpenSCAD source), it is remembered in `Program::fonts`; a
/// missing one gives the library warning and then the font error (`openscad -o x.echo` of the
/// same files).
#[test]
fn a_used_font_file_is_registered_not_loaded() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("scadbeam-includes-font-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Bytes no parser accepts, as a real font's are.
    std::fs::write(dir.join("F.TTF"), b"\0\x01\0\0\x7f{{{ not a model").unwrap();
    let main = dir.join("main.scad");
    std::fs::write(
        &main,
        "use <sub/missing.otf>\nuse <F.TTF>\nuse <F.TTF>\nuse <nothere.scad>\necho(1);\n",
    )
    .unwrap();
    let prog = Program::load(&main).expect("a used font is not parsed");
    assert_eq!(prog.files.len(), 1, "only the model is loaded");
    assert_eq!(
        prog.fonts,
        [std::fs::canonicalize(dir.join("F.TTF")).unwrap()]
    );
    let log = evaluate(&prog).log;
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(
        log,
        [
            "WARNING: Can't open library 'sub/missing.otf'.",
            "ERROR: Can't read font with path 'sub/missing.otf'",
            "WARNING: Can't open library 'nothere.scad'.",
            "ECHO: 1"
        ]
    );
}
