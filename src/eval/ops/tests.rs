//! Tests of the operators: 2021.01's results and messages.

use super::*;
use crate::eval::value::Closure;
use std::rc::Rc;

fn n(x: f64) -> Value {
    Value::Number(x)
}

fn v(items: &[Value]) -> Value {
    Value::vector(items.to_vec())
}

fn bin(op: BinOp, a: &Value, b: &Value) -> String {
    match binary(op, a, b) {
        Ok(r) => r.repr(),
        Err(m) => format!("ERR {m}"),
    }
}

fn func() -> Value {
    Value::Function(Rc::new(Closure {
        id: 0,
        text: Rc::from("function(x) x"),
    }))
}

#[test]
fn short_circuit_operators_are_not_binary() {
    assert!(binary(BinOp::And, &n(1.0), &n(1.0)).is_err());
    assert!(binary(BinOp::Or, &n(1.0), &n(1.0)).is_err());
}

#[test]
fn bitwise_operators_of_current_openscad() {
    assert_eq!(bin(BinOp::BitOr, &n(5.0), &n(3.0)), "7");
    assert_eq!(bin(BinOp::BitAnd, &n(5.0), &n(3.0)), "1");
    assert_eq!(bin(BinOp::BitOr, &n(5.7), &n(-0.9)), "5");
    assert_eq!(bin(BinOp::Shl, &n(1.0), &n(3.0)), "8");
    assert_eq!(bin(BinOp::Shr, &n(-8.0), &n(1.0)), "-4");
    assert_eq!(bin(BinOp::Shl, &n(1.0), &n(63.0)), "-9.22337e+18");
    assert_eq!(bin(BinOp::Shl, &n(1.0), &n(-1.0)), "ERR negative shift");
    assert_eq!(bin(BinOp::Shr, &n(1.0), &n(64.0)), "ERR shift too large");
    assert_eq!(bin(BinOp::Shl, &n(1.0), &n(f64::NAN)), "ERR negative shift");
    assert_eq!(
        bin(BinOp::BitOr, &Value::string("a"), &n(1.0)),
        "ERR undefined operation (string | number)"
    );
    assert_eq!(
        bin(BinOp::Shr, &v(&[]), &n(1.0)),
        "ERR undefined operation (vector >> number)"
    );
    assert_eq!(
        unary(UnOp::BitNot, &n(5.0)).map(|r| r.repr()),
        Ok("-6".into())
    );
    assert_eq!(
        unary(UnOp::BitNot, &Value::string("a")).err(),
        Some("undefined operation (~string)".into())
    );
    assert_eq!(to_int64(f64::INFINITY), i64::MIN);
    assert_eq!(to_int64(1e300), i64::MIN);
    assert_eq!(to_int64(-2.5), -2);
}

#[test]
fn functions_compare_by_identity() {
    let f = func();
    let g = func();
    assert!(equal(&f, &f.clone()));
    assert!(!equal(&f, &g));
    assert_eq!(bin(BinOp::Ne, &f, &g), "true");
    assert_eq!(
        bin(BinOp::Lt, &f, &f),
        "ERR operation undefined (function < function)"
    );
    assert_eq!(
        bin(BinOp::Add, &f, &n(1.0)),
        "ERR undefined operation (function + number)"
    );
    assert_eq!(
        unary(UnOp::Neg, &f).err(),
        Some("undefined operation (-function)".into())
    );
    assert_eq!(index(&f, &n(0.0)).map(|r| r.repr()), Ok("undef".into()));
    assert!(unary(UnOp::Not, &f).is_ok_and(|r| r.repr() == "false"));
}

#[test]
fn index_and_member_never_warn() {
    let vec = v(&[n(1.0), n(2.0)]);
    for i in [
        n(-1.0),
        n(2.0),
        n(f64::NAN),
        n(f64::INFINITY),
        n(1e300),
        Value::string("x"),
        Value::Undef,
    ] {
        assert_eq!(index(&vec, &i).map(|r| r.repr()), Ok("undef".into()));
        assert_eq!(
            index(&Value::string("ab"), &i).map(|r| r.repr()),
            Ok("undef".into())
        );
    }
    assert_eq!(index(&vec, &n(-0.99)).map(|r| r.repr()), Ok("1".into()));
    assert_eq!(member(&vec, "w").map(|r| r.repr()), Ok("undef".into()));
    assert_eq!(member(&n(1.0), "x").map(|r| r.repr()), Ok("undef".into()));
    let r = Value::Range(
        Range {
            begin: 1.0,
            step: 2.0,
            end: 9.0,
        }
        .into(),
    );
    assert_eq!(member(&r, "end").map(|r| r.repr()), Ok("9".into()));
    assert_eq!(member(&r, "x").map(|r| r.repr()), Ok("undef".into()));
}

#[test]
fn range_lengths() {
    let len = |begin, step, end| range_len(&Range { begin, step, end });
    assert_eq!(len(0.0, 0.1, 0.3), 4);
    assert_eq!(len(0.0, 1.0, 10.0), 11);
    assert_eq!(len(10.0, -1.0, 0.0), 11);
    assert_eq!(len(10.0, 1.0, 0.0), 0);
    assert_eq!(len(0.0, -1.0, 10.0), 0);
    assert_eq!(len(1.0, 0.0, 1.0), 1);
    assert_eq!(len(0.0, 0.0, 1.0), u32::MAX);
    assert_eq!(len(0.0, 1.0, f64::INFINITY), u32::MAX);
    assert_eq!(len(0.0, f64::INFINITY, 1.0), 1);
    assert_eq!(len(f64::NAN, 1.0, 1.0), 0);
    assert_eq!(len(0.0, 1e-300, 1.0), 1);
    assert_eq!(next_toward(1.0, 2.0), 1.0 + f64::EPSILON);
    assert_eq!(next_toward(-1.0, 2.0), -1.0 + f64::EPSILON / 2.0);
    assert_eq!(next_toward(0.0, -1.0), -f64::from_bits(1));
}

#[test]
fn unary_operators() {
    assert_eq!(
        unary(UnOp::Plus, &Value::string("a")).map(|r| r.repr()),
        Ok("\"a\"".into())
    );
    assert_eq!(
        unary(UnOp::Not, &v(&[])).map(|r| r.repr()),
        Ok("true".into())
    );
    assert_eq!(
        unary(UnOp::Neg, &v(&[n(1.0), v(&[n(2.0), Value::string("a")])])).map(|r| r.repr()),
        Ok("[-1, [-2, undef]]".into())
    );
    assert_eq!(
        unary(UnOp::Neg, &Value::Bool(true)).err(),
        Some("undefined operation (-bool)".into())
    );
}

/// Nests `leaf` `depth` levels deep, and takes such nests apart without recursing (a
/// `Value`'s own drop recurses).
struct Nest(Value);

impl Nest {
    fn new(leaf: Value, depth: usize) -> Nest {
        let mut x = leaf;
        for _ in 0..depth {
            x = Value::vector(vec![x]);
        }
        Nest(x)
    }
}

impl Drop for Nest {
    fn drop(&mut self) {
        let mut cur = std::mem::take(&mut self.0);
        while let Value::Vector(rc) = cur {
            cur = Rc::try_unwrap(rc).map_or(Value::Undef, |mut e| e.pop().unwrap_or_default());
        }
    }
}

#[test]
fn deep_vectors_are_linear_and_do_not_overflow() {
    const DEPTH: usize = 100_000;
    let a = Nest::new(n(1.0), DEPTH);
    let b = Nest::new(n(2.0), DEPTH);
    let s = Nest::new(Value::string("s"), DEPTH);
    assert!(equal(&a.0, &a.0.clone()));
    assert!(!equal(&a.0, &b.0));
    assert_eq!(bin(BinOp::Lt, &a.0, &b.0), "true");
    assert_eq!(bin(BinOp::Ge, &a.0, &b.0), "false");
    assert_eq!(bin(BinOp::Le, &a.0, &a.0), "true");
    let err = binary(BinOp::Lt, &a.0, &s.0).err().unwrap_or_default();
    assert!(err.starts_with("undefined operation (number < string)\n\tin vector comparison"));
    assert_eq!(err.matches('\n').count(), DEPTH);
    for r in [
        binary(BinOp::Add, &a.0, &b.0),
        binary(BinOp::Sub, &a.0, &b.0),
        binary(BinOp::Mul, &a.0, &n(2.0)),
        binary(BinOp::Div, &n(2.0), &a.0),
        unary(UnOp::Neg, &a.0),
    ] {
        let r = Nest(r.unwrap_or_default());
        assert!(matches!(r.0, Value::Vector(_)));
    }
}

#[test]
fn no_panics_on_odd_numbers() {
    let odd = [
        n(f64::NAN),
        n(f64::INFINITY),
        n(f64::NEG_INFINITY),
        n(-0.0),
        n(f64::MAX),
        n(f64::MIN_POSITIVE),
        v(&[]),
        v(&[n(f64::NAN), v(&[])]),
        Value::string(""),
        Value::Range(
            Range {
                begin: f64::NAN,
                step: 0.0,
                end: f64::INFINITY,
            }
            .into(),
        ),
        Value::Undef,
        Value::Bool(true),
    ];
    use BinOp::*;
    let ops = [
        Eq, Ne, Lt, Le, Gt, Ge, BitOr, BitAnd, Shl, Shr, Add, Sub, Mul, Div, Mod, Pow,
    ];
    for a in &odd {
        for b in &odd {
            for op in ops {
                let _ = binary(op, a, b);
            }
            let _ = index(a, b);
        }
        for op in [UnOp::Neg, UnOp::Plus, UnOp::Not, UnOp::BitNot] {
            let _ = unary(op, a);
        }
        for m in ["x", "y", "z", "begin", "step", "end"] {
            let _ = member(a, m);
        }
    }
}
