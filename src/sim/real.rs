//! The floating-point type of the particle state and of the explicit evaluation's arithmetic
//! (`method.precision`): `f64` by default, `f32` as an option.
//!
//! Everything the explicit step reads and writes per particle or per pair (positions,
//! velocities, densities, pressures, the kernel, the equation of state, the pair terms, the
//! integrators' updates) is generic over `R: Real`, and a definition's choice picks the
//! instantiation once, as the kernel is picked. What is resolved once per simulation (the
//! scene's geometry, time, the step size, the methods' parameters) stays `f64` and is rounded
//! to `R` where the step uses it; diagnostics read the state widened to `f64`.

use std::fmt::Debug;
use std::iter::Sum;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point type the particle state and the explicit step can be computed in.
pub trait Real:
    Copy
    + Send
    + Sync
    + 'static
    + Debug
    + Default
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Sum
{
    /// Zero.
    const ZERO: Self;
    /// One.
    const ONE: Self;
    /// `x` rounded to nearest (exact for `f64`).
    fn of(x: f64) -> Self;
    /// The value widened to `f64` (exact).
    fn f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Integer power (the platform's `powi`).
    fn powi(self, n: i32) -> Self;
    /// Real power.
    fn powf(self, e: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// The nearest integer, half-way cases away from zero.
    fn round(self) -> Self;
    /// The larger of two values (the other when one is NaN).
    fn max(self, o: Self) -> Self;
    /// The smaller of two values (the other when one is NaN).
    fn min(self, o: Self) -> Self;
    /// True when neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// The bits of the value, widened to `u64` (for bitwise comparisons in tests).
    fn bits(self) -> u64;
}

macro_rules! real {
    ($t:ident) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline(always)]
            fn of(x: f64) -> Self {
                x as $t
            }
            #[inline(always)]
            fn f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                $t::sqrt(self)
            }
            #[inline(always)]
            fn powi(self, n: i32) -> Self {
                $t::powi(self, n)
            }
            #[inline(always)]
            fn powf(self, e: Self) -> Self {
                $t::powf(self, e)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $t::abs(self)
            }
            #[inline(always)]
            fn round(self) -> Self {
                $t::round(self)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                $t::max(self, o)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                $t::min(self, o)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
            #[inline(always)]
            fn bits(self) -> u64 {
                u64::from(self.to_bits())
            }
        }
    };
}

real!(f64);
real!(f32);
