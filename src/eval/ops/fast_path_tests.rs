//! The evaluator's fast paths of numbers against the general operators.

use super::*;

/// The evaluator's number fast path gives exactly what the general operator gives.
#[test]
fn fmod_is_rusts_remainder_bit_for_bit() {
    let xs = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        2.0,
        -2.0,
        3.0,
        7.0,
        -7.0,
        10.0,
        0.5,
        -2.5,
        1e15,
        -1e15,
        9e15,
        -9e15,
        1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        9_007_199_254_740_991.0,
    ];
    for &x in &xs {
        for &y in &xs {
            let (a, b) = (fmod(x, y), x % y);
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "fmod({x}, {y}) = {a}, % gives {b}"
            );
        }
    }
}

#[test]
fn binary_numbers_agrees_with_binary() {
    let xs = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        3.0,
        1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    let ops = [
        BinOp::Eq,
        BinOp::Ne,
        BinOp::Lt,
        BinOp::Le,
        BinOp::Gt,
        BinOp::Ge,
        BinOp::Add,
        BinOp::Sub,
        BinOp::Mul,
        BinOp::Div,
        BinOp::Mod,
        BinOp::Pow,
    ];
    for op in ops {
        for &x in &xs {
            for &y in &xs {
                let fast = binary_numbers(op, x, y).expect("a number operator");
                let slow = binary(op, &Value::Number(x), &Value::Number(y)).expect("defined");
                let same = match (&fast, &slow) {
                    (Value::Bool(a), Value::Bool(b)) => a == b,
                    // NaNs all print as `nan`; their sign bits may differ.
                    (Value::Number(a), Value::Number(b)) => {
                        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
                    }
                    _ => false,
                };
                assert!(same, "{x} {op:?} {y}: {fast:?} vs {slow:?}");
            }
        }
    }
    assert!(binary_numbers(BinOp::BitAnd, 1.0, 1.0).is_none());
}
