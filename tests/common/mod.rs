//! Helpers shared by the integration tests and benchmarks: where the shared corpus is and which
//! `.scad` files it holds.
//!
//! The corpus lives outside the repository (`../shared/corpus/openscad`). Without it a test says
//! so and passes, unless `SCADBEAM_REQUIRE_CORPUS=1` (CI) makes a missing corpus a failure.

#![allow(dead_code)]

pub mod compare;
pub mod oracle;
pub mod scenes;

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
    oracle::say(&format!("SKIPPED: corpus not found at {}", dir.display()));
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

/// A program from `src`, called `name` in messages, in a folder that does not exist (so no
/// `include` or `use` is found). Panics if it does not parse.
pub fn program(name: &str, src: &str) -> scadbeam::eval::Program {
    scadbeam::eval::Program::from_text(&Path::new("/nonexistent").join(name), name, src.to_string())
        .unwrap_or_else(|_| panic!("parses: {src}"))
}

/// The normalised CSG tree of `src` (as `test.scad`).
pub fn scene(src: &str) -> scadbeam::csg::Scene {
    scadbeam::pipeline::Job::from_text("/nonexistent/test.scad", "test.scad", src)
        .load()
        .unwrap_or_else(|_| panic!("parses: {src}"))
        .evaluate()
        .lower()
        .into_scene()
}

/// splitmix64: deterministic random numbers without a dependency.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    /// Each coordinate uniform in [lo, hi).
    pub fn vec(&mut self, lo: f64, hi: f64) -> glam::DVec3 {
        glam::DVec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    /// A unit vector, uniform over directions.
    pub fn unit(&mut self) -> glam::DVec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}
