//! `--term`: a picture shown inline in the terminal. The kitty graphics protocol, iTerm2's
//! inline images or sixel where the terminal says it has them ([`detect`], from the
//! environment), truecolor Unicode half-blocks otherwise, and always under tmux (which passes
//! no graphics through by default).

use std::fmt::Write;

use base64::Engine;

use crate::render::Image;

/// How a picture is drawn in the terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// The kitty graphics protocol (kitty, Ghostty): a PNG in APC escapes.
    Kitty,
    /// iTerm2's inline images (iTerm2, WezTerm): a PNG in an OSC 1337 escape.
    Iterm2,
    /// DEC sixel graphics (foot, mlterm, and terminals that say so in `TERM`).
    Sixel,
    /// `▀` characters with a 24-bit foreground (the upper pixel) and background (the lower):
    /// two pixels a cell, in any truecolor terminal.
    HalfBlocks,
}

impl Protocol {
    /// Parses `--term`'s value: `auto` (`None`: detect), `kitty`, `iterm`/`iterm2`, `sixel`,
    /// `blocks`/`halfblocks`.
    pub fn parse(s: &str) -> Result<Option<Protocol>, String> {
        match s.to_ascii_lowercase().as_str() {
            "auto" | "" => Ok(None),
            "kitty" => Ok(Some(Protocol::Kitty)),
            "iterm" | "iterm2" => Ok(Some(Protocol::Iterm2)),
            "sixel" => Ok(Some(Protocol::Sixel)),
            "blocks" | "halfblocks" | "half-blocks" => Ok(Some(Protocol::HalfBlocks)),
            other => Err(format!(
                "unknown terminal protocol `{other}` (expected auto, kitty, iterm, sixel or blocks)"
            )),
        }
    }

    /// Whether the protocol draws pixels (so the picture may be larger than the cells).
    pub fn has_pixels(self) -> bool {
        !matches!(self, Protocol::HalfBlocks)
    }
}

/// The protocol the terminal described by these environment variables draws: half-blocks
/// under tmux or screen; kitty's for kitty (`KITTY_WINDOW_ID`, `TERM=xterm-kitty`) and
/// Ghostty; iTerm2's for iTerm2 (`TERM_PROGRAM=iTerm.app`, `LC_TERMINAL=iTerm2`) and WezTerm;
/// sixel for foot, mlterm and a `TERM` that names sixel; half-blocks otherwise.
pub fn detect(env: impl Fn(&str) -> Option<String>) -> Protocol {
    let var = |k: &str| env(k).unwrap_or_default();
    let term = var("TERM");
    let program = var("TERM_PROGRAM");
    if env("TMUX").is_some() || term.starts_with("screen") || term.starts_with("tmux") {
        return Protocol::HalfBlocks;
    }
    if env("KITTY_WINDOW_ID").is_some() || term == "xterm-kitty" || program == "ghostty" {
        return Protocol::Kitty;
    }
    if program == "iTerm.app" || var("LC_TERMINAL") == "iTerm2" || program == "WezTerm" {
        return Protocol::Iterm2;
    }
    if term.contains("sixel") || term.starts_with("foot") || term.starts_with("mlterm") {
        return Protocol::Sixel;
    }
    Protocol::HalfBlocks
}

/// The pixel of `img` at (x, y) over `background` (alpha composited), or `background` outside.
fn opaque(img: &Image, x: u32, y: u32, background: [u8; 3]) -> [u8; 3] {
    if x >= img.width || y >= img.height {
        return background;
    }
    let p = img.get(x, y);
    let a = u32::from(p[3]);
    std::array::from_fn(|i| {
        ((u32::from(p[i]) * a + u32::from(background[i]) * (255 - a) + 127) / 255) as u8
    })
}

/// The picture as half-blocks: a line of `▀` cells for every two rows of pixels (an odd last
/// row over `background`), each cell's foreground the upper pixel and its background the lower
/// (`ESC[38;2;r;g;bm`, `ESC[48;2;r;g;bm`), colours written only where they change, each line
/// ended by `ESC[0m` and a newline. Transparent pixels are composited over `background`.
pub fn half_blocks(img: &Image, background: [u8; 3]) -> String {
    let mut out = String::new();
    for row in 0..img.height.div_ceil(2) {
        let (mut fg, mut bg) = (None, None);
        for x in 0..img.width {
            let top = opaque(img, x, 2 * row, background);
            let bottom = opaque(img, x, 2 * row + 1, background);
            if fg != Some(top) {
                let _ = write!(out, "\x1b[38;2;{};{};{}m", top[0], top[1], top[2]);
                fg = Some(top);
            }
            if bg != Some(bottom) {
                let _ = write!(out, "\x1b[48;2;{};{};{}m", bottom[0], bottom[1], bottom[2]);
                bg = Some(bottom);
            }
            out.push('▀');
        }
        out.push_str("\x1b[0m\n");
    }
    out
}

/// The kitty graphics protocol's escapes for a PNG shown `columns` cells wide: the base64
/// payload in chunks of at most 4096 bytes, the first with the keys (`a=T,f=100,c=…`), each
/// with `m=1` but the last (`m=0`); then a newline.
pub fn kitty(png: &[u8], columns: u32) -> String {
    let data = base64::engine::general_purpose::STANDARD.encode(png);
    let chunks: Vec<&[u8]> = data.as_bytes().chunks(4096).collect();
    let mut out = String::new();
    for (i, c) in chunks.iter().enumerate() {
        let more = u8::from(i + 1 < chunks.len());
        let text = std::str::from_utf8(c).unwrap_or_default();
        if i == 0 {
            let _ = write!(out, "\x1b_Ga=T,f=100,c={columns},m={more};{text}\x1b\\");
        } else {
            let _ = write!(out, "\x1b_Gm={more};{text}\x1b\\");
        }
    }
    out.push('\n');
    out
}

/// iTerm2's inline-image escape for a PNG shown `columns` cells wide, then a newline.
pub fn iterm2(png: &[u8], columns: u32) -> String {
    let data = base64::engine::general_purpose::STANDARD.encode(png);
    format!(
        "\x1b]1337;File=inline=1;size={};width={columns};preserveAspectRatio=1:{data}\x07\n",
        png.len()
    )
}

/// The picture as sixel graphics (colour quantisation by the `icy_sixel` crate), over
/// `background` where it is transparent, then a newline.
pub fn sixel(img: &Image, background: [u8; 3]) -> Result<String, String> {
    let mut rgba = Vec::with_capacity(img.pixels.len() * 4);
    for y in 0..img.height {
        for x in 0..img.width {
            let [r, g, b] = opaque(img, x, y, background);
            rgba.extend([r, g, b, 255]);
        }
    }
    let s = icy_sixel::SixelImage::try_from_rgba(rgba, img.width as usize, img.height as usize)
        .map_err(|e| e.to_string())?
        .encode()
        .map_err(|e| e.to_string())?;
    Ok(s + "\n")
}

/// The picture drawn with `protocol`, `columns` cells wide for the pixel protocols.
pub fn encode(
    img: &Image,
    protocol: Protocol,
    columns: u32,
    background: [u8; 3],
) -> Result<String, String> {
    match protocol {
        Protocol::HalfBlocks => Ok(half_blocks(img, background)),
        Protocol::Sixel => sixel(img, background),
        Protocol::Kitty | Protocol::Iterm2 => {
            let png = img.to_png(true).map_err(|e| e.to_string())?;
            Ok(if protocol == Protocol::Kitty {
                kitty(&png, columns)
            } else {
                iterm2(&png, columns)
            })
        }
    }
}

/// The picture's size for a terminal `columns` cells wide and `rows` high: half-blocks one
/// pixel a column and two a row, pixel protocols 8 pixels a column; 4:3 at most, and at most
/// the rows the terminal has (less two, for the prompt).
pub fn picture_size(protocol: Protocol, columns: u32, rows: u32) -> (u32, u32) {
    let columns = columns.clamp(8, 400);
    let rows = rows.clamp(4, 200).saturating_sub(2).max(2);
    if protocol.has_pixels() {
        // Cells are about twice as high as wide: 8 × 16 pixels.
        let w = columns * 8;
        let h = (w * 3 / 4).min(rows * 16);
        (w, h.max(16))
    } else {
        let w = columns;
        let h = (w * 3 / 4).min(rows * 2) & !1;
        (w, h.max(2))
    }
}
