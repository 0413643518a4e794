//! The primitives (`cube`, `sphere`, `cylinder`, `polyhedron`, `square`, `circle`,
//! `polygon`) and the other leaves (`text`, `import`, `surface`): each call's node with
//! 2021.01's reading of its arguments and warnings.

use std::path::Path;

use super::args::{Bound, get_vec2, get_vec3, int_of, quoted};
use crate::diag::Span;
use crate::eval::builtin_modules::Builtin;
use crate::eval::builtins::Arg;
use crate::eval::interp::Interp;
use crate::eval::node::{
    ImportParams, NodeKind, Params, PolyhedronArgs, SurfaceParams, TextParams, fragments,
    write_number_g,
};
use crate::eval::value::Value;

impl Interp<'_> {
    /// `cube(size, center)`.
    pub(super) fn cube(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        // As 2021.01: a number is every edge; a vector of three is read in order up to
        // the first element that is not a number (what was read stays).
        let mut size = [1.0; 3];
        let sv = b.get("size");
        if !sv.is_undef() {
            let converted = match sv.as_number() {
                Some(s) => {
                    size = [s; 3];
                    true
                }
                None => get_vec3(&sv, &mut size),
            };
            if !converted {
                self.warn(
                    format!(
                        "Unable to convert cube(size={}, ...) parameter to a number or a vec3 of numbers",
                        sv.repr()
                    ),
                    span,
                );
            }
        }
        NodeKind::Cube {
            size,
            center: b.bool_or("center", false),
        }
    }

    /// `sphere(r | d)`.
    pub(super) fn sphere(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let frag = self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        let r = self.radius(&b, "d", "r", span).unwrap_or(1.0);
        NodeKind::Sphere { r, frag }
    }

    /// `cylinder(h, r1, r2, center)` with `r`, `d`, `d1`, `d2`.
    pub(super) fn cylinder(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let frag = self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        let r = self.radius(&b, "d", "r", span);
        let r1 = self.radius(&b, "d1", "r1", span);
        let r2 = self.radius(&b, "d2", "r2", span);
        if r.is_some() && (r1.is_some() || r2.is_some()) {
            self.warn("Cylinder parameters ambiguous", span);
        }
        let mut rr1 = 1.0;
        let mut rr2 = 1.0;
        if let Some(r) = r {
            rr1 = r;
            rr2 = r;
        }
        if let Some(r1) = r1 {
            rr1 = r1;
        }
        if let Some(r2) = r2 {
            rr2 = r2;
        }
        NodeKind::Cylinder {
            h: b.num("h").unwrap_or(1.0),
            r1: rr1,
            r2: rr2,
            center: b.bool_or("center", false),
            frag,
        }
    }

    /// `polyhedron(points, faces, convexity)` (or the deprecated `triangles`).
    pub(super) fn polyhedron(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        let mut faces = b.get("faces");
        if faces.is_undef() {
            let t = b.get("triangles");
            if !t.is_undef() {
                self.deprecated_plain("polyhedron(triangles=[]) will be removed in future releases. Use polyhedron(faces=[]) instead.");
                faces = t;
            }
        }
        NodeKind::Polyhedron(Box::new(PolyhedronArgs {
            points: b.get("points"),
            faces,
            convexity: int_of(b.num("convexity").unwrap_or(0.0)).max(1) as f64,
        }))
    }

    /// `square(size, center)`.
    pub(super) fn square(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        let mut size = [1.0; 2];
        let sv = b.get("size");
        if !sv.is_undef() {
            let converted = match (sv.as_number(), get_vec2(&sv, false)) {
                (Some(s), _) => {
                    size = [s; 2];
                    true
                }
                (None, Some(v)) => {
                    size = v;
                    true
                }
                (None, None) => false,
            };
            if !converted {
                self.warn(
                    format!(
                        "Unable to convert square(size={}, ...) parameter to a number or a vec2 of numbers",
                        sv.repr()
                    ),
                    span,
                );
            }
        }
        out.push_str("size = [");
        write_number_g(&mut out, size[0]);
        out.push_str(", ");
        write_number_g(&mut out, size[1]);
        let center = b.bool_or("center", false);
        out.push_str(&format!("], center = {center}"));
        NodeKind::Other {
            name: "square",
            args: out,
            params: Params::Square { size, center },
        }
    }

    /// `circle(r | d)`.
    pub(super) fn circle(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        let f = self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        let r = self.radius(&b, "d", "r", span).unwrap_or(1.0);
        fragments(&mut out, &f);
        out.push_str(", r = ");
        write_number_g(&mut out, r);
        NodeKind::Other {
            name: "circle",
            args: out,
            params: Params::Circle { r, frag: f },
        }
    }

    /// `polygon(points, paths, convexity)`.
    pub(super) fn polygon(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        self.primitive_fragments(a, span);
        let b = Bound::new(a, positional);
        out.push_str("points = ");
        b.get("points").write_repr(&mut out);
        out.push_str(", paths = ");
        b.get("paths").write_repr(&mut out);
        out.push_str(", convexity = ");
        out.push_str(&int_of(b.num("convexity").unwrap_or(0.0)).max(1).to_string());
        NodeKind::Other {
            name: "polygon",
            args: out,
            params: Params::Polygon(Box::new((b.get("points"), b.get("paths")))),
        }
    }

    /// `text(...)` with its arguments as OpenSCAD prints them.
    pub(super) fn text(&mut self, a: &[Arg], positional: &'static [&'static str]) -> NodeKind {
        let mut out = String::new();
        let b = Bound::new(a, positional);
        let s = |v: Value, d: &str| match v {
            Value::String(s) => s.to_string(),
            _ => d.to_string(),
        };
        out.push_str(&format!("text = \"{}\", size = ", s(b.get("text"), "")));
        write_number_g(&mut out, b.num("size").unwrap_or(10.0));
        out.push_str(", spacing = ");
        write_number_g(&mut out, b.num("spacing").unwrap_or(1.0));
        // HarfBuzz guesses the script from the text: Latin letters give "Latn", digits
        // and symbols alone give none.
        let text = s(b.get("text"), "");
        let script = match b.get("script") {
            Value::String(sc) => Some(sc.to_string()),
            _ if text.chars().any(|c| c.is_ascii_alphabetic()) => Some("Latn".into()),
            _ => None,
        };
        out.push_str(&format!(
            ", font = \"{}\", direction = \"{}\", language = \"{}\", ",
            s(b.get("font"), ""),
            s(b.get("direction"), "ltr"),
            s(b.get("language"), "en"),
        ));
        if let Some(sc) = script {
            out.push_str(&format!("script = \"{sc}\", "));
        }
        out.push_str(&format!(
            "halign = \"{}\", valign = \"{}\", ",
            s(b.get("halign"), "left"),
            s(b.get("valign"), "baseline"),
        ));
        let frag = self.fragments(a);
        fragments(&mut out, &frag);
        let given = |v: Value| match v {
            Value::String(s) => s.to_string(),
            _ => String::new(),
        };
        let params = TextParams {
            text,
            size: b.num("size").unwrap_or(10.0),
            font: given(b.get("font")),
            halign: s(b.get("halign"), "left"),
            valign: s(b.get("valign"), "baseline"),
            spacing: b.num("spacing").unwrap_or(1.0),
            direction: given(b.get("direction")),
            language: s(b.get("language"), "en"),
            script: given(b.get("script")),
            frag,
        };
        NodeKind::Other {
            name: "text",
            args: out,
            params: Params::Text(Box::new(params)),
        }
    }

    /// `import(...)` and its deprecated names (`id`).
    pub(super) fn import(
        &mut self,
        id: Builtin,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        let b = Bound::new(a, positional);
        // `file` and `layer` as strings (any defined value); else the deprecated names.
        let file = self.string_or_deprecated(&b, "file", "filename");
        let layer = self.string_or_deprecated(&b, "layer", "layername");
        let mut convexity = int_of(b.num("convexity").unwrap_or(0.0));
        if convexity <= 0 {
            convexity = 1;
        }
        // (2021.01's warning names linear_extrude here.)
        let origin = self.extrude_origin("linear_extrude", &b, span);
        let mut scale = b.num("scale").unwrap_or(0.0);
        if scale <= 0.0 {
            scale = 1.0;
        }
        let dir = self.lookup_dir(&file, span);
        out.push_str("file = ");
        quoted(&mut out, &self.relative_to_main(&file, &dir));
        out.push_str(", layer = ");
        quoted(&mut out, &layer);
        out.push_str(", origin = [");
        write_number_g(&mut out, origin[0]);
        out.push_str(", ");
        write_number_g(&mut out, origin[1]);
        out.push(']');
        // The type comes from the extension, except for import_stl() and the like.
        let dpi = b.num("dpi").filter(|&d| d >= 0.001).unwrap_or(72.0);
        let svg = id == Builtin::Import
            && Path::new(&file)
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
        if svg {
            out.push_str(&format!(
                ", center = {}, dpi = ",
                b.bool_or("center", false)
            ));
            write_number_g(&mut out, dpi);
        }
        out.push_str(", scale = ");
        write_number_g(&mut out, scale);
        out.push_str(&format!(", convexity = {convexity}, "));
        let frag = self.fragments(a);
        fragments(&mut out, &frag);
        out.push_str(&format!(", timestamp = {}", self.timestamp(&file, &dir)));
        let params = ImportParams {
            path: dir.join(&file),
            name: file.clone(),
            layer,
            origin,
            scale,
            center: svg && b.bool_or("center", false),
            dpi,
            frag,
        };
        NodeKind::Other {
            name: "import",
            args: out,
            params: Params::Import(Box::new(params)),
        }
    }

    /// `surface(file, center, invert)`.
    pub(super) fn surface(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        let b = Bound::new(a, positional);
        let fv = b.get("file");
        let file = if fv.is_undef() {
            String::new()
        } else {
            fv.to_str()
        };
        let dir = self.lookup_dir(&file, span);
        out.push_str("file = ");
        quoted(&mut out, &self.relative_to_main(&file, &dir));
        let (center, invert) = (b.bool_or("center", false), b.bool_or("invert", false));
        out.push_str(&format!(
            ", center = {center}, invert = {invert}, timestamp = {}",
            self.timestamp(&file, &dir)
        ));
        NodeKind::Other {
            name: "surface",
            args: out,
            params: Params::Surface(Box::new(SurfaceParams {
                path: dir.join(&file),
                center,
                invert,
            })),
        }
    }
}
