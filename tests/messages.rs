//! Warnings whose wording and order are OpenSCAD 2021.01's: `dxf_dim`/`dxf_cross` argument
//! checks and missing files, and the camera (`$vp*`) warnings. Expected lines are what
//! `openscad x.scad -o x.echo` prints for the same model.

use scadbeam::eval::{Program, evaluate};

fn log(src: &str) -> Vec<String> {
    let prog = Program::from_text(
        std::path::Path::new("/nonexistent/msg.scad"),
        "msg.scad",
        src.into(),
    )
    .expect("parses");
    evaluate(&prog).log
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
