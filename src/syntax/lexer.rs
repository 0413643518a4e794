//! Lexemes: whitespace and comments, identifiers, numbers and strings, recognised with nom.
//!
//! The grammar in [`super::parser`] calls these directly on the remaining input; there is no
//! separate token stream. Longest match decides between a number and a digit-leading identifier,
//! as OpenSCAD's flex lexer does (`1e3` is a number, `2e` and `1a` are identifiers).

use nom::bytes::complete::take_while;
use nom::error::{ErrorKind, ParseError};
use nom::{IResult, Parser};

/// A syntax error inside the parser: where (as an address into the input) and what.
///
/// The address is turned into a byte offset by the parser, which knows where the input starts.
/// (Boxing it was measured to be about 7% slower.)
#[derive(Debug, Clone, PartialEq)]
pub struct PErr(pub PErrData);

/// The contents of a [`PErr`].
#[derive(Debug, Clone, PartialEq)]
pub struct PErrData {
    /// Address of the first byte of the offending text.
    pub at: usize,
    /// Length in bytes of the offending text (0 = a position).
    pub len: usize,
    /// The headline.
    pub message: String,
    /// Text shown at the span.
    pub label: Option<String>,
    /// Suggestions.
    pub hints: Vec<String>,
}

impl PErr {
    /// An error at the start of `i`, covering `len` bytes.
    pub fn new(i: &str, len: usize, message: impl Into<String>) -> PErr {
        PErr(PErrData {
            at: i.as_ptr() as usize,
            len,
            message: message.into(),
            label: None,
            hints: Vec::new(),
        })
    }

    /// Adds a hint.
    pub fn hint(mut self, h: impl Into<String>) -> PErr {
        self.0.hints.push(h.into());
        self
    }

    /// Sets the label.
    pub fn label(mut self, l: impl Into<String>) -> PErr {
        self.0.label = Some(l.into());
        self
    }
}

impl<'a> ParseError<&'a str> for PErr {
    /// Only reached when a nom combinator itself fails, which the grammar always turns into a
    /// message of its own.
    fn from_error_kind(input: &'a str, _kind: ErrorKind) -> Self {
        PErr::new(input, 0, String::new())
    }
    fn append(_: &'a str, _: ErrorKind, other: Self) -> Self {
        other
    }
}

/// nom's result type with our error.
pub type LResult<'a, T> = IResult<&'a str, T, PErr>;

/// A hard (non-backtracking) error.
pub fn fail<T>(e: PErr) -> Result<T, nom::Err<PErr>> {
    Err(nom::Err::Failure(e))
}

/// Skips whitespace (space, tab, CR, LF, NBSP, BOM) and comments. Fails on an unterminated `/*`.
#[inline]
pub fn ws(i: &str) -> LResult<'_, ()> {
    // Fast path: most tokens are followed directly by another token or by one space.
    let b = i.as_bytes();
    match b.first() {
        None => return Ok((i, ())),
        Some(&c) if CLASS[c as usize] & GAP == 0 => return Ok((i, ())),
        Some(b' ') if b.get(1).is_some_and(|&c| CLASS[c as usize] & GAP == 0) => {
            return Ok((&i[1..], ()));
        }
        _ => {}
    }
    ws_slow(i)
}

#[inline(never)]
fn ws_slow(mut i: &str) -> LResult<'_, ()> {
    loop {
        let b = i.as_bytes();
        let n = b
            .iter()
            .position(|&c| CLASS[c as usize] & SPACE == 0)
            .unwrap_or(b.len());
        i = &i[n..];
        let b = i.as_bytes();
        if b.len() >= 2 && b[0] == b'/' && b[1] == b'/' {
            i = match memchr(b'\n', &b[2..]) {
                Some(p) => &i[p + 3..],
                None => &i[i.len()..],
            };
        } else if b.len() >= 2 && b[0] == b'/' && b[1] == b'*' {
            match find2(b'*', b'/', &b[2..]) {
                Some(p) => i = &i[p + 4..],
                None => {
                    return fail(
                        PErr::new(i, 2, "unterminated block comment")
                            .label("this comment is never closed")
                            .hint("close it with `*/`; block comments do not nest"),
                    );
                }
            }
        } else if i.starts_with('\u{a0}') {
            i = &i[2..];
        } else if i.starts_with('\u{feff}') {
            i = &i[3..];
        } else if i.starts_with('\u{10fea0}') {
            // A raw (Latin-1) no-break space, see `syntax::decode_source`.
            i = &i[4..];
        } else {
            return Ok((i, ()));
        }
    }
}

fn memchr(needle: u8, hay: &[u8]) -> Option<usize> {
    hay.iter().position(|&b| b == needle)
}

fn find2(a: u8, b: u8, hay: &[u8]) -> Option<usize> {
    let mut start = 0;
    while let Some(p) = memchr(a, &hay[start..]) {
        let p = start + p;
        if hay.get(p + 1) == Some(&b) {
            return Some(p);
        }
        start = p + 1;
    }
    None
}

/// True for the bytes that may continue an identifier.
#[inline]
pub fn is_word_byte(b: u8) -> bool {
    CLASS[b as usize] & WORD != 0
}

const WORD: u8 = 1;
const SPACE: u8 = 2;
/// Bytes that may start whitespace or a comment: spaces, `/`, and non-ASCII (NBSP, BOM).
const GAP: u8 = 4;

/// Byte classes, looked up once per byte in the two hottest loops (words and whitespace).
static CLASS: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut b = 0;
    while b < 256 {
        let c = b as u8;
        if c.is_ascii_alphanumeric() || c == b'_' {
            t[b] |= WORD;
        }
        if matches!(c, b' ' | b'\t' | b'\n' | b'\r') {
            t[b] |= SPACE | GAP;
        }
        if c == b'/' || c >= 0x80 {
            t[b] |= GAP;
        }
        b += 1;
    }
    t
};

/// Length of the run of word bytes at the start of `b`.
#[inline]
fn word_len(b: &[u8]) -> usize {
    b.iter().position(|&c| !is_word_byte(c)).unwrap_or(b.len())
}

/// A word: an identifier or a number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Word<'a> {
    /// An identifier (possibly starting with `$` or a digit).
    Ident(&'a str),
    /// A number literal (its text; [`number_value`] converts it).
    Number(&'a str),
}

/// Length of the decimal number forms `D+ E? | D* . D+ E? | D+ . D* E?` (with
/// `E = [eE] [+-]? D+`) or of hex `0x H+` at the start of `b`; 0 if there is none.
fn number_len(b: &[u8]) -> usize {
    let digits = |from: usize| b[from..].iter().take_while(|c| c.is_ascii_digit()).count();
    if b.starts_with(b"0x") {
        let n = b[2..].iter().take_while(|c| c.is_ascii_hexdigit()).count();
        if n > 0 {
            return 2 + n;
        }
    }
    let int = digits(0);
    let mut n = int;
    if b.get(n) == Some(&b'.') {
        let frac = digits(n + 1);
        if int == 0 && frac == 0 {
            return 0;
        }
        n += 1 + frac;
    } else if int == 0 {
        return 0;
    }
    if matches!(b.get(n), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(b.get(n + 1), Some(b'+' | b'-')));
        let exp = digits(n + 1 + sign);
        if exp > 0 {
            n += 1 + sign + exp;
        }
    }
    n
}

/// Lexes a word at the start of `i`, if there is one. Longest match wins; a tie is a number.
pub fn word(i: &str) -> Option<(&str, Word<'_>)> {
    let b = i.as_bytes();
    let first = *b.first()?;
    if first == b'$' {
        let n = 1 + word_len(&b[1..]);
        return (n > 1).then(|| (&i[n..], Word::Ident(&i[..n])));
    }
    let id_len = word_len(b);
    if first.is_ascii_digit() || first == b'.' {
        let n = number_len(b);
        if n > 0 && n >= id_len {
            return Some((&i[n..], Word::Number(&i[..n])));
        }
    }
    (id_len > 0).then(|| (&i[id_len..], Word::Ident(&i[..id_len])))
}

/// The word at the start of `i` if it starts with a letter or `_`: the only words that can be
/// keywords. Cheaper than [`word`] because it never considers a number.
pub fn alpha_word(i: &str) -> Option<&str> {
    let b = i.as_bytes();
    if !b.first()?.is_ascii_alphabetic() && b[0] != b'_' {
        return None;
    }
    Some(&i[..word_len(b)])
}

/// The value of a number literal recognised by [`word`].
pub fn number_value(text: &str) -> f64 {
    if let Some(hex) = text.strip_prefix("0x") {
        // Exact for up to 53 significant bits; longer literals round like a `strtoull` + cast.
        return u128::from_str_radix(hex, 16)
            .map(|v| v as f64)
            .unwrap_or(f64::INFINITY);
    }
    fast_decimal(text.as_bytes()).unwrap_or_else(|| text.parse::<f64>().unwrap_or(f64::NAN))
}

/// Exact powers of ten that an `f64` represents exactly.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path for a decimal literal already validated by [`word`]: when all digits fit
/// in 53 bits and the power of ten is exact, one multiplication or division of two exact values
/// is correctly rounded, so the result equals `str::parse`. `None` sends other literals there.
fn fast_decimal(b: &[u8]) -> Option<f64> {
    let mut mantissa: u64 = 0;
    let mut digits = 0u32;
    let mut frac = 0i32;
    let mut seen_dot = false;
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            c @ b'0'..=b'9' => {
                if mantissa != 0 || c != b'0' {
                    digits += 1;
                }
                mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
                frac += i32::from(seen_dot);
            }
            b'.' => seen_dot = true,
            _ => break,
        }
        i += 1;
    }
    if digits > 15 {
        return None;
    }
    let mut exp = -frac;
    if i < b.len() {
        // [eE][+-]?digits
        let (neg, start) = match b.get(i + 1) {
            Some(b'-') => (true, i + 2),
            Some(b'+') => (false, i + 2),
            _ => (false, i + 1),
        };
        let mut e: i32 = 0;
        for &c in &b[start..] {
            e = e.checked_mul(10)?.checked_add(i32::from(c - b'0'))?;
        }
        exp += if neg { -e } else { e };
    }
    let m = mantissa as f64;
    match exp {
        0..=22 => Some(m * POW10[exp as usize]),
        -22..=-1 => Some(m / POW10[(-exp) as usize]),
        _ if mantissa == 0 => Some(0.0),
        _ => None,
    }
}

/// An identifier (`$`? [A-Za-z0-9_]+) that is not a number by longest match.
pub fn ident(i: &str) -> Option<(&str, &str)> {
    match word(i)? {
        (rest, Word::Ident(name)) => Some((rest, name)),
        _ => None,
    }
}

/// The include/use path after `<`, up to (not including) `>`.
pub fn angle_path(i: &str) -> LResult<'_, &str> {
    take_while(|c| c != '>').parse(i)
}

/// A warning found while lexing a string.
#[derive(Debug, Clone)]
pub struct StrWarning {
    /// Address of the escape.
    pub at: usize,
    /// Its length in bytes.
    pub len: usize,
    /// What is wrong.
    pub message: String,
}

/// A string literal starting at `"` (which `i` must start with). Returns the decoded value.
///
/// Escapes as OpenSCAD 2021.01: `\n \t \r \\ \"`, `\xHH` (first digit 0–7, `\x00` becomes a space),
/// `\uHHHH` and `\UHHHHHH` (invalid or zero code point becomes a space). An unknown escape drops the
/// backslash with a warning. Raw line breaks inside the string are dropped (a line break
/// is written `\\n`).
pub fn string<'a>(i: &'a str, warnings: &mut Vec<StrWarning>) -> LResult<'a, String> {
    debug_assert!(i.starts_with('"'));
    let b = i.as_bytes();
    let mut out = String::new();
    let mut pos = 1;
    loop {
        let chunk = b[pos..]
            .iter()
            .position(|&c| matches!(c, b'"' | b'\\' | b'\n' | b'\r'))
            .map(|p| pos + p);
        let Some(p) = chunk else {
            return fail(
                PErr::new(i, 1, "unterminated string")
                    .label("this string is never closed")
                    .hint("add a closing `\"`"),
            );
        };
        out.push_str(&i[pos..p]);
        if b[p] == b'"' {
            return Ok((&i[p + 1..], out));
        }
        if b[p] == b'\n' || b[p] == b'\r' {
            // OpenSCAD 2021.01's lexer drops raw line breaks inside strings.
            pos = p + 1;
            continue;
        }
        // Backslash escape.
        let esc = &i[p..];
        let e = b.get(p + 1).copied();
        let simple = match e {
            Some(b'n') => Some('\n'),
            Some(b't') => Some('\t'),
            Some(b'r') => Some('\r'),
            Some(b'\\') => Some('\\'),
            Some(b'"') => Some('"'),
            _ => None,
        };
        if let Some(c) = simple {
            out.push(c);
            pos = p + 2;
            continue;
        }
        let hex_at = |start: usize, n: usize| -> Option<u32> {
            let s = i.get(p + start..p + start + n)?;
            if s.bytes().all(|c| c.is_ascii_hexdigit()) {
                u32::from_str_radix(s, 16).ok()
            } else {
                None
            }
        };
        match e {
            Some(b'x') if matches!(b.get(p + 2), Some(b'0'..=b'7')) && hex_at(2, 2).is_some() => {
                let v = hex_at(2, 2).unwrap_or(0);
                out.push(if v == 0 { ' ' } else { v as u8 as char });
                pos = p + 4;
            }
            Some(b'u') if hex_at(2, 4).is_some() => {
                out.push(codepoint(hex_at(2, 4).unwrap_or(0)));
                pos = p + 6;
            }
            Some(b'U') if hex_at(2, 6).is_some() => {
                out.push(codepoint(hex_at(2, 6).unwrap_or(0)));
                pos = p + 8;
            }
            _ => {
                let shown = esc.chars().take(2).collect::<String>();
                warnings.push(StrWarning {
                    at: esc.as_ptr() as usize,
                    len: shown.len(),
                    message: format!("unknown escape sequence `{shown}`: the backslash is dropped"),
                });
                pos = p + 1;
            }
        }
    }
}

fn codepoint(v: u32) -> char {
    match char::from_u32(v) {
        Some(c) if v != 0 => c,
        _ => ' ',
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path must agree with the standard library bit for bit.
    #[test]
    fn fast_decimal_equals_std_parse() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut checked = 0;
        for _ in 0..200_000 {
            let r = next();
            let int = r % 10u64.pow((r >> 60) as u32 % 12);
            let frac_digits = (r >> 40) as usize % 10;
            let frac = next() % 10u64.pow(frac_digits as u32);
            let mut text = match frac_digits {
                0 => format!("{int}"),
                n => format!("{int}.{frac:0n$}"),
            };
            if r & 1 == 1 {
                let e = (next() % 60) as i32 - 30;
                text.push_str(&format!("e{e}"));
            }
            let (_, w) = word(&text).unwrap();
            assert_eq!(w, Word::Number(&text));
            let ours = number_value(&text);
            let std = text.parse::<f64>().unwrap();
            assert_eq!(ours.to_bits(), std.to_bits(), "{text}");
            checked += 1;
        }
        for t in [
            "0",
            "0.0",
            ".5",
            "5.",
            "1e22",
            "1e23",
            "123456789012345678",
            "9007199254740993",
            "1.7976931348623157e308",
            "4.9e-324",
            "2.5e-7",
            "0.1",
            "0.30000000000000004",
            "1e-22",
        ] {
            assert_eq!(
                number_value(t).to_bits(),
                t.parse::<f64>().unwrap().to_bits(),
                "{t}"
            );
        }
        assert!(checked > 0);
    }

    #[test]
    fn longest_match_between_numbers_and_identifiers() {
        let w = |s| word(s).map(|(rest, w)| (w, rest));
        assert_eq!(w("1e3;"), Some((Word::Number("1e3"), ";")));
        assert_eq!(w("2e;"), Some((Word::Ident("2e"), ";")));
        assert_eq!(w("1e3x"), Some((Word::Ident("1e3x"), "")));
        assert_eq!(w("1.5e-3+"), Some((Word::Number("1.5e-3"), "+")));
        assert_eq!(w("1.e5"), Some((Word::Number("1.e5"), "")));
        assert_eq!(w("0x1F]"), Some((Word::Number("0x1F"), "]")));
        assert_eq!(w("0x"), Some((Word::Ident("0x"), "")));
        assert_eq!(w("$fn="), Some((Word::Ident("$fn"), "=")));
        assert_eq!(w("$"), None);
        assert_eq!(w(".x"), None);
        assert_eq!(number_value("0x10"), 16.0);
    }
}
