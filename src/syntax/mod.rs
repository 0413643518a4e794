//! The OpenSCAD front end: source text to [`ast::File`].
//!
//! [`parse`] reads one file on its own: `include` and `use` stay nodes, resolved only by evaluation.
//! It never panics; a syntax error is returned as a [`Diagnostic`] with a span, an
//! "expected ..." message and hints. What is accepted is written down in `grammar/openscad.ebnf`:
//! the union of OpenSCAD 2021.01 and current OpenSCAD syntax.
//!
//! ```
//! use scadbeam::diag::{self, FileId, SourceMap};
//! use scadbeam::syntax;
//!
//! let parsed = syntax::parse("translate([1, 0, 0]) cube(2);", FileId(0)).unwrap();
//! assert_eq!(parsed.ast.stmts.len(), 1);
//!
//! // Errors are data; render them like rustc does.
//! let mut sources = SourceMap::new();
//! let id = sources.add("model.scad", "cube(1)".to_string());
//! let errors = syntax::parse(sources.text(id), id).unwrap_err();
//! let text = diag::render(&errors, &sources, diag::RenderOptions::default());
//! assert!(text.contains("model.scad:1:7"));
//! ```

pub mod ast;
pub mod dump;
mod lexer;
mod parser;
pub mod print;

pub use parser::MAX_DEPTH;

use crate::diag::{Diagnostic, FileId, Span};

/// The result of parsing a file that has no syntax error.
#[derive(Clone, Debug)]
pub struct Parsed {
    /// The syntax tree.
    pub ast: ast::File,
    /// Warnings (e.g. unknown string escapes).
    pub warnings: Vec<Diagnostic>,
}

/// The largest source file accepted (spans are 32-bit).
pub const MAX_FILE_BYTES: usize = u32::MAX as usize - 1;

/// Parses `text` (the contents of file `file`).
///
/// On a syntax error returns the error diagnostic, preceded by any warnings found before it.
pub fn parse(text: &str, file: FileId) -> Result<Parsed, Vec<Diagnostic>> {
    if text.len() > MAX_FILE_BYTES {
        return Err(vec![Diagnostic::error(
            Span::new(file, 0, 0),
            format!(
                "file too large: {} bytes (at most {MAX_FILE_BYTES})",
                text.len()
            ),
        )]);
    }
    let p = parser::Parser::new(text, file);
    match p.file() {
        Ok(ast) => Ok(Parsed {
            ast,
            warnings: p.take_warnings(),
        }),
        Err(nom::Err::Error(e) | nom::Err::Failure(e)) => {
            let mut diags = p.take_warnings();
            diags.push(p.diagnostic(e));
            Err(diags)
        }
        Err(nom::Err::Incomplete(_)) => Err(vec![Diagnostic::error(
            Span::new(file, text.len(), text.len()),
            "unexpected end of file",
        )]),
    }
}

/// Decodes the bytes of a source file. Valid UTF-8 is taken as it is; otherwise each byte that is
/// not part of a valid UTF-8 sequence is kept as a raw byte: it becomes the private-use character
/// [`raw_char`] stands for it with, and [`encode_raw`] turns it back into the byte on output. This
/// is what OpenSCAD does (its strings are bytes): a string literal with invalid UTF-8 is printed
/// byte for byte, and `ord()` warns that it is not valid UTF-8. A raw no-break space (byte A0) is
/// whitespace, as it is to OpenSCAD. The flag says whether any byte was kept raw.
pub fn decode_source(bytes: &[u8]) -> (String, bool) {
    match std::str::from_utf8(bytes) {
        Ok(s) => (s.to_owned(), false),
        Err(_) => {
            let mut out = String::with_capacity(bytes.len() + 16);
            for chunk in bytes.utf8_chunks() {
                out.push_str(chunk.valid());
                out.extend(chunk.invalid().iter().map(|&b| raw_char(b)));
            }
            (out, true)
        }
    }
}

/// The code point `raw_char(b)` is `RAW_BASE + b`, for the bytes 80..FF: U+10FE80..U+10FEFF, private
/// use characters no model is expected to hold (one that does, e.g. from `chr()`, would print them
/// as those bytes: the price of keeping strings `str`).
const RAW_BASE: u32 = 0x10_FE00;

/// The character that stands for the raw byte `b` (80..FF: bytes below 80 are always valid).
pub fn raw_char(b: u8) -> char {
    debug_assert!(b >= 0x80);
    char::from_u32(RAW_BASE + u32::from(b)).unwrap_or(char::REPLACEMENT_CHARACTER)
}

/// The raw byte `c` stands for, if it is one of the [`raw_char`] characters.
pub fn raw_byte(c: char) -> Option<u8> {
    let u = u32::from(c);
    (RAW_BASE + 0x80..=RAW_BASE + 0xFF)
        .contains(&u)
        .then(|| (u - RAW_BASE) as u8)
}

/// Whether `s` holds any raw byte (cheap when it holds none: they all start with byte F4).
pub fn has_raw(s: &str) -> bool {
    s.as_bytes().contains(&0xF4) && s.chars().any(|c| raw_byte(c).is_some())
}

/// The bytes OpenSCAD would have for `s`: the text as UTF-8 with each raw-byte character
/// replaced by its byte.
pub fn encode_raw(s: &str) -> std::borrow::Cow<'_, [u8]> {
    if !has_raw(s) {
        return std::borrow::Cow::Borrowed(s.as_bytes());
    }
    let mut out = Vec::with_capacity(s.len());
    for c in s.chars() {
        match raw_byte(c) {
            Some(b) => out.push(b),
            None => out.extend_from_slice(c.encode_utf8(&mut [0; 4]).as_bytes()),
        }
    }
    std::borrow::Cow::Owned(out)
}
