//! End-to-end tests of the `scadbeam` binary for the front end: `-o x.ast`, `-o -`, exit codes,
//! diagnostics on stderr and untouched output files on failure.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scadbeam"))
}

/// Runs `scadbeam MODEL [extra] -o - --export-format ast`.
fn ast_to_stdout(model: &Path, extra: &[&str]) -> Output {
    bin()
        .arg(model)
        .args(extra)
        .args(["-o", "-", "--export-format", "ast"])
        .output()
        .unwrap()
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("scadbeam-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn writes_ast_dump_from_the_extension() {
    let d = tmpdir("ast");
    let model = d.join("m.scad");
    std::fs::write(&model, "cube(1);\n").unwrap();
    let out = d.join("m.ast");
    let st = bin().arg(&model).arg("-o").arg(&out).status().unwrap();
    assert!(st.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text,
        "file  @1:1-2:1\n  call cube  @1:1-1:9\n    arg  @1:6-1:7\n      number 1  @1:6-1:7\n    empty  @1:8-1:9\n"
    );
}

#[test]
fn dash_writes_to_stdout_with_export_format() {
    let d = tmpdir("stdout");
    let model = d.join("m.scad");
    std::fs::write(&model, "x = 1;").unwrap();
    let o = ast_to_stdout(&model, &[]);
    assert!(o.status.success());
    assert!(String::from_utf8(o.stdout).unwrap().contains("assign x"));
}

#[test]
fn syntax_error_exits_1_with_location_and_snippet_and_keeps_old_output() {
    let d = tmpdir("err");
    let model = d.join("bad.scad");
    std::fs::write(&model, "cube(1);\nx = [1, 2;\n").unwrap();
    let out = d.join("bad.ast");
    std::fs::write(&out, "previous").unwrap();
    let o = bin().arg(&model).arg("-o").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("bad.scad:2:10"), "{err}");
    assert!(err.contains("x = [1, 2;"), "{err}");
    assert!(err.contains("expected `,` or `]`"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous");
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn usage_errors_exit_2() {
    let d = tmpdir("usage");
    let model = d.join("m.scad");
    std::fs::write(&model, "cube();").unwrap();
    let no_format = bin().arg(&model).args(["-o", "-"]).output().unwrap();
    assert_eq!(no_format.status.code(), Some(2));
    let unknown = bin()
        .arg(&model)
        .arg("-o")
        .arg(d.join("x.unknown"))
        .output()
        .unwrap();
    assert_eq!(unknown.status.code(), Some(2));
    let missing = bin()
        .arg(d.join("nope.scad"))
        .arg("-o")
        .arg(d.join("x.ast"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let bad_flag = bin().arg("--no-such-flag").output().unwrap();
    assert_eq!(bad_flag.status.code(), Some(2));
    // The usage line is the program's, not one built around the flag clap suggests.
    let err = String::from_utf8_lossy(&bad_flag.stderr);
    assert!(
        err.contains("Usage: scadbeam [OPTIONS] <MODEL> [-o <OUTPUT>]"),
        "{err}"
    );
    for misspelt in ["--lok", "--foo", "--camra"] {
        let out = bin().args([misspelt, "x"]).arg(&model).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{misspelt}: {err}");
        let usage = err.lines().find(|l| l.starts_with("Usage:")).unwrap_or("");
        assert_eq!(
            usage, "Usage: scadbeam [OPTIONS] <MODEL> [-o <OUTPUT>]",
            "{misspelt}"
        );
    }
    // An unknown format lists the supported ones, as `--help` does.
    let err = String::from_utf8_lossy(&unknown.stderr);
    assert!(err.contains("ast, csg, echo, json, png, pov"), "{err}");
}

#[test]
fn help_lists_every_output_format() {
    let out = bin().arg("--help").output().unwrap();
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    let line = help
        .lines()
        .find(|l| l.contains("--export-format"))
        .expect("--export-format is documented");
    for format in ["ast", "csg", "echo", "json", "png", "pov"] {
        assert!(line.contains(format), "{format} missing from: {line}");
    }
}

#[test]
fn include_and_use_need_no_files_for_ast() {
    let d = tmpdir("inc");
    let model = d.join("m.scad");
    std::fs::write(
        &model,
        "include <missing/lib.scad>\nuse <gone.scad>\ncube();\n",
    )
    .unwrap();
    let o = ast_to_stdout(&model, &[]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("include <missing/lib.scad>") && text.contains("use <gone.scad>"));
}

#[test]
fn warnings_go_to_stderr_and_do_not_fail() {
    let d = tmpdir("warn");
    let model = d.join("w.scad");
    std::fs::write(&model, "s = \"\\q\";\n").unwrap();
    let o = ast_to_stdout(&model, &[]);
    assert!(o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("unknown escape sequence"), "{err}");
    let q = ast_to_stdout(&model, &["-q"]);
    assert!(q.stderr.is_empty());
}

#[test]
fn output_is_deterministic() {
    let d = tmpdir("det");
    let model = d.join("m.scad");
    std::fs::write(
        &model,
        "module m(a = [1, 2]) { for (i = a) translate([i, 0]) cube(i); }\nm();\n",
    )
    .unwrap();
    let run = || ast_to_stdout(&model, &[]).stdout;
    assert_eq!(run(), run());
}

#[test]
fn csg_and_echo_outputs_with_warnings_as_diagnostics() {
    let d = tmpdir("eval");
    let model = d.join("m.scad");
    std::fs::write(
        &model,
        "x = y + 1;\necho(x = x);\ntranslate([1, 0, 0]) cube(2);\n",
    )
    .unwrap();
    let csg = d.join("m.csg");
    let o = bin().arg(&model).arg("-o").arg(&csg).output().unwrap();
    assert!(o.status.success());
    assert_eq!(
        std::fs::read_to_string(&csg).unwrap(),
        "multmatrix([[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {\n\tcube(size = [2, 2, 2], center = false);\n}\n\n"
    );
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("Ignoring unknown variable 'y'"), "{err}");
    assert!(err.contains("m.scad:1:5"), "{err}");
    assert!(err.contains("x = y + 1;"), "{err}");
    assert!(err.contains("ECHO: x = undef"), "{err}");
    let echo = d.join("m.echo");
    assert!(
        bin()
            .arg(&model)
            .arg("-o")
            .arg(&echo)
            .arg("-q")
            .status()
            .unwrap()
            .success()
    );
    assert_eq!(
        std::fs::read_to_string(&echo).unwrap(),
        "WARNING: Ignoring unknown variable 'y' in file m.scad, line 1\n\
         WARNING: undefined operation (undefined + number) in file m.scad, line 1\n\
         ECHO: x = undef\n"
    );
}

#[test]
fn overwritten_assignments_and_deprecations_are_diagnostics_with_spans() {
    let d = tmpdir("overwrite");
    let model = d.join("o.scad");
    std::fs::write(&model, "a = 1;\nb = [3:1];\na = 2;\necho(a, b);\n").unwrap();
    let echo = d.join("o.echo");
    let o = bin().arg(&model).arg("-o").arg(&echo).output().unwrap();
    assert!(o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("a was assigned on line 1 but was overwritten"),
        "{err}"
    );
    assert!(err.contains("o.scad:3:1"), "{err}");
    assert!(err.contains("is deprecated"), "{err}");
    assert!(err.contains("o.scad:2:5"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&echo).unwrap(),
        "WARNING: a was assigned on line 1 but was overwritten in file o.scad, line 3\n\
         DEPRECATED: Using ranges of the form [begin:end] with begin value greater than the end value is deprecated in file o.scad, line 2\n\
         ECHO: 2, [1 : 1 : 3]\n"
    );
}

#[test]
fn failed_assertion_exits_1_and_still_writes_the_echo() {
    let d = tmpdir("assert");
    let model = d.join("a.scad");
    std::fs::write(&model, "echo(1);\nassert(false, \"boom\");\n").unwrap();
    let echo = d.join("a.echo");
    let o = bin()
        .arg(&model)
        .arg("-o")
        .arg(&echo)
        .arg("-q")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        std::fs::read_to_string(&echo).unwrap(),
        "ECHO: 1\nERROR: Assertion 'false' failed: \"boom\" in file a.scad, line 2\n\
         TRACE: called by 'assert' in file a.scad, line 2\n"
    );
}

/// Warnings of the later stages are diagnostics with the place of the node that gave them, and
/// `--hardwarnings` reads their severity: a model whose only warning comes from lowering writes
/// nothing and exits 1.
#[test]
fn lowering_warnings_have_a_place_and_count_for_hardwarnings() {
    let d = tmpdir("lowering");
    let model = d.join("m.scad");
    std::fs::write(&model, "cube(1);\nprojection() cube(2);\n").unwrap();
    let png = d.join("m.png");
    let out = bin().arg(&model).arg("-o").arg(&png).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("projection() is not rendered yet"), "{err}");
    assert!(
        err.contains("m.scad:2:1"),
        "the warning shows its place: {err}"
    );
    assert!(png.exists());
    let png2 = d.join("m2.png");
    let hard = bin()
        .arg(&model)
        .arg("-o")
        .arg(&png2)
        .arg("--hardwarnings")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&hard.stderr);
    assert_eq!(hard.status.code(), Some(1), "{err}");
    assert!(err.contains("stopping on warnings"), "{err}");
    assert!(!png2.exists(), "nothing is written");
}
