//! Many runs per core: the number type of the hot paths, with which the
//! batch driver ([`crate::batch::lanes`]) advances four runs at once, one
//! per SIMD lane.
//!
//! The rigid dynamics, the RK4 stages and the lever sine and cosine are
//! written once, generic over [`Lane`]: at `f64` they are the scalar path
//! ([`crate::Robot::accel`], [`crate::Robot::rk4_step`], [`crate::sim::tick()`]),
//! at [`F64x4`] they advance four independent runs in the four lanes of a
//! structure-of-arrays state. Every operation of [`F64x4`] is the IEEE
//! operation of `f64` applied lane by lane, in the same order (no fused
//! multiply-add), so a run gives the same numbers bit for bit in a lane and
//! alone. Branches of the scalar code (pivot checks, cable-length checks)
//! are lane masks: a lane that fails is latched and reported with the
//! scalar path's error, and the others go on.
//!
//! The polynomial `sin_cos` of both paths is [`crate::math::trig`].

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// The number type of the generic hot paths: `f64` (one run) or [`F64x4`]
/// (four runs, one per lane). Arithmetic is lane-wise IEEE double.
pub trait Lane:
    nalgebra::Scalar
    + Copy
    + num_traits::Zero
    + num_traits::One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// A per-lane boolean.
    type Mask: Copy
        + Debug
        + BitOr<Output = Self::Mask>
        + BitAnd<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Number of lanes.
    const LANES: usize;
    /// `v` in every lane.
    fn splat(v: f64) -> Self;
    /// Square root, lane-wise.
    fn sqrt(self) -> Self;
    /// Magnitude, lane-wise (`f64::abs`: the sign bit cleared).
    fn abs(self) -> Self;
    /// The larger of `self` and `o`, lane-wise, as `f64::max` (a NaN
    /// operand gives the other).
    fn max(self, o: Self) -> Self;
    /// `self > o`, lane-wise (false for NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// `self < o`, lane-wise (false for NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lanes where the bit pattern of `self` has `bit` set.
    fn has_bit(self, bit: u64) -> Self::Mask;
    /// Whether any lane of `m` is set.
    fn any(m: Self::Mask) -> bool;
    /// The all-false mask.
    fn none() -> Self::Mask;
    /// `f64::sin_cos` (the platform's), lane by lane: the fallback of
    /// [`crate::math::trig::sin_cos`] for arguments beyond its reduction's range.
    fn std_sin_cos(self) -> (Self, Self);
}

impl Lane for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn has_bit(self, bit: u64) -> bool {
        self.to_bits() & bit != 0
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn none() -> bool {
        false
    }
    #[inline(never)]
    fn std_sin_cos(self) -> (Self, Self) {
        self.sin_cos()
    }
}

/// Number of lanes of [`F64x4`] and [`Mask4`]: four `f64` in one 256-bit
/// register. The same as `<F64x4 as Lane>::LANES`, which the code above
/// this module spells.
pub const WIDTH: usize = 4;

/// Four `f64` lanes, one run each. Each operation is the `f64` operation
/// lane by lane; the compiler turns the lane loops into one AVX2 instruction
/// (x86-64-v3) or two SSE2 instructions (baseline).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; WIDTH]);

/// A per-lane boolean of [`F64x4`]: all 64 bits of a lane set for true,
/// none for false, as a vector compare gives it, so that
/// [`Lane::select`] is a bitwise blend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Mask4([u64; WIDTH]);

impl Mask4 {
    /// The mask of the four booleans.
    #[inline(always)]
    pub fn from_bools(b: [bool; WIDTH]) -> Mask4 {
        Mask4(b.map(bits_of))
    }

    /// Lane `i`.
    #[inline(always)]
    pub fn get(self, i: usize) -> bool {
        self.0[i] != 0
    }

    /// Sets lane `i` to `b`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, b: bool) {
        self.0[i] = bits_of(b);
    }
}

/// All bits set for true, none for false.
#[inline(always)]
fn bits_of(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl F64x4 {
    /// Lane `i`.
    #[inline(always)]
    pub fn lane(self, i: usize) -> f64 {
        self.0[i]
    }

    /// Sets lane `i` to `v`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }

    #[inline(always)]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F64x4([
            f(self.0[0], o.0[0]),
            f(self.0[1], o.0[1]),
            f(self.0[2], o.0[2]),
            f(self.0[3], o.0[3]),
        ])
    }

    #[inline(always)]
    fn test(self, f: impl Fn(f64) -> bool) -> Mask4 {
        Mask4(self.0.map(|a| bits_of(f(a))))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                self.map2(o, |a, b| a $op b)
            }
        }
        impl $atr for F64x4 {
            #[inline(always)]
            fn $af(&mut self, o: F64x4) {
                *self = *self $op o;
            }
        }
    };
}
lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        F64x4(self.0.map(|a| -a))
    }
}

impl num_traits::Zero for F64x4 {
    #[inline(always)]
    fn zero() -> Self {
        F64x4([0.0; WIDTH])
    }
    fn is_zero(&self) -> bool {
        self.0 == [0.0; WIDTH]
    }
}

impl num_traits::One for F64x4 {
    #[inline(always)]
    fn one() -> Self {
        F64x4([1.0; WIDTH])
    }
}

impl BitOr for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitor(self, o: Mask4) -> Mask4 {
        Mask4(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl BitAnd for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitand(self, o: Mask4) -> Mask4 {
        Mask4(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
}

impl Not for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn not(self) -> Mask4 {
        Mask4(self.0.map(|a| !a))
    }
}

impl Lane for F64x4 {
    type Mask = Mask4;
    const LANES: usize = WIDTH;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x4([v; WIDTH])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x4(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x4(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.map2(o, f64::max)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Mask4 {
        Mask4(std::array::from_fn(|i| bits_of(self.0[i] > o.0[i])))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Mask4 {
        Mask4(std::array::from_fn(|i| bits_of(self.0[i] < o.0[i])))
    }
    #[inline(always)]
    fn select(m: Mask4, a: Self, b: Self) -> Self {
        F64x4(std::array::from_fn(|i| {
            f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]))
        }))
    }
    #[inline(always)]
    fn has_bit(self, bit: u64) -> Mask4 {
        self.test(|a| a.to_bits() & bit != 0)
    }
    #[inline(always)]
    fn any(m: Mask4) -> bool {
        (m.0[0] | m.0[1] | m.0[2] | m.0[3]) != 0
    }
    #[inline(always)]
    fn none() -> Mask4 {
        Mask4([0; WIDTH])
    }
    #[inline(never)]
    fn std_sin_cos(self) -> (Self, Self) {
        let sc = self.0.map(f64::sin_cos);
        (F64x4(sc.map(|p| p.0)), F64x4(sc.map(|p| p.1)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_the_scalar_ops() {
        let a = F64x4([1.5, -2.25, 1e-300, f64::NAN]);
        let b = F64x4([3.0, 0.1, 1e300, 1.0]);
        for i in 0..4 {
            let (x, y) = (a.lane(i), b.lane(i));
            for (v, w) in [
                ((a + b).lane(i), x + y),
                ((a - b).lane(i), x - y),
                ((a * b).lane(i), x * y),
                ((a / b).lane(i), x / y),
                ((-a).lane(i), -x),
                (a.sqrt().lane(i), x.sqrt()),
                (a.abs().lane(i), x.abs()),
                (Lane::max(a, b).lane(i), x.max(y)),
                (Lane::max(b, a).lane(i), y.max(x)),
                (
                    F64x4::select(a.gt(b), a, b).lane(i),
                    if x > y { x } else { y },
                ),
            ] {
                assert_eq!(v.to_bits(), w.to_bits());
            }
            assert_eq!(a.lt(b).get(i), x < y);
            assert_eq!(Mask4::from_bools([x < y; 4]).get(i), x < y);
            let mut m = Mask4::default();
            m.set(i, true);
            assert!(m.get(i) && (0..4).all(|k| k == i || !m.get(k)));
        }
        assert!(!F64x4::any(Mask4::default()));
        assert!(F64x4::any(a.gt(b) | a.lt(b)));
    }
}
