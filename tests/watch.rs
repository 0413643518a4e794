//! `--watch`: start it, change the model and see the new image appear; change a file the model
//! includes and see it again; break the model and see the diagnostic with the old image kept,
//! then fix it and see a new one; break and fix the included file likewise; then stop it with
//! SIGTERM and see it end cleanly (exit 0, no temporary file left).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn wait_for(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn read(p: &Path) -> Option<Vec<u8>> {
    std::fs::read(p).ok()
}

/// Writes a file as an editor does: a new file renamed over the old one.
fn save(path: &Path, text: &str) {
    let tmp = path.with_extension("swp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

#[test]
fn watch_renders_again_and_keeps_the_last_good_image() {
    let dir =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("watch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("model.scad");
    let part = dir.join("part.scad");
    let out = dir.join("out.png");
    std::fs::write(&part, "module part() { cube(4); }\n").unwrap();
    std::fs::write(&model, "include <part.scad>\npart();\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_scadbeam"))
        .arg(&model)
        .args(["-o"])
        .arg(&out)
        .args(["--imgsize", "48,48", "--watch"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log = Arc::new(Mutex::new(String::new()));
    let reader = {
        let log = log.clone();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                let mut l = log.lock().unwrap();
                l.push_str(&line);
                l.push('\n');
            }
        })
    };
    let runs =
        |log: &Arc<Mutex<String>>| log.lock().unwrap().matches("watching for changes").count();
    let limit = Duration::from_secs(30);

    // 1. The first picture.
    wait_for("the first image", limit, || {
        runs(&log) >= 1 && out.is_file()
    });
    let first = read(&out).unwrap();

    // 2. The model changes: a new picture.
    save(
        &model,
        "include <part.scad>\npart();\ntranslate([6, 0, 0]) sphere(3);\n",
    );
    wait_for("the second image", limit, || {
        read(&out).is_some_and(|b| b != first)
    });
    wait_for("the second run's message", limit, || runs(&log) >= 2);
    let second = read(&out).unwrap();

    // 3. The included file changes: another picture.
    save(&part, "module part() { cylinder(h = 4, r = 3); }\n");
    wait_for("the third image", limit, || {
        read(&out).is_some_and(|b| b != second)
    });
    wait_for("the third run's message", limit, || runs(&log) >= 3);
    let third = read(&out).unwrap();

    // 4. A syntax error: the diagnostic, and the picture stays.
    save(&model, "include <part.scad>\npart(;\n");
    wait_for("the diagnostic", limit, || {
        log.lock().unwrap().contains("model.scad:2:6")
    });
    wait_for("the failed run's message", limit, || runs(&log) >= 4);
    assert!(log.lock().unwrap().contains("is left as it was"));
    assert_eq!(
        read(&out).unwrap(),
        third,
        "the last good image was replaced"
    );

    // 5. The model fixed: a new picture again.
    save(&model, "include <part.scad>\npart();\nsphere(2);\n");
    wait_for("the image after the fix", limit, || {
        read(&out).is_some_and(|b| b != third)
    });
    wait_for("the fixed run's message", limit, || runs(&log) >= 5);
    let fourth = read(&out).unwrap();

    // 6. The included file broken, then fixed: it stays watched while it does not load.
    save(&part, "module part() { cube(; }\n");
    wait_for("the include's diagnostic", limit, || {
        log.lock().unwrap().contains("part.scad:1:22")
    });
    wait_for("the failed run's message", limit, || runs(&log) >= 6);
    assert_eq!(
        read(&out).unwrap(),
        fourth,
        "the last good image was replaced"
    );
    save(&part, "module part() { cube([8, 2, 2]); }\n");
    wait_for("the image after fixing the include", limit, || {
        read(&out).is_some_and(|b| b != fourth)
    });

    // 7. SIGTERM: a clean stop.
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < limit, "--watch did not stop");
        std::thread::sleep(Duration::from_millis(50));
    };
    reader.join().unwrap();
    assert!(status.success(), "exit: {status}\n{}", log.lock().unwrap());
    assert!(log.lock().unwrap().contains("stopped watching"));
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}
