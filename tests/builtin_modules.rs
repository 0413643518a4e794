//! Built-in modules' argument handling against OpenSCAD 2021.01: how each reads (and warns
//! about) odd arguments, as the `.csg` node it prints and the `.echo` messages.
//!
//! Each row of [`TABLE`] is a one-line model `m.scad`, then what `openscad -o m.csg m.scad` and
//! `openscad -o m.echo m.scad` (OpenSCAD 2021.01, Debian, run in the model's folder with
//! `LC_ALL=C.UTF-8`) wrote for it. [`oracle_agrees_with_the_table`] re-runs that whenever
//! `openscad` is installed, so the table cannot drift from the oracle.
//!
//! The rules covered: positional parameters as 2021.01 declares them (`rotate_extrude(45)` and
//! `linear_extrude("f")` read a file), "Too many unnamed arguments" and "supplied more than once"
//! for positional ones; the deprecated DXF file modes of the extrusions (printed once); the
//! finite-number checks of `linear_extrude` and `rotate_extrude`; `QuotedString` escapes in file
//! and layer names; `import(filename=, layername=)`; leaf modules that ignore their children;
//! `Value::getVec2`/`getVec3` as `cube`, `square`, `translate`, `scale`, `mirror` read vectors
//! (partial reads kept); `resize`; `multmatrix` divided by any `m[3][3]` other than 1; and the
//! `static_cast<int>` / `unsigned` convexities; `color` of vectors (floats, out-of-range warnings)
//! and of unknown names (lower case).

mod common;

use std::process::Command;

use scadbeam::eval::{Program, evaluate, node::dump_csg};

/// (model, `.csg`, `.echo`) as OpenSCAD 2021.01 writes them.
#[rustfmt::skip]
const TABLE: &[(&str, &str, &str)] = &[
    (
        r##"rotate_extrude(45) square();"##,
        r##"rotate_extrude(file = "45", layer = "", origin = [0, 0], scale = 1, timestamp = 0, angle = 360, convexity = 2, $fn = 0, $fa = 12, $fs = 2);

"##,
        r##"DEPRECATED: Support for reading files in rotate_extrude will be removed in future releases. Use a child import() instead.
"##,
    ),
    (
        r##"rotate_extrude(angle=-360) square(); rotate_extrude(angle=0/0) square(); rotate_extrude(angle=360.5, convexity=-1, scale=-2) square();"##,
        r##"rotate_extrude(angle = 360, convexity = 2, $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}
rotate_extrude(angle = 360, convexity = 2, $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}
rotate_extrude(angle = 360, convexity = 2, $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}

"##,
        r##""##,
    ),
    (
        r##"rotate_extrude(file="", angle=20) square();"##,
        r##"rotate_extrude(angle = 20, convexity = 2, $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}

"##,
        r##"DEPRECATED: Support for reading files in rotate_extrude will be removed in future releases. Use a child import() instead.
"##,
    ),
    (
        r##"rotate_extrude(file="c.dxf", layer=5, origin=[3,4], scale=-1, convexity=3.9) echo("not seen");"##,
        r##"rotate_extrude(file = "c.dxf", layer = "5", origin = [3, 4], scale = 1, timestamp = 0, angle = 360, convexity = 3, $fn = 0, $fa = 12, $fs = 2);

"##,
        r##"DEPRECATED: Support for reading files in rotate_extrude will be removed in future releases. Use a child import() instead.
"##,
    ),
    (
        r##"linear_extrude(5, convexity=0, twist=1/0, slices=2.7, scale=[1,1/0]) square();"##,
        r##"linear_extrude(height = 5, center = false, convexity = 1, slices = 2, scale = [1, 1]) {
	square(size = [1, 1], center = false);
}

"##,
        r##""##,
    ),
    (
        r##"linear_extrude(height=-1/0) square(); linear_extrude(-3) square(); linear_extrude(7, height=undef, center=1) square();"##,
        r##"linear_extrude(height = 100, center = false, convexity = 1, scale = [1, 1], $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}
linear_extrude(height = 0, center = false, convexity = 1, scale = [1, 1], $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}
linear_extrude(height = 7, center = false, convexity = 1, scale = [1, 1], $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}

"##,
        r##""##,
    ),
    (
        r##"linear_extrude(height=3, origin=[1/0, 2], scale="x") square(); linear_extrude(height=3, scale=[2, -1]) square();"##,
        r##"linear_extrude(height = 3, center = false, convexity = 1, scale = [1, 1], $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}
linear_extrude(height = 3, center = false, convexity = 1, scale = [2, 0], $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}

"##,
        r##"WARNING: linear_extrude(..., origin=[inf, 2]) could not be converted in file m.scad, line 1
WARNING: linear_extrude(..., scale="x") could not be converted in file m.scad, line 1
"##,
    ),
    (
        r##"linear_extrude("c.dxf", "l\"a\tb", 5, [1,2], 2, true) echo("not seen");"##,
        r##"linear_extrude(file = "c.dxf", layer = "l\"a\tb", origin = [1, 2], timestamp = 0, height = 5, center = true, convexity = 1, scale = [2, 2], $fn = 0, $fa = 12, $fs = 2);

"##,
        r##"DEPRECATED: Support for reading files in linear_extrude will be removed in future releases. Use a child import() instead.
"##,
    ),
    (
        r##"dxf_linear_extrude(height=2) square(); dxf_rotate_extrude(angle=20) square();"##,
        r##"linear_extrude(height = 2, center = false, convexity = 1, scale = [1, 1], $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}
rotate_extrude(angle = 20, convexity = 2, $fn = 0, $fa = 12, $fs = 2) {
	square(size = [1, 1], center = false);
}

"##,
        r##"DEPRECATED: The dxf_linear_extrude() module will be removed in future releases. Use linear_extrude() instead. in file m.scad, line 1
DEPRECATED: The dxf_rotate_extrude() module will be removed in future releases. Use rotate_extrude() instead. in file m.scad, line 1
"##,
    ),
    (
        r##"import(file="a\"b\\c", layer="c\td\ne");"##,
        r##"import(file = "a\"b\\c", layer = "c\td\ne", origin = [0, 0], scale = 1, convexity = 1, $fn = 0, $fa = 12, $fs = 2, timestamp = 0);

"##,
        r##""##,
    ),
    (
        r##"import(filename="p.stl", layername="q"); import(filename="p.stl"); import_stl("p.svg", convexity=-2, scale=0);"##,
        r##"import(file = "p.stl", layer = "q", origin = [0, 0], scale = 1, convexity = 1, $fn = 0, $fa = 12, $fs = 2, timestamp = 0);
import(file = "p.stl", layer = "", origin = [0, 0], scale = 1, convexity = 1, $fn = 0, $fa = 12, $fs = 2, timestamp = 0);
import(file = "p.svg", layer = "", origin = [0, 0], scale = 1, convexity = 1, $fn = 0, $fa = 12, $fs = 2, timestamp = 0);

"##,
        r##"DEPRECATED: filename= is deprecated. Please use file=
DEPRECATED: layername= is deprecated. Please use layer=
DEPRECATED: The import_stl() module will be removed in future releases. Use import() instead. in file m.scad, line 1
"##,
    ),
    (
        r##"import("x.stl") echo("not seen"); surface("y.png") echo("not seen"); text("t") echo("not seen");"##,
        r##"import(file = "x.stl", layer = "", origin = [0, 0], scale = 1, convexity = 1, $fn = 0, $fa = 12, $fs = 2, timestamp = 0);
surface(file = "y.png", center = false, invert = false, timestamp = 0);
text(text = "t", size = 10, spacing = 1, font = "", direction = "ltr", language = "en", script = "Latn", halign = "left", valign = "baseline", $fn = 0, $fa = 12, $fs = 2);

"##,
        r##""##,
    ),
    (
        r##"cube(1, x=2) cube(); sphere(2, d=3, $fs=0) cube();"##,
        r##"cube(size = [1, 1, 1], center = false);
sphere($fn = 0, $fa = 12, $fs = 0.01, r = 1.5);

"##,
        r##"WARNING: module cube() does not support child modules in file m.scad, line 1
WARNING: variable x not specified as parameter in file m.scad, line 1
WARNING: module sphere() does not support child modules in file m.scad, line 1
WARNING: $fs too small - clamping to 0.010000 in file m.scad, line 1
WARNING: Ignoring radius variable 'r' as diameter 'd' is defined too. in file m.scad, line 1
"##,
    ),
    (
        r##"cube(2, false, size=3); translate([1,0,0], 5) cube(); resize(5, 0, auto=true) cube();"##,
        r##"cube(size = [3, 3, 3], center = false);
multmatrix([[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
resize(newsize = [0,0,0], auto = [1,1,1], convexity = 0) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##"WARNING: argument size supplied more than once in file m.scad, line 1
WARNING: Too many unnamed arguments supplied in file m.scad, line 1
WARNING: argument auto supplied more than once in file m.scad, line 1
"##,
    ),
    (
        r##"resize([9]) cube(); resize(5) cube(); resize([1,"a",3,4], [1,0]) cube(); resize([-2,1], false) cube();"##,
        r##"resize(newsize = [9,0,0], auto = [0,0,0], convexity = 0) {
	cube(size = [1, 1, 1], center = false);
}
resize(newsize = [0,0,0], auto = [0,0,0], convexity = 0) {
	cube(size = [1, 1, 1], center = false);
}
resize(newsize = [1,0,3], auto = [1,0,0], convexity = 0) {
	cube(size = [1, 1, 1], center = false);
}
resize(newsize = [-2,1,0], auto = [0,0,0], convexity = 0) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##""##,
    ),
    (
        r##"cube([5,"x",2]); cube([1,2]); cube(["a",2,3]);"##,
        r##"cube(size = [5, 1, 1], center = false);
cube(size = [1, 1, 1], center = false);
cube(size = [1, 1, 1], center = false);

"##,
        r##"WARNING: Unable to convert cube(size=[5, "x", 2], ...) parameter to a number or a vec3 of numbers in file m.scad, line 1
WARNING: Unable to convert cube(size=[1, 2], ...) parameter to a number or a vec3 of numbers in file m.scad, line 1
WARNING: Unable to convert cube(size=["a", 2, 3], ...) parameter to a number or a vec3 of numbers in file m.scad, line 1
"##,
    ),
    (
        r##"square([5,"x"]); square([1,2,3]); square("1");"##,
        r##"square(size = [1, 1], center = false);
square(size = [1, 1], center = false);
square(size = [1, 1], center = false);

"##,
        r##"WARNING: Unable to convert square(size=[5, "x"], ...) parameter to a number or a vec2 of numbers in file m.scad, line 1
WARNING: Unable to convert square(size=[1, 2, 3], ...) parameter to a number or a vec2 of numbers in file m.scad, line 1
WARNING: Unable to convert square(size="1", ...) parameter to a number or a vec2 of numbers in file m.scad, line 1
"##,
    ),
    (
        r##"translate([1,"a"]) cube(); translate([1,2,"a"]) cube(); translate([0,1/0,0]) cube();"##,
        r##"multmatrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##"WARNING: Unable to convert translate([1, 2, "a"]) parameter to a vec3 or vec2 of numbers in file m.scad, line 1
WARNING: Unable to convert translate([0, inf, 0]) parameter to a vec3 or vec2 of numbers in file m.scad, line 1
"##,
    ),
    (
        r##"scale([2,"a",3]) cube(); scale([1,2,3,4]) cube(); scale(1/0) cube(); scale(-2) cube();"##,
        r##"multmatrix([[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[inf, nan, nan, 0], [nan, inf, nan, 0], [nan, nan, inf, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[-2, 0, 0, 0], [0, -2, 0, 0], [0, 0, -2, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##"WARNING: Unable to convert scale([2, "a", 3]) parameter to a number, a vec3 or vec2 of numbers or a number in file m.scad, line 1
WARNING: Unable to convert scale([1, 2, 3, 4]) parameter to a number, a vec3 or vec2 of numbers or a number in file m.scad, line 1
"##,
    ),
    (
        r##"mirror(["a",1]) cube(); mirror([0,1,"a"]) cube(); mirror([1/0,0,0]) cube(); mirror([0,0,0]) cube();"##,
        r##"multmatrix([[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[nan, nan, nan, 0], [nan, 1, 0, 0], [nan, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##"WARNING: Unable to convert mirror([0, 1, "a"]) parameter to a vec3 or vec2 of numbers in file m.scad, line 1
"##,
    ),
    (
        r##"multmatrix([[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,0]]) cube(); multmatrix([[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,2]]) cube();"##,
        r##"multmatrix([[inf, nan, nan, nan], [nan, inf, nan, nan], [nan, nan, inf, nan], [nan, nan, nan, nan]]) {
	cube(size = [1, 1, 1], center = false);
}
multmatrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##""##,
    ),
    (
        r##"render(convexity=1/0) cube(); minkowski(convexity=-1/0) cube(); resize([1,1,1], convexity=-3) cube(); projection(convexity=2.5) cube();"##,
        r##"render(convexity = -2147483648) {
	cube(size = [1, 1, 1], center = false);
}
minkowski(convexity = 2147483648) {
	cube(size = [1, 1, 1], center = false);
}
resize(newsize = [1,1,1], auto = [0,0,0], convexity = 4294967293) {
	cube(size = [1, 1, 1], center = false);
}
projection(cut = false, convexity = 2) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##""##,
    ),
    (
        r##"polygon([[0,0]], convexity=-5); polyhedron([[0,0,0]], [[0]], convexity=0); polyhedron(points=[[0,0,0]], triangles=[[0]]); polyhedron(points=[[0,0,0]], triangles=[[0]]);"##,
        r##"polygon(points = [[0, 0]], paths = undef, convexity = 1);
polyhedron(points = [[0, 0, 0]], faces = [[0]], convexity = 1);
polyhedron(points = [[0, 0, 0]], faces = [[0]], convexity = 1);
polyhedron(points = [[0, 0, 0]], faces = [[0]], convexity = 1);

"##,
        r##"DEPRECATED: polyhedron(triangles=[]) will be removed in future releases. Use polyhedron(faces=[]) instead.
"##,
    ),
    (
        r##"color([-1,0,1,2]) cube(); color([1.05, "a", 0.1234567]) cube(); color([0.5, 1e300, -1/0, 0/0], alpha=0.3333333333) cube();"##,
        r##"color([-1, 0, 1, 2]) {
	cube(size = [1, 1, 1], center = false);
}
color([1.05, 0, 0.123457, 1]) {
	cube(size = [1, 1, 1], center = false);
}
color([0.5, inf, -inf, 0.333333]) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##"WARNING: color() expects numbers between 0.0 and 1.0. Value of -1.0 is out of range in file m.scad, line 1
WARNING: color() expects numbers between 0.0 and 1.0. Value of 2.0 is out of range in file m.scad, line 1
WARNING: color() expects numbers between 0.0 and 1.0. Value of 1.0 is out of range in file m.scad, line 1
WARNING: color() expects numbers between 0.0 and 1.0. Value of inf is out of range in file m.scad, line 1
WARNING: color() expects numbers between 0.0 and 1.0. Value of -inf is out of range in file m.scad, line 1
"##,
    ),
    (
        r##"color("NotAName") cube(); color([1,2,3,4,5]) cube(); color([]) cube(); color("RED", 1.0000005) cube();"##,
        r##"color([-1, -1, -1, 1]) {
	cube(size = [1, 1, 1], center = false);
}
color([1, 2, 3, 4]) {
	cube(size = [1, 1, 1], center = false);
}
color([1, 1, 1, 1]) {
	cube(size = [1, 1, 1], center = false);
}
color([1, 0, 0, 1]) {
	cube(size = [1, 1, 1], center = false);
}

"##,
        r##"WARNING: Unable to parse color "notaname" in file m.scad, line 1
Please see https://en.wikipedia.org/wiki/Web_colors
WARNING: color() expects numbers between 0.0 and 1.0. Value of 2.0 is out of range in file m.scad, line 1
WARNING: color() expects numbers between 0.0 and 1.0. Value of 3.0 is out of range in file m.scad, line 1
WARNING: color() expects numbers between 0.0 and 1.0. Value of 4.0 is out of range in file m.scad, line 1
"##,
    ),
];

/// What scadbeam writes for `src` as `m.scad`: (`.csg`, `.echo`).
fn ours(src: &str) -> (String, String) {
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/m.scad"),
        "m.scad",
        src.into(),
    )
    .unwrap_or_else(|_| panic!("parses: {src}"));
    let ev = evaluate(&prog);
    let echo: String = ev.log.iter().map(|l| format!("{l}\n")).collect();
    (dump_csg(&ev.top), echo)
}

#[test]
fn builtin_modules_read_arguments_as_openscad() {
    let mut failures = Vec::new();
    for &(src, csg, echo) in TABLE {
        let (c, e) = ours(src);
        if (c.as_str(), e.as_str()) != (csg, echo) {
            failures.push(format!(
                "{src}\n--- ours\n{c}{e}--- OpenSCAD 2021.01\n{csg}{echo}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn oracle_agrees_with_the_table() {
    if !common::have_openscad() {
        common::oracle::say("SKIPPED: openscad not found (oracle_agrees_with_the_table)");
        return;
    }
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("builtin-modules-oracle");
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let mut failures = Vec::new();
    for &(src, csg, echo) in TABLE {
        std::fs::write(dir.join("m.scad"), format!("{src}\n")).expect("write m.scad");
        let mut got = Vec::new();
        for ext in ["csg", "echo"] {
            let out = format!("m.{ext}");
            let _ = std::fs::remove_file(dir.join(&out));
            let run = Command::new("openscad")
                .current_dir(&dir)
                .env("LC_ALL", "C.UTF-8")
                .env_remove("OPENSCADPATH")
                .args(["-o", &out, "m.scad"])
                .output()
                .expect("openscad runs");
            assert!(run.status.success(), "{src}: {run:?}");
            got.push(std::fs::read_to_string(dir.join(&out)).expect("openscad wrote its output"));
        }
        if (got[0].as_str(), got[1].as_str()) != (csg, echo) {
            failures.push(format!(
                "{src}\n--- table\n{csg}{echo}--- openscad\n{}{}",
                got[0], got[1]
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
