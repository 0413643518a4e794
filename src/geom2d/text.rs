//! `text()`: fonts found as fontconfig finds them, shaped with rustybuzz, outlines from
//! ttf-parser, curves flattened as OpenSCAD 2021.01 flattens them.

use std::path::PathBuf;

use glam::DVec2;

use crate::eval::node::TextParams;

/// The fonts a job can use: the files registered with `use <font.ttf>` and the system's.
#[derive(Debug, Default)]
pub struct Fonts {
    registered: Vec<PathBuf>,
}

impl Fonts {
    /// The system's fonts and the registered files.
    pub fn new(registered: &[PathBuf]) -> Fonts {
        Fonts {
            registered: registered.to_vec(),
        }
    }
}

/// The glyph outlines of `p` (in model units, placed and aligned), before their union: each
/// glyph's contours as the font gives them. `Err` with OpenSCAD's message when no font can
/// be used.
pub fn glyph_outlines(p: &TextParams, fonts: &Fonts) -> Result<Vec<Vec<DVec2>>, String> {
    let _ = (p, &fonts.registered);
    Err("text() is not rendered yet".into())
}
