//! Tests of the built-in functions: values, warnings, the order arguments are read in.

use super::rands::{DEFAULT_SEED, MAX_RANDS, Mt19937, frexp, hash_floating_point};
use super::trig::{
    acos_degrees, asin_degrees, atan_degrees, atan2_degrees, cos_degrees, sin_degrees, tan_degrees,
};
use super::*;
use crate::eval::ops::equal;

fn args(values: &[Value]) -> Vec<Arg> {
    values
        .iter()
        .map(|v| Arg {
            name: None,
            value: v.clone(),
        })
        .collect()
}

fn n(x: f64) -> Value {
    Value::Number(x)
}

/// `name(values...)` printed, with its warnings.
fn run(name: &str, values: &[Value]) -> (String, Vec<String>) {
    let mut w = Vec::new();
    let v = call(name, &args(values), &mut w).map_or("<none>".into(), |v| v.repr());
    (v, w)
}

fn rands(min: f64, max: f64, count: f64, seed: f64) -> String {
    run("rands", &[n(min), n(max), n(count), n(seed)]).0
}

#[test]
fn rands_matches_openscad_sequences() {
    // From `openscad -o x.echo` (2021.01).
    assert_eq!(rands(0.0, 1.0, 2.0, 42.0), "[0.796543, 0.183435]");
    assert_eq!(rands(0.0, 1.0, 3.0, 0.0), "[0.592845, 0.844266, 0.857946]");
    assert_eq!(
        rands(5.0, 10.0, 4.0, 7.0),
        "[6.1367, 6.59486, 9.89111, 7.27792]"
    );
    assert_eq!(
        rands(10.0, 5.0, 4.0, 7.0),
        "[6.1367, 6.59486, 9.89111, 7.27792]"
    );
    assert_eq!(rands(0.0, 1.0, 2.0, 1.5), "[0.7768, 0.0249309]");
    assert_eq!(rands(0.0, 1.0, 2.0, -1.0), "[0.111607, 0.562693]");
    assert_eq!(
        rands(-100.0, 100.0, 3.0, 123456789.0),
        "[98.1298, -97.3691, 44.7731]"
    );
    assert_eq!(rands(0.0, 1.0, 2.0, 1e20), "[0.263902, 0.6545]");
    assert_eq!(rands(0.0, 1.0, 2.0, f64::INFINITY), "[0.0776717, 0.997662]");
    assert_eq!(
        rands(0.0, 1.0, 2.0, f64::NEG_INFINITY),
        "[0.458262, 0.925352]"
    );
    assert_eq!(rands(0.0, 1.0, 2.0, f64::NAN), "[0.592845, 0.844266]");
    assert_eq!(rands(0.0, 1.0, 2.0, 0.1), "[0.855521, 0.678363]");
    assert_eq!(rands(0.0, 1.0, 2.0, -0.1), "[0.00170276, 0.360636]");
    assert_eq!(rands(0.0, 1.0, 2.0, 1e-300), "[0.238691, 0.371707]");
    assert_eq!(rands(0.0, 1.0, -2.0, 42.0), "[0.796543, 0.183435]");
    assert_eq!(rands(0.0, 1.0, 2.5, 42.0), "[0.796543, 0.183435]");
    assert_eq!(rands(0.0, 1.0, 0.0, 42.0), "[]");
    assert_eq!(rands(3.0, 3.0, 2.0, 42.0), "[3, 3]");
}

#[test]
fn rands_without_seed_continues_the_sequence() {
    reset_rands();
    let (fresh, _) = run("rands", &[n(0.0), n(1.0), n(3.0)]);
    assert_eq!(fresh, rands(0.0, 1.0, 3.0, f64::from(DEFAULT_SEED)));
    let both = rands(0.0, 1.0, 2.0, 42.0);
    let first = rands(0.0, 1.0, 1.0, 42.0);
    let (second, _) = run("rands", &[n(0.0), n(1.0), n(1.0)]);
    assert_eq!(
        both,
        format!(
            "[{}, {}]",
            &first[1..first.len() - 1],
            &second[1..second.len() - 1]
        )
    );
}

#[test]
fn rands_infinite_arguments() {
    let (v, w) = run("rands", &[n(0.0), n(f64::INFINITY), n(1.0), n(42.0)]);
    assert_eq!(v, "[7.1597e+307]");
    assert_eq!(w[0], "rands() range max cannot be infinite");
    assert!(w[1].starts_with("resetting to 8988465674311578540726371186585217839903"));
    assert!(w[1].ends_with("2062429184.000000"));
    let (v, w) = run("rands", &[n(0.0), n(1.0), n(f64::INFINITY), n(42.0)]);
    assert_eq!(v, "[0.796543]");
    assert_eq!(
        w,
        [
            "rands() cannot create an infinite number of results",
            "resetting number of results to 1"
        ]
    );
    let mut w = Vec::new();
    let v = call("rands", &args(&[n(0.0), n(1.0), n(1e300)]), &mut w);
    assert_eq!(
        v.as_ref().and_then(Value::as_vector).map(<[Value]>::len),
        Some(MAX_RANDS)
    );
    assert_eq!(
        w,
        ["rands() cannot create 1e+300 results, limited to 10000000"]
    );
}

#[test]
fn seed_hash() {
    assert_eq!(hash_floating_point(0.0), 0);
    assert_eq!(hash_floating_point(42.0), 42);
    assert_eq!(hash_floating_point(-1.0), u32::MAX);
    assert_eq!(hash_floating_point(f64::INFINITY), 314_159);
    // Python: hash(1.5) == 1073741825 (2^30 + 1) with a 31-bit modulus.
    assert_eq!(hash_floating_point(1.5), 1_073_741_825);
    assert_eq!(hash_floating_point(5e-324), hash_floating_point(5e-324));
    assert_eq!(frexp(8.0), (0.5, 4));
    assert_eq!(frexp(-3.0), (-0.75, 2));
    assert_eq!(frexp(5e-324), (0.5, -1073));
}

#[test]
fn mt19937_reference_value() {
    // The C++ standard requires the 10000th output of a default-seeded mt19937.
    let mut m = Mt19937::new(5489);
    let mut last = 0;
    for _ in 0..10000 {
        last = m.next_u32();
    }
    assert_eq!(last, 4_123_659_995);
}

#[test]
fn trig_is_exact_at_special_angles() {
    for (deg, s) in [
        (0.0, 0.0),
        (30.0, 0.5),
        (90.0, 1.0),
        (150.0, 0.5),
        (180.0, 0.0),
    ] {
        assert_eq!(sin_degrees(deg), s, "sin {deg}");
    }
    assert_eq!(sin_degrees(-30.0), -0.5);
    assert_eq!(sin_degrees(750.0), 0.5);
    assert_eq!(cos_degrees(60.0), 0.5);
    assert_eq!(cos_degrees(90.0), 0.0);
    assert_eq!(cos_degrees(120.0), -0.5);
    assert_eq!(cos_degrees(-60.0), 0.5);
    assert_eq!(tan_degrees(45.0), 1.0);
    assert_eq!(tan_degrees(90.0), f64::INFINITY);
    assert_eq!(tan_degrees(-90.0), f64::NEG_INFINITY);
    assert_eq!(tan_degrees(270.0), f64::NEG_INFINITY);
    assert_eq!(tan_degrees(135.0), -1.0);
    assert_eq!(asin_degrees(0.5), 30.0);
    assert_eq!(acos_degrees(0.5), 60.0);
    assert_eq!(atan_degrees(1.0), 45.0);
    assert_eq!(atan2_degrees(1.0, 1.0), 45.0);
    assert_eq!(atan2_degrees(-0.0, -1.0), -180.0);
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
        assert!(sin_degrees(x).is_nan());
        assert!(cos_degrees(x).is_nan());
        assert!(tan_degrees(x).is_nan());
    }
    // 2021.01 overflows `int cycles` here; the result is what it prints.
    assert_eq!(
        crate::eval::value::fmt_number(tan_degrees(1e17)),
        "-4.30594"
    );
}

#[test]
fn argument_counts_and_types() {
    assert_eq!(
        run("abs", &[]),
        (
            "undef".into(),
            vec!["abs() number of parameters does not match".into()]
        )
    );
    assert_eq!(
        run("sqrt", &[Value::string("x")]),
        (
            "undef".into(),
            vec!["sqrt() parameter could not be converted".into()]
        )
    );
    assert_eq!(run("ord", &[]), ("undef".into(), vec![]));
    assert_eq!(run("str", &[]).0, "\"\"");
    assert_eq!(run("nosuch", &[]).0, "<none>");
    assert_eq!(run("parent_module", &[]).0, "<none>");
    assert_eq!(run("version", &[n(1.0)]).0, "[2021, 1, 0]");
    assert_eq!(run("version_num", &[]).0, "2.02101e+7");
}

#[test]
fn named_arguments_are_positional() {
    let mut w = Vec::new();
    let a = vec![Arg {
        name: Some("x".into()),
        value: n(30.0),
    }];
    assert_eq!(
        call("sin", &a, &mut w).map(|v| v.repr()),
        Some("0.5".into())
    );
}

#[test]
fn chr_conversions() {
    assert_eq!(run("chr", &[n(4294967361.0)]).0, "\"A\"");
    assert_eq!(run("chr", &[n(55296.0)]).0, "\"\"");
    assert_eq!(run("chr", &[n(1e300)]).0, "\"\"");
    assert_eq!(run("chr", &[n(f64::NAN)]).0, "\"\"");
    let r = Value::Range(
        crate::eval::value::Range {
            begin: 0.0,
            step: 1.0,
            end: 20000.0,
        }
        .into(),
    );
    assert_eq!(
        run("chr", &[r]),
        (
            "\"\"".into(),
            vec!["Bad range parameter in for statement: too many elements (20001).".into()]
        )
    );
    let r = Value::Range(
        crate::eval::value::Range {
            begin: 65.0,
            step: 0.0,
            end: 70.0,
        }
        .into(),
    );
    assert_eq!(run("chr", &[r]).1.len(), 1);
}

#[test]
fn deep_vectors_are_fast_and_do_not_overflow() {
    let mut v = n(65.0);
    for _ in 0..200_000 {
        v = Value::vector(vec![v]);
    }
    let pair = Value::vector(vec![v.clone(), v.clone()]);
    let mut w = Vec::new();
    assert_eq!(run("chr", std::slice::from_ref(&v)).0, "\"A\"");
    let max = call("max", &args(std::slice::from_ref(&pair)), &mut w);
    assert!(max.is_some_and(|m| equal(&m, &v)));
    assert_eq!(run("search", &[pair.clone(), pair.clone()]).0, "[0, 0]");
    assert!(w.is_empty());
    drop(pair);
    // Value's own drop recurses; take the nest apart from the outside.
    while let Value::Vector(rc) = v {
        v = std::rc::Rc::try_unwrap(rc).map_or(Value::Undef, |mut e| e.pop().unwrap_or_default());
    }
}

/// Records the order in which a built-in reads its arguments and warns.
struct Recorder {
    values: Vec<Value>,
    log: Vec<String>,
}

impl Caller for Recorder {
    fn arg_count(&self) -> usize {
        self.values.len()
    }

    fn arg(&mut self, i: usize) -> Value {
        self.log.push(format!("arg {i}"));
        self.values.get(i).cloned().unwrap_or_default()
    }

    fn warn(&mut self, msg: String) {
        self.log.push(msg);
    }
}

fn reads(name: &str, values: &[Value]) -> Vec<String> {
    let mut r = Recorder {
        values: values.to_vec(),
        log: Vec::new(),
    };
    let _ = call_lazy(name, &mut r);
    r.log
}

#[test]
fn arguments_are_read_as_2021_01_reads_them() {
    let s = Value::string("a");
    assert_eq!(
        reads("abs", &[n(1.0), n(2.0)]),
        ["abs() number of parameters does not match"]
    );
    assert_eq!(reads("sin", &[n(1.0)]), ["arg 0"]);
    assert_eq!(
        reads("pow", &[s.clone(), n(2.0)]),
        ["arg 0", "arg 1", "pow() parameter could not be converted"]
    );
    assert_eq!(
        reads("log", &[s.clone(), n(2.0)]),
        ["arg 0", "log() parameter could not be converted"]
    );
    assert_eq!(
        reads("max", &[n(1.0), s.clone(), n(3.0)]),
        ["arg 0", "arg 1", "max() parameter could not be converted"]
    );
    assert_eq!(
        reads("max", &[s.clone(), n(1.0)]),
        ["arg 0", "max() parameter could not be converted"]
    );
    assert_eq!(
        reads("lookup", &[s.clone(), v(&[])]),
        [
            "arg 0",
            "arg 0",
            "lookup(\"a\", ...) first argument is not a number"
        ]
    );
    let log = reads("rands", &[n(f64::INFINITY), s.clone(), n(1.0)]);
    assert_eq!(log[..2], ["arg 0", "rands() range min cannot be infinite"]);
    assert!(log[2].starts_with("resetting to -8988"));
    assert_eq!(log[3..], ["arg 1"]);
    assert_eq!(reads("version", &[n(1.0)]), Vec::<String>::new());
    assert_eq!(
        reads("ord", &[s.clone(), s.clone()]),
        ["ord() called with 2 arguments, only 1 argument expected"]
    );
    assert_eq!(
        reads("cross", &[n(1.0)]),
        ["Invalid number of parameters for cross()"]
    );
    let big = Value::Range(
        crate::eval::value::Range {
            begin: 0.0,
            step: 1.0,
            end: 1e6,
        }
        .into(),
    );
    assert_eq!(
        reads("chr", &[n(65.0), big, n(66.0)]),
        [
            "arg 0",
            "arg 1",
            "Bad range parameter in for statement: too many elements (1000001).",
            "arg 2"
        ]
    );
    assert_eq!(
        reads("search", &[s.clone(), s, n(0.0), n(0.0)]),
        ["arg 0", "arg 1", "arg 2", "arg 3"]
    );
}

fn v(items: &[Value]) -> Value {
    Value::vector(items.to_vec())
}
