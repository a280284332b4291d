//! Eight f32 lanes as plain arrays, [`F8`], with lane masks [`M8`], a bitwise select and
//! 3-vectors of lanes [`V3`]: every operation is a loop over the eight lanes, which the
//! compiler vectorises.

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use crate::batch::math::{LANES, atan2, mask, sqrt};

/// Eight f32 lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct F8(pub [f32; LANES]);

/// Eight lane masks: all bits set (true) or clear (false).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct M8(pub [u32; LANES]);

impl F8 {
    /// Every lane `v`.
    #[inline(always)]
    pub const fn splat(v: f32) -> Self {
        Self([v; LANES])
    }

    /// `f` applied lane-wise.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        Self(r)
    }

    /// `f` applied lane-wise to two vectors.
    #[inline(always)]
    pub fn zip(self, b: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut r = self.0;
        for (x, y) in r.iter_mut().zip(b.0) {
            *x = f(*x, y);
        }
        Self(r)
    }

    /// Lane-wise predicate as a mask.
    #[inline(always)]
    pub fn test(self, b: Self, f: impl Fn(f32, f32) -> bool) -> M8 {
        let mut r = [0u32; LANES];
        for ((m, x), y) in r.iter_mut().zip(self.0).zip(b.0) {
            *m = mask(f(x, y));
        }
        M8(r)
    }

    /// `|x|` per lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f32::abs)
    }

    /// `f32::min` per lane (NaN-ignoring, as the scalar path's).
    #[inline(always)]
    pub fn min(self, b: Self) -> Self {
        self.zip(b, f32::min)
    }

    /// `f32::max` per lane (NaN-ignoring, as the scalar path's).
    #[inline(always)]
    pub fn max(self, b: Self) -> Self {
        self.zip(b, f32::max)
    }

    /// `self < b` per lane.
    #[inline(always)]
    pub fn lt(self, b: Self) -> M8 {
        self.test(b, |x, y| x < y)
    }

    /// `self > b` per lane.
    #[inline(always)]
    pub fn gt(self, b: Self) -> M8 {
        self.test(b, |x, y| x > y)
    }

    /// `self >= b` per lane.
    #[inline(always)]
    pub fn ge(self, b: Self) -> M8 {
        self.test(b, |x, y| x >= y)
    }

    /// Finite lanes.
    #[inline(always)]
    pub fn finite(self) -> M8 {
        self.test(self, |x, _| x.is_finite())
    }

    /// `√x` per lane ([`sqrt`]).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(sqrt)
    }
}

impl M8 {
    /// `if self { a } else { b }` per lane, bitwise.
    #[inline(always)]
    pub fn select(self, a: F8, b: F8) -> F8 {
        let mut r = b.0;
        for ((x, m), y) in r.iter_mut().zip(self.0).zip(a.0) {
            *x = f32::from_bits((m & y.to_bits()) | (!m & x.to_bits()));
        }
        F8(r)
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, b: F8) -> F8 {
                self.zip(b, |x, y| x $op y)
            }
        }
        impl $tr<f32> for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, b: f32) -> F8 {
                self.map(|x| x $op b)
            }
        }
        impl $tr<F8> for f32 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, b: F8) -> F8 {
                b.map(|y| self $op y)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

macro_rules! mask_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for M8 {
            type Output = M8;
            #[inline(always)]
            fn $f(self, b: M8) -> M8 {
                let mut r = self.0;
                for (x, y) in r.iter_mut().zip(b.0) {
                    *x $op y;
                }
                M8(r)
            }
        }
    };
}
mask_op!(BitAnd, bitand, &=);
mask_op!(BitOr, bitor, |=);

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(self.0.map(|x| !x))
    }
}

/// Three lane vectors: the x, y and z components of eight 3-vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct V3(pub [F8; 3]);

impl V3 {
    /// `a · b`, in the scalar path's order `(a₀b₀ + a₁b₁) + a₂b₂`.
    #[inline(always)]
    pub fn dot(self, b: Self) -> F8 {
        let [a0, a1, a2] = self.0;
        let [b0, b1, b2] = b.0;
        a0 * b0 + a1 * b1 + a2 * b2
    }

    /// `|a|` as `√(a · a)`.
    #[inline(always)]
    pub fn norm(self) -> F8 {
        self.dot(self).sqrt()
    }

    /// `a × b`.
    #[inline(always)]
    pub fn cross(self, b: Self) -> Self {
        let [a0, a1, a2] = self.0;
        let [b0, b1, b2] = b.0;
        Self([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    }

    /// Each component divided by `s`.
    #[inline(always)]
    pub fn div(self, s: F8) -> Self {
        Self(self.0.map(|c| c / s))
    }

    /// `a − b s`.
    #[inline(always)]
    pub fn sub_scaled(self, b: Self, s: F8) -> Self {
        let [a0, a1, a2] = self.0;
        let [b0, b1, b2] = b.0;
        Self([a0 - b0 * s, a1 - b1 * s, a2 - b2 * s])
    }

    /// `if m { a } else { b }` per lane and component.
    #[inline(always)]
    pub fn select(m: M8, a: Self, b: Self) -> Self {
        let [a0, a1, a2] = a.0;
        let [b0, b1, b2] = b.0;
        Self([m.select(a0, b0), m.select(a1, b1), m.select(a2, b2)])
    }
}

/// `atan2` per lane.
#[inline(always)]
pub(crate) fn atan2_8(y: F8, x: F8) -> F8 {
    y.zip(x, atan2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_and_masks() {
        let a = F8([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let b = F8::splat(4.5);
        let m = a.lt(b);
        assert_eq!(m.select(a, b).0, [1.0, 2.0, 3.0, 4.0, 4.5, 4.5, 4.5, 4.5]);
        assert_eq!(
            (!m).select(a, b).0,
            [4.5, 4.5, 4.5, 4.5, 5.0, 6.0, 7.0, 8.0]
        );
        assert_eq!((m & a.gt(F8::splat(2.0))).0[2], u32::MAX);
        assert_eq!((m | a.gt(F8::splat(7.5))).0[7], u32::MAX);
    }
}
