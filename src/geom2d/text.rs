//! `text()`: fonts found as fontconfig finds them, shaped with rustybuzz, outlines from
//! ttf-parser, curves flattened as OpenSCAD 2021.01 flattens them.
//!
//! OpenSCAD 2021.01 (`FreetypeRenderer.cc`, `DrawingCallback.cc`) sets FreeType's char size to
//! 1e5/64 pt at 100 dpi (≈ 2170.14 pixels per em), loads each glyph at that size and divides
//! its outline points (26.6 fixed point) by 1e5; the pen advances by HarfBuzz's advances
//! divided by 1.024e5 (a mismatch of 2.4% that makes 2021.01's glyphs sit tighter than their
//! outlines' scale). Every vertex is `size · (point/1e5 + offset + pen)`. This module repeats
//! that arithmetic from the font's units:
//!
//! * The scale. OpenSCAD's glyphs are loaded hinted: for TrueType fonts whose `head.flags`
//!   bit 3 asks for integer ppem (Liberation has it) FreeType then scales outlines from the
//!   rounded ppem, `x_scale = FT_DivFix(2170·64, upem)` (67.8125 26.6 units per font unit at
//!   upem 2048), else from the requested `FT_DivFix(138889, upem)`. hb_ft's advances are
//!   loaded unhinted and so always use the unrounded 138889/upem (67.8169): Liberation's 'H'
//!   advance of 1479 units is 100301 units of 26.6, 9.795 at size 10. A point in 26.6 is
//!   `FT_MulFix(units, x_scale)` (rounded half away from zero); a TrueType implied on-curve
//!   point is the two scaled off-curve points' sum halved towards zero, as
//!   `FT_Outline_Decompose` computes it.
//! * Hinting is not done. 2021.01 loads the outlines hinted (`FT_LOAD_DEFAULT`); a font whose
//!   instructions move points at 2170 ppem would differ from this by a multiple of 1/64
//!   pixel, 1e-5·size. In every string measured (Liberation 2.00.1 and 2.1 Sans, Serif, Mono,
//!   Bold, Italic, Amiri's Latin) each of 2021.01's vertices is reproduced exactly once both
//!   are truncated to Clipper's 2⁻¹⁶, so hinting moved nothing there. The alignment's
//!   grid-fitted boxes come from the unhinted points too.
//! * Positions are rustybuzz's, in font units, rounded once to 26.6; HarfBuzz rounds each
//!   GPOS value at the font's scale, so chained attachments (Arabic cursive joins, marks)
//!   may land up to ~2.5e-4·size away (Amiri, size 20: 0.005).
//! * Curves: each quadratic or cubic Bézier segment becomes `max(⌊fragments(size)/8⌋ + 1, 2)`
//!   points at `t = k/seg`, `k = 1..=seg` (OpenSCAD's `get_fragments_from_r` with `r = size`).
//! * Alignment (2021.01): `width = Σ advance·spacing`; `right` shifts by −width, `center` by
//!   −width/2. From the glyphs' grid-fitted boxes, `ascent = max(0, yMax)` and
//!   `descent = max(0, −yMin)`; `top` shifts by −ascent, `center` by (descent − ascent)/2,
//!   `bottom` by +descent. Vertical directions use the widest box for the width and the sum of
//!   the vertical advances for the ascent. Other values leave the text where it is, with
//!   2021.01's message.
//! * Fonts: a fontconfig name (`"Family,Other:style=Bold Italic"`, `:bold`, `:italic`,
//!   `:weight=…`, `:slant=…`) is matched first by family (case and spaces ignored, the files
//!   registered with `use <font.ttf>` before the system's), then by style name, slant, weight
//!   and width. A family that is not found falls back silently to Liberation Sans (the alias
//!   OpenSCAD's own `fonts/10-liberation.conf` makes), then DejaVu Sans, then any font.
//!   2021.01 on a fontconfig without that alias (Debian's package) picks DejaVu Sans first.
//!
//!   Other properties (`fontfeatures=+liga`…) are ignored, as 2021.01 ignores them.
//!
//! Vertical text (`ttb`, `btt`) of a font without `vmtx` (Liberation, most fonts) is placed
//! with the vertical metrics FreeType makes up and hb_ft reports (see `freetype_vertical`),
//! which 2021.01's output matches; with `vmtx`, rustybuzz's vertical advances and origins are
//! taken. CFF outlines are scaled like TrueType ones (FreeType's CFF hinter is not
//! reproduced).

use std::path::PathBuf;
use std::sync::OnceLock;

use glam::DVec2;
use ttf_parser::{GlyphId, OutlineBuilder};

use crate::eval::node::TextParams;

/// The font 2021.01 asks fontconfig for when `font` is empty.
pub const DEFAULT_FONT: &str = "Liberation Sans:style=Regular";

/// Families tried, in order, when none of the requested ones exists.
const FALLBACK_FAMILIES: &[&str] = &["Liberation Sans", "DejaVu Sans"];

/// FreeType's 26.6 char size request, 1e5/64 pt at 100 dpi, in 26.6 pixels:
/// `(1e5·100 + 36) / 72` (`FT_REQUEST_WIDTH`).
const SCALED_SIZE_26_6: i64 = (100_000 * 100 + 36) / 72;

/// Outline points (26.6 at OpenSCAD's char size) per model unit of a size-1 text.
const POINT_SCALE: f64 = 1e5;

/// Advances, offsets and boxes (26.6) per model unit of a size-1 text (2021.01: 64·16·100).
const ADVANCE_SCALE: f64 = 1.024e5;

/// The most points a curve segment is cut into (a `$fn` of millions would otherwise ask for
/// more memory than there is; OpenSCAD would take forever).
const MAX_CURVE_POINTS: u32 = 100_000;

/// The fonts a job can use: the files registered with `use <font.ttf>` and the system's.
///
/// The font database is read once, on the first `text()` that needs it, and then kept.
#[derive(Debug, Default)]
pub struct Fonts {
    registered: Vec<PathBuf>,
    /// Whether the system's fonts are looked at too.
    system: bool,
    db: OnceLock<FontDb>,
}

/// The loaded font database and which of its faces came from registered files.
#[derive(Debug)]
struct FontDb {
    db: fontdb::Database,
    registered: Vec<fontdb::ID>,
}

impl Fonts {
    /// The system's fonts and the registered files.
    pub fn new(registered: &[PathBuf]) -> Fonts {
        Fonts {
            registered: registered.to_vec(),
            system: true,
            db: OnceLock::new(),
        }
    }

    /// Only the given font files, not the system's (for reproducible tests; no files: no
    /// font at all).
    pub fn only(files: &[PathBuf]) -> Fonts {
        Fonts {
            system: false,
            ..Fonts::new(files)
        }
    }

    /// The database: the registered files first, then the system's font folders (those
    /// fontdb knows, `$HOME/.fonts` among them) and each folder of `OPENSCAD_FONT_PATH`
    /// (`:`-separated), as 2021.01's `FontCache` adds them.
    fn db(&self) -> &FontDb {
        self.db.get_or_init(|| {
            let mut db = fontdb::Database::new();
            for p in &self.registered {
                // An unreadable or broken file is no font: fontconfig ignores it too.
                let _ = db.load_font_file(p);
            }
            let registered = db.faces().map(|f| f.id).collect();
            if !self.system {
                return FontDb { db, registered };
            }
            db.load_system_fonts();
            if let Some(dirs) = std::env::var_os("OPENSCAD_FONT_PATH") {
                for dir in std::env::split_paths(&dirs) {
                    if !dir.as_os_str().is_empty() {
                        db.load_fonts_dir(dir);
                    }
                }
            }
            FontDb { db, registered }
        })
    }

    /// Whether some font can be used at all.
    pub fn any(&self) -> bool {
        !self.db().db.is_empty()
    }

    /// The font file and face index `font` (a fontconfig name, empty for the default)
    /// resolves to, with its family name, or `None` when there is no font at all.
    pub fn resolve(&self, font: &str) -> Option<(PathBuf, u32, String)> {
        let db = self.db();
        let id = select_face(db, &FontRequest::parse(font))?;
        let (source, index) = db.db.face_source(id)?;
        let path = match source {
            fontdb::Source::File(p) => p,
            fontdb::Source::SharedFile(p, _) => p,
            fontdb::Source::Binary(_) => PathBuf::new(),
        };
        let family = db.db.face(id)?.families.first()?.0.clone();
        Some((path, index, family))
    }
}

/// The outlines of a `text()` and the messages 2021.01 prints while making them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TextOutlines {
    /// Each glyph's closed contours (the last point joins the first), in model units, placed
    /// and aligned, oriented as the font draws them.
    pub outlines: Vec<Vec<DVec2>>,
    /// Messages such as an unknown `halign`, worded as 2021.01 words them.
    pub warnings: Vec<String>,
}

/// The glyph outlines of `p` (in model units, placed and aligned), before their union: each
/// glyph's contours as the font gives them. `Err` with OpenSCAD's message when no font can
/// be used.
pub fn glyph_outlines(p: &TextParams, fonts: &Fonts) -> Result<Vec<Vec<DVec2>>, String> {
    text_outlines(p, fonts).map(|t| t.outlines)
}

/// [`glyph_outlines`] with the messages (unknown `halign` or `valign`).
pub fn text_outlines(p: &TextParams, fonts: &Fonts) -> Result<TextOutlines, String> {
    let mut out = TextOutlines::default();
    let halign = match p.halign.as_str() {
        "left" | "" => HAlign::Left,
        "right" => HAlign::Right,
        "center" => HAlign::Center,
        other => {
            out.warnings.push(format!(
                "Unknown value for the halign parameter (use \"left\", \"right\" or \"center\"): '{other}'"
            ));
            HAlign::Left
        }
    };
    let valign = match p.valign.as_str() {
        "baseline" | "" => VAlign::Baseline,
        "top" => VAlign::Top,
        "center" => VAlign::Center,
        "bottom" => VAlign::Bottom,
        other => {
            out.warnings.push(format!(
                "Unknown value for the valign parameter (use \"baseline\", \"bottom\", \"top\" or \"center\"): '{other}'"
            ));
            VAlign::Baseline
        }
    };
    if p.text.is_empty() || !p.size.is_finite() || !p.spacing.is_finite() {
        return Ok(out);
    }
    let db = fonts.db();
    let Some(id) = select_face(db, &FontRequest::parse(&p.font)) else {
        return Err(format!(
            "Can't get font {}: no font is installed",
            if p.font.is_empty() {
                DEFAULT_FONT
            } else {
                &p.font
            }
        ));
    };
    let seg = (p.frag.for_radius(p.size) / 8 + 1).clamp(2, MAX_CURVE_POINTS);
    let layout = Layout {
        halign,
        valign,
        seg,
    };
    let drawn = db
        .db
        .with_face_data(id, |data, index| draw(data, index, p, &layout))
        .flatten();
    match drawn {
        Some(outlines) => out.outlines = outlines,
        None => {
            return Err(format!(
                "Can't read the font file of '{}'",
                db.db
                    .face(id)
                    .and_then(|f| f.families.first())
                    .map_or("?", |f| f.0.as_str())
            ));
        }
    }
    Ok(out)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum HAlign {
    Left,
    Center,
    Right,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum VAlign {
    Baseline,
    Top,
    Center,
    Bottom,
}

struct Layout {
    halign: HAlign,
    valign: VAlign,
    seg: u32,
}

/// Shapes and draws `p` with the face `index` of the font file `data`; `None` when the file
/// does not parse.
fn draw(data: &[u8], index: u32, p: &TextParams, layout: &Layout) -> Option<Vec<Vec<DVec2>>> {
    let face = rustybuzz::Face::from_slice(data, index)?;
    let scale = Scale::of(&face);

    // 2021.01 (`FreetypeRenderer::Params::detect_properties`) fills an empty or invalid
    // direction and an empty script with what HarfBuzz guesses from the text alone.
    let mut guess = rustybuzz::UnicodeBuffer::new();
    guess.push_str(&p.text);
    guess.guess_segment_properties();
    let mut buf = rustybuzz::UnicodeBuffer::new();
    buf.push_str(&p.text);
    let direction = p
        .direction
        .parse::<rustybuzz::Direction>()
        .unwrap_or(guess.direction());
    buf.set_direction(direction);
    let script = match p.script.parse::<rustybuzz::Script>() {
        Ok(s) if !p.script.is_empty() => s,
        _ => guess.script(),
    };
    buf.set_script(script);
    if let Ok(lang) = p.language.parse::<rustybuzz::Language>() {
        buf.set_language(lang);
    }
    let shaped = rustybuzz::shape(&face, &[], buf);
    let horizontal = matches!(
        direction,
        rustybuzz::Direction::LeftToRight | rustybuzz::Direction::RightToLeft
    );

    let glyphs: Vec<Glyph> = shaped
        .glyph_infos()
        .iter()
        .zip(shaped.glyph_positions())
        .map(|(info, pos)| {
            let mut b = Collector::default();
            let gid = GlyphId(u16::try_from(info.glyph_id).unwrap_or(0));
            face.outline_glyph(gid, &mut b);
            let mut g = Glyph {
                contours: b.finish(&scale),
                x_advance: scale.advance(pos.x_advance),
                y_advance: scale.advance(pos.y_advance),
                x_offset: scale.advance(pos.x_offset),
                y_offset: scale.advance(pos.y_offset),
            };
            if !horizontal && face.tables().vmtx.is_none() {
                freetype_vertical(&face, gid, &scale, &mut g);
            }
            g
        })
        .collect();

    // The alignment, in 26.6 units / 1.024e5 as 2021.01 computes it.
    let (mut width, mut ascend, mut descend) = (0.0f64, 0.0f64, 0.0f64);
    for g in &glyphs {
        let b = g.cbox_gridfit();
        if horizontal {
            width += g.x_advance as f64 * p.spacing;
            ascend = ascend.max((b[3] as f64 / ADVANCE_SCALE).max(0.0));
            descend = descend.max((-b[1] as f64 / ADVANCE_SCALE).max(0.0));
        } else {
            width = width.max((b[2] - b[0]) as f64 / ADVANCE_SCALE);
            ascend += g.y_advance as f64 * p.spacing;
        }
    }
    if horizontal {
        width /= ADVANCE_SCALE;
    } else {
        ascend /= ADVANCE_SCALE;
    }
    let x_offset = match layout.halign {
        HAlign::Left => 0.0,
        HAlign::Right => -width,
        HAlign::Center => -width / 2.0,
    };
    let y_offset = match layout.valign {
        VAlign::Baseline => 0.0,
        VAlign::Top => -ascend,
        VAlign::Center => descend / 2.0 - ascend / 2.0,
        VAlign::Bottom => descend,
    };

    let size = p.size;
    let seg = layout.seg;
    let mut outlines = Vec::new();
    let mut advance = DVec2::ZERO;
    for g in &glyphs {
        let offset = DVec2::new(
            x_offset + g.x_offset as f64 / ADVANCE_SCALE,
            y_offset + g.y_offset as f64 / ADVANCE_SCALE,
        );
        let place = |v: DVec2| size * (v + offset + advance);
        for c in &g.contours {
            let mut pts: Vec<DVec2> = Vec::new();
            let mut pen = c.start;
            let push = |v: DVec2, pts: &mut Vec<DVec2>| {
                let v = place(v);
                if pts.last() != Some(&v) {
                    pts.push(v);
                }
            };
            push(pen.to_f(), &mut pts);
            for s in &c.segs {
                match *s {
                    Seg::Line(to) => {
                        push(to.to_f(), &mut pts);
                        pen = to;
                    }
                    Seg::Quad(c1, to) => {
                        let (p0, p1, p2) = (pen.to_f(), c1.to_f(), to.to_f());
                        for k in 1..=seg {
                            let a = k as f64 * (1.0 / seg as f64);
                            let v = p0 * (1.0 - a).powi(2) + p1 * 2.0 * (1.0 - a) * a + p2 * a * a;
                            push(v, &mut pts);
                        }
                        pen = to;
                    }
                    Seg::Cubic(c1, c2, to) => {
                        let (p0, p1, p2, p3) = (pen.to_f(), c1.to_f(), c2.to_f(), to.to_f());
                        for k in 1..=seg {
                            let a = k as f64 * (1.0 / seg as f64);
                            let v = p0 * (1.0 - a).powi(3)
                                + p1 * 3.0 * (1.0 - a).powi(2) * a
                                + p2 * 3.0 * (1.0 - a) * a.powi(2)
                                + p3 * a.powi(3);
                            push(v, &mut pts);
                        }
                        pen = to;
                    }
                }
            }
            while pts.len() > 1 && pts.first() == pts.last() {
                pts.pop();
            }
            if pts.len() >= 3 && pts.iter().all(|v| v.is_finite()) {
                outlines.push(pts);
            }
        }
        advance += DVec2::new(
            g.x_advance as f64 * p.spacing / ADVANCE_SCALE,
            g.y_advance as f64 * p.spacing / ADVANCE_SCALE,
        );
    }
    Some(outlines)
}

/// The vertical advance and origin hb_ft gives a glyph of a font without `vmtx`: FreeType
/// makes them up (`ttgload.c` `compute_glyph_metrics`): the advance is the OS/2 typographic
/// ascender minus descender (hhea's without OS/2), the glyph's box is centred in it
/// vertically and the origin sits at half the horizontal advance. HarfBuzz then offsets the
/// glyph by minus that origin.
fn freetype_vertical(face: &ttf_parser::Face, gid: GlyphId, s: &Scale, g: &mut Glyph) {
    let advance = match face.tables().os2 {
        Some(os2) => i64::from(os2.typographic_ascender()) - i64::from(os2.typographic_descender()),
        None => i64::from(face.ascender()) - i64::from(face.descender()),
    }
    .abs();
    let bbox = face.glyph_bounding_box(gid);
    let (y_min, y_max) = bbox.map_or((0, 0), |b| {
        (
            Scale::mul_fix(f64::from(b.y_min), s.advance),
            Scale::mul_fix(f64::from(b.y_max), s.advance),
        )
    });
    // FT_DivFix back to font units, then the top bearing in whole units.
    let height = ((y_max - y_min) * 65536 + s.advance / 2) / s.advance.max(1);
    let top = Scale::mul_fix(((advance - height) / 2) as f64, s.advance);
    let hori = Scale::mul_fix(
        f64::from(face.glyph_hor_advance(gid).unwrap_or(0)),
        s.advance,
    );
    g.x_advance = 0;
    g.y_advance = -Scale::mul_fix(advance as f64, s.advance);
    g.x_offset = -(hori / 2);
    g.y_offset = -(y_max + top);
}

/// FreeType's 16.16 scales of the face at OpenSCAD's char size.
struct Scale {
    /// 26.6 units per font unit of the (hinted) outlines, 16.16 fixed point.
    outline: i64,
    /// 26.6 units per font unit of HarfBuzz's (unhinted) advances and offsets.
    advance: i64,
}

impl Scale {
    fn of(face: &ttf_parser::Face) -> Scale {
        let upem = i64::from(face.units_per_em().max(1));
        // head.flags bit 3: "force ppem to integer values". FreeType then loads hinted
        // TrueType glyphs at the rounded ppem (`tt_size_reset`'s hinted metrics: (scaled + 32)
        // >> 6), while the size's public scale, which unhinted loads and so hb_ft's advances
        // use, stays unrounded.
        let integer_ppem = face
            .raw_face()
            .table(ttf_parser::Tag::from_bytes(b"head"))
            .and_then(|h| h.get(16..18))
            .is_some_and(|f| u16::from_be_bytes([f[0], f[1]]) & 8 != 0)
            && face.tables().glyf.is_some();
        let hinted = if integer_ppem {
            ((SCALED_SIZE_26_6 + 32) >> 6) << 6
        } else {
            SCALED_SIZE_26_6
        };
        // FT_DivFix(scaled, upem).
        let div_fix = |a: i64| (a * 65536 + upem / 2) / upem;
        Scale {
            outline: div_fix(hinted),
            advance: div_fix(SCALED_SIZE_26_6),
        }
    }

    /// FT_MulFix(units, scale): 26.6 units, rounded half away from zero.
    fn mul_fix(units: f64, scale: i64) -> i64 {
        let v = units.abs() * scale as f64 / 65536.0 + 0.5;
        let v = if v.is_finite() { v.floor() as i64 } else { 0 };
        if units < 0.0 { -v } else { v }
    }

    /// An outline coordinate in font units, in 26.6 units.
    fn point(&self, units: f64) -> i64 {
        Scale::mul_fix(units, self.outline)
    }

    /// A HarfBuzz position in font units, as hb_ft gives it in 26.6 units.
    fn advance(&self, units: i32) -> i64 {
        Scale::mul_fix(f64::from(units), self.advance)
    }
}

/// A point in 26.6 units at OpenSCAD's char size.
#[derive(Clone, Copy, Debug, PartialEq)]
struct P26 {
    x: i64,
    y: i64,
}

impl P26 {
    fn to_f(self) -> DVec2 {
        DVec2::new(self.x as f64 / POINT_SCALE, self.y as f64 / POINT_SCALE)
    }
}

#[derive(Clone, Copy, Debug)]
enum Seg {
    Line(P26),
    Quad(P26, P26),
    Cubic(P26, P26, P26),
}

#[derive(Debug)]
struct Contour {
    start: P26,
    segs: Vec<Seg>,
}

struct Glyph {
    contours: Vec<Contour>,
    x_advance: i64,
    y_advance: i64,
    x_offset: i64,
    y_offset: i64,
}

impl Glyph {
    /// FT_Glyph_Get_CBox(FT_GLYPH_BBOX_GRIDFIT): the box of every outline point (control
    /// points too), floored and ceiled to whole pixels; zero for an empty glyph.
    fn cbox_gridfit(&self) -> [i64; 4] {
        let mut b: Option<[i64; 4]> = None;
        let mut add = |p: P26| {
            let e = b.get_or_insert([p.x, p.y, p.x, p.y]);
            e[0] = e[0].min(p.x);
            e[1] = e[1].min(p.y);
            e[2] = e[2].max(p.x);
            e[3] = e[3].max(p.y);
        };
        for c in &self.contours {
            add(c.start);
            for s in &c.segs {
                match *s {
                    Seg::Line(a) => add(a),
                    Seg::Quad(a, b) => {
                        add(a);
                        add(b)
                    }
                    Seg::Cubic(a, b, c) => {
                        add(a);
                        add(b);
                        add(c)
                    }
                }
            }
        }
        let [x0, y0, x1, y1] = b.unwrap_or([0; 4]);
        [
            x0.div_euclid(64) * 64,
            y0.div_euclid(64) * 64,
            (x1 + 63).div_euclid(64) * 64,
            (y1 + 63).div_euclid(64) * 64,
        ]
    }
}

/// A segment in font units, as ttf-parser gives it.
#[derive(Clone, Copy, Debug)]
enum RawSeg {
    Line([f32; 2]),
    Quad([f32; 2], [f32; 2]),
    Cubic([f32; 2], [f32; 2], [f32; 2]),
}

impl RawSeg {
    fn end(&self) -> [f32; 2] {
        match *self {
            RawSeg::Line(e) | RawSeg::Quad(_, e) | RawSeg::Cubic(_, _, e) => e,
        }
    }
}

/// Collects a glyph's contours in font units.
#[derive(Default)]
struct Collector {
    contours: Vec<([f32; 2], Vec<RawSeg>)>,
}

impl OutlineBuilder for Collector {
    fn move_to(&mut self, x: f32, y: f32) {
        self.contours.push(([x, y], Vec::new()));
    }

    fn line_to(&mut self, x: f32, y: f32) {
        if let Some(c) = self.contours.last_mut() {
            c.1.push(RawSeg::Line([x, y]));
        }
    }

    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        if let Some(c) = self.contours.last_mut() {
            c.1.push(RawSeg::Quad([x1, y1], [x, y]));
        }
    }

    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        if let Some(c) = self.contours.last_mut() {
            c.1.push(RawSeg::Cubic([x1, y1], [x2, y2], [x, y]));
        }
    }

    fn close(&mut self) {}
}

impl Collector {
    /// The contours in 26.6 units. A point between two quadratic segments that is the middle
    /// of their control points is TrueType's implied on-curve point: FreeType computes it
    /// from the two scaled control points, halving their sum towards zero.
    fn finish(self, s: &Scale) -> Vec<Contour> {
        let sp = |p: [f32; 2]| P26 {
            x: s.point(f64::from(p[0])),
            y: s.point(f64::from(p[1])),
        };
        let mid = |a: [f32; 2], b: [f32; 2]| {
            let (a, b) = (sp(a), sp(b));
            P26 {
                x: (a.x + b.x) / 2,
                y: (a.y + b.y) / 2,
            }
        };
        let implied = |end: [f32; 2], c0: [f32; 2], c1: [f32; 2]| {
            end[0] == (c0[0] + c1[0]) * 0.5 && end[1] == (c0[1] + c1[1]) * 0.5
        };
        let mut out = Vec::with_capacity(self.contours.len());
        for (start, segs) in self.contours {
            if segs.is_empty() {
                continue;
            }
            let n = segs.len();
            // The scaled end of segment i, with the implied-point rule against segment i+1
            // (cyclically: the last segment's end is the start).
            let end_of = |i: usize| -> P26 {
                let e = segs[i].end();
                if let (RawSeg::Quad(c0, _), RawSeg::Quad(c1, _)) = (segs[i], segs[(i + 1) % n])
                    && (i + 1 < n || e == start)
                    && implied(e, c0, c1)
                {
                    return mid(c0, c1);
                }
                sp(e)
            };
            let closes = segs[n - 1].end() == start;
            let first = if closes { end_of(n - 1) } else { sp(start) };
            let mut conv = Vec::with_capacity(n + 1);
            for (i, seg) in segs.iter().enumerate() {
                let e = if i + 1 == n && closes {
                    first
                } else {
                    end_of(i)
                };
                conv.push(match *seg {
                    RawSeg::Line(_) => Seg::Line(e),
                    RawSeg::Quad(c, _) => Seg::Quad(sp(c), e),
                    RawSeg::Cubic(c0, c1, _) => Seg::Cubic(sp(c0), sp(c1), e),
                });
            }
            out.push(Contour {
                start: first,
                segs: conv,
            });
        }
        out
    }
}

/// A parsed fontconfig name.
#[derive(Clone, Debug, Default, PartialEq)]
struct FontRequest {
    families: Vec<String>,
    style: Option<String>,
    weight: Option<u16>,
    /// fontconfig slant: 0 roman, 100 italic, 110 oblique.
    slant: Option<u16>,
    /// fontdb stretch number 1 (ultra-condensed) ..= 9 (ultra-expanded).
    width: Option<u16>,
}

impl FontRequest {
    /// Parses `"Fam1,Fam2:style=Bold:weight=bold:slant=italic:bold:italic"` (fontconfig's
    /// `FcNameParse`; `\` escapes the next character). An empty name is [`DEFAULT_FONT`].
    fn parse(name: &str) -> FontRequest {
        let name = if name.trim().is_empty() {
            DEFAULT_FONT
        } else {
            name
        };
        // Split on unescaped ':'; the first part holds the families (split on ',').
        let mut parts: Vec<String> = vec![String::new()];
        let mut chars = name.chars();
        while let Some(c) = chars.next() {
            match c {
                '\\' => {
                    if let Some(n) = chars.next() {
                        parts.last_mut().unwrap_or(&mut String::new()).push(n);
                    }
                }
                ':' => parts.push(String::new()),
                c => {
                    if let Some(l) = parts.last_mut() {
                        l.push(c)
                    }
                }
            }
        }
        let mut r = FontRequest {
            families: parts[0]
                .split(',')
                .map(|f| f.trim().to_string())
                .filter(|f| !f.is_empty())
                .collect(),
            ..FontRequest::default()
        };
        for prop in &parts[1..] {
            let (key, value) = match prop.split_once('=') {
                Some((k, v)) => (k.trim().to_ascii_lowercase(), v.trim().to_string()),
                None => (String::new(), prop.trim().to_string()),
            };
            match key.as_str() {
                "style" => {
                    let (w, s, wd) = style_words(&value);
                    r.weight = r.weight.or(w);
                    r.slant = r.slant.or(s);
                    r.width = r.width.or(wd);
                    r.style = Some(value);
                }
                "weight" => r.weight = value.parse().ok().or_else(|| style_words(&value).0),
                "slant" => r.slant = value.parse().ok().or_else(|| style_words(&value).1),
                "width" => r.width = style_words(&value).2,
                "family" => r.families.push(value),
                "" => {
                    // A constant (`bold`, `italic`, `condensed`…).
                    let (w, s, wd) = style_words(&value);
                    r.weight = w.or(r.weight);
                    r.slant = s.or(r.slant);
                    r.width = wd.or(r.width);
                }
                _ => {}
            }
        }
        r
    }
}

/// The weight, slant and width a style name or fontconfig constant says (`"Bold Italic"`,
/// `"Condensed Light"`, `"Book"`).
fn style_words(s: &str) -> (Option<u16>, Option<u16>, Option<u16>) {
    let (mut w, mut sl, mut wd) = (None, None, None);
    for word in s.split([' ', '-', '_']).filter(|x| !x.is_empty()) {
        match word.to_ascii_lowercase().as_str() {
            "thin" | "hairline" => w = Some(100),
            "extralight" | "ultralight" => w = Some(200),
            "light" => w = Some(300),
            "regular" | "normal" | "book" | "roman" | "plain" => {
                w = w.or(Some(400));
                sl = sl.or(Some(0));
            }
            "medium" => w = Some(500),
            "semibold" | "demibold" | "demi" => w = Some(600),
            "bold" => w = Some(700),
            "extrabold" | "ultrabold" => w = Some(800),
            "black" | "heavy" => w = Some(900),
            "italic" => sl = Some(100),
            "oblique" => sl = Some(110),
            "ultracondensed" => wd = Some(1),
            "extracondensed" => wd = Some(2),
            "condensed" | "narrow" => wd = Some(3),
            "semicondensed" => wd = Some(4),
            "semiexpanded" => wd = Some(6),
            "expanded" => wd = Some(7),
            "extraexpanded" => wd = Some(8),
            "ultraexpanded" => wd = Some(9),
            _ => {}
        }
    }
    (w, sl, wd)
}

/// A family name as fontconfig compares it: case and spaces ignored.
fn family_key(s: &str) -> String {
    s.chars()
        .filter(|c| !c.is_whitespace())
        .flat_map(char::to_lowercase)
        .collect()
}

/// The face fontconfig would match for `r`: the first requested family that exists (then
/// the fallbacks, then every face), and in it the closest style.
fn select_face(db: &FontDb, r: &FontRequest) -> Option<fontdb::ID> {
    let generic = |f: &str| -> Option<&'static [&'static str]> {
        match family_key(f).as_str() {
            "sans-serif" | "sans" => Some(&["Liberation Sans", "DejaVu Sans"]),
            "serif" => Some(&["Liberation Serif", "DejaVu Serif"]),
            "monospace" | "mono" => Some(&["Liberation Mono", "DejaVu Sans Mono"]),
            _ => None,
        }
    };
    let mut families: Vec<&str> = Vec::new();
    for f in &r.families {
        match generic(f) {
            Some(g) => families.extend_from_slice(g),
            None => families.push(f),
        }
    }
    families.extend_from_slice(FALLBACK_FAMILIES);
    for fam in families {
        let key = family_key(fam);
        let faces: Vec<&fontdb::FaceInfo> = db
            .db
            .faces()
            .filter(|f| f.families.iter().any(|(n, _)| family_key(n) == key))
            .collect();
        if let Some(id) = best_style(db, &faces, r) {
            return Some(id);
        }
    }
    let mut all: Vec<&fontdb::FaceInfo> = db.db.faces().collect();
    // Any font, in a stable order: sans-serif-looking names first, then by name.
    all.sort_by_key(|f| {
        let n = f.families.first().map(|x| x.0.clone()).unwrap_or_default();
        (!n.to_ascii_lowercase().contains("sans"), n)
    });
    if let Some(first) = all.first() {
        let fam = first.families.first().map(|x| family_key(&x.0));
        let same: Vec<&fontdb::FaceInfo> = all
            .iter()
            .copied()
            .filter(|f| f.families.first().map(|x| family_key(&x.0)) == fam)
            .collect();
        return best_style(db, &same, r);
    }
    None
}

/// The face of `faces` closest to the requested style: fontconfig's order of priorities
/// (style name, slant, weight, width), registered files first on ties.
fn best_style(db: &FontDb, faces: &[&fontdb::FaceInfo], r: &FontRequest) -> Option<fontdb::ID> {
    let want_style = r.style.as_deref().map(family_key);
    let weight = r.weight.unwrap_or(400);
    let slant = r.slant.unwrap_or(0);
    let width = r.width.unwrap_or(5);
    faces
        .iter()
        .map(|f| {
            let style_miss = match &want_style {
                Some(want) => !style_names(&db.db, f.id)
                    .iter()
                    .any(|n| family_key(n) == *want),
                None => false,
            };
            let f_slant: u16 = match f.style {
                fontdb::Style::Normal => 0,
                fontdb::Style::Italic => 100,
                fontdb::Style::Oblique => 110,
            };
            let f_width = stretch_number(f.stretch);
            let key = (
                style_miss,
                f_slant.abs_diff(slant),
                f.weight.0.abs_diff(weight),
                f_width.abs_diff(width),
                !db.registered.contains(&f.id),
            );
            (key, f.id)
        })
        .min_by_key(|(k, _)| *k)
        .map(|(_, id)| id)
}

fn stretch_number(s: fontdb::Stretch) -> u16 {
    use fontdb::Stretch::*;
    match s {
        UltraCondensed => 1,
        ExtraCondensed => 2,
        Condensed => 3,
        SemiCondensed => 4,
        Normal => 5,
        SemiExpanded => 6,
        Expanded => 7,
        ExtraExpanded => 8,
        UltraExpanded => 9,
    }
}

/// The subfamily names (`name` IDs 2 and 17) of a face, which fontconfig matches `style=`
/// against.
fn style_names(db: &fontdb::Database, id: fontdb::ID) -> Vec<String> {
    db.with_face_data(id, |data, index| {
        let Ok(face) = ttf_parser::Face::parse(data, index) else {
            return Vec::new();
        };
        face.names()
            .into_iter()
            .filter(|n| {
                n.name_id == ttf_parser::name_id::SUBFAMILY
                    || n.name_id == ttf_parser::name_id::TYPOGRAPHIC_SUBFAMILY
            })
            .filter_map(|n| n.to_string())
            .collect()
    })
    .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_fontconfig_names() {
        let r = FontRequest::parse("Liberation Sans:style=Bold Italic");
        assert_eq!(r.families, vec!["Liberation Sans"]);
        assert_eq!(r.style.as_deref(), Some("Bold Italic"));
        assert_eq!((r.weight, r.slant), (Some(700), Some(100)));
        let r = FontRequest::parse("A\\:B, C:bold:italic");
        assert_eq!(r.families, vec!["A:B", "C"]);
        assert_eq!((r.weight, r.slant, r.style), (Some(700), Some(100), None));
        assert_eq!(FontRequest::parse("").families, vec!["Liberation Sans"]);
    }

    #[test]
    fn scale_is_freetypes() {
        // upem 2048, integer ppem 2170: 67.8125 26.6 units per font unit.
        let s = Scale {
            outline: ((2170 * 64) * 65536 + 1024) / 2048,
            advance: (138889 * 65536 + 1024) / 2048,
        };
        // Liberation 'H' cap 1409 units (1409 · 67.8125 = 95547.8): 9.5548 at size 10, as
        // 2021.01 draws it; stem 168 units (11392.5, rounded away from zero): 1.1393.
        assert_eq!(s.point(1409.0), 95548);
        assert_eq!(s.point(168.0), 11393);
        assert_eq!(s.point(-168.0), -11393);
        // Liberation 'H' advance 1479 units: 2021.01's 'HH' pitch 9.795 at size 10.
        assert_eq!(s.advance(1479), 100301);
    }
}
