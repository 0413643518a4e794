//! SVG files as OpenSCAD 2021.01's `import()` reads them: units, `dpi`, the viewBox, `center`.
//!
//! 2021.01 reads SVG with its own small library (`libsvg`), not a renderer's model of SVG, and
//! models depend on its choices, so this reader follows it rather than a general SVG library:
//! the XML is read with `roxmltree`, and the shapes are made as libsvg makes them:
//! - `rect` (4 corners, or with `rx`/`ry` a path with arcs), `circle` and `ellipse` (40 points),
//!   `line`, `polyline`, `polygon`, `path` (Bézier curves 20 points each, arcs
//!   `int(|Δ|·10/π + 4)` steps), `g`, nested `svg` (no `use`: 2021.01 draws nothing for it);
//! - `transform` of the element and of its ancestors (not of the root `svg`);
//! - fill, `display`, `visibility`, CSS and inherited properties are ignored (every shape is
//!   filled); open paths (ends more than 0.1 apart), lines and polylines are stroked with half
//!   their own `stroke-width` (attribute, else `style`; under 0.01 → 1) before their transform,
//!   with `stroke-linecap` (default square) and `stroke-linejoin` (default miter), through
//!   Clipper at 10⁻⁴ units, as libsvg does with Clipper 1 (here Clipper2: round caps and joins
//!   get other point counts);
//! - the page: `width`/`height` in mm (unitless → 25.4·v/dpi, px → 25.4·v/96, pt, pc, in, cm,
//!   mm; another unit → the viewBox size; missing → 25.4·viewBox/dpi), the viewBox scale with
//!   `preserveAspectRatio` (without a viewBox, 1 user unit = 1 mm), Y flipped about the page
//!   height with the viewBox y offset *added* (2021.01's formula), and `center` moving the
//!   bounding box's centre to the origin.

use std::path::Path;

use glam::{DAffine2, DVec2};

/// What an SVG file gave: per shape, its subpaths (combined even-odd within the shape, and
/// the shapes then unioned non-zero by the caller), in millimetres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgShapes {
    /// Each shape's closed subpaths.
    pub shapes: Vec<Vec<Vec<DVec2>>>,
    /// OpenSCAD's warnings while reading, without the `WARNING: ` prefix.
    pub warnings: Vec<String>,
}

/// Reads the shapes of an SVG file. `Err` with OpenSCAD's message when it cannot be read.
pub fn read_shapes(path: &Path, dpi: f64, center: bool) -> Result<SvgShapes, String> {
    let bytes = std::fs::read(path)
        .map_err(|_| format!("Can't open file '{}'", path.to_string_lossy()))?;
    let text = String::from_utf8_lossy(&bytes);
    parse(&text, dpi, center).ok_or_else(|| {
        format!("Error parsing file '{}'", path.to_string_lossy())
    })
}

/// Reads SVG text; `None` when it is not well-formed XML.
pub fn parse(text: &str, dpi: f64, center: bool) -> Option<SvgShapes> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts).ok()?;
    let root = doc.root_element();
    let mut out = SvgShapes::default();
    let mut warnings = Vec::new();
    let dpi = if dpi < 0.001 {
        warnings.push(format!("Invalid dpi value {dpi}, using default of 72 dpi."));
        72.0
    } else {
        dpi
    };
    let mut raw: Vec<Vec<Vec<DVec2>>> = Vec::new();
    if root.tag_name().name() == "svg" {
        for c in root.children().filter(|c| c.is_element()) {
            walk(c, DAffine2::IDENTITY, &mut raw, 0);
        }
    }
    let page = Page::of(root, dpi);
    let mut shapes: Vec<Vec<Vec<DVec2>>> = raw
        .into_iter()
        .map(|s| {
            s.into_iter()
                .map(|p| p.into_iter().map(|v| page.map(v)).collect())
                .collect()
        })
        .collect();
    if center {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for v in shapes.iter().flatten().flatten() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if lo.x <= hi.x {
            let c = (lo + hi) / 2.0;
            for v in shapes.iter_mut().flatten().flatten() {
                *v -= c;
            }
        }
    }
    for s in &mut shapes {
        for p in s.iter_mut() {
            if p.len() > 1 && p.first() == p.last() {
                p.pop();
            }
        }
        s.retain(|p| !p.is_empty());
    }
    shapes.retain(|s| !s.is_empty());
    out.shapes = shapes;
    out.warnings = warnings;
    Some(out)
}

/// The root element's page: the map from user units to millimetres.
struct Page {
    scale: DVec2,
    viewbox: DVec2,
    /// `cx`, `cy` of 2021.01's `x = sx·(vx − vbx) − cx`, `y = sy·(−vby − vy) + cy`.
    c: DVec2,
}

impl Page {
    fn of(root: roxmltree::Node, dpi: f64) -> Page {
        let vb: Option<[f64; 4]> = root.attribute("viewBox").and_then(|s| {
            let v: Vec<f64> = s
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| t.parse::<f64>().ok())
                .collect::<Option<_>>()?;
            (v.len() == 4).then(|| [v[0], v[1], v[2], v[3]])
        });
        let vb = vb.filter(|v| v[2] > 0.0 && v[3] > 0.0);
        let size = |attr: &str, vbsize: Option<f64>| -> f64 {
            match root.attribute(attr) {
                Some(s) => {
                    let (v, unit) = number_prefix(s);
                    match unit.trim() {
                        "" => 25.4 * v / dpi,
                        "px" => 25.4 * v / 96.0,
                        "pt" => 25.4 * v / 72.0,
                        "pc" => 25.4 * v / 6.0,
                        "in" => 25.4 * v,
                        "cm" => 10.0 * v,
                        "mm" => v,
                        _ => vbsize.unwrap_or(0.0),
                    }
                }
                None => vbsize.map(|v| 25.4 * v / dpi).unwrap_or(0.0),
            }
        };
        let w = size("width", vb.map(|v| v[2]));
        let h = size("height", vb.map(|v| v[3]));
        let Some(vb) = vb else {
            return Page {
                scale: DVec2::ONE,
                viewbox: DVec2::ZERO,
                c: DVec2::new(0.0, h),
            };
        };
        let par = root.attribute("preserveAspectRatio").unwrap_or("");
        let mut words = par.split_whitespace();
        let align = words.next().unwrap_or("xMidYMid");
        let slice = words.next() == Some("slice");
        let (mut sx, mut sy) = (w / vb[2], h / vb[3]);
        let (mut ax, mut ay) = (0.0, 0.0);
        if align != "none" {
            let s = if slice { sx.max(sy) } else { sx.min(sy) };
            sx = s;
            sy = s;
            let (dx, dy) = (w - s * vb[2], h - s * vb[3]);
            if align.contains("xMid") {
                ax = dx / 2.0;
            } else if align.contains("xMax") {
                ax = dx;
            }
            if align.contains("YMid") {
                ay = dy / 2.0;
            } else if align.contains("YMax") {
                ay = dy;
            }
        }
        Page {
            scale: DVec2::new(sx, sy),
            viewbox: DVec2::new(vb[0], vb[1]),
            c: DVec2::new(-ax, h - ay),
        }
    }

    fn map(&self, v: DVec2) -> DVec2 {
        DVec2::new(
            self.scale.x * (v.x - self.viewbox.x) - self.c.x,
            self.scale.y * (-self.viewbox.y - v.y) + self.c.y,
        )
    }
}

/// The longest number at the start of `s` (0 when there is none) and the rest, as libsvg's
/// `parse_double` reads attribute values.
fn number_prefix(s: &str) -> (f64, &str) {
    let s = s.trim_start();
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let digits = |i: &mut usize| {
        let s = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i > s
    };
    let mut any = digits(&mut i);
    if i < b.len() && b[i] == b'.' {
        i += 1;
        any |= digits(&mut i);
    }
    if !any {
        return (0.0, s);
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if digits(&mut j) {
            i = j;
        }
    }
    (s[..i].parse().unwrap_or(0.0), &s[i..])
}

fn attr_num(n: roxmltree::Node, name: &str) -> f64 {
    n.attribute(name).map(|s| number_prefix(s).0).unwrap_or(0.0)
}

/// A style property from the element's own `style` attribute (`name:value;...`).
fn style<'a>(n: roxmltree::Node<'a, '_>, name: &str) -> Option<&'a str> {
    n.attribute("style")?.split(';').find_map(|kv| {
        let mut it = kv.split(':');
        let (k, v) = (it.next()?, it.next()?);
        (it.next().is_none() && k == name).then_some(v)
    })
}

fn property<'a>(n: roxmltree::Node<'a, '_>, name: &str) -> Option<&'a str> {
    n.attribute(name).or_else(|| style(n, name))
}

/// libsvg's `transform` attribute: matrix, translate, scale, rotate, skewX, skewY, applied
/// left to right as in SVG.
fn transform(s: &str) -> DAffine2 {
    let mut m = DAffine2::IDENTITY;
    let mut rest = s;
    while let Some(open) = rest.find('(') {
        let name = rest[..open].trim_matches(|c: char| c.is_whitespace() || c == ',');
        let Some(close) = rest[open..].find(')') else {
            break;
        };
        let args: Vec<f64> = rest[open + 1..open + close]
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| number_prefix(t).0)
            .collect();
        rest = &rest[open + close + 1..];
        let a = |i: usize| args.get(i).copied().unwrap_or(0.0);
        let t = match name {
            "matrix" if args.len() == 6 => DAffine2::from_cols_array(&[a(0), a(1), a(2), a(3), a(4), a(5)]),
            "translate" => DAffine2::from_translation(DVec2::new(a(0), a(1))),
            "scale" => {
                let sy = if args.len() > 1 { a(1) } else { a(0) };
                DAffine2::from_scale(DVec2::new(a(0), sy))
            }
            "rotate" => {
                let r = DAffine2::from_angle(a(0).to_radians());
                if args.len() == 3 {
                    let c = DVec2::new(a(1), a(2));
                    DAffine2::from_translation(c) * r * DAffine2::from_translation(-c)
                } else {
                    r
                }
            }
            "skewX" => DAffine2::from_cols_array(&[1.0, 0.0, a(0).to_radians().tan(), 1.0, 0.0, 0.0]),
            "skewY" => DAffine2::from_cols_array(&[1.0, a(0).to_radians().tan(), 0.0, 1.0, 0.0, 0.0]),
            _ => DAffine2::IDENTITY,
        };
        m *= t;
    }
    m
}

/// Adds the shapes of `n` (and of its children) with the transform `m` of its ancestors.
fn walk(n: roxmltree::Node, m: DAffine2, out: &mut Vec<Vec<Vec<DVec2>>>, depth: usize) {
        if depth > 64 {
            return;
        }
        let name = n.tag_name().name();
        if name == "defs" {
            return;
        }
        let m = m * n.attribute("transform").map(transform).unwrap_or(DAffine2::IDENTITY);
        match name {
            "g" | "svg" | "a" | "switch" => {
                for c in n.children().filter(|c| c.is_element()) {
                    walk(c, m, out, depth + 1);
                }
            }
            // 2021.01's libsvg has no `use` (nothing it references is drawn, checked with
            // `openscad -o x.svg` on the corpus's use-transform.svg).
            "use" => {}
            _ => {
                let paths = shape_paths(n);
                if !paths.is_empty() {
                    out.push(
                        paths
                            .into_iter()
                            .map(|p| p.into_iter().map(|v| m.transform_point2(v)).collect())
                            .collect(),
                    );
                }
            }
        }
}

/// An element's subpaths in its own user units, as libsvg makes them (strokes included).
fn shape_paths(n: roxmltree::Node) -> Vec<Vec<DVec2>> {
    let num = |a: &str| attr_num(n, a);
    match n.tag_name().name() {
        "rect" => {
            let (x, y, w, h) = (num("x"), num("y"), num("width"), num("height"));
            let (mut rx, mut ry) = (num("rx"), num("ry"));
            let (has_rx, has_ry) = (rx.abs() >= 1e-8, ry.abs() >= 1e-8);
            if has_rx || has_ry {
                if !has_rx {
                    rx = ry;
                } else if !has_ry {
                    ry = rx;
                }
                rx = rx.min(w / 2.0);
                ry = ry.min(h / 2.0);
                let f = fmt6;
                let d = format!(
                    "M {},{} H {} A {},{} 0 0,1 {},{} V {} A {},{} 0 0,1 {},{} H {} A {},{} 0 0,1 {},{} V {} A {},{} 0 0,1 {},{} z",
                    f(x + rx), f(y), f(x + w - rx), f(rx), f(ry), f(x + w), f(y + ry),
                    f(y + h - ry), f(rx), f(ry), f(x + w - rx), f(y + h), f(x + rx),
                    f(rx), f(ry), f(x), f(y + h - ry), f(y + ry), f(rx), f(ry), f(x + rx), f(y)
                );
                path_data(&d, &Stroke::of(n))
            } else {
                vec![vec![
                    DVec2::new(x, y),
                    DVec2::new(x + w, y),
                    DVec2::new(x + w, y + h),
                    DVec2::new(x, y + h),
                    DVec2::new(x, y),
                ]]
            }
        }
        "circle" => {
            let r = num("r");
            vec![ellipse(num("cx"), num("cy"), r, r)]
        }
        "ellipse" => vec![ellipse(num("cx"), num("cy"), num("rx"), num("ry"))],
        "line" => {
            let p = vec![DVec2::new(num("x1"), num("y1")), DVec2::new(num("x2"), num("y2"))];
            Stroke::of(n).apply(&p)
        }
        "polyline" => Stroke::of(n).apply(&points(n.attribute("points").unwrap_or(""))),
        "polygon" => {
            let mut p = points(n.attribute("points").unwrap_or(""));
            if let Some(&f) = p.first() {
                p.push(f);
            }
            vec![p]
        }
        "path" => path_data(n.attribute("d").unwrap_or(""), &Stroke::of(n)),
        _ => Vec::new(),
    }
}

/// `boost::format("%1%")` of a double: 6 significant digits, as libsvg writes a rounded
/// rectangle's path.
fn fmt6(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if !(-5..6).contains(&e) {
        let s = format!("{:.5e}", v);
        return s;
    }
    let decimals = (5 - e).max(0) as usize;
    let s = format!("{:.*}", decimals, v);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn points(s: &str) -> Vec<DVec2> {
    let v: Vec<f64> = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| number_prefix(t).0)
        .collect();
    v.chunks_exact(2).map(|c| DVec2::new(c[0], c[1])).collect()
}

/// libsvg's `draw_ellipse`: 40 points, from the top (angle measured from +y towards +x).
fn ellipse(x: f64, y: f64, rx: f64, ry: f64) -> Vec<DVec2> {
    (1..=40)
        .map(|i| {
            let a = i as f64 * (2.0 * std::f64::consts::PI / 40.0);
            DVec2::new(rx * a.sin() + x, ry * a.cos() + y)
        })
        .collect()
}

/// An element's stroke: width, cap, join.
struct Stroke {
    width: f64,
    cap: clipper2::EndType,
    join: clipper2::JoinType,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Hash)]
struct Tenth4;

impl clipper2::PointScaler for Tenth4 {
    const MULTIPLIER: f64 = 10000.0;
}

impl Stroke {
    fn of(n: roxmltree::Node) -> Stroke {
        let width = property(n, "stroke-width").map(|s| number_prefix(s).0).unwrap_or(0.0);
        let width = if width < 0.01 { 1.0 } else { width };
        let cap = match property(n, "stroke-linecap").map(str::trim) {
            Some("butt") => clipper2::EndType::Butt,
            Some("round") => clipper2::EndType::Round,
            _ => clipper2::EndType::Square,
        };
        let join = match property(n, "stroke-linejoin").map(str::trim) {
            Some("round") => clipper2::JoinType::Round,
            Some("bevel") => clipper2::JoinType::Square,
            _ => clipper2::JoinType::Miter,
        };
        Stroke { width, cap, join }
    }

    /// libsvg's `offset_path`: the outline of the stroked open path (points truncated to
    /// 10⁻⁴ units, offset by half the width, miter limit 2).
    fn apply(&self, path: &[DVec2]) -> Vec<Vec<DVec2>> {
        if path.is_empty() || !path.iter().all(|p| p.is_finite()) {
            return Vec::new();
        }
        let line: Vec<(f64, f64)> = path
            .iter()
            .map(|p| ((p.x * 10000.0).trunc() / 10000.0, (p.y * 10000.0).trunc() / 10000.0))
            .collect();
        let paths: clipper2::Paths<Tenth4> = vec![clipper2::Path::<Tenth4>::from(line)].into();
        // The crate scales the miter limit like a coordinate; undo that.
        let out = clipper2::inflate(paths, self.width / 2.0, self.join, self.cap, 2.0 / 10000.0);
        out.iter()
            .map(|p| {
                let mut v: Vec<DVec2> = p.iter().map(|q| DVec2::new(q.x(), q.y())).collect();
                if let Some(&f) = v.first() {
                    v.push(f);
                }
                v
            })
            .collect()
    }
}

/// libsvg's path tokens: numbers, and command letters (and `-`) split off as tokens of their
/// own.
fn tokens(d: &str) -> Vec<&str> {
    const COMMANDS: &str = "-zmlcqahvstZMLCQAHVST";
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in d.char_indices() {
        let sep = c == ' ' || c == ',' || c.is_whitespace();
        let cmd = COMMANDS.contains(c);
        if sep || cmd {
            if let Some(s) = start.take() {
                out.push(&d[s..i]);
            }
            if cmd {
                out.push(&d[i..i + 1]);
            }
        } else if start.is_none() {
            start = Some(i);
        }
    }
    if let Some(s) = start {
        out.push(&d[s..]);
    }
    out
}

fn is_open(p: &[DVec2]) -> bool {
    match (p.first(), p.last()) {
        (Some(a), Some(b)) => a.distance(*b) > 0.1,
        _ => false,
    }
}

/// libsvg's `path::set_attrs`: the subpaths of path data, open ones stroked.
fn path_data(d: &str, stroke: &Stroke) -> Vec<Vec<DVec2>> {
    let mut list: Vec<Vec<DVec2>> = vec![Vec::new()];
    let (mut x, mut y, mut xx) = (0.0f64, 0.0f64, 0.0f64);
    let mut yy: f64;
    let (mut rx, mut ry, mut cx1, mut cy1, mut cx2, mut cy2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut angle, mut large, mut sweep) = (0.0, false, false);
    let (mut last_cubic, mut last_quad) = (false, false);
    let mut cmd = ' ';
    let mut point: i64 = 0;
    let mut negate = false;
    let mut closed = false;
    let mut exp = String::new();
    for v in tokens(d) {
        let mut p = 0.0;
        if v.len() == 1 && "-zmlcqahvstZMLCQAHVST".contains(v) {
            if v == "-" {
                negate = true;
                continue;
            }
            point = -1;
            cmd = v.chars().next().unwrap_or(' ');
        } else {
            if v.ends_with('e') || v.ends_with('E') {
                exp = if negate { format!("-{v}") } else { v.to_string() };
                negate = false;
                continue;
            }
            if exp.is_empty() {
                p = number_prefix(v).0;
                if negate {
                    p = -p;
                }
            } else {
                let s = format!("{exp}{}{v}", if negate { "-" } else { "" });
                p = number_prefix(&s).0;
                exp.clear();
            }
            negate = false;
        }
        let rel = cmd.is_ascii_lowercase();
        let last = list.len() - 1;
        match cmd.to_ascii_lowercase() {
            'a' => match point {
                0 => rx = p.abs(),
                1 => ry = p.abs(),
                2 => angle = p,
                3 => large = p > 0.5,
                4 => sweep = p > 0.5,
                5 => xx = if rel { x + p } else { p },
                6 => {
                    yy = if rel { y + p } else { p };
                    arc_to(&mut list[last], x, y, rx, ry, xx, yy, angle, large, sweep);
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (false, false);
                }
                _ => {}
            },
            'l' => match point {
                0 => xx = if rel { x + p } else { p },
                1 => {
                    yy = if rel { y + p } else { p };
                    list[last].push(DVec2::new(xx, yy));
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (false, false);
                }
                _ => {}
            },
            'c' => match point {
                0 => cx1 = p,
                1 => cy1 = p,
                2 => cx2 = p,
                3 => cy2 = p,
                4 => xx = if rel { x + p } else { p },
                5 => {
                    yy = if rel { y + p } else { p };
                    if rel {
                        (cx1, cy1, cx2, cy2) = (x + cx1, y + cy1, x + cx2, y + cy2);
                    }
                    cubic(&mut list[last], x, y, cx1, cy1, cx2, cy2, xx, yy);
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (true, false);
                }
                _ => {}
            },
            's' => match point {
                0 => {
                    if last_cubic {
                        (cx1, cy1) = (2.0 * x - cx2, 2.0 * y - cy2);
                    } else {
                        (cx1, cy1) = (x, y);
                    }
                    cx2 = p;
                }
                1 => cy2 = p,
                2 => xx = if rel { x + p } else { p },
                3 => {
                    yy = if rel { y + p } else { p };
                    if rel {
                        (cx2, cy2) = (x + cx2, y + cy2);
                    }
                    cubic(&mut list[last], x, y, cx1, cy1, cx2, cy2, xx, yy);
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (true, false);
                }
                _ => {}
            },
            'q' => match point {
                0 => cx1 = p,
                1 => cy1 = p,
                2 => xx = if rel { x + p } else { p },
                3 => {
                    yy = if rel { y + p } else { p };
                    if rel {
                        (cx1, cy1) = (x + cx1, y + cy1);
                    }
                    quad(&mut list[last], x, y, cx1, cy1, xx, yy);
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (false, true);
                }
                _ => {}
            },
            't' => match point {
                0 => {
                    if last_quad {
                        (cx1, cy1) = (2.0 * x - cx1, 2.0 * y - cy1);
                    } else {
                        (cx1, cy1) = (x, y);
                    }
                    xx = if rel { x + p } else { p };
                }
                1 => {
                    yy = if rel { y + p } else { p };
                    quad(&mut list[last], x, y, cx1, cy1, xx, yy);
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (false, true);
                }
                _ => {}
            },
            'm' => match point {
                0 => xx = if rel { x + p } else { p },
                1 => {
                    yy = if rel { y + p } else { p };
                    cmd = if rel { 'l' } else { 'L' };
                    if !list[last].is_empty() {
                        if is_open(&list[last]) {
                            let path = list.pop().unwrap_or_default();
                            list.extend(stroke.apply(&path));
                        }
                        list.push(Vec::new());
                    }
                    let last = list.len() - 1;
                    list[last].push(DVec2::new(xx, yy));
                    (x, y) = (xx, yy);
                    point = -1;
                    (last_cubic, last_quad) = (false, false);
                }
                _ => {}
            },
            'v' if point == 0 => {
                y = if rel { y + p } else { p };
                list[last].push(DVec2::new(x, y));
                point = -1;
                (last_cubic, last_quad) = (false, false);
            }
            'h' if point == 0 => {
                x = if rel { x + p } else { p };
                list[last].push(DVec2::new(x, y));
                point = -1;
                (last_cubic, last_quad) = (false, false);
            }
            'z' => {
                if let Some(&f) = list[last].first() {
                    list[last].push(f);
                    (x, y) = (f.x, f.y);
                }
                list.push(Vec::new());
                closed = true;
                (last_cubic, last_quad) = (false, false);
            }
            _ => {}
        }
        point += 1;
    }
    while list.last().is_some_and(|p| p.is_empty()) {
        list.pop();
    }
    if !closed && list.last().is_some_and(|p| is_open(p)) {
        let path = list.pop().unwrap_or_default();
        list.extend(stroke.apply(&path));
    }
    list
}

/// libsvg's `arc_to` (SVG's implementation notes F.6.5), `int(|Δ|·10/π + 4)` steps.
#[allow(clippy::too_many_arguments)]
fn arc_to(
    path: &mut Vec<DVec2>,
    x1: f64,
    y1: f64,
    mut rx: f64,
    mut ry: f64,
    x2: f64,
    y2: f64,
    angle: f64,
    large: bool,
    sweep: bool,
) {
    use std::f64::consts::PI;
    let (sin_r, cos_r) = (PI * angle / 180.0).sin_cos();
    let (dx, dy) = ((x1 - x2) / 2.0, (y1 - y2) / 2.0);
    let x1_ = cos_r * dx + sin_r * dy;
    let y1_ = -sin_r * dx + cos_r * dy;
    let d = (x1_ * x1_) / (rx * rx) + (y1_ * y1_) / (ry * ry);
    if d > 1.0 {
        rx = (d.sqrt() * rx).abs();
        ry = (d.sqrt() * ry).abs();
    }
    let t1 = (rx * rx * ry * ry - rx * rx * y1_ * y1_ - ry * ry * x1_ * x1_).max(0.0);
    let t2 = rx * rx * y1_ * y1_ + ry * ry * x1_ * x1_;
    let mut t3 = (t1 / t2).sqrt();
    if large == sweep {
        t3 = -t3;
    }
    let cx_ = t3 * rx * y1_ / ry;
    let cy_ = t3 * -ry * x1_ / rx;
    let cx = cos_r * cx_ - sin_r * cy_ + (x1 + x2) / 2.0;
    let cy = sin_r * cx_ + cos_r * cy_ + (y1 + y2) / 2.0;
    let (ux, uy) = ((x1_ - cx_) / rx, (y1_ - cy_) / ry);
    let (vx, vy) = ((-x1_ - cx_) / rx, (-y1_ - cy_) / ry);
    let vector_angle = |ux: f64, uy: f64, vx: f64, vy: f64| {
        let a = vy.atan2(vx) - uy.atan2(ux);
        if a < 0.0 { a + 2.0 * PI } else { a }
    };
    let theta = vector_angle(1.0, 0.0, ux, uy);
    let mut delta = vector_angle(ux, uy, vx, vy);
    if !sweep {
        delta -= 2.0 * PI;
    }
    let steps = delta.abs() * 10.0 / PI + 4.0;
    if !steps.is_finite() {
        return;
    }
    let steps = steps.min(1e6) as i64;
    for a in 0..=steps {
        let phi = theta + delta * a as f64 / steps as f64;
        let xx = cos_r * phi.cos() * rx - sin_r * phi.sin() * ry;
        let yy = sin_r * phi.cos() * rx + cos_r * phi.sin() * ry;
        path.push(DVec2::new(xx + cx, yy + cy));
    }
}

/// A quadratic Bézier curve, 20 points after its start.
fn quad(path: &mut Vec<DVec2>, x: f64, y: f64, cx1: f64, cy1: f64, x2: f64, y2: f64) {
    for i in 1..=20 {
        let a = i as f64 / 20.0;
        let t = 1.0 - a;
        path.push(DVec2::new(
            x * t * t + cx1 * 2.0 * t * a + x2 * a * a,
            y * t * t + cy1 * 2.0 * t * a + y2 * a * a,
        ));
    }
}

/// A cubic Bézier curve, 20 points after its start.
#[allow(clippy::too_many_arguments)]
fn cubic(
    path: &mut Vec<DVec2>,
    x: f64,
    y: f64,
    cx1: f64,
    cy1: f64,
    cx2: f64,
    cy2: f64,
    x2: f64,
    y2: f64,
) {
    for i in 1..=20 {
        let a = i as f64 / 20.0;
        let t = 1.0 - a;
        path.push(DVec2::new(
            x * t * t * t + cx1 * 3.0 * t * t * a + cx2 * 3.0 * t * a * a + x2 * a * a * a,
            y * t * t * t + cy1 * 3.0 * t * t * a + cy2 * 3.0 * t * a * a + y2 * a * a * a,
        ));
    }
}
