//! Writing outputs: atomically to a file (temporary file + rename), or to stdout for `-o -`;
//! and the output formats of the tree besides PNG: [`pov`] (a POV-Ray scene) and
//! [`tree_json`] (the tree as JSON, for mesh engines); and [`term`], pictures in the terminal.
//!
//! A failed run never leaves a half-written output file, and an existing file is replaced only
//! once the new content is complete.

pub mod pov;
mod pov_sweep;
pub mod term;
pub mod tree_json;

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically, or to stdout if `path` is `-`.
pub fn write_output(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        out.write_all(bytes)?;
        return out.flush();
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
