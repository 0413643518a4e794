//! What built-in modules share to read their arguments: the arguments bound to 2021.01's
//! parameter names ([`Bound`]), its conversions of values (`getVec2`, `getVec3`, `int`), the
//! `$fn`/`$fa`/`$fs` a call sees, radii and diameters, and the paths of the files some read.

use std::path::Path;

use smallvec::SmallVec;

use crate::diag::Span;
use crate::eval::builtins::Arg;
use crate::eval::frame::dollar_epoch;
use crate::eval::interp::Interp;
use crate::eval::load::display_name;
use crate::eval::names::name_key;
use crate::eval::node::{Fragments, ImportParams, write_number_g};
use crate::eval::value::Value;

/// Arguments of a built-in module bound to its positional parameter names.
pub(super) struct Bound<'a> {
    /// (key, name, value) of each argument, a later one of a name replacing an earlier one;
    /// the key is the name's length and first bytes (see [`name_key`]).
    named: SmallVec<[(u64, &'a str, &'a Value); 6]>,
}

impl<'a> Bound<'a> {
    /// Binds `args` to the parameters, positional ones to `positional` in order.
    pub(super) fn new(args: &'a [Arg], positional: &[&'static str]) -> Bound<'a> {
        let mut named: SmallVec<[(u64, &'a str, &'a Value); 6]> = SmallVec::new();
        let mut pos = 0;
        for a in args {
            let key: &'a str = match &a.name {
                Some(n) => n.as_str(),
                None => {
                    let Some(p) = positional.get(pos) else {
                        pos += 1;
                        continue;
                    };
                    pos += 1;
                    p
                }
            };
            let k = name_key(key);
            match named.iter_mut().find(|(kk, n, _)| *kk == k && *n == key) {
                Some(slot) => slot.2 = &a.value,
                None => named.push((k, key, &a.value)),
            }
        }
        Bound { named }
    }

    /// The argument bound to `name`, `undef` if none.
    pub(super) fn get(&self, name: &str) -> Value {
        let k = name_key(name);
        self.named
            .iter()
            .find(|(kk, n, _)| *kk == k && (name.len() <= 7 || *n == name))
            .map(|(_, _, v)| (*v).clone())
            .unwrap_or(Value::Undef)
    }

    /// The argument bound to `name` if it is a number.
    pub(super) fn num(&self, name: &str) -> Option<f64> {
        self.get(name).as_number()
    }

    /// The argument bound to `name` if it is a boolean, else `default`.
    pub(super) fn bool_or(&self, name: &str, default: bool) -> bool {
        match self.get(name) {
            Value::Bool(b) => b,
            _ => default,
        }
    }
}

/// 2021.01's `Value::getVec2`: both elements of a two-element vector, if they are numbers
/// (finite ones with `finite`); nothing is read otherwise.
pub(super) fn get_vec2(v: &Value, finite: bool) -> Option<[f64; 2]> {
    let items = v.as_vector().filter(|i| i.len() == 2)?;
    let x = items[0].as_number()?;
    let y = items[1].as_number()?;
    (!finite || (x.is_finite() && y.is_finite())).then_some([x, y])
}

/// 2021.01's `Value::getVec3(x, y, z)`: a three-element vector read in order into `out` up to
/// the first element that is not a number (the elements before it stay written).
pub(super) fn get_vec3(v: &Value, out: &mut [f64; 3]) -> bool {
    let Some(items) = v.as_vector().filter(|i| i.len() == 3) else {
        return false;
    };
    for (slot, item) in out.iter_mut().zip(items.iter()) {
        match item.as_number() {
            Some(x) => *slot = x,
            None => return false,
        }
    }
    true
}

/// 2021.01's `Value::getVec3(x, y, z, default)`: as [`get_vec3`], and a two-element vector sets
/// z to `default` and x, y as [`get_vec2`] does, and counts as converted even if they are not
/// numbers.
pub(super) fn get_vec3_or(v: &Value, out: &mut [f64; 3], default: f64) -> bool {
    if let Some(items) = v.as_vector()
        && items.len() == 2
    {
        if let Some([x, y]) = get_vec2(v, false) {
            out[0] = x;
            out[1] = y;
        }
        out[2] = default;
        return true;
    }
    get_vec3(v, out)
}

/// `static_cast<int>` of a double: truncated, and `INT_MIN` (what x86 gives) for a value that
/// does not fit or is not finite, which every caller treats as "not positive".
pub(super) fn int_of(x: f64) -> i64 {
    if x.is_finite() && x.abs() < 2_147_483_648.0 {
        x as i64
    } else {
        i64::from(i32::MIN)
    }
}

/// [`int_of`] stored in an `unsigned int` (the convexity of `minkowski` and `resize`).
pub(super) fn unsigned(x: f64) -> u32 {
    int_of(x) as i32 as u32
}

/// A finite number (`Value::getFiniteDouble`).
pub(super) fn finite(v: &Value) -> Option<f64> {
    v.as_number().filter(|x| x.is_finite())
}

/// A string as 2021.01's `QuotedString` prints it: in double quotes, with `\t \n \r \" \\`
/// escaped.
pub(super) fn quoted(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '\t' => out.push_str("\\t"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c => out.push(c),
        }
    }
    out.push('"');
}

impl Interp<'_> {
    /// The value of `$name`: a `$` argument of the call, else the dynamic binding.
    pub(super) fn special(&mut self, name: &str, args: &[Arg]) -> Value {
        if let Some(a) = args.iter().rev().find(|a| a.name.as_deref() == Some(name)) {
            return a.value.clone();
        }
        let root = self.stack[0].clone();
        self.lookup_special(name, &root)
    }

    /// `$fn`, `$fa`, `$fs` as a module call sees them: its own `$` arguments, else the dynamic
    /// bindings. Without `$` arguments the dynamic values are reused from the last call unless
    /// a `$` binding changed or a frame with one entered or left the stack since
    /// ([`dollar_epoch`]).
    fn fragment_values(&mut self, args: &[Arg]) -> [Value; 3] {
        let own = args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')));
        let epoch = dollar_epoch();
        if !own
            && let Some((e, v)) = &self.fragments_cache
            && *e == epoch
        {
            return v.clone();
        }
        let v = [
            self.special("$fn", args),
            self.special("$fa", args),
            self.special("$fs", args),
        ];
        if !own {
            self.fragments_cache = Some((epoch, v.clone()));
        }
        v
    }

    /// `$fn`, `$fa`, `$fs` as numbers (their defaults where they are not).
    pub(super) fn fragments(&mut self, args: &[Arg]) -> Fragments {
        let [fn_, fa, fs] = self.fragment_values(args);
        Fragments {
            fn_: fn_.as_number().unwrap_or(0.0),
            fa: fa.as_number().unwrap_or(12.0),
            fs: fs.as_number().unwrap_or(2.0),
        }
    }

    /// `$fn`, `$fa`, `$fs` as a primitive reads them: `$fa` and `$fs` clamped to 0.01, with
    /// 2021.01's warnings.
    pub(super) fn primitive_fragments(&mut self, args: &[Arg], span: Span) -> Fragments {
        const F_MINIMUM: f64 = 0.01;
        // Without `$` arguments and while the dynamic bindings are unchanged, the numbers of
        // the last primitive are this one's (when they needed no clamping, which warns).
        let own = args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')));
        let epoch = dollar_epoch();
        if !own
            && let Some((e, f)) = self.primitive_fragments_cache
            && e == epoch
        {
            return f;
        }
        let [fn_, fa, fs] = self.fragment_values(args);
        let mut f = Fragments {
            fn_: fn_.as_number().unwrap_or(0.0),
            fs: fs.as_number().unwrap_or(0.0),
            fa: fa.as_number().unwrap_or(0.0),
        };
        let mut clamped = false;
        if f.fs < F_MINIMUM {
            self.warn("$fs too small - clamping to 0.010000", span);
            f.fs = F_MINIMUM;
            clamped = true;
        }
        if f.fa < F_MINIMUM {
            self.warn("$fa too small - clamping to 0.010000", span);
            f.fa = F_MINIMUM;
            clamped = true;
        }
        // A clamped value warns at every primitive: not remembered.
        if !own && !clamped {
            self.primitive_fragments_cache = Some((epoch, f));
        }
        f
    }

    /// Argument `name` as a string (any defined value, `""` if none), else the deprecated
    /// `old` one, with 2021.01's deprecation line.
    pub(super) fn string_or_deprecated(&mut self, b: &Bound, name: &str, old: &str) -> String {
        let mut v = b.get(name);
        if v.is_undef() {
            v = b.get(old);
            if !v.is_undef() {
                self.deprecated_plain(&format!("{old}= is deprecated. Please use {name}="));
            }
        }
        if v.is_undef() {
            String::new()
        } else {
            v.to_str()
        }
    }

    /// A radius from `d`/`r` (diameter wins, with OpenSCAD's warning if both are given).
    pub(super) fn radius(&mut self, b: &Bound, d: &str, r: &str, span: Span) -> Option<f64> {
        let dv = b.num(d);
        let rv = b.num(r);
        match (dv, rv) {
            (Some(dv), Some(_)) => {
                self.warn(
                    format!("Ignoring radius variable '{r}' as diameter '{d}' is defined too."),
                    span,
                );
                Some(dv / 2.0)
            }
            (Some(dv), None) => Some(dv / 2.0),
            (None, rv) => rv,
        }
    }

    /// The `origin` of an extrusion as 2021.01 reads it: a vector of two numbers, else [0, 0]
    /// (or what was read of it), with a warning if it is given but not two finite numbers.
    pub(super) fn extrude_origin(&mut self, module: &str, b: &Bound, span: Span) -> [f64; 2] {
        let ov = b.get("origin");
        let origin = get_vec2(&ov, false);
        let ok = origin.is_some_and(|[x, y]| x.is_finite() && y.is_finite());
        if !ov.is_undef() && !ok {
            self.warn(
                format!("{module}(..., origin={}) could not be converted", ov.repr()),
                span,
            );
        }
        origin.unwrap_or([0.0, 0.0])
    }

    /// `file = "F", layer = "L", origin = [x, y]` of an extrusion of a file, printed into `out`,
    /// and the file as the 2D stage reads it (DXF `scale` 1 unless the caller sets it).
    pub(super) fn file_fields(
        &self,
        out: &mut String,
        file: &str,
        b: &Bound,
        origin: [f64; 2],
        dir: &Path,
        frag: Fragments,
    ) -> ImportParams {
        out.push_str("file = ");
        quoted(out, &self.relative_to_main(file, dir));
        out.push_str(", layer = ");
        let layer = b.get("layer");
        let layer = if layer.is_undef() {
            String::new()
        } else {
            layer.to_str()
        };
        quoted(out, &layer);
        out.push_str(", origin = [");
        write_number_g(out, origin[0]);
        out.push_str(", ");
        write_number_g(out, origin[1]);
        out.push(']');
        ImportParams {
            path: dir.join(file),
            name: file.to_string(),
            layer,
            origin,
            scale: 1.0,
            center: false,
            dpi: 72.0,
            frag,
        }
    }

    /// The folder a file named in the code of `span`'s file is read from, as 2021.01's
    /// `lookup_file` finds it: that file's own folder, or, when the file is not there but is in
    /// the main file's folder ("the document root"), the main folder, with a deprecation.
    pub(crate) fn lookup_dir(&mut self, file: &str, span: Span) -> std::path::PathBuf {
        let dir = self.source_dir(span);
        if file.is_empty() || Path::new(file).is_absolute() {
            return dir;
        }
        let main = self.main_dir();
        if !dir.join(file).exists() && main.join(file).exists() {
            self.deprecated_plain(&format!(
                "Imported file ({file}) found in document root instead of relative to the importing module. This behavior is deprecated"
            ));
            return main;
        }
        dir
    }

    /// A path written in the code, found in `dir` ([`Self::lookup_dir`]), as OpenSCAD prints
    /// it: relative to the main file's folder.
    pub(super) fn relative_to_main(&self, file: &str, dir: &Path) -> String {
        if file.is_empty() || Path::new(file).is_absolute() {
            return file.to_string();
        }
        let main = self.main_dir();
        if dir == main {
            return file.to_string();
        }
        display_name(&main, &dir.join(file))
    }

    /// The modification time (seconds) of a file found in `dir` ([`Self::lookup_dir`]), or 0.
    pub(super) fn timestamp(&self, file: &str, dir: &Path) -> u64 {
        if file.is_empty() {
            return 0;
        }
        std::fs::metadata(dir.join(file))
            .ok()
            .filter(|m| m.is_file())
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_secs())
    }
}
