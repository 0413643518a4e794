//! Trigonometry in degrees, exact at multiples of 30° and 45° as OpenSCAD's `degree_trig` is.

use std::f64::consts::FRAC_1_SQRT_2;

/// √3 / 2.
const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// Beyond this the angle has no accurate fraction of a turn left: the result is NaN.
const TRIG_HUGE: f64 = (1u64 << 26) as f64 * 360.0 * (1u64 << 26) as f64;

/// Reduces to [0, 360), or NaN when that is meaningless.
fn reduce(x: f64) -> f64 {
    if (0.0..360.0).contains(&x) {
        x
    } else if x < TRIG_HUGE && x > -TRIG_HUGE {
        x - 360.0 * (x / 360.0).floor()
    } else {
        f64::NAN
    }
}

/// `sin(x°)`: exact 0, ±0.5, ±√½, ±√3/2, ±1 at multiples of 30° and 45°.
pub fn sin_deg(x: f64) -> f64 {
    let mut x = reduce(x);
    if x.is_nan() {
        return f64::NAN;
    }
    let oppose = x >= 180.0;
    if oppose {
        x -= 180.0;
    }
    if x > 90.0 {
        x = 180.0 - x;
    }
    let v = if x < 45.0 {
        if x == 30.0 { 0.5 } else { x.to_radians().sin() }
    } else if x == 45.0 {
        FRAC_1_SQRT_2
    } else if x == 60.0 {
        SQRT3_2
    } else {
        (90.0 - x).to_radians().cos()
    };
    if oppose { -v } else { v }
}

/// `cos(x°)`: exact at multiples of 30° and 45°.
pub fn cos_deg(x: f64) -> f64 {
    let mut x = reduce(x);
    if x.is_nan() {
        return f64::NAN;
    }
    let mut oppose = false;
    if x >= 180.0 {
        x -= 180.0;
        oppose = true;
    }
    if x > 90.0 {
        x = 180.0 - x;
        oppose = !oppose;
    }
    let v = if x > 45.0 {
        if x == 60.0 {
            0.5
        } else {
            (90.0 - x).to_radians().sin()
        }
    } else if x == 45.0 {
        FRAC_1_SQRT_2
    } else if x == 30.0 {
        SQRT3_2
    } else {
        x.to_radians().cos()
    };
    if oppose { -v } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_at_special_angles() {
        assert_eq!(sin_deg(30.0), 0.5);
        assert_eq!(sin_deg(150.0), 0.5);
        assert_eq!(sin_deg(210.0), -0.5);
        assert_eq!(sin_deg(180.0), 0.0);
        assert_eq!(sin_deg(360.0), 0.0);
        assert_eq!(sin_deg(-90.0), -1.0);
        assert_eq!(cos_deg(60.0), 0.5);
        assert_eq!(cos_deg(90.0), 0.0);
        assert_eq!(cos_deg(180.0), -1.0);
        assert_eq!(cos_deg(270.0), 0.0);
        assert_eq!(cos_deg(45.0), FRAC_1_SQRT_2);
        assert!((sin_deg(10.0) - 10f64.to_radians().sin()).abs() < 1e-15);
        assert!((cos_deg(100.0) - 100f64.to_radians().cos()).abs() < 1e-15);
        assert!(sin_deg(f64::INFINITY).is_nan());
    }
}
