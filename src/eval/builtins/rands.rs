//! Random numbers: `rands`, with 2021.01's sequence (`std::mt19937` and libstdc++'s
//! `uniform_real_distribution<double>`) and its seeds.

use std::cell::RefCell;

use super::super::value::{Value, fmt_number};
use super::Call;

/// Most results `rands` makes at once (OpenSCAD has no limit and runs out of memory).
pub(super) const MAX_RANDS: usize = 10_000_000;

impl Call<'_> {
    /// `rands(min, max, n[, seed])`: OpenSCAD 2021.01's sequence (a `std::mt19937` seeded with
    /// a hash of the double seed, shared by all calls: a call without seed continues it).
    pub(super) fn rands(&mut self) -> Value {
        let n = self.count();
        if n != 3 && n != 4 {
            return self.count_mismatch();
        }
        let Some(mut min) = self.number(0) else {
            return Value::Undef;
        };
        if !min.is_finite() {
            self.warn("rands() range min cannot be infinite");
            min = -f64::MAX / 2.0;
            self.warn_plain(format!("resetting to {min:.6}"));
        }
        let Some(mut max) = self.number(1) else {
            return Value::Undef;
        };
        if !max.is_finite() {
            self.warn("rands() range max cannot be infinite");
            max = f64::MAX / 2.0;
            self.warn_plain(format!("resetting to {max:.6}"));
        }
        if max < min {
            std::mem::swap(&mut min, &mut max);
        }
        let Some(count) = self.number(2) else {
            return Value::Undef;
        };
        let mut count = count.abs();
        if !count.is_finite() {
            self.warn("rands() cannot create an infinite number of results");
            self.warn_plain("resetting number of results to 1");
            count = 1.0;
        }
        if count >= MAX_RANDS as f64 + 1.0 {
            self.warn(format!(
                "rands() cannot create {} results, limited to {MAX_RANDS}",
                fmt_number(count)
            ));
            count = MAX_RANDS as f64;
        }
        let count = count as usize;
        if n > 3 {
            let Some(seed) = self.number(3) else {
                return Value::Undef;
            };
            RNG.with(|r| r.borrow_mut().seed(hash_floating_point(seed)));
        }
        if min >= max {
            return Value::vector(vec![Value::Number(min); count]);
        }
        RNG.with(|r| {
            let mut r = r.borrow_mut();
            Value::vector(
                (0..count)
                    .map(|_| Value::Number(r.canonical() * (max - min) + min))
                    .collect(),
            )
        })
    }
}

thread_local! {
    /// The generator every `rands` call shares (2021.01's `deterministic_rng`), seeded with
    /// mt19937's default seed until a call passes one.
    static RNG: RefCell<Mt19937> = RefCell::new(Mt19937::new(DEFAULT_SEED));
}

/// Puts the generator of unseeded `rands` calls back to its initial state (as at the start of a
/// process), so that an evaluation does not depend on the ones before it in the same thread.
pub(crate) fn reset_rands() {
    RNG.with(|r| r.borrow_mut().seed(DEFAULT_SEED));
}

/// The seed unseeded `rands` start from (OpenSCAD uses the time and process id).
pub(super) const DEFAULT_SEED: u32 = 5489;

/// The 32-bit Mersenne Twister (`std::mt19937`).
pub(super) struct Mt19937 {
    state: [u32; 624],
    index: usize,
}

impl Mt19937 {
    pub(super) fn new(seed: u32) -> Self {
        let mut m = Mt19937 {
            state: [0; 624],
            index: 624,
        };
        m.seed(seed);
        m
    }

    fn seed(&mut self, seed: u32) {
        self.state[0] = seed;
        for i in 1..624 {
            let prev = self.state[i - 1];
            self.state[i] = 1_812_433_253u32
                .wrapping_mul(prev ^ (prev >> 30))
                .wrapping_add(i as u32);
        }
        self.index = 624;
    }

    fn twist(&mut self) {
        for i in 0..624 {
            let y = (self.state[i] & 0x8000_0000) | (self.state[(i + 1) % 624] & 0x7fff_ffff);
            let mut v = self.state[(i + 397) % 624] ^ (y >> 1);
            if y & 1 != 0 {
                v ^= 0x9908_b0df;
            }
            self.state[i] = v;
        }
        self.index = 0;
    }

    pub(super) fn next_u32(&mut self) -> u32 {
        if self.index >= 624 {
            self.twist();
        }
        let mut y = self.state[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// libstdc++'s `generate_canonical<double, 53>`: two draws, `(a + b·2³²) / 2⁶⁴` in double
    /// arithmetic, kept below 1.
    fn canonical(&mut self) -> f64 {
        let a = f64::from(self.next_u32());
        let b = f64::from(self.next_u32());
        let r = (a + b * 4_294_967_296.0) / 18_446_744_073_709_551_616.0;
        if r >= 1.0 {
            1.0 - f64::EPSILON / 2.0
        } else {
            r
        }
    }
}

/// `frexp`: `v = m · 2^e` with 0.5 ≤ |m| < 1 (`(v, 0)` for 0, infinities and NaN).
pub(super) fn frexp(v: f64) -> (f64, i32) {
    if v == 0.0 || !v.is_finite() {
        return (v, 0);
    }
    let bits = v.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    if exp == 0 {
        // Subnormal: scale into the normal range first.
        let (m, e) = frexp(v * 18_014_398_509_481_984.0); // 2^54
        return (m, e - 54);
    }
    let m = f64::from_bits((bits & !(0x7ffu64 << 52)) | (1022u64 << 52));
    (m, exp - 1022)
}

/// The seed 2021.01 derives from a double: Python's numeric hash modulo 2³¹−1, in 32-bit
/// unsigned arithmetic (`hash_floating_point` in linalg.cc).
pub(super) fn hash_floating_point(v: f64) -> u32 {
    const BITS: i32 = 31;
    const MODULUS: u32 = (1 << BITS) - 1;
    const INF: u32 = 314_159;
    if v.is_infinite() {
        return if v > 0.0 { INF } else { INF.wrapping_neg() };
    }
    if v.is_nan() {
        return 0;
    }
    let (mut m, mut e) = frexp(v);
    let mut sign = 1u32;
    if m < 0.0 {
        sign = u32::MAX; // -1
        m = -m;
    }
    let mut x: u32 = 0;
    while m != 0.0 {
        x = ((x << 28) & MODULUS) | (x >> (BITS - 28));
        m *= 268_435_456.0; // 2^28
        e -= 28;
        let y = m as u32;
        m -= f64::from(y);
        x += y;
        if x >= MODULUS {
            x -= MODULUS;
        }
    }
    let e = if e >= 0 {
        e % BITS
    } else {
        BITS - 1 - ((-1 - e) % BITS)
    } as u32;
    x = ((x << e) & MODULUS) | (x >> (BITS as u32 - e));
    x.wrapping_mul(sign)
}
