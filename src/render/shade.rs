//! OpenSCAD 2021.01's preview colours and lighting.
//!
//! - [`ColorScheme`]: the render colour schemes (`--colorscheme`), values from
//!   `@2021.01:color-schemes/render/*.json` and the built-in Cornfield
//!   (`@2021.01:src/colormap.cc`, `RenderColorScheme::RenderColorScheme()`).
//! - [`preview_color`]: which colour a surface gets in the OpenCSG preview
//!   (`@2021.01:src/renderer.cc` `Renderer::setColor`, `src/OpenCSGRenderer.cc`
//!   `renderCSGProducts`), including the `#` and `%` colours, which no scheme holds.
//! - [`openscad_look`]: the fixed-function lighting of `GLView::initializeGL`
//!   (`@2021.01:src/GLView.cc`): two white directional lights along ±(−1, 1, 1) in eye space,
//!   global ambient 0.2, no specular, which is `c · (0.2 + |n_eye · normalize(−1, 1, 1)|)`.
//! - scadbeam's own look (`Look::Shaded`): the key light ([`KEY_LIGHT`], [`KEY_STRENGTH`]) and
//!   the ambient light from the viewer's side and the sky ([`AMBIENT_STRENGTH`],
//!   [`SKY_STRENGTH`]), which the point sampler lights surfaces with.
//! - 8-bit conversion: OpenGL keeps colours as plain numbers in `[0, 1]` and writes them to
//!   the 8-bit framebuffer as `round(c · 255)`, with no transfer function. Every colour here
//!   is such a value (what ends up in the PNG divided by 255), and [`unit_to_u8`] is the one
//!   conversion to bytes. [`srgb_to_linear`]/[`linear_to_srgb`] exist for code that wants to
//!   filter in linear light; OpenSCAD itself never applies them. The PNG is 8-bit RGB: the
//!   framebuffer is read as RGBA bytes and its alpha dropped (`@2021.01:src/imageutils-lodepng.cc`
//!   `write_png`, `LCT_RGB`; rows flipped in `src/OffscreenContextAll.hpp`).

use glam::DVec3;

/// An RGBA colour, each channel in `[0, 1]` (straight, not premultiplied, alpha).
pub type Rgba = [f64; 4];

/// An opaque colour from 8-bit channels (`Color4f(int r, int g, int b)`: each / 255).
pub const fn rgb8(r: u8, g: u8, b: u8) -> Rgba {
    rgba8(r, g, b, 255)
}

/// A colour from 8-bit channels including alpha.
pub const fn rgba8(r: u8, g: u8, b: u8, a: u8) -> Rgba {
    [
        r as f64 / 255.0,
        g as f64 / 255.0,
        b as f64 / 255.0,
        a as f64 / 255.0,
    ]
}

/// One channel in `[0, 1]` to a byte: `round(c · 255)` after clamping (NaN → 0). This is
/// the rounding that reproduces OpenSCAD's PNG bytes (see `tests/render_shade.rs`).
pub fn unit_to_u8(c: f64) -> u8 {
    if c.is_nan() {
        return 0;
    }
    // Rounds half up, as `round()` does for non-negative numbers, without libm's software
    // `round` (no SSE4.1 in the baseline target): the conversion truncates.
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// A byte to a channel in `[0, 1]`.
pub fn u8_to_unit(b: u8) -> f64 {
    b as f64 / 255.0
}

/// A colour to 8-bit RGBA with [`unit_to_u8`].
pub fn to_rgba8(c: Rgba) -> [u8; 4] {
    c.map(unit_to_u8)
}

/// `#rrggbb` of a colour (alpha ignored), with [`unit_to_u8`].
pub fn to_hex(c: Rgba) -> String {
    let [r, g, b, _] = to_rgba8(c);
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Parses `#rrggbb` or `#rrggbbaa` (the `#` optional, hex digits of either case).
pub fn parse_hex(s: &str) -> Option<Rgba> {
    let h = s.strip_prefix('#').unwrap_or(s);
    if !(h.len() == 6 || h.len() == 8) || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&h[i..i + 2], 16).ok();
    let a = if h.len() == 8 { byte(6)? } else { 255 };
    Some(rgba8(byte(0)?, byte(2)?, byte(4)?, a))
}

/// The sRGB decoding function (encoded value → linear light), for filtering in linear light.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB encoding function (linear light → encoded value), the inverse of
/// [`srgb_to_linear`].
pub fn linear_to_srgb(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The colour of `#` (highlighted) objects in the preview: `#ff5151` with alpha 128/255,
/// whatever `color()` says (`@2021.01:src/renderer.cc`, `Renderer::Renderer`,
/// `colormap[ColorMode::HIGHLIGHT] = {255, 81, 81, 128}`; the same in every scheme).
pub const HIGHLIGHT: Rgba = rgba8(255, 81, 81, 128);

/// The colour of `%` (background) objects in the preview: `#b4b4b4` with alpha 128/255,
/// each channel replaced by the object's own `color()` where it has one
/// (`@2021.01:src/renderer.cc`, `colormap[ColorMode::BACKGROUND] = {180, 180, 180, 128}`).
pub const BACKGROUND_MODIFIER: Rgba = rgba8(180, 180, 180, 128);

/// A render colour scheme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorScheme {
    /// The name OpenSCAD shows and `--colorscheme` takes.
    pub name: &'static str,
    /// The image background (`background`).
    pub background: Rgba,
    /// Axes (`axes-color`).
    pub axes: Rgba,
    /// Crosshair (`crosshair`).
    pub crosshair: Rgba,
    /// The model's surfaces in the preview (`opencsg-face-front`, "MATERIAL").
    pub face_front: Rgba,
    /// Surfaces contributed by subtracted objects in the preview (`opencsg-face-back`,
    /// "CUTOUT").
    pub face_back: Rgba,
    /// The model in a `--render` image (`cgal-face-front`).
    pub cgal_face_front: Rgba,
    /// Subtracted surfaces in a `--render` image (`cgal-face-back`).
    pub cgal_face_back: Rgba,
    /// 2D objects in a `--render` image (`cgal-face-2d`).
    pub cgal_face_2d: Rgba,
    /// Edges of the model (`cgal-edge-front`).
    pub cgal_edge_front: Rgba,
    /// Edges of subtracted surfaces (`cgal-edge-back`).
    pub cgal_edge_back: Rgba,
    /// Edges of 2D objects (`cgal-edge-2d`).
    pub cgal_edge_2d: Rgba,
    /// `#` objects ([`HIGHLIGHT`]: not part of any scheme).
    pub highlight: Rgba,
    /// `%` objects ([`BACKGROUND_MODIFIER`]: not part of any scheme).
    pub background_modifier: Rgba,
}

/// Builds a scheme from its JSON keys in file order: background, axes-color,
/// opencsg-face-front, opencsg-face-back, cgal-face-front, cgal-face-back, cgal-face-2d,
/// cgal-edge-front, cgal-edge-back, cgal-edge-2d, crosshair.
const fn scheme(name: &'static str, c: [u32; 11]) -> ColorScheme {
    const fn hex(v: u32) -> Rgba {
        rgb8((v >> 16) as u8, (v >> 8) as u8, v as u8)
    }
    ColorScheme {
        name,
        background: hex(c[0]),
        axes: hex(c[1]),
        face_front: hex(c[2]),
        face_back: hex(c[3]),
        cgal_face_front: hex(c[4]),
        cgal_face_back: hex(c[5]),
        cgal_face_2d: hex(c[6]),
        cgal_edge_front: hex(c[7]),
        cgal_edge_back: hex(c[8]),
        cgal_edge_2d: hex(c[9]),
        crosshair: hex(c[10]),
        highlight: HIGHLIGHT,
        background_modifier: BACKGROUND_MODIFIER,
    }
}

impl ColorScheme {
    /// OpenSCAD's default scheme, built in (`@2021.01:src/colormap.cc`).
    pub const CORNFIELD: ColorScheme = scheme(
        "Cornfield",
        [
            0xffffe5, 0x000000, 0xf9d72c, 0x9dcb51, 0xf9d72c, 0x9dcb51, 0x00bf99, 0xffec5e,
            0xabd856, 0xff0000, 0x800000,
        ],
    );
    /// `metallic.json`.
    pub const METALLIC: ColorScheme = scheme(
        "Metallic",
        [
            0xaaaaff, 0x222233, 0xddddff, 0xdd22dd, 0xddddff, 0xdd22dd, 0x00bf99, 0xff0000,
            0xff0000, 0xff0000, 0x800000,
        ],
    );
    /// `sunset.json`.
    pub const SUNSET: ColorScheme = scheme(
        "Sunset",
        [
            0xaa4444, 0x220d0d, 0xffaaaa, 0x882233, 0xffaaaa, 0x882233, 0x00bf99, 0xff0000,
            0xff0000, 0xff0000, 0x800000,
        ],
    );
    /// `starnight.json`.
    pub const STARNIGHT: ColorScheme = scheme(
        "Starnight",
        [
            0x000000, 0xe5e5e5, 0xffffe0, 0x00ffff, 0xffffe0, 0x00ffff, 0x9370db, 0x0000ff,
            0x0000ff, 0xff00ff, 0xf0f0f0,
        ],
    );
    /// `beforedawn.json`.
    pub const BEFORE_DAWN: ColorScheme = scheme(
        "BeforeDawn",
        [
            0x333333, 0xc1c1c1, 0xcccccc, 0x5563dd, 0xcccccc, 0x5563dd, 0x00bf99, 0xff0000,
            0xff0000, 0xff0000, 0xf0f0f0,
        ],
    );
    /// `nature.json`.
    pub const NATURE: ColorScheme = scheme(
        "Nature",
        [
            0xfafafa, 0x323232, 0x16a085, 0xdbf4da, 0x16a085, 0xdbf4da, 0x00bf99, 0xff0000,
            0xff0000, 0xff0000, 0x111111,
        ],
    );
    /// `deepocean.json`.
    pub const DEEP_OCEAN: ColorScheme = scheme(
        "DeepOcean",
        [
            0x333333, 0xc1c1c1, 0xeeeeee, 0x0babc8, 0xeeeeee, 0x0babc8, 0x9370db, 0x0000ff,
            0x0000ff, 0xff00ff, 0xf0f0f0,
        ],
    );
    /// `solarized.json`.
    pub const SOLARIZED: ColorScheme = scheme(
        "Solarized",
        [
            0xfdf6e3, 0x191816, 0xb58800, 0x882233, 0xb58800, 0x882233, 0x6c71c4, 0xb58800,
            0xb58800, 0xb58800, 0x800000,
        ],
    );
    /// `tomorrow.json`.
    pub const TOMORROW: ColorScheme = scheme(
        "Tomorrow",
        [
            0xf8f8f8, 0x181818, 0x4271ae, 0xf5871f, 0x3e999f, 0xeab700, 0x718c00, 0x4d4d4c,
            0x4d4d4c, 0xc82829, 0x8959a8,
        ],
    );
    /// `tomorrow-night.json`.
    pub const TOMORROW_NIGHT: ColorScheme = scheme(
        "Tomorrow Night",
        [
            0x1d1f21, 0xe8e8e8, 0x81a2be, 0xde935f, 0x8abeb7, 0xf0c674, 0xb5bd68, 0xc5c8c6,
            0xc5c8c6, 0xcc6666, 0xb294bb,
        ],
    );
    /// `monotone.json` (hidden in OpenSCAD's GUI; front and back faces alike).
    pub const MONOTONE: ColorScheme = scheme(
        "Monotone",
        [
            0xffffe5, 0x191916, 0xf9d72c, 0xf9d72c, 0xf9d72c, 0xf9d72c, 0x00bf99, 0xff0000,
            0xff0000, 0xff0000, 0x800000,
        ],
    );

    /// Every scheme of OpenSCAD 2021.01, in its `index` order.
    pub const ALL: [ColorScheme; 11] = [
        ColorScheme::CORNFIELD,
        ColorScheme::METALLIC,
        ColorScheme::SUNSET,
        ColorScheme::STARNIGHT,
        ColorScheme::BEFORE_DAWN,
        ColorScheme::NATURE,
        ColorScheme::DEEP_OCEAN,
        ColorScheme::SOLARIZED,
        ColorScheme::TOMORROW,
        ColorScheme::TOMORROW_NIGHT,
        ColorScheme::MONOTONE,
    ];

    /// The scheme called `name`, ignoring case; the file name form (`tomorrow-night`) is
    /// accepted too.
    pub fn by_name(name: &str) -> Option<ColorScheme> {
        let key = |s: &str| -> String {
            s.chars()
                .map(|c| if c == '-' || c == '_' { ' ' } else { c })
                .collect::<String>()
                .to_lowercase()
        };
        let k = key(name.trim());
        ColorScheme::ALL
            .iter()
            .find(|s| key(s.name) == k || key(s.name).replace(' ', "") == k)
            .copied()
    }
}

impl Default for ColorScheme {
    fn default() -> ColorScheme {
        ColorScheme::CORNFIELD
    }
}

/// What a surface is, for choosing its preview colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A surface of a positive (intersected) object of the model ("MATERIAL").
    Material,
    /// A surface contributed by a subtracted object, seen from inside the cut ("CUTOUT").
    Cutout,
    /// Any surface of a `#` subtree, drawn again over the model ("HIGHLIGHT").
    Highlight,
    /// Any surface of a `%` subtree ("BACKGROUND").
    Background,
}

/// The colour `Renderer::setColor(colormode, leaf_colour)` gives a surface before lighting.
/// Material and cutout surfaces take their object's `color()` channel by channel where it
/// has one (a channel that is not `≥ 0`, as OpenSCAD's "no colour" −1, takes the scheme's),
/// else the scheme's face-front or face-back; background surfaces likewise over
/// [`BACKGROUND_MODIFIER`]; highlighted ones are always [`HIGHLIGHT`].
///
/// How 2021.01 draws them (`renderCSGProducts`): the model's products first, then the `%`
/// products, then the `#` products, each alone, blended over what is there
/// ([`over`], depth test `GL_LEQUAL`); a translucent surface draws its back faces
/// first, then its front faces.
pub fn preview_color(scheme: &ColorScheme, role: Role, user: Option<Rgba>) -> Rgba {
    let base = match role {
        Role::Material => scheme.face_front,
        Role::Cutout => scheme.face_back,
        Role::Highlight => return scheme.highlight,
        Role::Background => scheme.background_modifier,
    };
    match user {
        None => base,
        Some(u) => std::array::from_fn(|i| if u[i] >= 0.0 { u[i] } else { base[i] }),
    }
}

/// `GL_LIGHT0`'s direction in eye space, normalised: `(−1, 1, 1) / √3` (`GL_LIGHT1` is its
/// opposite).
pub const LIGHT0: DVec3 = DVec3::new(
    -0.577_350_269_189_625_8,
    0.577_350_269_189_625_8,
    0.577_350_269_189_625_8,
);

/// OpenGL's global ambient light (`GL_LIGHT_MODEL_AMBIENT` default).
pub const AMBIENT: f64 = 0.2;

/// OpenSCAD's lighting of a surface of colour `base` with eye-space unit normal `n_eye`
/// (from [`super::camera::Camera::eye_normal`]): `clamp(c · (0.2 + |n_eye · LIGHT0|))` per
/// colour channel, alpha kept. Which side the normal points to does not matter: one of the
/// two opposite lights always falls on it.
pub fn openscad_look(base: Rgba, n_eye: DVec3) -> Rgba {
    let k = AMBIENT + n_eye.dot(LIGHT0).abs();
    let ch = |c: f64| (c * k).clamp(0.0, 1.0);
    [ch(base[0]), ch(base[1]), ch(base[2]), base[3]]
}

/// The key light of scadbeam's look (`Look::Shaded`), in eye space (towards the light), unit
/// length: `normalize(−1, 1.6, 0.6)`, from the upper left of the picture and a little from
/// the viewer's side, so that shadows fall down and right, in front of what casts them.
pub const KEY_LIGHT: DVec3 = DVec3::new(
    -0.505_076_272_276_105_3,
    0.808_122_035_641_768_7,
    0.303_045_763_365_663_2,
);
/// scadbeam's look: the key light's strength.
pub const KEY_STRENGTH: f64 = 0.72;
/// scadbeam's look: ambient light on a surface facing the viewer; plus [`SKY_STRENGTH`] times
/// how much it faces up (eye space).
pub const AMBIENT_STRENGTH: f64 = 0.32;
/// scadbeam's look: the extra ambient light on surfaces facing up (a sky above).
pub const SKY_STRENGTH: f64 = 0.12;

/// `src` over `dst`, both premultiplied (`[r·a, g·a, b·a, a]`): `src + dst · (1 − src.a)`.
/// Over an opaque `dst` the colour is OpenGL's `glBlendFunc(GL_SRC_ALPHA,
/// GL_ONE_MINUS_SRC_ALPHA)` of the straight colours, as OpenSCAD blends; premultiplied, it also
/// composes over a transparent background (`--transparent`).
pub fn over(src: Rgba, dst: Rgba) -> Rgba {
    let k = 1.0 - src[3];
    std::array::from_fn(|i| src[i] + dst[i] * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_light_is_unit() {
        let k = DVec3::new(-1.0, 1.6, 0.6).normalize();
        assert!((KEY_LIGHT - k).length() < 1e-15);
    }

    #[test]
    fn light0_is_unit() {
        assert!((LIGHT0 - DVec3::new(-1.0, 1.0, 1.0).normalize()).length() < 1e-16);
    }

    #[test]
    fn bytes_round_trip() {
        for b in 0..=255u8 {
            assert_eq!(unit_to_u8(u8_to_unit(b)), b);
            let s = linear_to_srgb(srgb_to_linear(u8_to_unit(b)));
            assert_eq!(unit_to_u8(s), b);
        }
        assert_eq!(unit_to_u8(f64::NAN), 0);
        assert_eq!(unit_to_u8(-3.0), 0);
        assert_eq!(unit_to_u8(7.0), 255);
    }

    #[test]
    fn hex_round_trip() {
        for s in ColorScheme::ALL {
            assert_eq!(parse_hex(&to_hex(s.face_front)), Some(s.face_front));
        }
        assert_eq!(parse_hex("#ff515180"), Some(HIGHLIGHT));
        assert_eq!(parse_hex("#ff51"), None);
        assert_eq!(parse_hex("#gg0000"), None);
        assert_eq!(parse_hex("#ffé000"), None);
    }

    #[test]
    fn cornfield_is_default() {
        assert_eq!(
            ColorScheme::default(),
            ColorScheme::by_name("cornfield").unwrap()
        );
        assert_eq!(to_hex(ColorScheme::CORNFIELD.background), "#ffffe5");
    }
}
