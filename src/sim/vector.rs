//! A small fixed-size vector, generic over the spatial dimension `D` and the floating-point
//! type `R` (`f64` unless named).
//!
//! Every part of the engine is written over `Vector<D>`, so 3-D is a new instantiation
//! (`D = 3`) of the same code, not a copy; the explicit step is written over `Vector<D, R>`,
//! so `f32` is one more.

use super::real::Real;
use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A point or direction in `D` dimensions, stored as `[R; D]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vector<const D: usize, R: Real = f64>(pub [R; D]);

impl<const D: usize, R: Real> Vector<D, R> {
    /// The zero vector.
    pub const ZERO: Self = Vector([R::ZERO; D]);

    /// The vector rounded to the floating-point type `S` (exact when `S` is at least as wide).
    #[inline(always)]
    pub fn cast<S: Real>(self) -> Vector<D, S> {
        Vector(self.0.map(|c| S::of(c.f64())))
    }

    /// The vector widened to `f64` (exact).
    #[inline(always)]
    pub fn f64(self) -> Vector<D> {
        Vector(self.0.map(R::f64))
    }

    /// Dot product `a . b`.
    #[inline(always)]
    pub fn dot(self, o: Self) -> R {
        let mut s = R::ZERO;
        for k in 0..D {
            s += self.0[k] * o.0[k];
        }
        s
    }

    /// Squared Euclidean norm `|a|^2`.
    #[inline(always)]
    pub fn norm2(self) -> R {
        self.dot(self)
    }

    /// Euclidean norm `|a|`.
    #[inline(always)]
    pub fn norm(self) -> R {
        self.norm2().sqrt()
    }

    /// True when every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }

    /// The vector with `value` in component `axis` and zero elsewhere.
    pub fn axis(axis: usize, value: R) -> Self {
        let mut v = Self::ZERO;
        v.0[axis] = value;
        v
    }

    /// Component-wise minimum.
    pub fn min(self, o: Self) -> Self {
        let mut v = self;
        for k in 0..D {
            v.0[k] = v.0[k].min(o.0[k]);
        }
        v
    }

    /// Component-wise maximum.
    pub fn max(self, o: Self) -> Self {
        let mut v = self;
        for k in 0..D {
            v.0[k] = v.0[k].max(o.0[k]);
        }
        v
    }
}

impl<const D: usize, R: Real> Add for Vector<D, R> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        for k in 0..D {
            self.0[k] += o.0[k];
        }
        self
    }
}

impl<const D: usize, R: Real> Sub for Vector<D, R> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        for k in 0..D {
            self.0[k] -= o.0[k];
        }
        self
    }
}

impl<const D: usize, R: Real> Neg for Vector<D, R> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        for k in 0..D {
            self.0[k] = -self.0[k];
        }
        self
    }
}

impl<const D: usize, R: Real> Mul<R> for Vector<D, R> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, s: R) -> Self {
        for k in 0..D {
            self.0[k] *= s;
        }
        self
    }
}

impl<const D: usize, R: Real> Div<R> for Vector<D, R> {
    type Output = Self;
    #[inline(always)]
    fn div(self, s: R) -> Self {
        self * (R::ONE / s)
    }
}

impl<const D: usize, R: Real> AddAssign for Vector<D, R> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        for k in 0..D {
            self.0[k] += o.0[k];
        }
    }
}

impl<const D: usize, R: Real> SubAssign for Vector<D, R> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        for k in 0..D {
            self.0[k] -= o.0[k];
        }
    }
}

impl<const D: usize, R: Real> Index<usize> for Vector<D, R> {
    type Output = R;
    #[inline(always)]
    fn index(&self, k: usize) -> &R {
        &self.0[k]
    }
}

impl<const D: usize, R: Real> IndexMut<usize> for Vector<D, R> {
    #[inline(always)]
    fn index_mut(&mut self, k: usize) -> &mut R {
        &mut self.0[k]
    }
}
