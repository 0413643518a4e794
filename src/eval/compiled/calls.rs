//! Calls in compiled code: a call site's callee (a compiled function or module) found from the
//! caller's frame and remembered with its argument plan, the defaults and arguments bound to
//! the callee's slots, and a variable holding a function that would be called instead.

use std::cell::RefCell;
use std::rc::Rc;

use smallvec::SmallVec;

use super::run::{Act, Bail, CRes};
use crate::eval::compile::{CExpr, CFunc, CallSite, Callee, Resolved, VarCheck};
use crate::eval::frame::{DefTable, Frame, find_var};
use crate::eval::interp::Interp;
use crate::eval::limits::MAX_CALL_DEPTH;
use crate::eval::value::Value;
use crate::syntax::ast::*;

/// Each argument's parameter slot, as 2021.01 matches arguments to parameters
/// (`Interp::bind_call`); `None` where the interpreter would warn (an unknown or repeated name,
/// too many positional arguments) or bind a `$` name.
fn plan(f: &CFunc<'_>, args: &[(Option<&Name>, CExpr<'_>)]) -> Option<Rc<[u32]>> {
    let params = f.written;
    let mut keys: SmallVec<[&Name; 8]> = SmallVec::new();
    let mut out = Vec::with_capacity(args.len());
    let mut pos = 0;
    for (name, _) in args {
        let key = match name {
            Some(n) => {
                if n.starts_with('$') || !params.iter().any(|p| p.name.name == **n) {
                    return None;
                }
                if keys.contains(n) {
                    return None;
                }
                *n
            }
            None => {
                let p = params.get(pos)?;
                pos += 1;
                &p.name.name
            }
        };
        if !keys.contains(&key) {
            keys.push(key);
        }
        out.push(f.params.iter().position(|n| *n == key)? as u32);
    }
    Some(out.into())
}

impl<'p> Interp<'p> {
    /// Bails if a variable named like the callee holds a function (which would be called).
    pub(super) fn ccheck(&self, check: &VarCheck<'p>, act: Act<'_, 'p>) -> CRes<()> {
        if self.closures.is_empty() {
            // No function literal was evaluated: no variable holds a function.
            return Ok(());
        }
        let v = match check {
            VarCheck::None => return Ok(()),
            VarCheck::Local(s) => Some(self.cstack[act.base + *s as usize].clone()),
            VarCheck::Free(n, cache) => find_var(n, cache, act.env),
        };
        match v {
            Some(Value::Function(_)) => Err(Bail),
            _ => Ok(()),
        }
    }

    /// A call site's callee, its defining frame and file, and the argument plan.
    pub(super) fn resolve(
        &mut self,
        site: &CallSite<'p>,
        act: Act<'_, 'p>,
    ) -> CRes<Callee<'p, CFunc<'p>>> {
        self.ccheck(&site.check, act)?;
        self.resolve_callee(
            &site.resolved,
            site.name,
            &site.args,
            act,
            Frame::functions,
            Self::compiled_fn,
            |f: &CFunc<'p>| f,
        )
    }

    /// The callee of a call site (a function or a module), from the site's cache while the
    /// caller's frame is the one it was found from, else looked up (without loading a used
    /// library: that would evaluate its assignments), compiled and cached with its argument
    /// plan.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn resolve_callee<D, T>(
        &mut self,
        cell: &RefCell<Option<Resolved<'p, T>>>,
        name: &Name,
        args: &[(Option<&'p Name>, CExpr<'p>)],
        act: Act<'_, 'p>,
        table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, D>,
        compile: impl FnOnce(&mut Self, &'p D) -> Option<Rc<T>>,
        code: impl Fn(&T) -> &CFunc<'p>,
    ) -> CRes<Callee<'p, T>> {
        if let Some(c) = Resolved::get(cell, act.env, |t: &T| code(t).failed.get()) {
            return Ok(c);
        }
        let def = self
            .find_loaded_def(name, act.env, act.file, table)
            .ok()
            .flatten()
            .ok_or(Bail)?;
        let callee = compile(self, def.def).ok_or(Bail)?;
        let env = def.env.upgrade().ok_or(Bail)?;
        let plan = plan(code(&callee), args).ok_or(Bail)?;
        *cell.borrow_mut() = Some(Resolved {
            from: Rc::downgrade(act.env),
            callee: callee.clone(),
            env: def.env.clone(),
            file: def.file,
            plan: plan.clone(),
        });
        Ok((callee, env, def.file, plan))
    }

    /// Every parameter's default into its slot (evaluated in the defining frame, `act` being
    /// the callee's).
    pub(super) fn cdefaults(&mut self, act: Act<'_, 'p>) -> CRes<()> {
        for (slot, d) in act.func.defaults.iter() {
            let v = match d {
                Some(e) => self.ce(e, act)?,
                None => Value::Undef,
            };
            self.cstack[act.base + *slot as usize] = v;
        }
        Ok(())
    }

    /// A call of a user function from compiled code.
    pub(super) fn ccall(&mut self, site: &CallSite<'p>, act: Act<'_, 'p>) -> CRes<Value> {
        let (func, env, file, plan) = self.resolve(site, act)?;
        self.ccall_to(site, act, &func, &env, file, &plan)
    }

    /// A call of `func` (defined in `env`) from `act`: a new set of slots.
    pub(super) fn ccall_to(
        &mut self,
        site: &CallSite<'p>,
        act: Act<'_, 'p>,
        func: &CFunc<'p>,
        env: &Rc<Frame<'p>>,
        file: usize,
        plan: &[u32],
    ) -> CRes<Value> {
        self.cstep(1)?;
        if self.cdepth + 1 > MAX_CALL_DEPTH / 2 {
            return Err(Bail);
        }
        let base = self.cstack.len();
        self.cstack.resize(base + func.nslots, Value::Undef);
        let callee = Act {
            base,
            env,
            file,
            func,
        };
        // The defaults, then the arguments (evaluated in the caller's slots) into the callee's.
        let r = self.cdefaults(callee).and_then(|()| {
            for ((_, a), &slot) in site.args.iter().zip(plan) {
                let v = self.ce(a, act)?;
                self.cstack[base + slot as usize] = v;
            }
            self.cdepth += 1;
            let r = stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || self.cbody(callee, 0));
            self.cdepth -= 1;
            r
        });
        self.cstack.truncate(base);
        r
    }
}
