//! Cross-check of rendering against OpenSCAD 2021.01: `-o x.png --imgsize=320,240` for every
//! core-only corpus file, compared with the image that the real `openscad` renders for the same
//! file, under OpenSCAD's own image-comparison rule (below).
//!
//! The oracle's images come from `tests/oracle/generate-png` (run here, cached under
//! `target/oracle/png/320x240/`, re-run only for files that changed; OpenSCAD needs an X display,
//! the script starts one Xvfb for the batch). Both programs are run the same way as in
//! `tests/oracle_csg.rs`: from the model's own folder, with its base name as the argument and an
//! absolute output path, with `LC_ALL=C.UTF-8`, without `OPENSCADPATH`, stdin from `/dev/null`:
//!
//! ```text
//! openscad -o OUT.png --imgsize=320,240 MODEL.scad
//! scadbeam -o OUT.png --imgsize=320,240 --look openscad --aa none --facets exact MODEL.scad
//! ```
//!
//! Only files "with geometry" are compared: those for which OpenSCAD wrote an image that is not a
//! single uniform colour. The others (nothing drawn, only the background) are counted and
//! reported apart.
//!
//! # The comparison rule
//!
//! OpenSCAD's test suite compares a rendered PNG with the expected one in `tests/image_compare.py`
//! (openscad/openscad, `Compare3x3` and `CompareImageFiles`; the default comparator since
//! "Switch to new image_compare.py for testing", #4506, 2023; read at commit
//! e4fdec49730103274a4e21c2390b9a12882f01aa), called from `compare_png` in
//! `tests/test_cmdline_tool.py`. What it does:
//!
//! 1. Both images are loaded as arrays of their channels (`np.array(Image.open(..), dtype=float)`,
//!    so H x W x 3 for RGB, x 4 for RGBA) and subtracted: `d = expected - actual`, per pixel and
//!    channel.
//! 2. Differences with `|d| < PIXEL_TOLERANCE` (8) are set to 0: a difference of exactly 8 is
//!    kept. (The docstring and a comment there still say "3", the code uses 8.)
//! 3. For every 3x3 block of pixels (overlapping: every top-left corner (x, y) with
//!    `0 <= x < W-2`, `0 <= y < H-2`) and every channel separately, the block fails when the sign
//!    of `d` is the same non-zero sign in all nine pixels (`abs(sum of the nine signs) == 9`):
//!    the whole block is brighter, or the whole block darker, by 8 or more in that channel.
//! 4. The images match when no (block, channel) fails. Any single failing block fails the test;
//!    there is no count threshold (the percentage and median it prints are only information).
//!    `compare_png` treats any non-zero exit of the script as a failure, so images of different
//!    sizes or channel counts (numpy cannot broadcast them) fail, and so do images smaller than
//!    3x3 (no blocks: 0/0 is NaN, which is not 0).
//!
//! Here both images are decoded with the `image` crate and converted to RGBA8, and the four
//! channels are compared: OpenSCAD 2021.01 writes 8-bit RGB PNGs (alpha 255 after conversion),
//! so ours must be opaque (or RGB) to match, which is what the Python rule gives when both
//! files have the same colour type; unlike it, an RGB file and an opaque RGBA file with the
//! same pixels match. (Palette images are compared by colour, not by palette index.)
//!
//! The rule is `compare` in `tests/common/compare.rs` (shared with other image tests), and its
//! tests are in `tests/compare_helper.rs`.
//!
//! OpenSCAD 2021.01's own suite used another rule (ImageMagick: `-compose difference -composite
//! -threshold 10% -morphology Erode Square`, fewer than 32 pixels left); the rule above is the
//! one OpenSCAD uses now, and the stricter of the two in the usual case.
//!
//! # The list and the floor
//!
//! `tests/oracle/png-known-differences.tsv` lists the files known to differ, with a reason. The
//! test fails on any other failing file, on a listed file that now matches (or has no geometry),
//! and on a malformed list. Every run writes its failures in that format to
//! `target/tmp/oracle-png/differences.tsv`. `MIN_PASS_RATE` is the floor for matching files
//! among the files with geometry.
//!
//! Environment (as for `tests/oracle_csg.rs`):
//! - `SCADBEAM_REQUIRE_CORPUS=1` / `SCADBEAM_REQUIRE_ORACLE=1`: fail instead of skipping when the
//!   corpus / `openscad` or an X display for it is missing.
//! - `SCADBEAM_ORACLE_DIFFS=DIR`: also write `DIR/<file>/{ours,theirs,diff}.png` for every failing
//!   file and `DIR/differences.tsv` (DIR is emptied first, if it is empty or such a folder).
//! - `SCADBEAM_ORACLE_SELFTEST=1`: use `openscad` itself as "ours" (with `--imgsize` only, under
//!   an Xvfb that the test starts when `DISPLAY` is unset) and ignore the list: every file must
//!   then match, which checks the harness.
//! - `SCADBEAM_ORACLE_OURS=PROG`: run PROG as "ours" instead of this build's `scadbeam`.
//! - `OPENSCAD=PROG`: the oracle binary (default `openscad`).
//!
//! While `scadbeam` cannot write a PNG yet (it exits with 2, a usage error, on `cube(1);` with the
//! options above), the test is skipped with a message.

mod common;

use common::compare::{compare, diff_image};
use common::oracle::{Exit, env_is, oracle_program, run_generator, run_model, say};

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use image::RgbaImage;

/// The image size, for both programs.
const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;
/// The least share of the files with geometry that must match.
const MIN_PASS_RATE: f64 = 0.90;
/// The floor for the files of issue 20's features (raised to [`MIN_PASS_RATE`] as they are
/// completed).
const MIN_PASS_RATE_MESH: f64 = 0.84;
/// How long one run of ours may take before it is killed and counted as a difference.
const TIMEOUT: Duration = Duration::from_secs(60);
/// Parallel runs of ours (and of the oracle in `generate-png`).
const THREADS: usize = 2;
const KNOWN: &str = "tests/oracle/png-known-differences.tsv";
/// The 2D selection and its known differences.
const LIST_2D: &str = "tests/oracle/2d-files.txt";
const KNOWN_2D: &str = "tests/oracle/png-known-differences-2d.tsv";
/// The files of issue 20's features (`tests/oracle/select-mesh`) and their known differences.
const LIST_MESH: &str = "tests/oracle/mesh-files.txt";
const KNOWN_MESH: &str = "tests/oracle/png-known-differences-mesh.tsv";
/// Our options besides `-o` and `--imgsize`: OpenSCAD's colours and lighting, no antialiasing,
/// the same facets as OpenSCAD.
const OUR_OPTIONS: [&str; 6] = ["--look", "openscad", "--aa", "none", "--facets", "exact"];

// ---------------------------------------------------------------------------------------------
// The comparison rule: `common::compare::{compare, diff_image}`

/// Whether an image is one colour throughout (OpenSCAD drew only the background).
fn is_uniform(img: &RgbaImage) -> bool {
    let mut px = img.pixels();
    match px.next() {
        None => true,
        Some(first) => px.all(|p| p == first),
    }
}

// ---------------------------------------------------------------------------------------------
// Running the programs

/// Skips (returns false, after saying why) or, with `SCADBEAM_REQUIRE_ORACLE=1`, fails.
fn oracle_unavailable(why: &str) -> bool {
    if env_is("SCADBEAM_REQUIRE_ORACLE", "1") {
        panic!("SCADBEAM_REQUIRE_ORACLE=1 but {why}");
    }
    say(&format!("SKIPPED: {why}"));
    false
}

fn have_openscad() -> bool {
    let ok = Command::new(oracle_program())
        .arg("--version")
        .stdin(Stdio::null())
        .output()
        .is_ok_and(|o| o.status.success());
    ok || oracle_unavailable(&format!("`{}` cannot be run", oracle_program()))
}

/// How "ours" is run: the program, its options after `-o OUT --imgsize=W,H`, and the X display
/// it needs (only `openscad` in the self-test).
struct Ours {
    program: PathBuf,
    options: Vec<&'static str>,
    display: Option<String>,
}

/// Runs `program -o OUT --imgsize=W,H OPTIONS BASENAME` in the model's folder, as `generate-png`
/// runs the oracle, with stdout and stderr to `OUT.stdout` / `OUT.stderr`; kills it after
/// `TIMEOUT`.
fn run(ours: &Ours, model: &Path, out: &Path) -> Exit {
    let mut args = vec![format!("--imgsize={WIDTH},{HEIGHT}")];
    args.extend(ours.options.iter().map(|o| o.to_string()));
    run_model(&ours.program, &args, model, out, TIMEOUT, |cmd| {
        if let Some(d) = &ours.display {
            cmd.env("DISPLAY", d);
        }
    })
}

/// An X server that this test started (for `openscad` as ours); stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
    _stdout: BufReader<std::process::ChildStdout>,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM, so that it removes its lock file and socket (SIGKILL leaves them behind).
        let term = Command::new("kill")
            .arg(self.child.id().to_string())
            .status()
            .is_ok_and(|s| s.success());
        if !term {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

/// Starts `Xvfb` on a free display (it prints the number it chose on `-displayfd 1`).
/// `-noreset`: an X server resets when its last client leaves, and a client that connects
/// during the reset fails ("Unable to open a connection to the X server").
fn start_xvfb() -> Option<Xvfb> {
    let mut child = Command::new("Xvfb")
        .args(["-displayfd", "1", "-nolisten", "tcp", "-noreset"])
        .args(["-screen", "0", "1024x768x24"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    let _ = stdout.read_line(&mut line);
    let n = line.trim();
    if n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) {
        let _ = child.kill();
        let _ = child.wait();
        return None;
    }
    Some(Xvfb {
        display: format!(":{n}"),
        child,
        _stdout: stdout,
    })
}

/// The files of a selection, relative to the corpus folder: one per line of `list`, blank lines
/// and `#` comments left out.
fn listed_files(list: &Path) -> Vec<String> {
    let files: Vec<String> = fs::read_to_string(list)
        .unwrap_or_else(|e| panic!("{}: {e}", list.display()))
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(String::from)
        .collect();
    assert!(!files.is_empty(), "no files listed in {}", list.display());
    files
}

/// Which corpus files a run compares.
struct Selection {
    /// How the report names them.
    name: &'static str,
    /// The list of files (the corpus's core-only list, or one of ours).
    list: PathBuf,
    /// The known differences among them.
    known: &'static str,
    /// The least share of the files with geometry that must match.
    min_rate: f64,
    /// The folder under `CARGO_TARGET_TMPDIR` for ours.
    tmp: &'static str,
}

/// Runs `tests/oracle/generate-png` on `files` into `cache` and prints its summary. `false` when
/// it cannot render (exit 3: no `openscad` or no X display), after skipping or failing as
/// `SCADBEAM_REQUIRE_ORACLE` says.
fn generate(corpus: &Path, cache: &Path, files: &[String]) -> bool {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/generate-png");
    let out = run_generator(
        &script,
        corpus,
        cache,
        THREADS,
        &[format!("--imgsize={WIDTH},{HEIGHT}")],
        files,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    if out.status.code() == Some(3) {
        return oracle_unavailable(
            "tests/oracle/generate-png cannot render with openscad (exit 3; why is above)",
        );
    }
    assert!(
        out.status.success(),
        "tests/oracle/generate-png failed ({}; its errors are above):\n{stdout}",
        out.status
    );
    print!("{stdout}");
    true
}

/// Decodes a PNG as RGBA8; `Err` with a short reason.
fn load(path: &Path) -> Result<RgbaImage, String> {
    match image::open(path) {
        Ok(img) => Ok(img.to_rgba8()),
        Err(e) if !path.exists() => Err(format!("no image ({e})")),
        Err(e) => Err(format!("cannot decode: {e}")),
    }
}

// ---------------------------------------------------------------------------------------------
// The list of known differences

/// A known-differences list (its text): file -> reason; errors for malformed lines,
/// duplicates, empty reasons and files not in `core` (the selection).
fn parse_known(text: &str, core: &BTreeSet<&str>) -> Result<BTreeMap<String, String>, Vec<String>> {
    let mut known = BTreeMap::new();
    let mut errors = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let n = n + 1;
        if line.trim().is_empty() || line.starts_with('#') || line == "file\treason" {
            continue;
        }
        let Some((file, reason)) = line.split_once('\t') else {
            errors.push(format!("line {n}: want `file<TAB>reason`: {line:?}"));
            continue;
        };
        if reason.trim().is_empty() {
            errors.push(format!("line {n}: {file}: give a reason"));
        }
        if !core.contains(file) {
            errors.push(format!("line {n}: {file} is not a file of this selection"));
        }
        if known.insert(file.to_string(), reason.to_string()).is_some() {
            errors.push(format!("line {n}: {file} listed twice"));
        }
    }
    if errors.is_empty() {
        Ok(known)
    } else {
        Err(errors)
    }
}

fn known_differences(list: &str, core: &BTreeSet<&str>) -> BTreeMap<String, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(list);
    let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{list}: {e}"));
    parse_known(&text, core).unwrap_or_else(|errors| panic!("{list}:\n{}", errors.join("\n")))
}

// ---------------------------------------------------------------------------------------------
// The test

/// A failing file: its path, the reason (one line), and the images to write next to it.
struct Failure {
    rel: String,
    why: String,
    theirs: PathBuf,
    ours: PathBuf,
    diff: Option<RgbaImage>,
}

/// Writes theirs and the diff image next to ours for every failure under `work`, and the list of
/// failures as `differences.tsv`, in the format of the known-differences list.
fn write_failures(work: &Path, failures: &[Failure]) {
    let mut tsv = String::from("file\treason\n");
    for f in failures {
        let dir = work.join(&f.rel);
        fs::create_dir_all(&dir).unwrap();
        if f.ours != dir.join("ours.png") && f.ours.exists() {
            fs::copy(&f.ours, dir.join("ours.png")).unwrap();
        }
        if f.theirs.exists() {
            fs::copy(&f.theirs, dir.join("theirs.png")).unwrap();
        }
        if let Some(d) = &f.diff {
            d.save(dir.join("diff.png")).unwrap();
        }
        tsv.push_str(&format!("{}\t{}\n", f.rel, f.why));
    }
    fs::write(work.join("differences.tsv"), tsv).unwrap();
}

#[test]
fn core_only_files_render_like_openscad() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    check(&Selection {
        name: "core-only",
        list: corpus.join("core-only-2021.01-ok.txt"),
        known: KNOWN,
        min_rate: MIN_PASS_RATE,
        tmp: "oracle-png",
    });
}

/// The corpus files whose only features beyond the core are the 2D ones (2D shapes and
/// booleans, `offset`, `text`, `import` of DXF and SVG, the extrusions): `tests/oracle/2d-files.txt`,
/// made by `tests/oracle/select-2d` from OpenSCAD's own `.csg` dumps.
#[test]
fn two_d_files_render_like_openscad() {
    check_listed("2D", LIST_2D, KNOWN_2D, MIN_PASS_RATE, "oracle-png-2d");
}

/// The corpus files that use what issue 20 meshes (`hull`, `minkowski`, `resize`, `import` of
/// STL/OFF/OBJ/AMF, `surface`) beside core and 2D features: `tests/oracle/mesh-files.txt`, made
/// by `tests/oracle/select-mesh` from OpenSCAD's own `.csg` dumps.
#[test]
fn mesh_files_render_like_openscad() {
    check_listed(
        "mesh",
        LIST_MESH,
        KNOWN_MESH,
        MIN_PASS_RATE_MESH,
        "oracle-png-mesh",
    );
}

/// [`check`] of a file list kept in this crate (`list`, relative to its root), when the
/// corpus is there.
fn check_listed(
    name: &'static str,
    list: &str,
    known: &'static str,
    min_rate: f64,
    tmp: &'static str,
) {
    if common::corpus_dir().is_none() {
        return;
    }
    check(&Selection {
        name,
        list: Path::new(env!("CARGO_MANIFEST_DIR")).join(list),
        known,
        min_rate,
        tmp,
    });
}

fn check(sel: &Selection) {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    if !have_openscad() {
        return;
    }
    let selftest = env_is("SCADBEAM_ORACLE_SELFTEST", "1");
    // In the self-test ours is `openscad`, which needs a display: ours gets its own Xvfb.
    let mut _xvfb = None;
    let ours = if selftest {
        let display = match std::env::var("DISPLAY") {
            Ok(d) if !d.is_empty() => d,
            _ => match start_xvfb() {
                Some(x) => _xvfb.insert(x).display.clone(),
                None => {
                    oracle_unavailable("the self-test needs Xvfb (or DISPLAY) for openscad");
                    return;
                }
            },
        };
        Ours {
            program: oracle_program().into(),
            options: Vec::new(),
            display: Some(display),
        }
    } else {
        Ours {
            program: std::env::var("SCADBEAM_ORACLE_OURS")
                .unwrap_or_else(|_| env!("CARGO_BIN_EXE_scadbeam").to_string())
                .into(),
            options: OUR_OPTIONS.to_vec(),
            display: None,
        }
    };
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join(sel.tmp);

    // Can ours write a PNG? Exit code 2 (usage error) on `cube(1);` means not yet.
    // One probe folder per selection: the two tests run at once.
    let probe = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{}-probe", sel.tmp));
    let _ = fs::remove_dir_all(&probe);
    fs::create_dir_all(&probe).unwrap();
    fs::write(probe.join("probe.scad"), "cube(1);\n").unwrap();
    let exit = run(&ours, &probe.join("probe.scad"), &probe.join("probe.png"));
    if exit == Exit::Code(2) {
        say(&format!(
            "SKIPPED: scadbeam cannot write .png yet (exit code 2 on `cube(1);` with \
             `-o probe.png --imgsize={WIDTH},{HEIGHT} {}`: {})",
            ours.options.join(" "),
            fs::read_to_string(probe.join("probe.png.stderr"))
                .unwrap_or_default()
                .lines()
                .next()
                .unwrap_or("")
        ));
        return;
    }

    let files = listed_files(&sel.list);
    let core: BTreeSet<&str> = files.iter().map(String::as_str).collect();
    let known = if selftest {
        BTreeMap::new()
    } else {
        known_differences(sel.known, &core)
    };

    // The oracle, shared with manual runs of `tests/oracle/generate-png`.
    let target = Path::new(env!("CARGO_TARGET_TMPDIR")).parent().unwrap();
    let cache = target.join(format!("oracle/png/{WIDTH}x{HEIGHT}"));
    let started = Instant::now();
    if !generate(&corpus, &cache, &files) {
        return;
    }
    let oracle_time = started.elapsed();

    // Ours, on THREADS threads, into target/tmp/oracle-png/<file>/ours.png.
    let _ = fs::remove_dir_all(&tmp);
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Exit, Duration)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..THREADS {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(rel) = files.get(i) else { break };
                    let dir = tmp.join(rel);
                    fs::create_dir_all(&dir).unwrap();
                    let t = Instant::now();
                    let exit = run(&ours, &corpus.join(rel), &dir.join("ours.png"));
                    results.lock().unwrap().push((i, exit, t.elapsed()));
                }
            });
        }
    });
    let ours_time = started.elapsed();
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| std::cmp::Reverse(r.2));
    let slowest: Vec<String> = results
        .iter()
        .take(5)
        .map(|(i, _, t)| format!("{} {:.2}s", files[*i], t.as_secs_f64()))
        .collect();
    println!("slowest runs of ours: {}", slowest.join(", "));
    results.sort_by_key(|r| r.0);

    // Compare.
    let mut pass = 0;
    let mut no_geometry = Vec::new();
    let mut failures = Vec::new();
    for (i, exit, _) in &results {
        let rel = &files[*i];
        let theirs_path = cache.join("out").join(rel).join("out.png");
        let theirs = match load(&theirs_path) {
            Ok(img) if !is_uniform(&img) => img,
            Ok(_) => {
                no_geometry.push(format!("{rel} (uniform image)"));
                continue;
            }
            Err(e) => {
                no_geometry.push(format!("{rel} ({e})"));
                continue;
            }
        };
        let ours_path = tmp.join(rel).join("ours.png");
        let exited = format!("ours exited {exit}");
        let (why, diff) = match load(&ours_path) {
            Err(e) => (format!("ours: {e}; {exited}"), None),
            Ok(img) => match compare(&img, &theirs) {
                Err(size) => (format!("{size}; {exited}"), None),
                Ok(c) if c.matches() && !matches!(exit, Exit::Timeout(_)) => {
                    pass += 1;
                    continue;
                }
                Ok(c) => (
                    format!(
                        "{} failing 3x3 blocks, {} pixels differ; {exited}",
                        c.failing_blocks, c.differing_pixels
                    ),
                    Some(diff_image(&theirs, &c)),
                ),
            },
        };
        failures.push(Failure {
            rel: rel.clone(),
            why,
            theirs: theirs_path,
            ours: ours_path,
            diff,
        });
    }
    write_failures(&tmp, &failures);
    if let Ok(dir) = std::env::var("SCADBEAM_ORACLE_DIFFS") {
        let dir = PathBuf::from(dir);
        let empty = fs::read_dir(&dir).map_or(true, |mut d| d.next().is_none());
        assert!(
            empty || dir.join("differences.tsv").is_file(),
            "SCADBEAM_ORACLE_DIFFS={}: not emptied, it is neither empty nor a folder of \
             differences (no differences.tsv)",
            dir.display()
        );
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        write_failures(&dir, &failures);
        say(&format!(
            "wrote {} failing files to {}/<file>/{{ours,theirs,diff}}.png",
            failures.len(),
            dir.display()
        ));
    }

    // Report.
    let with_geometry = results.len() - no_geometry.len();
    let listed = failures
        .iter()
        .filter(|f| known.contains_key(&f.rel))
        .count();
    let summary = format!(
        "{}png: {pass}/{with_geometry} {} files with geometry match OpenSCAD ({listed} \
         listed differences, {} without geometry; oracle {:.1}s, ours {:.1}s)",
        if selftest {
            "SELF-TEST (ours = openscad): "
        } else {
            ""
        },
        sel.name,
        no_geometry.len(),
        oracle_time.as_secs_f64(),
        ours_time.as_secs_f64()
    );
    say(&summary);
    println!("without geometry:\n  {}", no_geometry.join("\n  "));

    // Check against the list of known differences.
    let failing: BTreeSet<&str> = failures.iter().map(|f| f.rel.as_str()).collect();
    let mut problems = Vec::new();
    for f in &failures {
        if !known.contains_key(&f.rel) {
            problems.push(format!("{}: {}", f.rel, f.why));
        }
    }
    let unexpected = problems.len();
    let geometry_free: BTreeSet<&str> = no_geometry
        .iter()
        .map(|l| l.split(" (").next().unwrap_or(l))
        .collect();
    for (rel, reason) in &known {
        if geometry_free.contains(rel.as_str()) {
            problems.push(format!(
                "{rel} has no geometry in OpenSCAD's image, so it is not compared (listed: \
                 {reason}): remove it from {}",
                sel.known
            ));
        } else if !failing.contains(rel.as_str()) {
            problems.push(format!(
                "{rel} now matches OpenSCAD (listed: {reason}): remove it from {}",
                sel.known
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "{summary}\n{unexpected} unexpected differences, {} stale list entries:\n  {}\n\
         Images (ours, theirs, diff): {}/<file>/; all failures as TSV: {}",
        problems.len() - unexpected,
        problems.join("\n  "),
        tmp.display(),
        tmp.join("differences.tsv").display()
    );
    assert!(with_geometry > 0, "no {} file has geometry", sel.name);
    let rate = pass as f64 / with_geometry as f64;
    assert!(
        rate >= sel.min_rate,
        "{summary}\nonly {:.1}% of the files with geometry match, the floor is {:.0}%",
        rate * 100.0,
        sel.min_rate * 100.0
    );
}

// ---------------------------------------------------------------------------------------------
// This test's own helpers, on small synthetic inputs (the rule's tests are in
// `tests/compare_helper.rs`)

mod rule {
    use super::*;
    use common::compare::{Comparison, changed, plain};

    fn cmp(a: &RgbaImage, b: &RgbaImage) -> Comparison {
        compare(a, b).unwrap()
    }

    #[test]
    fn uniform_images() {
        let a = plain(4, 4);
        assert!(is_uniform(&a));
        assert!(!is_uniform(&changed(&a, &[(3, 3)], 2, 1)));
    }

    #[test]
    fn png_colour_types_decode_alike() {
        // OpenSCAD writes RGB; an opaque RGBA or a grey file with the same pixels compares equal.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("oracle-png-rule");
        fs::create_dir_all(&dir).unwrap();
        let rgb = image::RgbImage::from_pixel(4, 4, image::Rgb([100, 100, 100]));
        rgb.save(dir.join("rgb.png")).unwrap();
        plain(4, 4).save(dir.join("rgba.png")).unwrap();
        image::GrayImage::from_pixel(4, 4, image::Luma([100]))
            .save(dir.join("grey.png"))
            .unwrap();
        let rgb = load(&dir.join("rgb.png")).unwrap();
        assert!(cmp(&load(&dir.join("rgba.png")).unwrap(), &rgb).matches());
        assert!(cmp(&load(&dir.join("grey.png")).unwrap(), &rgb).matches());
        assert!(
            load(&dir.join("missing.png"))
                .unwrap_err()
                .starts_with("no image")
        );
    }

    #[test]
    fn the_list_of_known_differences() {
        let core: BTreeSet<&str> = ["a.scad", "b/c.scad"].into();
        let ok = "# comment\nfile\treason\n\na.scad\tedges one pixel off\n";
        let known = parse_known(ok, &core).unwrap();
        assert_eq!(known["a.scad"], "edges one pixel off");
        let bad = "a.scad\n\
                   b/c.scad\t \n\
                   x.scad\tnot core\n\
                   a.scad\tfirst\n\
                   a.scad\ttwice\n";
        let errors = parse_known(bad, &core).unwrap_err();
        assert_eq!(
            errors,
            [
                "line 1: want `file<TAB>reason`: \"a.scad\"",
                "line 2: b/c.scad: give a reason",
                "line 3: x.scad is not a file of this selection",
                "line 5: a.scad listed twice",
            ]
        );
        // The file in the repository parses.
        let text = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(KNOWN)).unwrap();
        let header = text.lines().find(|l| !l.starts_with('#'));
        assert_eq!(header, Some("file\treason"));
    }
}
