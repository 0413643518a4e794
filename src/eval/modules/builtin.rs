//! A built-in module call's node: 2021.01's warnings about the argument names, then the node
//! of the module the call's row in the table (`eval::builtin_modules`) names.

use smallvec::SmallVec;

use crate::diag::Span;
use crate::eval::builtin_modules::{Builtin, BuiltinModule};
use crate::eval::builtins::Arg;
use crate::eval::interp::Interp;
use crate::eval::node::{NodeKind, Params};

impl Interp<'_> {
    /// The node of a call of built-in module `m` with arguments `a`, without its children;
    /// `None` for the statements (`children`, `echo`, `assert`, `let`, the loops), which
    /// `Interp::call_module` handles itself.
    pub(crate) fn builtin_module(
        &mut self,
        m: &'static BuiltinModule,
        a: &[Arg],
        span: Span,
    ) -> Option<NodeKind> {
        self.builtin_module_checked(m, a, span, false)
    }

    /// [`Interp::builtin_module`]; `names_checked` when the call's argument names are known
    /// to draw no warning (see `builtin_modules::arguments_warn`).
    pub(crate) fn builtin_module_checked(
        &mut self,
        m: &'static BuiltinModule,
        a: &[Arg],
        span: Span,
        names_checked: bool,
    ) -> Option<NodeKind> {
        let params = m.params;
        let positional: &'static [&'static str] = params.map_or(&[], |(p, _)| p);
        // As 2021.01's `EvalContext::resolveArguments`: one pass over the arguments.
        if let Some((pos, opt)) = params
            && !names_checked
        {
            let mut resolved: SmallVec<[&str; 8]> = SmallVec::new();
            let mut posarg = 0;
            let mut too_many = false;
            for arg in a {
                match &arg.name {
                    Some(n) => {
                        let n = n.as_str();
                        if !n.starts_with('$') && !pos.contains(&n) && !opt.contains(&n) {
                            self.warn(format!("variable {n} not specified as parameter"), span);
                        }
                        if resolved.contains(&n) {
                            self.warn(format!("argument {n} supplied more than once"), span);
                        }
                        resolved.push(n);
                    }
                    None if posarg < pos.len() => {
                        resolved.push(pos[posarg]);
                        posarg += 1;
                    }
                    None => {
                        if !too_many {
                            self.warn("Too many unnamed arguments supplied", span);
                            too_many = true;
                        }
                    }
                }
            }
        }
        Some(match m.id {
            Builtin::Group => NodeKind::Group,
            Builtin::Union => NodeKind::Union,
            Builtin::Difference => NodeKind::Difference,
            Builtin::Intersection => NodeKind::Intersection,
            Builtin::Cube => self.cube(a, positional, span),
            Builtin::Sphere => self.sphere(a, positional, span),
            Builtin::Cylinder => self.cylinder(a, positional, span),
            Builtin::Polyhedron => self.polyhedron(a, positional, span),
            Builtin::Translate => self.translate(a, positional, span),
            Builtin::Rotate => self.rotate(a, positional, span),
            Builtin::Scale => self.scale(a, positional, span),
            Builtin::Mirror => self.mirror(a, positional, span),
            Builtin::Multmatrix => self.multmatrix(a, positional),
            Builtin::Color => self.color(a, positional, span),
            Builtin::Render => self.render(a, positional),
            Builtin::Hull => NodeKind::Other {
                name: "hull",
                args: String::new(),
                params: Params::None,
            },
            Builtin::Minkowski => self.minkowski(a, positional),
            Builtin::Square => self.square(a, positional, span),
            Builtin::Circle => self.circle(a, positional, span),
            Builtin::Polygon => self.polygon(a, positional, span),
            Builtin::LinearExtrude | Builtin::DxfLinearExtrude => {
                self.linear_extrude(a, positional, span)
            }
            Builtin::RotateExtrude | Builtin::DxfRotateExtrude => {
                self.rotate_extrude(a, positional, span)
            }
            Builtin::Projection => self.projection(a, positional),
            Builtin::Offset => self.offset(a, positional),
            Builtin::Resize => self.resize(a, positional),
            Builtin::Text => self.text(a, positional),
            Builtin::Import | Builtin::ImportStl | Builtin::ImportDxf | Builtin::ImportOff => {
                self.import(m.id, a, positional, span)
            }
            Builtin::Surface => self.surface(a, positional, span),
            Builtin::Children
            | Builtin::Echo
            | Builtin::Assert
            | Builtin::Let
            | Builtin::For
            | Builtin::IntersectionFor => return None,
        })
    }
}
