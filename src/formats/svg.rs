//! SVG files as OpenSCAD 2021.01's `import()` reads them: units, `dpi`, the viewBox, `center`.

use std::path::Path;

use glam::DVec2;

/// What an SVG file gave: per shape, its subpaths (combined even-odd within the shape, and
/// the shapes then unioned non-zero by the caller), in millimetres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgShapes {
    /// Each shape's closed subpaths.
    pub shapes: Vec<Vec<Vec<DVec2>>>,
    /// OpenSCAD's warnings while reading, without the `WARNING: ` prefix.
    pub warnings: Vec<String>,
}

/// Reads the shapes of an SVG file. `Err` with OpenSCAD's message when it cannot be read.
pub fn read_shapes(path: &Path, dpi: f64, center: bool) -> Result<SvgShapes, String> {
    let _ = (path, dpi, center);
    Err("reading SVG files is not supported by scadbeam yet".into())
}
