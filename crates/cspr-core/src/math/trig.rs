//! `sin_cos` as polynomials, lane-wise: the one sine and cosine of the lever
//! angle, in the scalar path and in the lanes.
//!
//! The argument is reduced to `r = x - n pi/2`, `|r| <= pi/4`, with `pi/2`
//! in three parts (about 118 bits, as fdlibm's `__ieee754_rem_pio2` for
//! medium arguments), and `r` is kept as a head and a tail. The sine and
//! cosine of `r` are fdlibm's kernel polynomials (`__kernel_sin`,
//! `__kernel_cos`), and the quadrant `n mod 4` picks and signs them with
//! lane selects. No branch, no table: the same IEEE operations in every
//! lane. Accurate to 1 ulp against `f64::sin_cos` for `|x| <= 1e5` (tested);
//! the lever angles of a run stay within a few radians. Lanes beyond
//! [`REDUCED`] (where the three-part reduction loses its digits and, for
//! huge arguments, gives NaN) take `f64::sin_cos` instead, in the scalar
//! path and in the lanes alike, so both still give the same bits.

// The constants are fdlibm's, as published (more digits than a double holds).
#![allow(clippy::excessive_precision)]

use super::Lane;

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
// pi/2 = PIO2_1 + PIO2_2 + PIO2_2T, the first two with 33 bits.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
/// 1.5 * 2^52: adding it rounds to an integer, held in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Largest |x| reduced here, rad; beyond it `f64::sin_cos` is used.
pub const REDUCED: f64 = 1e5;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_9e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)`, lane-wise (see the [module docs](self)).
///
/// ```
/// let (s, c) = cspr_core::math::trig::sin_cos(0.3f64);
/// assert!((s - 0.3f64.sin()).abs() <= 1e-16 && (c - 0.3f64.cos()).abs() <= 1e-16);
/// ```
#[inline(always)]
pub fn sin_cos<T: Lane>(x: T) -> (T, T) {
    let k = T::splat;
    // n = rint(x 2/pi); the bits of `rounded` hold n mod 4.
    let rounded = x * k(INV_PIO2) + k(ROUND);
    let n = rounded - k(ROUND);
    let t = x - n * k(PIO2_1);
    let w = n * k(PIO2_2);
    let r = t - w;
    let w = n * k(PIO2_2T) - ((t - r) - w);
    let y0 = r - w;
    let y1 = (r - y0) - w;
    let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    let odd = rounded.has_bit(1);
    let second = rounded.has_bit(2);
    let sin = T::select(odd, c, s);
    let cos = T::select(odd, s, c);
    let neg_cos = (odd | second) & !(odd & second);
    let (sin, cos) = (T::select(second, -sin, sin), T::select(neg_cos, -cos, cos));
    let far = x.gt(k(REDUCED)) | x.lt(k(-REDUCED));
    if T::any(far) {
        let (s, c) = x.std_sin_cos();
        return (T::select(far, s, sin), T::select(far, c, cos));
    }
    (sin, cos)
}

/// sin(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm `__kernel_sin`).
#[inline(always)]
fn kernel_sin<T: Lane>(x: T, y: T) -> T {
    let k = T::splat;
    let z = x * x;
    let v = z * x;
    let r = k(S2) + z * (k(S3) + z * (k(S4) + z * (k(S5) + z * k(S6))));
    x - ((z * (k(0.5) * y - v * r) - y) - v * k(S1))
}

/// cos(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm `__kernel_cos`).
#[inline(always)]
fn kernel_cos<T: Lane>(x: T, y: T) -> T {
    let k = T::splat;
    let z = x * x;
    let r = z * (k(C1) + z * (k(C2) + z * (k(C3) + z * (k(C4) + z * (k(C5) + z * k(C6))))));
    let hz = k(0.5) * z;
    let w = k(1.0) - hz;
    w + (((k(1.0) - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::F64x4;

    /// Distance from `want` in units of the spacing of doubles just above |want|.
    fn ulps(got: f64, want: f64) -> f64 {
        let a = want.abs();
        let spacing = f64::from_bits(a.to_bits() + 1) - a;
        (got - want).abs() / spacing
    }

    fn worst(xs: impl Iterator<Item = f64>) -> f64 {
        let mut worst: f64 = 0.0;
        for x in xs {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            worst = worst.max(ulps(s, ws)).max(ulps(c, wc));
        }
        worst
    }

    #[test]
    fn within_one_ulp_on_a_dense_grid() {
        // The lever angles: a dense grid over [-8 pi, 8 pi], with the
        // multiples of pi/2 and their neighbours.
        let n = 2_000_000;
        let span = 8.0 * std::f64::consts::PI;
        let grid = (0..=n).map(|i| -span + 2.0 * span * i as f64 / n as f64);
        assert!(worst(grid) <= 1.0);
        let near = (-16..=16).flat_map(|k| {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            let mut v = vec![x];
            let (mut lo, mut hi) = (x, x);
            for _ in 0..64 {
                lo = f64::from_bits(if lo > 0.0 {
                    lo.to_bits() - 1
                } else {
                    lo.to_bits() + 1
                });
                hi = f64::from_bits(if hi >= 0.0 {
                    hi.to_bits() + 1
                } else {
                    hi.to_bits() - 1
                });
                v.extend([lo, hi]);
            }
            v
        });
        assert!(worst(near) <= 1.0);
        // Small arguments, down to subnormals.
        let tiny = (0..1100).flat_map(|e| [2f64.powi(-e), -(2f64.powi(-e)) * 1.3]);
        assert!(worst(tiny) <= 1.0);
    }

    proptest::proptest! {
        #[test]
        fn within_one_ulp_at_random(x in -1e5..1e5f64) {
            proptest::prop_assert!(worst(std::iter::once(x)) <= 1.0, "x = {x}");
        }

        #[test]
        fn lanes_equal_the_scalar_bit_for_bit(x in proptest::array::uniform4(-1e3..1e3f64)) {
            let (s, c) = sin_cos(F64x4(x));
            for (i, &xi) in x.iter().enumerate() {
                let (ws, wc) = sin_cos(xi);
                proptest::prop_assert_eq!(s.lane(i).to_bits(), ws.to_bits());
                proptest::prop_assert_eq!(c.lane(i).to_bits(), wc.to_bits());
            }
        }
    }

    #[test]
    fn far_arguments_are_the_platforms_in_every_lane() {
        // Beyond REDUCED the reduction would lose its digits (and give NaN
        // for huge arguments): those lanes are f64::sin_cos, bit for bit,
        // next to reduced lanes that keep the polynomial.
        for far in [1.000_001e5, -3.7e7, 1e22, -1e300, f64::MAX] {
            let (s, c) = sin_cos(far);
            let (ws, wc) = far.sin_cos();
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (ws.to_bits(), wc.to_bits()),
                "{far}"
            );
            let x = F64x4([0.3, far, -2.0, REDUCED]);
            let (ls, lc) = sin_cos(x);
            for i in 0..4 {
                let (a, b) = sin_cos(x.lane(i));
                assert_eq!(
                    (ls.lane(i).to_bits(), lc.lane(i).to_bits()),
                    (a.to_bits(), b.to_bits())
                );
                assert!(a.is_finite() && b.is_finite());
            }
        }
    }

    #[test]
    fn not_a_number_in_nan_out() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }
}
