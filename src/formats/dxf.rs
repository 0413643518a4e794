//! DXF files as OpenSCAD 2021.01's `DxfData` reads them: the outlines of `import()` and the
//! extrusions' `file`, and the dimensions and crosses of `dxf_dim`/`dxf_cross`.

use std::path::Path;

use glam::DVec2;

use crate::eval::node::Fragments;

/// What a DXF file gave.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DxfOutlines {
    /// Closed outlines (open paths closed), in model units: (v − origin) · scale.
    pub outlines: Vec<Vec<DVec2>>,
    /// OpenSCAD's warnings while reading (unsupported entities and the like), without the
    /// `WARNING: ` prefix.
    pub warnings: Vec<String>,
}

/// Reads the outlines of `layer` (empty: every layer). `Err` with OpenSCAD's message when the
/// file cannot be read.
pub fn read_outlines(
    path: &Path,
    layer: &str,
    origin: DVec2,
    scale: f64,
    frag: &Fragments,
) -> Result<DxfOutlines, String> {
    let _ = (path, layer, origin, scale, frag);
    Err("reading DXF files is not supported by scadbeam yet".into())
}
