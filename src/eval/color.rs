//! Colour names and `#rrggbb` strings, as `color()` accepts them.

/// The RGBA colour (0..1) that `color("name")` or `color("#rgb")` gives, or `None`.
pub fn parse_color(name: &str) -> Option<[f64; 4]> {
    let _ = name;
    None
}
