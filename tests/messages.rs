//! Warnings whose wording and order are OpenSCAD 2021.01's: `dxf_dim`/`dxf_cross` argument
//! checks and missing files, and the camera (`$vp*`) warnings. Expected lines are what
//! `openscad x.scad -o x.echo` prints for the same model.

mod common;

use scadbeam::eval::evaluate;

fn log(src: &str) -> Vec<String> {
    evaluate(&common::program("msg.scad", src)).log
}

#[test]
fn dxf_functions_check_arguments_and_report_missing_files() {
    let src = "echo(dxf_dim());\n\
               echo(dxf_cross(file = \"nothere.dxf\", origin = [1], 5));\n\
               echo(dxf_dim(file = \"x.dxf\", name = \"a\", bogus = 1));\n";
    assert_eq!(
        log(src),
        [
            "WARNING: Can't open DXF file ''! in file msg.scad, line 1",
            "ECHO: undef",
            "WARNING: dxf_cross(..., origin=[1]) could not be converted in file msg.scad, line 2",
            "WARNING: dxf_cross(..., =...) is not supported in file msg.scad, line 2",
            "WARNING: Can't open DXF file 'nothere.dxf'! in file msg.scad, line 2",
            "ECHO: undef",
            "WARNING: dxf_dim(..., bogus=...) is not supported in file msg.scad, line 3",
            "WARNING: Can't open DXF file 'x.dxf'! in file msg.scad, line 3",
            "ECHO: undef",
        ]
    );
}

#[test]
fn camera_variables_are_read_in_openscads_order() {
    // $vpr, $vpt, $vpd, $vpf; the last line only because one of them ($vpr) was usable.
    assert_eq!(
        log("$vpd = \"far\";\n$vpr = [1, 2];\n$vpt = [1, 2, 3, 4];\n"),
        [
            "WARNING: Unable to convert $vpt=[1, 2, 3, 4] to a vec3 or vec2 of numbers",
            "WARNING: Unable to convert $vpd=\"far\" to a number",
            "WARNING: Viewall and autocenter disabled in favor of $vp*",
        ]
    );
    // None usable: no line about viewall.
    assert_eq!(
        log("$vpd = \"far\";\n"),
        ["WARNING: Unable to convert $vpd=\"far\" to a number"]
    );
}

/// A clamped `$fs` or `$fa` warns at every primitive, also when the primitives before it
/// reused their fragment settings (OpenSCAD 2021.01's output, checked with `openscad -o
/// x.echo`).
#[test]
fn clamped_fragment_settings_warn_at_every_primitive() {
    let w = |line: u32| {
        format!("WARNING: $fs too small - clamping to 0.010000 in file msg.scad, line {line}")
    };
    assert_eq!(
        log("$fs = 0.001;\nsphere(1);\nsphere(2);\nfor (i = [0:2]) cylinder(1, 1, 1);\n"),
        [w(2), w(3), w(4), w(4), w(4)]
    );
    // Settings that need no clamping are reused; a `$` argument is the call's own.
    assert_eq!(
        log("sphere(1);\nsphere(2, $fs = 0.001);\nsphere(3);\n"),
        [w(2)]
    );
}
