//! Parse throughput (issue 2): `cargo bench --bench parse`.
//!
//! Two groups, both measured in bytes of source per second:
//!
//! * `parse/generated`: about 8 MB of OpenSCAD produced by a deterministic generator below
//!   (a fixed-seed LCG, no randomness crate), mixing module definitions and calls, nested
//!   point lists, expressions, recursive functions, list comprehensions, strings and comments.
//! * `parse/corpus`: every `.scad` file of `../shared/corpus/openscad/` (relative to the crate
//!   root), except the four deliberately broken `issues/issue1890-*.scad`, parsed one after
//!   another per iteration.
//!
//! Results and the rule for recording them: `docs/benchmarks.md`.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// The same allocator as the `scadbeam` binary (see the `mimalloc` feature).
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use scadbeam::diag::FileId;
use scadbeam::syntax::{decode_source, parse};

/// Size the generator aims for (it stops at the first unit boundary past it).
const TARGET_BYTES: usize = 8_000_000;

// ------------------------------------------------------------------------------- generator

/// Knuth's MMIX linear congruential generator; the high bits are used.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }

    /// A number in `0..n`.
    fn below(&mut self, n: u32) -> u32 {
        self.next() % n
    }

    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len() as u32) as usize]
    }

    /// A number literal as people write them: integers, decimals, a few exponents.
    fn num(&mut self) -> String {
        match self.below(10) {
            0..=3 => format!("{}", self.below(200)),
            4..=7 => format!("{}.{}", self.below(100), self.below(1000)),
            8 => format!("{}.{:02}", self.below(10), self.below(100)),
            _ => format!("{}e-{}", self.below(9) + 1, self.below(4) + 1),
        }
    }

    /// A signed number literal.
    fn snum(&mut self) -> String {
        let n = self.num();
        if self.below(3) == 0 {
            format!("-{n}")
        } else {
            n
        }
    }
}

/// Generates about `target` bytes of valid OpenSCAD, the same text for the same `seed`.
fn generate(seed: u64, target: usize) -> String {
    let mut g = Lcg(seed);
    let mut s = String::with_capacity(target + 16 * 1024);
    s.push_str(
        "// Generated benchmark input for scadbeam's parser.\n\
         /* It mixes modules, functions, comprehensions, vectors,\n   strings and comments. */\n\
         $fn = 48;\n$fa = 6; $fs = 0.5;\nunit = 1.0;\n\n",
    );
    let mut k = 0usize;
    while s.len() < target {
        unit(&mut g, &mut s, k);
        k += 1;
    }
    s
}

/// One self-contained part: variables, point lists, functions, a module and calls to it.
fn unit(g: &mut Lcg, s: &mut String, k: usize) {
    let w = |s: &mut String, args: std::fmt::Arguments| s.write_fmt(args).unwrap();

    // Comments.
    w(
        s,
        format_args!(
            "/*\n * Part {k}: {} bracket, revision {}.\n * Units are millimetres.\n */\n",
            g.pick(&["corner", "hinge", "mount", "spacer", "clip", "rail"]),
            g.below(20)
        ),
    );
    w(s, format_args!("// Parameters of part {k}\n"));

    // Plain variables with arithmetic, comparisons and ternaries.
    w(
        s,
        format_args!("wall_{k} = {} + {k} * 0.25; // wall thickness\n", g.num()),
    );
    w(
        s,
        format_args!("size_{k} = [{}, {}, {}];\n", g.num(), g.num(), g.num()),
    );
    w(
        s,
        format_args!(
            "r_{k} = wall_{k} > {} ? wall_{k} / 2 : (wall_{k} + {}) * {} - {} % 7;\n",
            g.num(),
            g.num(),
            g.num(),
            g.below(50)
        ),
    );
    w(
        s,
        format_args!(
            "ok_{k} = (size_{k}[0] >= {} && size_{k}[1] != {}) || !(r_{k} <= {}) ? true : false;\n",
            g.num(),
            g.num(),
            g.num()
        ),
    );
    w(
        s,
        format_args!(
            "h_{k} = -size_{k}.z + 2 ^ 3 * sin({}) - cos(r_{k} * {}) / (1 + abs({}));\n",
            g.num(),
            g.num(),
            g.snum()
        ),
    );
    w(
        s,
        format_args!(
            "label_{k} = \"Part \\\"{k}\\\"\\tsize\\n\\\\ {} \\u00B0 \\x41\";\n",
            g.pick(&["left", "right", "top", "bottom", "ø 5 mm", "déjà vu"])
        ),
    );

    // A polyhedron-like point list and its faces.
    let npts = 12 + g.below(40) as usize;
    w(s, format_args!("points_{k} = [\n"));
    for p in 0..npts {
        let sep = if p + 1 < npts { "," } else { "" };
        w(
            s,
            format_args!("    [{}, {}, {}]{sep}\n", g.snum(), g.snum(), g.snum()),
        );
    }
    s.push_str("];\n");
    let nfaces = 4 + g.below(16) as usize;
    w(s, format_args!("faces_{k} = ["));
    for f in 0..nfaces {
        if f > 0 {
            s.push_str(", ");
        }
        let n = 3 + g.below(2);
        s.push('[');
        for v in 0..n {
            if v > 0 {
                s.push_str(", ");
            }
            w(s, format_args!("{}", g.below(npts as u32)));
        }
        s.push(']');
    }
    s.push_str("];\n");

    // Functions: recursion, let, function literals.
    w(
        s,
        format_args!("function sum_{k}(v, i = 0) = i >= len(v) ? 0 : v[i] + sum_{k}(v, i + 1);\n"),
    );
    w(
        s,
        format_args!("function fact_{k}(n) = n <= 1 ? 1 : n * fact_{k}(n - 1); /* recursive */\n"),
    );
    w(
        s,
        format_args!(
            "function shape_{k}(x, y = {}) =\n    let (a = x * {}, b = y - a % 3, c = [a, b, a + b])\n    \
             a > b ? c[0] + c[1] * c[2] : -(a + b) / 2;\n",
            g.num(),
            g.num()
        ),
    );
    w(
        s,
        format_args!(
            "function flip_{k}(pts) = [for (p = pts) [p[1], p[0], -p[2]]];\n\
             scale_{k} = function (v, f) [for (e = v) e * f];\n"
        ),
    );

    // List comprehensions of every kind.
    let n = 4 + g.below(30);
    w(
        s,
        format_args!("evens_{k} = [for (i = [0:{n}]) if (i % 2 == 0) i * 2];\n"),
    );
    w(
        s,
        format_args!(
            "steps_{k} = [for (i = [0 : {} : {}]) let (a = i * {}, b = a + 1) [a, b]];\n",
            1 + g.below(3),
            n * 3,
            g.num()
        ),
    );
    w(
        s,
        format_args!("flat_{k} = [for (row = points_{k}) each row];\n"),
    );
    w(
        s,
        format_args!(
            "squares_{k} = [for (i = 0; i < {}; i = i + 1) i * i];\n",
            5 + g.below(20)
        ),
    );
    w(
        s,
        format_args!(
            "mixed_{k} = [0, each [1, 2, 3], for (j = [1:3], m = [0:1]) if (j > m) j - m else -j, \
             each evens_{k}, (wall_{k} < 2 ? \"thin\" : \"thick\")];\n"
        ),
    );

    // A module with nested transforms, booleans, loops and conditionals.
    w(
        s,
        format_args!(
            "\nmodule part_{k}(size = size_{k}, r = r_{k}, center = false, label = \"\") {{\n"
        ),
    );
    w(s, format_args!("    // body of part {k}\n"));
    s.push_str("    difference() {\n        union() {\n");
    w(
        s,
        format_args!(
            "            translate([{}, {}, {}]) rotate([0, 0, {}]) cube(size, center = center);\n",
            g.snum(),
            g.snum(),
            g.num(),
            g.below(360)
        ),
    );
    w(
        s,
        format_args!(
            "            for (i = [0 : {}]) translate([i * r, 0, 0])\n                \
             cylinder(h = {}, r1 = r, r2 = r / 2, $fn = {});\n",
            2 + g.below(6),
            g.num(),
            12 + g.below(40)
        ),
    );
    w(
        s,
        format_args!(
            "            rotate(a = {}, v = [1, 0, 0]) linear_extrude(height = {}, twist = {}, slices = {})\n                \
             offset(r = {}) square([size[0], size[1] / 2], center = true);\n",
            g.below(180),
            g.num(),
            g.below(90),
            2 + g.below(20),
            g.num()
        ),
    );
    s.push_str("        }\n");
    w(
        s,
        format_args!(
            "        if (r > {}) {{\n            sphere(r = r * 0.9);\n        }} else if (center) \
             cube(r, center = true);\n        else {{ %cube([r, r, r]); }}\n",
            g.num()
        ),
    );
    w(
        s,
        format_args!(
            "        #for (a = [0 : 60 : 359]) rotate([0, 0, a]) translate([size[0] / 3, 0, -1])\n            \
             cylinder(d = {}, h = size[2] + 2);\n",
            g.num()
        ),
    );
    s.push_str("    }\n");
    w(
        s,
        format_args!(
            "    intersection() {{\n        polyhedron(points = points_{k}, faces = faces_{k}, convexity = {});\n        \
             scale([1, 1, 0.5]) sphere({});\n    }}\n",
            1 + g.below(10),
            g.num()
        ),
    );
    w(
        s,
        format_args!(
            "    for (p = flip_{k}(points_{k})) if (norm(p) < {}) translate(p) children();\n",
            g.num()
        ),
    );
    s.push_str(
        "    if (label != \"\") echo(str(\"label: \", label));\n    \
         assert(r >= 0, \"negative radius\");\n}\n",
    );

    // Calls: positional, named, with child blocks.
    w(
        s,
        format_args!(
            "part_{k}([{}, {}, {}], r = {}, label = label_{k}) {{\n    cube({});\n    \
             sphere(r = {}, $fn = 16);\n}}\n",
            g.num(),
            g.num(),
            g.num(),
            g.num(),
            g.num(),
            g.num()
        ),
    );
    w(
        s,
        format_args!(
            "translate([{}, {}, 0]) mirror([1, 0, 0]) part_{k}(center = true) \
             color(\"red\", 0.5) cylinder(h = {}, r = {});\n",
            g.snum(),
            g.snum(),
            g.num(),
            g.num()
        ),
    );
    w(
        s,
        format_args!(
            "echo(sum_{k}(evens_{k}), fact_{k}({}), shape_{k}({}), scale_{k}([1, 2, 3], {}));\n\n",
            g.below(10),
            g.num(),
            g.num()
        ),
    );
}

// ------------------------------------------------------------------------------- corpus

/// The deliberately broken corpus files (unterminated comment, string, include and use).
fn is_deliberately_broken(p: &Path) -> bool {
    p.parent()
        .and_then(Path::file_name)
        .is_some_and(|d| d == "issues")
        && p.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with("issue1890-"))
}

// ------------------------------------------------------------------------------- benches

fn bench_generated(c: &mut Criterion) {
    let text = generate(0x5CAD_BEA3, TARGET_BYTES);
    if let Err(diags) = parse(&text, FileId(0)) {
        let d = &diags[diags.len() - 1];
        let at = d.span.map_or(0, |s| s.start as usize);
        let lo = text[..at].rfind('\n').map_or(0, |p| p + 1);
        let hi = text[at..].find('\n').map_or(text.len(), |p| at + p);
        panic!(
            "the generated benchmark input does not parse: {d:?}\nat byte {at}, line:\n{}",
            &text[lo..hi]
        );
    }
    println!("parse/generated: {} bytes", text.len());
    // For profiling outside criterion: SCADBEAM_BENCH_DUMP=/tmp/gen.scad writes the input out.
    if let Some(path) = std::env::var_os("SCADBEAM_BENCH_DUMP") {
        std::fs::write(path, &text).expect("write the generated input");
    }
    let mut group = c.benchmark_group("parse");
    // One iteration takes a large fraction of a second, so every sample is one or a few
    // iterations (flat sampling) and 20 samples need a longer window than the corpus group.
    group
        .throughput(Throughput::Bytes(text.len() as u64))
        .sampling_mode(SamplingMode::Flat)
        .sample_size(20)
        .measurement_time(Duration::from_secs(20));
    // `generated` times parsing alone (the AST is dropped outside the timing, as a caller that
    // keeps it pays for that later); `generated_with_drop` includes freeing the tree.
    group.bench_function("generated", |b| {
        b.iter_with_large_drop(|| parse(black_box(&text), FileId(0)).unwrap())
    });
    group.bench_function("generated_with_drop", |b| {
        b.iter(|| parse(black_box(&text), FileId(0)).unwrap())
    });
    group.finish();
}

fn bench_corpus(c: &mut Criterion) {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let paths = common::scad_files(&dir);
    let mut texts = Vec::new();
    let mut skipped = 0;
    for p in &paths {
        if is_deliberately_broken(p) {
            skipped += 1;
            continue;
        }
        let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        texts.push((p, decode_source(&bytes).0));
    }
    let total: usize = texts.iter().map(|(_, t)| t.len()).sum();
    let mut failed = 0;
    for (i, (p, t)) in texts.iter().enumerate() {
        if let Err(d) = parse(t, FileId(i as u32)) {
            failed += 1;
            eprintln!(
                "parse/corpus: {} does not parse: {:?}",
                p.display(),
                d.last()
            );
        }
    }
    println!(
        "parse/corpus: {} files, {total} bytes ({skipped} deliberately broken files skipped, \
         {failed} others fail to parse)",
        texts.len()
    );
    let mut group = c.benchmark_group("parse");
    group
        .throughput(Throughput::Bytes(total as u64))
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    let parse_all = || {
        texts
            .iter()
            .enumerate()
            .map(|(i, (_, t))| parse(black_box(t), FileId(i as u32)))
            .collect::<Vec<_>>()
    };
    group.bench_function("corpus", |b| b.iter_with_large_drop(parse_all));
    group.bench_function("corpus_with_drop", |b| b.iter(parse_all));
    group.finish();
}

criterion_group!(benches, bench_generated, bench_corpus);
criterion_main!(benches);
