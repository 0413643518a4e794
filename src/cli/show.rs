//! `--term`: the picture in the terminal, sized to it.

use scadbeam::render::Image;

/// The terminal's size in cells: stdout's, else `COLUMNS`/`LINES`, else 80 × 24.
pub fn terminal_cells() -> (u32, u32) {
    if let Some((w, h)) = terminal_size::terminal_size() {
        return (u32::from(w.0), u32::from(h.0));
    }
    let env = |k: &str, d: u32| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    (env("COLUMNS", 80), env("LINES", 24))
}

/// `--term`'s protocol: the one named, or the one the environment says the terminal has.
pub fn term_protocol(name: &str) -> Result<scadbeam::output::term::Protocol, String> {
    use scadbeam::output::term::{Protocol, detect};
    Ok(Protocol::parse(name)?.unwrap_or_else(|| detect(|k| std::env::var(k).ok())))
}

/// `--term`: the picture on stdout, scaled down to the terminal's width if it is wider.
pub fn show_in_terminal(image: &Image, name: &str, background: [u8; 3]) -> Result<(), String> {
    use scadbeam::output::term;
    use std::io::Write;
    let protocol = term_protocol(name)?;
    let (cols, rows) = terminal_cells();
    let (mw, mh) = term::picture_size(protocol, cols, rows);
    let scale = (f64::from(mw) / f64::from(image.width))
        .min(f64::from(mh) / f64::from(image.height))
        .min(1.0);
    let shown = if scale < 1.0 {
        let w = ((f64::from(image.width) * scale).round() as u32).max(1);
        let h = ((f64::from(image.height) * scale).round() as u32).max(1);
        let src = image::RgbaImage::from_raw(
            image.width,
            image.height,
            image.pixels.iter().flatten().copied().collect(),
        )
        .ok_or("bad image")?;
        let small = image::imageops::resize(&src, w, h, image::imageops::FilterType::Triangle);
        std::borrow::Cow::Owned(Image {
            width: w,
            height: h,
            pixels: small.pixels().map(|p| p.0).collect(),
        })
    } else {
        std::borrow::Cow::Borrowed(image)
    };
    let columns = if protocol.has_pixels() {
        shown.width.div_ceil(8).min(cols).max(1)
    } else {
        shown.width
    };
    let text = term::encode(&shown, protocol, columns, background)?;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| e.to_string())
}
