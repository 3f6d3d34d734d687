//! Sine and cosine for the flight software's hot paths (the CMG spin axes every
//! attitude step, the strut preload every base tick).
//!
//! In `f64` these are the float type's own (nalgebra's `ComplexField`, `libm`'s `sin`
//! and `cos`), as before: the host's results do not change by a bit. In `f32` they
//! are evaluated in single precision: `libm`'s `sinf`/`cosf` reduce the argument and
//! evaluate their kernels in `f64`, which a Cortex-M4F (single-precision FPU) does in
//! software, about 2 000 instructions per `sin_cos`; this evaluation needs about 60.
//!
//! The method (Cody and Waite's reduction, the Cephes single-precision kernels):
//! `j = round(x 4/pi)` made even, `r = ((x - j P1) - j P2) - j P3` with
//! `P1 + P2 + P3 = pi/4` split so that `j P1` and `j P2` are exact in `f32` for
//! `|x| < 8192`, then on `|r| <= pi/4`, with `z = r^2`,
//!
//! ```text
//!   sin r = r + r z (s1 + z (s2 + z s3)),   cos r = 1 - z/2 + z^2 (c1 + z (c2 + z c3))
//! ```
//!
//! and the octant `j/2 mod 4` selects and signs them. The error against `f64`'s sine
//! and cosine of the same argument, over a dense grid of `|x| < 8192` and the octant
//! boundaries (unit tests), is at most 9.2e-8 absolute (0.8 units of the last place of
//! 1; the test bounds it by two), and relative near 0; outside that range (and for NaN
//! and infinities) the float type's own functions are used.

use nalgebra::RealField;

/// Largest `|x|` the single-precision reduction is exact for.
const REDUCTION_LIMIT: f32 = 8192.0;

/// Whether `T` carries no more than `f32`'s 24 significand bits.
fn is_single<T: RealField + Copy>() -> bool {
    // 1 + 2^-30 rounds to 1 in f32 and not in f64.
    nalgebra::convert::<f64, T>(1.0 + 1.0 / 1_073_741_824.0) == T::one()
}

/// `(sin x, cos x)`.
pub(crate) fn sin_cos<T: RealField + Copy>(x: T) -> (T, T) {
    if is_single::<T>() {
        // Exact for T = f32: its value as f64 and back.
        let xf = nalgebra::try_convert::<T, f64>(x).map_or(f32::NAN, |v| v as f32);
        if let Some((s, c)) = sin_cos_f32(xf) {
            return (nalgebra::convert(f64::from(s)), nalgebra::convert(f64::from(c)));
        }
    }
    x.sin_cos()
}

/// `sin x`.
pub(crate) fn sin<T: RealField + Copy>(x: T) -> T {
    if is_single::<T>() {
        let xf = nalgebra::try_convert::<T, f64>(x).map_or(f32::NAN, |v| v as f32);
        if let Some((s, _)) = sin_cos_f32(xf) {
            return nalgebra::convert(f64::from(s));
        }
    }
    x.sin()
}

/// `(sin x, cos x)` in single precision, `None` outside `|x| < 8192` (and for NaN).
pub(crate) fn sin_cos_f32(x: f32) -> Option<(f32, f32)> {
    if x.is_nan() || x.abs() >= REDUCTION_LIMIT {
        return None;
    }
    const FOUR_OVER_PI: f32 = 1.273_239_5;
    // pi/4 = P1 + P2 + P3; P1 and P2 have few significant bits (P2 is exactly
    // 2.4187564849853515625e-4, P3 the f32 nearest 3.77489497744594108e-8).
    const P1: f32 = 0.785_156_25;
    const P2: f32 = 2.418_756_5e-4;
    const P3: f32 = 3.774_895e-8;
    let a = x.abs();
    // |x| < 8192: j < 10431, exact in f32 and in u32.
    let mut j = (a * FOUR_OVER_PI) as u32;
    j = j.saturating_add(j & 1);
    let y = j as f32;
    let r = ((a - y * P1) - y * P2) - y * P3;
    let z = r * r;
    let s = r + r * z * ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1);
    let c = 1.0 - 0.5 * z + z * z * ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2);
    // Octant pair q = j/2 mod 4: (sin, cos) of a = (s, c), (c, -s), (-s, -c), (-c, s).
    let (sa, ca) = match (j >> 1) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    Some((if x < 0.0 { -sa } else { sa }, ca))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against `f64`'s sine and cosine of the same `f32` argument, on a dense grid of
    /// the reduction's range, its ends, the octant boundaries and tiny arguments.
    #[test]
    fn single_precision_within_two_units_of_one() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let (s, c) = sin_cos_f32(x).expect("in range");
            let xd = f64::from(x);
            let es = (f64::from(s) - xd.sin()).abs();
            let ec = (f64::from(c) - xd.cos()).abs();
            worst = worst.max(es).max(ec);
            // Near 0 the sine is relative: within two units of its own last place.
            if x.abs() < 1e-3 {
                assert!(es <= 2.0 * f64::from(f32::EPSILON) * xd.abs(), "sin {x}: {s} against {}", xd.sin());
            }
        };
        let n = 2_000_000;
        for i in 0..=n {
            check(-8191.9 + 16383.8 * i as f32 / n as f32);
        }
        for k in -10430i32..=10430 {
            let b = k as f32 * core::f32::consts::FRAC_PI_4;
            for x in [b, f32::from_bits(b.to_bits().wrapping_add(1)), f32::from_bits(b.to_bits().wrapping_sub(1))] {
                if x.abs() < REDUCTION_LIMIT {
                    check(x);
                }
            }
        }
        for x in [0.0f32, -0.0, 1e-30, -1e-30, 1e-38, 1e-45, 1e-7, 0.5, 1.0, 3.0, 8191.999] {
            check(x);
        }
        assert!(worst <= 2.0 * f64::from(f32::EPSILON), "worst error {worst:e}");
        assert!(worst > 0.0, "the comparison saw no rounding at all");
    }

    #[test]
    fn outside_the_range_the_float_types_own() {
        for x in [8192.0f32, -8192.0, 1e30, f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            assert!(sin_cos_f32(x).is_none());
            let (s, c) = sin_cos(x);
            let (s0, c0) = nalgebra::ComplexField::sin_cos(x);
            assert!(s.to_bits() == s0.to_bits() || (s.is_nan() && s0.is_nan()));
            assert!(c.to_bits() == c0.to_bits() || (c.is_nan() && c0.is_nan()));
        }
    }

    #[test]
    fn double_precision_is_the_float_types_own() {
        for i in -1000..1000 {
            let x = i as f64 * 0.0137;
            // The RealField functions the callers used before (libm's through simba).
            let (s0, c0) = nalgebra::ComplexField::sin_cos(x);
            let (s, c) = sin_cos(x);
            assert_eq!((s.to_bits(), c.to_bits()), (s0.to_bits(), c0.to_bits()));
            assert_eq!(sin(x).to_bits(), nalgebra::ComplexField::sin(x).to_bits());
        }
    }

    #[test]
    fn single_precision_detected() {
        assert!(is_single::<f32>());
        assert!(!is_single::<f64>());
    }
}
