//! The operations on children that are neither CSG nor transforms of a matrix: `render`,
//! `minkowski`, the extrusions (of children, or of a DXF file), `projection`, `offset`,
//! `resize`. Their nodes keep OpenSCAD's printed arguments.

use super::args::{Bound, finite, get_vec2, int_of, unsigned};
use crate::diag::Span;
use crate::eval::builtins::Arg;
use crate::eval::interp::Interp;
use crate::eval::node::{
    LinearExtrudeParams, NodeKind, OffsetJoin, Params, RotateExtrudeParams, fragments,
    write_number_g,
};
use crate::eval::value::Value;

impl Interp<'_> {
    /// `render(convexity)`.
    pub(super) fn render(&mut self, a: &[Arg], positional: &'static [&'static str]) -> NodeKind {
        let b = Bound::new(a, positional);
        let args = format!("convexity = {}", b.num("convexity").map_or(1, int_of));
        NodeKind::Other {
            name: "render",
            args,
            params: Params::None,
        }
    }

    /// `minkowski(convexity)`.
    pub(super) fn minkowski(&mut self, a: &[Arg], positional: &'static [&'static str]) -> NodeKind {
        let b = Bound::new(a, positional);
        let args = format!(
            "convexity = {}",
            unsigned(b.num("convexity").unwrap_or(0.0))
        );
        NodeKind::Other {
            name: "minkowski",
            args,
            params: Params::None,
        }
    }

    /// `linear_extrude(...)` (and `dxf_linear_extrude`), of its children or of a DXF file.
    pub(super) fn linear_extrude(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        let b = Bound::new(a, positional);
        // A string `file` (deprecated) is a DXF to extrude; the children are ignored then.
        let file = match b.get("file") {
            Value::String(f) => {
                self.deprecated_plain(
                    "Support for reading files in linear_extrude will be removed in future releases. Use a child import() instead.",
                );
                f.to_string()
            }
            _ => String::new(),
        };
        // A finite height; without one, a first positional number (it is bound to
        // `file` too).
        let mut height = 100.0;
        let hv = b.get("height");
        if !hv.is_undef() {
            height = finite(&hv).unwrap_or(height);
        } else if let Some(first) = a.first()
            && first.name.is_none()
            && let Some(h) = finite(&first.value)
        {
            height = h;
        }
        let mut convexity = int_of(finite(&b.get("convexity")).unwrap_or(0.0));
        let origin = self.extrude_origin("linear_extrude", &b, span);
        let sv = b.get("scale");
        let mut scale = [1.0, 1.0];
        let mut scale_ok = match finite(&sv) {
            Some(x) => {
                scale = [x, x];
                true
            }
            None => false,
        };
        if let Some(v) = get_vec2(&sv, true) {
            scale = v;
            scale_ok = true;
        }
        // 2021.01 checks the scale only when an origin is given.
        if !b.get("origin").is_undef() && !scale_ok {
            self.warn(
                format!(
                    "linear_extrude(..., scale={}) could not be converted",
                    sv.repr()
                ),
                span,
            );
        }
        let center = b.bool_or("center", false);
        if height <= 0.0 {
            height = 0.0;
        }
        if convexity <= 0 {
            convexity = 1;
        }
        let scale = scale.map(|x| if x < 0.0 { 0.0 } else { x });
        let slices = int_of(finite(&b.get("slices")).unwrap_or(0.0));
        let twist = finite(&b.get("twist")).unwrap_or(0.0);
        let frag = self.fragments(a);
        let mut file_params = None;
        if !file.is_empty() {
            let dir = self.lookup_dir(&file, span);
            file_params = Some(self.file_fields(&mut out, &file, &b, origin, &dir, frag));
            out.push_str(&format!(", timestamp = {}, ", self.timestamp(&file, &dir)));
        }
        out.push_str("height = ");
        write_number_g(&mut out, height);
        out.push_str(&format!(", center = {center}, convexity = {convexity}"));
        if twist != 0.0 {
            out.push_str(", twist = ");
            write_number_g(&mut out, twist);
        }
        if slices > 0 {
            out.push_str(&format!(", slices = {slices}"));
        }
        out.push_str(", scale = [");
        write_number_g(&mut out, scale[0]);
        out.push_str(", ");
        write_number_g(&mut out, scale[1]);
        out.push(']');
        if slices <= 0 {
            out.push_str(", ");
            fragments(&mut out, &frag);
        }
        let params = LinearExtrudeParams {
            height,
            center,
            twist,
            slices: slices.clamp(0, i64::from(u32::MAX)) as u32,
            scale,
            frag,
            file: file_params,
        };
        NodeKind::Other {
            name: "linear_extrude",
            args: out,
            params: Params::LinearExtrude(Box::new(params)),
        }
    }

    /// `rotate_extrude(...)` (and `dxf_rotate_extrude`), of its children or of a DXF file.
    pub(super) fn rotate_extrude(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let mut out = String::new();
        let b = Bound::new(a, positional);
        // Any defined `file` (deprecated) is a DXF to extrude, as its string; an empty
        // one extrudes the children after all.
        let fv = b.get("file");
        let mut file = String::new();
        if !fv.is_undef() {
            self.deprecated_plain(
                "Support for reading files in rotate_extrude will be removed in future releases. Use a child import() instead.",
            );
            file = fv.to_str();
        }
        let mut convexity = int_of(b.num("convexity").unwrap_or(0.0));
        let origin = self.extrude_origin("rotate_extrude", &b, span);
        let mut scale = b.num("scale").unwrap_or(0.0);
        let mut angle = finite(&b.get("angle")).unwrap_or(360.0);
        if convexity <= 0 {
            convexity = 2;
        }
        if scale <= 0.0 {
            scale = 1.0;
        }
        if angle <= -360.0 || angle > 360.0 {
            angle = 360.0;
        }
        let frag = self.fragments(a);
        let mut file_params = None;
        if !file.is_empty() {
            let dir = self.lookup_dir(&file, span);
            let mut p = self.file_fields(&mut out, &file, &b, origin, &dir, frag);
            p.scale = scale;
            file_params = Some(p);
            out.push_str(", scale = ");
            write_number_g(&mut out, scale);
            out.push_str(&format!(", timestamp = {}, ", self.timestamp(&file, &dir)));
        }
        out.push_str("angle = ");
        write_number_g(&mut out, angle);
        out.push_str(&format!(", convexity = {convexity}, "));
        fragments(&mut out, &frag);
        let params = RotateExtrudeParams {
            angle,
            frag,
            file: file_params,
        };
        NodeKind::Other {
            name: "rotate_extrude",
            args: out,
            params: Params::RotateExtrude(Box::new(params)),
        }
    }

    /// `projection(cut)`.
    pub(super) fn projection(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
    ) -> NodeKind {
        let mut out = String::new();
        let b = Bound::new(a, positional);
        out.push_str(&format!("cut = {}, convexity = ", b.bool_or("cut", false)));
        out.push_str(&int_of(b.num("convexity").unwrap_or(0.0)).to_string());
        NodeKind::Other {
            name: "projection",
            args: out,
            params: Params::None,
        }
    }

    /// `offset(r | delta, chamfer)`.
    pub(super) fn offset(&mut self, a: &[Arg], positional: &'static [&'static str]) -> NodeKind {
        let mut out = String::new();
        // As 2021.01: a numeric r wins over a numeric delta; chamfer only if it is true.
        let b = Bound::new(a, positional);
        let (join, amount) = if let Some(r) = b.num("r") {
            out.push_str("r = ");
            write_number_g(&mut out, r);
            (OffsetJoin::Round, r)
        } else if let Some(d) = b.num("delta") {
            out.push_str("delta = ");
            write_number_g(&mut out, d);
            let chamfer = matches!(b.get("chamfer"), Value::Bool(true));
            out.push_str(&format!(", chamfer = {chamfer}"));
            let join = if chamfer {
                OffsetJoin::Chamfer
            } else {
                OffsetJoin::Miter
            };
            (join, d)
        } else {
            out.push_str("r = 1");
            (OffsetJoin::Round, 1.0)
        };
        out.push_str(", ");
        let frag = self.fragments(a);
        fragments(&mut out, &frag);
        NodeKind::Other {
            name: "offset",
            args: out,
            params: Params::Offset { join, amount, frag },
        }
    }

    /// `resize(newsize, auto, convexity)`.
    pub(super) fn resize(&mut self, a: &[Arg], positional: &'static [&'static str]) -> NodeKind {
        let mut out = String::new();
        // As 2021.01: up to three elements of a vector (`toDouble`: 0 if not a number);
        // `auto` a vector of up to three truth values or one boolean for all.
        let b = Bound::new(a, positional);
        let mut size = [0.0; 3];
        if let Some(items) = b.get("newsize").as_vector() {
            for (slot, x) in size.iter_mut().zip(items.iter()) {
                *slot = x.as_number().unwrap_or(0.0);
            }
        }
        let mut auto = [false; 3];
        match b.get("auto") {
            Value::Bool(t) => auto = [t; 3],
            Value::Vector(items) => {
                for (slot, x) in auto.iter_mut().zip(items.iter()) {
                    *slot = x.truthy();
                }
            }
            _ => {}
        }
        out.push_str("newsize = [");
        for (i, x) in size.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            write_number_g(&mut out, *x);
        }
        out.push_str("], auto = [");
        for (i, x) in auto.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            out.push(if *x { '1' } else { '0' });
        }
        out.push_str("], convexity = ");
        out.push_str(&unsigned(b.num("convexity").unwrap_or(0.0)).to_string());
        NodeKind::Other {
            name: "resize",
            args: out,
            params: Params::Resize {
                newsize: size,
                auto,
            },
        }
    }
}
