//! What evaluation does around the main file's scope: the built-in frame the program starts
//! in, the warnings OpenSCAD's parser gives about names assigned twice, and the camera
//! variables the main file sets.

use std::rc::Rc;

use super::frame::Frame;
use super::interp::{Interp, Viewport};
use super::load::{MAX_INCLUDE_EXPANSIONS, Program};
use super::value::Value;
use crate::syntax::ast::*;

impl<'p> Interp<'p> {
    /// The outermost frame: the built-in `$` variables and `PI`.
    pub(crate) fn builtin_frame(&self) -> Rc<Frame<'p>> {
        // The address of the interpreter's program stands for the built-in scope's layout.
        let f = Frame::new(None, 0, self.prog as *const Program as usize);
        for (n, v) in [
            ("$fn", Value::Number(0.0)),
            ("$fs", Value::Number(2.0)),
            ("$fa", Value::Number(12.0)),
            ("$t", Value::Number(self.prog.specials.t)),
            ("$preview", Value::Bool(self.prog.specials.preview)),
            (
                "$vpt",
                Value::vector(vec![
                    Value::Number(0.0),
                    Value::Number(0.0),
                    Value::Number(0.0),
                ]),
            ),
            (
                "$vpr",
                Value::vector(vec![
                    Value::Number(0.0),
                    Value::Number(0.0),
                    Value::Number(0.0),
                ]),
            ),
            ("$vpd", Value::Number(500.0)),
            ("$vpf", Value::Number(22.5)),
            ("PI", Value::Number(std::f64::consts::PI)),
        ] {
            f.set(&Name::new(n), v);
        }
        f.seal();
        f
    }

    /// OpenSCAD's warnings when the file sets the camera through `$vpr $vpt $vpd $vpf` (in
    /// that order, as 2021.01's `Camera::updateView` reads them): one for each that cannot be
    /// converted, then, if any could, that viewall and autocenter are off. Returns the usable
    /// ones.
    pub(crate) fn camera_warnings(&mut self, file: &Rc<Frame<'p>>) -> Viewport {
        let mut vp = Viewport::default();
        let mut any = false;
        for (name, vector) in [
            ("$vpr", true),
            ("$vpt", true),
            ("$vpd", false),
            ("$vpf", false),
        ] {
            let Some(v) = file.get_local(name) else {
                continue;
            };
            if v.is_undef() {
                continue;
            }
            let ok = if vector {
                v.as_vector().is_some_and(|items| {
                    (2..=3).contains(&items.len()) && items.iter().all(|x| x.as_number().is_some())
                })
            } else {
                v.as_number().is_some()
            };
            if ok {
                any = true;
                let items = v.as_vector().unwrap_or(&[]);
                let n = |i: usize| items.get(i).and_then(Value::as_number).unwrap_or(0.0);
                match name {
                    "$vpr" => vp.vpr = Some([n(0), n(1), n(2)]),
                    "$vpt" => vp.vpt = Some([n(0), n(1), n(2)]),
                    "$vpd" => vp.vpd = v.as_number(),
                    _ => vp.vpf = v.as_number(),
                }
            } else {
                let what = if vector {
                    "a vec3 or vec2 of numbers"
                } else {
                    "a number"
                };
                self.warn_plain(format!("Unable to convert {name}={} to {what}", v.repr()));
            }
        }
        if any {
            self.warn_plain("Viewall and autocenter disabled in favor of $vp*");
        }
        vp
    }

    /// OpenSCAD's parser warns, in source order, about every name assigned twice in one scope,
    /// includes expanded where they are. Each assignment's file and line replace the name's
    /// earlier ones; 2021.01 words the warning by where both are, and says nothing when the
    /// earlier one is in an included file and the later one in another file:
    /// - both in the main file: `x was assigned on line 1 but was overwritten`;
    /// - both in one included file, or the earlier in the main file: `... on line 1 of "f.scad"
    ///   but was overwritten`;
    /// - none for the same statement again (a file included twice).
    pub(crate) fn overwrite_warnings(&mut self, file: usize) {
        struct Walk {
            /// Files being included (the main file is not on it, as in 2021.01).
            stack: Vec<usize>,
            expanded: usize,
        }
        fn walk(
            it: &mut Interp<'_>,
            w: &mut Walk,
            stmts: &[Stmt],
            file: usize,
            seen: &mut Vec<(Name, usize, usize, u32)>,
        ) {
            for s in stmts {
                match &s.kind {
                    StmtKind::Assign(a) => {
                        let line = it.line(file, s.span);
                        match seen.iter_mut().find(|(n, ..)| *n == a.name.name) {
                            Some(slot) => {
                                let (prev_file, prev_line) = (slot.1, slot.2);
                                let defined = file == 0
                                    && it
                                        .prog
                                        .defines_at
                                        .is_some_and(|at| s.span.start as usize >= at);
                                let msg = if defined {
                                    // A `-D` assignment overrides silently.
                                    None
                                } else if prev_file == file && slot.3 == s.span.start {
                                    // The same statement again (a file included twice).
                                    None
                                } else if prev_file == 0 && file == 0 {
                                    Some(format!(
                                        "{} was assigned on line {prev_line} but was overwritten",
                                        a.name.name
                                    ))
                                } else if prev_file == file || prev_file == 0 {
                                    Some(format!(
                                        "{} was assigned on line {prev_line} of \"{}\" but was overwritten",
                                        a.name.name, it.prog.files[prev_file].display
                                    ))
                                } else {
                                    None
                                };
                                if let Some(msg) = msg {
                                    it.warn(msg, s.span);
                                }
                                *slot = (a.name.name.clone(), file, line, s.span.start);
                            }
                            None => seen.push((a.name.name.clone(), file, line, s.span.start)),
                        }
                    }
                    StmtKind::Block(b) => walk(it, w, b, file, seen),
                    StmtKind::Include(p) => {
                        let Some(&target) = it.prog.resolved.get(&(file, p.path.clone())) else {
                            continue;
                        };
                        w.expanded += 1;
                        if w.stack.contains(&target) || w.expanded > MAX_INCLUDE_EXPANSIONS {
                            continue;
                        }
                        w.stack.push(target);
                        let inc = &it.prog.files[target].ast.stmts;
                        walk(it, w, inc, target, seen);
                        w.stack.pop();
                    }
                    StmtKind::ModuleDef(m) => {
                        walk(it, w, std::slice::from_ref(&m.body), file, &mut Vec::new())
                    }
                    StmtKind::Instance(i) => match &i.kind {
                        InstanceKind::Call { child, .. } => {
                            walk(it, w, std::slice::from_ref(child), file, &mut Vec::new())
                        }
                        InstanceKind::If {
                            then, otherwise, ..
                        } => {
                            walk(it, w, std::slice::from_ref(then), file, &mut Vec::new());
                            if let Some(o) = otherwise {
                                walk(it, w, std::slice::from_ref(o), file, &mut Vec::new());
                            }
                        }
                    },
                    _ => {}
                }
            }
        }
        let stmts = &self.prog.files[file].ast.stmts;
        let mut w = Walk {
            stack: Vec::new(),
            expanded: 0,
        };
        walk(self, &mut w, stmts, file, &mut Vec::new());
    }
}
