//! Readers of the files models import: DXF and SVG outlines, and meshes (STL, OFF, OBJ, AMF). Both the
//! evaluator (`dxf_dim`, `dxf_cross`) and the 2D stage (`import()`) read through them.

// Until the 2D stage reads `import()` through them, only `dxf_dim`/`dxf_cross` (and the tests,
// with `internals`) use these readers.

pub mod dxf;
pub mod meshfile;
pub mod svg;
