//! Helpers shared by the integration tests and benchmarks: where the shared corpus is and which
//! `.scad` files it holds.
//!
//! The corpus lives outside the repository (`../shared/corpus/openscad`). Without it a test says
//! so and passes, unless `SCADBEAM_REQUIRE_CORPUS=1` (CI) makes a missing corpus a failure.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The corpus folder, or `None` (after saying so) when it is absent and not required.
pub fn corpus_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/openscad");
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("SCADBEAM_REQUIRE_CORPUS").as_deref() == Ok("1") {
        panic!("SCADBEAM_REQUIRE_CORPUS=1 but {} is missing", dir.display());
    }
    eprintln!("SKIPPED: corpus not found at {}", dir.display());
    None
}

/// Every `.scad` file below `dir`, in a stable (sorted) order.
pub fn scad_files(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "scad") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out
}

/// `path` relative to the corpus folder, with `/` separators.
pub fn relative(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir)
        .unwrap_or(path)
        .to_string_lossy()
        .replace('\\', "/")
}

/// Whether `openscad` (the oracle) runs; without it oracle tests are skipped, unless
/// `SCADBEAM_REQUIRE_ORACLE=1` (CI) makes that a failure.
pub fn have_openscad() -> bool {
    let ok = Command::new("openscad")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok && std::env::var("SCADBEAM_REQUIRE_ORACLE").as_deref() == Ok("1") {
        panic!("SCADBEAM_REQUIRE_ORACLE=1 but `openscad` cannot be run");
    }
    ok
}
