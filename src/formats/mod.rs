//! Readers of the files models import: DXF and SVG outlines (meshes come later). Both the
//! evaluator (`dxf_dim`, `dxf_cross`) and the 2D stage (`import()`) read through them.

// Until the 2D stage reads `import()` through them, only `dxf_dim`/`dxf_cross` (and the tests,
// with `internals`) use these readers.
#![cfg_attr(not(feature = "internals"), allow(dead_code))]

pub mod dxf;
pub mod svg;
