#!/usr/bin/env python3
"""Behaviour unchanged, bit for bit: run two scadbeam binaries on the same inputs and compare.

    tests/same-bits/compare.py OLD_BINARY NEW_BINARY [--work DIR] [--jobs N] [--only png|text]

Compares, byte for byte:
  * PNGs of examples/*.scad and of every model benches/beam.rs loads (the corpus's core-only
    examples/ files), 256x256, under --aa beam, beam:16, ss:4, none, --look openscad,
    --beam-occlusion off, --threads 1 (and 2) and --debug-subdivision (both the image and the
    region picture);
  * their --stats JSON, except the timings (keys parse, eval, prepare, render, seconds);
  * the .csg, .echo, .ast, .pov and .json outputs of every corpus .scad file, plus the exit
    code and stderr of each run.
Exits 0 when every output file and exit code is identical, 1 otherwise (listing what differs);
runs whose stderr alone differs are listed apart (diagnostics may be worded or placed better
without any output changing). work/differences.txt lists everything that differs. Build each binary
with `cargo build --release` and copy target/release/scadbeam away before changing the code.
"""
import argparse
import concurrent.futures as cf
import json
import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORPUS = ROOT.parent / "shared" / "corpus" / "openscad"
TIMING_KEYS = {"parse", "eval", "prepare", "render", "seconds", "encode"}

PNG_VARIANTS = {
    "beam": ["--aa", "beam"],
    "beam16": ["--aa", "beam:16"],
    "ss4": ["--aa", "ss:4"],
    "none": ["--aa", "none"],
    "openscad": ["--look", "openscad"],
    "occl-off": ["--beam-occlusion", "off"],
    "t1": ["--threads", "1"],
    "t2": ["--threads", "2"],
    "debug": ["--debug-subdivision", "{out}.sub.png"],
}
TEXT_FORMATS = ["csg", "echo", "ast", "pov", "json"]


def png_models():
    files = sorted((ROOT / "examples").glob("*.scad"))
    listing = CORPUS / "core-only-2021.01-ok.txt"
    if listing.exists():
        for line in listing.read_text().splitlines():
            if line.startswith("examples/"):
                files.append(CORPUS / line.strip())
    return files


def corpus_models():
    return sorted(CORPUS.rglob("*.scad"))


def run(binary, args, cwd):
    p = subprocess.run([binary] + args, cwd=cwd, capture_output=True, timeout=600)
    return p.returncode, p.stderr


def strip_timings(v):
    if isinstance(v, dict):
        return {k: strip_timings(x) for k, x in v.items() if k not in TIMING_KEYS}
    if isinstance(v, list):
        return [strip_timings(x) for x in v]
    return v


def job_png(binary, side, model, name, variant, args):
    d = side / "png" / variant
    d.mkdir(parents=True, exist_ok=True)
    out = d / (name + ".png")
    stats = d / (name + ".stats.json")
    a = [str(model), "-o", str(out), "--imgsize", "256,256", "--stats", str(stats), "-q"]
    a += [x.replace("{out}", str(d / name)) for x in args]
    rc, err = run(binary, a, model.parent)
    (d / (name + ".rc")).write_bytes(str(rc).encode() + b"\n" + err)
    if stats.exists():
        v = strip_timings(json.loads(stats.read_text()))
        stats.write_text(json.dumps(v, indent=1, sort_keys=True))


def job_text(binary, side, model, rel, fmt):
    d = side / "text" / fmt / rel.parent
    d.mkdir(parents=True, exist_ok=True)
    out = d / (rel.stem + "." + fmt)
    rc, err = run(binary, [str(model), "-o", str(out)], model.parent)
    (d / (rel.stem + "." + fmt + ".rc")).write_bytes(str(rc).encode() + b"\n" + err)


def produce(binary, side, jobs, only):
    if side.exists():
        shutil.rmtree(side)
    side.mkdir(parents=True)
    tasks = []
    with cf.ThreadPoolExecutor(jobs) as ex:
        if only in (None, "png"):
            for m in png_models():
                name = m.stem
                for variant, args in PNG_VARIANTS.items():
                    tasks.append(ex.submit(job_png, binary, side, m, name, variant, args))
        if only in (None, "text"):
            for m in corpus_models():
                rel = m.relative_to(CORPUS)
                for fmt in TEXT_FORMATS:
                    tasks.append(ex.submit(job_text, binary, side, m, rel, fmt))
        for t in tasks:
            t.result()
    return len(tasks)


def tree(side):
    return {p.relative_to(side): p for p in side.rglob("*") if p.is_file()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--work", default="/tmp/scadbeam-same-bits")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--only", choices=["png", "text"])
    ap.add_argument("--reuse-old", action="store_true", help="keep OLD's outputs from a previous run")
    ap.add_argument("--compare-only", action="store_true", help="compare the outputs of a previous run")
    a = ap.parse_args()
    work = pathlib.Path(a.work)
    old, new = work / "old", work / "new"
    n = 0
    if not ((a.reuse_old or a.compare_only) and old.exists()):
        n = produce(os.path.abspath(a.old), old, a.jobs, a.only)
    if not (a.compare_only and new.exists()):
        n = produce(os.path.abspath(a.new), new, a.jobs, a.only)
    to, tn = tree(old), tree(new)
    if a.only:
        to = {k: v for k, v in to.items() if k.parts[0] == a.only}
        tn = {k: v for k, v in tn.items() if k.parts[0] == a.only}
    bad = sorted(set(to) ^ set(tn))
    stderr_only = []
    for k in sorted(set(to) & set(tn)):
        x, y = to[k].read_bytes(), tn[k].read_bytes()
        if x == y:
            continue
        if k.suffix == ".rc":
            # The exit code is the first line; the rest is what the run printed on stderr.
            (cx, _, ex), (cy, _, ey) = x.partition(b"\n"), y.partition(b"\n")
            if cx == cy:
                stderr_only.append(k)
                continue
        bad.append(k)
    counts = {}
    for k in to:
        counts[k.suffix] = counts.get(k.suffix, 0) + 1
    print(f"{n} runs per binary; files compared: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    listing = work / "differences.txt"
    listing.write_text("".join(f"{k}\n" for k in bad) + "".join(f"{k} (stderr only)\n" for k in stderr_only))
    if stderr_only:
        print(f"{len(stderr_only)} runs printed other messages on stderr (same exit code, same outputs); all in {listing}:")
        for k in stderr_only[:10]:
            print("  ", k)
    if bad:
        print(f"{len(bad)} files differ (outputs or exit codes); all in {listing}:")
        for k in bad[:200]:
            print("  ", k)
        return 1
    print("outputs and exit codes identical" + (" (stderr differs as listed)" if stderr_only else "; stderr identical too"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
