//! End-to-end tests of the binary as OpenSCAD users call it (issue 7): every output format from
//! the extension and with `-o -`, `-D` overriding, `--animate` frames, `--hardwarnings`,
//! `--render`, exit codes, and an existing output left untouched when a render fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scadbeam"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("cli-openscad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(model: &Path, args: &[&str]) -> Output {
    bin().arg(model).args(args).output().unwrap()
}

fn model(dir: &Path, text: &str) -> PathBuf {
    let m = dir.join("m.scad");
    std::fs::write(&m, text).unwrap();
    m
}

#[test]
fn every_output_format_from_its_extension() {
    let d = tmpdir("formats");
    let m = model(
        &d,
        "a = 2;\necho(a = a);\ndifference() { cube(a * 5); sphere(a * 3); }\n",
    );
    for ext in ["ast", "csg", "echo", "png", "pov", "json"] {
        let out = d.join(format!("m.{ext}"));
        let o = run(&m, &["-o", out.to_str().unwrap(), "--imgsize", "40,30"]);
        assert!(
            o.status.success(),
            "{ext}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let bytes = std::fs::read(&out).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        match ext {
            "ast" => assert!(text.contains("assign a"), "{text}"),
            "csg" => assert!(
                text.contains("difference() {") && text.contains("sphere("),
                "{text}"
            ),
            "echo" => assert_eq!(text, "ECHO: a = 2\n"),
            "png" => {
                let img = image::load_from_memory(&bytes).unwrap();
                assert_eq!((img.width(), img.height()), (40, 30));
            }
            "pov" => assert!(
                text.contains("difference {") && text.contains("camera {"),
                "{text}"
            ),
            "json" => {
                let v: serde_json::Value = serde_json::from_str(&text).unwrap();
                assert!(v["root"]["difference"].is_array(), "{text}");
            }
            _ => unreachable!(),
        }
        // The same bytes on stdout with `-o - --export-format`.
        let o = run(
            &m,
            &["-o", "-", "--export-format", ext, "--imgsize", "40,30"],
        );
        assert!(o.status.success(), "{ext} to stdout");
        assert_eq!(o.stdout, bytes, "{ext}: stdout differs from the file");
    }
}

#[test]
fn dash_d_overrides_the_models_assignment_silently() {
    let d = tmpdir("define");
    let m = model(&d, "a = 1;\nb = \"x\";\necho(a = a, b = b, c = a + 10);\n");
    let o = run(
        &m,
        &[
            "-o",
            "-",
            "--export-format",
            "echo",
            "-D",
            "a=3",
            "-D",
            "b=str(a, \"y\")",
        ],
    );
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "ECHO: a = 3, b = \"3y\", c = 13\n"
    );
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("overwritten"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A new variable, and one that only a -D value refers to.
    let m2 = d.join("ball.scad");
    std::fs::write(&m2, "sphere(1);\n").unwrap();
    let o = run(&m2, &["-o", "-", "--export-format", "csg", "-D", "$fn=6"]);
    assert!(o.status.success());
    let csg = String::from_utf8_lossy(&o.stdout);
    assert!(
        csg.contains("sphere($fn = 6, $fa = 12, $fs = 2, r = 1);"),
        "{csg}"
    );
    // A bad value is a syntax error at the line OpenSCAD 2021.01 reports (the file's 3 lines,
    // an empty one, its end-of-text marker's, then the assignments).
    let o = run(&m, &["-o", "-", "--export-format", "echo", "-D", "a="]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("m.scad:6:3"), "{err}");
}

#[test]
fn animate_writes_frames_with_t() {
    let d = tmpdir("animate");
    let m = model(&d, "echo(t = $t);\ncube($t * 10 + 1);\n");
    let out = d.join("f.csg");
    let o = run(&m, &["--animate", "4", "-o", out.to_str().unwrap()]);
    assert!(o.status.success());
    for (i, size) in [(0, "1"), (1, "3.5"), (2, "6"), (3, "8.5")] {
        let f = d.join(format!("f{i:05}.csg"));
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            text.contains(&format!("cube(size = [{size}, {size}, {size}]")),
            "{text}"
        );
    }
    assert!(!out.exists());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("ECHO: t = 0.75"), "{err}");
    let o = run(&m, &["--animate", "0", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn hardwarnings_fail_and_write_nothing() {
    let d = tmpdir("hard");
    let m = model(&d, "cube(undefined_size);\n");
    let out = d.join("x.png");
    let o = run(&m, &["-o", out.to_str().unwrap(), "--imgsize", "20,20"]);
    assert!(o.status.success(), "a warning alone does not fail");
    std::fs::remove_file(&out).unwrap();
    let o = run(
        &m,
        &[
            "--hardwarnings",
            "-o",
            out.to_str().unwrap(),
            "--imgsize",
            "20,20",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists());
    assert!(String::from_utf8_lossy(&o.stderr).contains("undefined_size"));
}

#[test]
fn render_sets_preview_false_and_preview_is_accepted() {
    let d = tmpdir("render");
    let m = model(&d, "echo($preview);\n");
    let echo = |args: &[&str]| {
        let mut a = vec!["-o", "-", "--export-format", "echo"];
        a.extend_from_slice(args);
        let o = run(&m, &a);
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert_eq!(echo(&[]), "ECHO: true\n");
    assert_eq!(echo(&["--preview"]), "ECHO: true\n");
    assert_eq!(echo(&["--render"]), "ECHO: false\n");
    assert_eq!(echo(&["--render=cgal"]), "ECHO: false\n");
}

#[test]
fn exit_codes_and_untouched_outputs() {
    let d = tmpdir("exits");
    let out = d.join("x.png");
    std::fs::write(&out, b"previous").unwrap();
    // A model error: exit 1, with file:line:col and the line, and the old file kept.
    let bad = model(&d, "cube(1);\nsphere(r = );\n");
    let o = run(&bad, &["-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("m.scad:2:12"), "{err}");
    assert!(err.contains("sphere(r = );"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
    // An evaluation error (failed assertion): exit 1, and no picture replaces the old one.
    let assert_fails = model(&d, "assert(false, \"no\");\ncube(1);\n");
    let o = run(&assert_fails, &["-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    // Usage errors: exit 2, the old file kept.
    for args in [
        vec!["-o", out.to_str().unwrap(), "--imgsize", "0,0"],
        vec!["-o", out.to_str().unwrap(), "--aa", "ss:99"],
        vec!["-o", out.to_str().unwrap(), "--colorscheme", "Nope"],
        vec!["-o", out.to_str().unwrap(), "--term", "vt52"],
        vec!["--no-such-flag"],
        vec![],
    ] {
        let good = model(&d, "cube(1);\n");
        let o = run(&good, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
    // Success: exit 0.
    let good = model(&d, "cube(1);\n");
    let o = run(&good, &["-o", out.to_str().unwrap(), "--imgsize", "16,16"]);
    assert_eq!(o.status.code(), Some(0));
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(names.is_empty(), "{names:?}");
}
