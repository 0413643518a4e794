//! Trigonometry in degrees, exact at multiples of 30 and 45 degrees (2021.01's
//! degree_trig.cc).

/// `M_DEG2RAD` of 2021.01 (π/180 as the literal it writes).
const DEG2RAD: f64 = 0.017_453_292_519_943_295;
/// `M_RAD2DEG` (180/π).
const RAD2DEG: f64 = 57.295_779_513_082_32;
/// sqrt(3/4).
const SQRT3_4: f64 = 0.866_025_403_784_438_6;
/// sqrt(1/3), as 2021.01 writes it (`0.57735026918962573106`, one ulp below the true value).
const SQRT1_3: f64 = 0.577_350_269_189_625_7;
/// sqrt(3).
const SQRT3: f64 = 1.732_050_807_568_877_2;
/// Beyond this the reduction to one revolution loses all precision: the result is NaN.
const TRIG_HUGE_VAL: f64 = (1u64 << 26) as f64 * 360.0 * (1u64 << 26) as f64;

/// Reduces `x` to [0, 360) as `sin_degrees`/`cos_degrees` do; `None` (a NaN result) when |x|
/// is too large for that, or infinite, or NaN.
fn reduce_360(x: f64) -> Option<f64> {
    if (0.0..360.0).contains(&x) {
        Some(x)
    } else if x < TRIG_HUGE_VAL && x > -TRIG_HUGE_VAL {
        Some(x - 360.0 * (x / 360.0).floor())
    } else {
        None
    }
}

/// `sin` of degrees.
pub(crate) fn sin_degrees(x: f64) -> f64 {
    let Some(mut x) = reduce_360(x) else {
        return f64::NAN;
    };
    let oppose = x >= 180.0;
    if oppose {
        x -= 180.0;
    }
    if x > 90.0 {
        x = 180.0 - x;
    }
    let r = if x < 45.0 {
        if x == 30.0 { 0.5 } else { (x * DEG2RAD).sin() }
    } else if x == 45.0 {
        std::f64::consts::FRAC_1_SQRT_2
    } else if x == 60.0 {
        SQRT3_4
    } else {
        ((90.0 - x) * DEG2RAD).cos()
    };
    if oppose { -r } else { r }
}

/// `cos` of degrees.
pub(crate) fn cos_degrees(x: f64) -> f64 {
    let Some(mut x) = reduce_360(x) else {
        return f64::NAN;
    };
    let mut oppose = x >= 180.0;
    if oppose {
        x -= 180.0;
    }
    if x > 90.0 {
        x = 180.0 - x;
        oppose = !oppose;
    }
    let r = if x > 45.0 {
        if x == 60.0 {
            0.5
        } else {
            ((90.0 - x) * DEG2RAD).sin()
        }
    } else if x == 45.0 {
        std::f64::consts::FRAC_1_SQRT_2
    } else if x == 30.0 {
        SQRT3_4
    } else {
        (x * DEG2RAD).cos()
    };
    if oppose { -r } else { r }
}

/// C++'s `int cycles = floor(x)` on x86-64: out of range (and NaN) gives `INT_MIN`.
fn x86_f64_to_i32(x: f64) -> i32 {
    if (-2_147_483_648.0..2_147_483_648.0).contains(&x) {
        x as i32
    } else {
        i32::MIN
    }
}

/// `tan` of degrees (±inf at odd multiples of 90).
pub(super) fn tan_degrees(x: f64) -> f64 {
    let cycles = x86_f64_to_i32((x / 180.0).floor());
    let mut x = x;
    if !(0.0..180.0).contains(&x) {
        if !(x < TRIG_HUGE_VAL && x > -TRIG_HUGE_VAL) {
            return f64::NAN;
        }
        x -= 180.0 * f64::from(cycles);
    }
    let oppose = x > 90.0;
    if oppose {
        x = 180.0 - x;
    }
    let even = cycles % 2 == 0;
    let r = if x == 0.0 {
        if even { 0.0 } else { -0.0 }
    } else if x == 30.0 {
        SQRT1_3
    } else if x == 45.0 {
        1.0
    } else if x == 60.0 {
        SQRT3
    } else if x == 90.0 {
        if even {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    } else {
        (x * DEG2RAD).tan()
    };
    if oppose { -r } else { r }
}

/// `asin` in degrees, a whole number when that is exact.
pub(super) fn asin_degrees(x: f64) -> f64 {
    let degs = x.asin() * RAD2DEG;
    let whole = degs.round();
    if sin_degrees(whole) == x { whole } else { degs }
}

/// `acos` in degrees, a whole number when that is exact.
pub(super) fn acos_degrees(x: f64) -> f64 {
    let degs = x.acos() * RAD2DEG;
    let whole = degs.round();
    if cos_degrees(whole) == x { whole } else { degs }
}

/// `atan` in degrees, a whole number when that is exact.
pub(super) fn atan_degrees(x: f64) -> f64 {
    let degs = x.atan() * RAD2DEG;
    let whole = degs.round();
    if tan_degrees(whole) == x { whole } else { degs }
}

/// `atan2(y, x)` in degrees, snapped to a whole number within 3e-14.
pub(crate) fn atan2_degrees(y: f64, x: f64) -> f64 {
    let degs = y.atan2(x) * RAD2DEG;
    let whole = degs.round();
    if (degs - whole).abs() < 3.0e-14 {
        whole
    } else {
        degs
    }
}
