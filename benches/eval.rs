//! Evaluation benchmarks (issue 3): scadbeam's evaluator against `openscad -o x.echo` on the
//! same models, in the same run, and the `.csg` dump's throughput.
//!
//! scadbeam is timed three ways: in-process as the binary works (load and evaluate; the tree
//! is kept, as the binary keeps it until it exits), the same with the tree's drop, and the
//! release binary as a process exactly as OpenSCAD is timed.
//!
//! Models are in `benches/models/`: a fractal tree of modules (9,841 branches), for-loops making
//! 100,000 primitives, and a function-heavy computation (recursive quicksort of 30,000 numbers
//! with list comprehensions, naive Fibonacci). scadbeam is timed in-process (load, parse and
//! evaluate: what `-o x.echo` does before writing); OpenSCAD as a subprocess, whose start-up
//! (measured on an empty model as `openscad/empty`) is included in its figures.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use scadbeam::eval::node::dump_csg;
use scadbeam::pipeline::Job;

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/models")
}

fn have_openscad() -> bool {
    Command::new("openscad")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn run_openscad(dir: &Path, file: &str) {
    let out = std::env::temp_dir().join(format!("scadbeam-bench-{}.echo", std::process::id()));
    let st = Command::new("openscad")
        .arg("-o")
        .arg(&out)
        .arg(file)
        .current_dir(dir)
        .output()
        .expect("openscad runs");
    assert!(st.status.success());
}

fn run_binary(binary: &str, dir: &Path, file: &str) {
    let out = std::env::temp_dir().join(format!("scadbeam-bench-ours-{}.echo", std::process::id()));
    let st = Command::new(binary)
        .arg(file)
        .arg("-o")
        .arg(&out)
        .current_dir(dir)
        .output()
        .expect("scadbeam runs");
    assert!(st.status.success());
}

fn bench_eval(c: &mut Criterion) {
    // As the binary: freed memory stays mapped (see `Allocator::keep_memory`).
    #[cfg(feature = "mimalloc")]
    scadbeam::alloc::Allocator::keep_memory();
    let dir = models();
    let oracle = have_openscad();
    if !oracle {
        println!("eval: openscad not found, timing scadbeam only");
    }
    let mut g = c.benchmark_group("eval");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    let binary = env!("CARGO_BIN_EXE_scadbeam");
    for name in ["tree", "loop", "functions"] {
        let path = dir.join(format!("{name}.scad"));
        // What the binary does before writing: load and evaluate; it keeps the tree until the
        // process ends (`scadbeam/` drops it outside the timing, `scadbeam_with_drop/` inside).
        g.bench_function(format!("{name}/scadbeam"), |b| {
            // Each iteration's tree is dropped after its own timing (criterion's
            // `iter_with_large_drop` would keep a batch of trees alive, and the page faults of
            // that memory would be timed).
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let t = Instant::now();
                    let ev = Job::from_path(&path).load().expect("loads").evaluate();
                    total += t.elapsed();
                    drop(black_box(ev));
                }
                total
            })
        });
        g.bench_function(format!("{name}/scadbeam_with_drop"), |b| {
            b.iter(|| black_box(Job::from_path(&path).load().expect("loads").evaluate()))
        });
        // The binary as a process, as OpenSCAD is timed: start-up, writing and exit included.
        g.bench_function(format!("{name}/scadbeam_process"), |b| {
            b.iter(|| run_binary(binary, &dir, &format!("{name}.scad")))
        });
        if oracle {
            g.bench_function(format!("{name}/openscad"), |b| {
                b.iter(|| run_openscad(&dir, &format!("{name}.scad")))
            });
        }
    }
    if oracle {
        let empty = std::env::temp_dir().join("scadbeam-bench-empty.scad");
        std::fs::write(&empty, "").expect("write");
        g.bench_function("empty/openscad", |b| {
            b.iter(|| run_openscad(empty.parent().unwrap(), "scadbeam-bench-empty.scad"))
        });
    }
    g.finish();
}

fn bench_dump(c: &mut Criterion) {
    let evaluated = Job::from_path(models().join("loop.scad"))
        .load()
        .expect("loads")
        .evaluate();
    let ev = evaluated.result();
    let bytes = dump_csg(&ev.top).len();
    let mut g = c.benchmark_group("csg_dump");
    g.throughput(Throughput::Bytes(bytes as u64))
        .sample_size(10);
    g.bench_function("loop", |b| b.iter(|| black_box(dump_csg(&ev.top))));
    g.finish();
}

criterion_group!(benches, bench_eval, bench_dump);
criterion_main!(benches);
