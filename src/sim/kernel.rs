//! Smoothing kernels `W(r, h)`, normalised so that `∫ W dV = 1` in 2-D and in 3-D.
//!
//! Each kernel is a small `Copy` type holding its precomputed constants, constructed from the
//! smoothing length `h`. The report's kernels (poly6, linear, Clavet, spiky) vanish at `r = h`
//! (support radius `h`); the cubic spline and Wendland C2 use the SPH convention of a support
//! radius `2h`. [`Kernel::support`] returns the radius that the neighbour search must cover.
//!
//! The solver is generic over `K: Kernel<D>`, so the kernel is inlined into the pair loop and
//! never dispatched per pair; [`KernelKind`] is the tag read from an experiment definition.

use super::real::Real;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A radially symmetric smoothing kernel in `D` dimensions, evaluated in the floating-point
/// type `R` (its constants are computed in `f64` and rounded to `R` once).
pub trait Kernel<const D: usize, R: Real = f64>: Copy + Send + Sync {
    /// Radius beyond which `W = 0`.
    fn support(&self) -> f64;
    /// The kernel value `W(r)`; zero for `r >= support`.
    fn w(&self, r: R) -> R;
    /// The radial derivative `dW/dr`; zero for `r >= support`. The gradient with respect to
    /// particle `i` is `∇_i W_ij = dW/dr (r_i - r_j) / r`.
    fn dw(&self, r: R) -> R;
    /// `(dW/dr) / r`, so that `∇_i W_ij = (dW/dr / r) r_ij`; kernels whose derivative carries
    /// a factor `r` give it without the division.
    #[inline(always)]
    fn dw_over_r(&self, r: R) -> R {
        self.dw(r) / r
    }
    /// The kernel value from the squared distance, `W(sqrt(r2))`; kernels of `r^2` alone
    /// (poly6) give it without the square root.
    #[inline(always)]
    fn w_of_r2(&self, r2: R) -> R {
        self.w(r2.sqrt())
    }
}

/// Surface measure of the unit sphere times the integral `∫_0^1 f(q) q^(D-1) dq` turns a
/// radial profile into a volume integral; this helper returns `2π` in 2-D and `4π` in 3-D.
fn sphere_area<const D: usize>() -> f64 {
    match D {
        1 => 2.0,
        2 => 2.0 * PI,
        3 => 4.0 * PI,
        _ => panic!("kernels are defined for D = 1, 2, 3, not {D}"),
    }
}

/// `∫_0^1 (1 - q)^a q^b dq = a! b! / (a + b + 1)!` (the Beta function), used for normalisation.
fn beta_int(a: u32, b: u32) -> f64 {
    let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
    fact(a) * fact(b) / fact(a + b + 1)
}

/// Normalisation `1 / ∫ (1 - r/h)^a dV` over the ball of radius `h`.
fn power_norm<const D: usize>(a: u32, h: f64) -> f64 {
    1.0 / (sphere_area::<D>() * beta_int(a, D as u32 - 1) * h.powi(D as i32))
}

/// Poly6 kernel (Müller et al. 2003; report eq. 2.3): `W = A (h^2 - r^2)^3` for `r <= h`,
/// `A = 4 / (π h^8)` in 2-D and `315 / (64 π h^9)` in 3-D.
#[derive(Clone, Copy, Debug)]
pub struct Poly6<R: Real = f64> {
    h: R,
    h2: R,
    a: R,
}

impl<R: Real> Poly6<R> {
    /// Poly6 with support radius `h`.
    pub fn new<const D: usize>(h: f64) -> Self {
        // ∫ (h^2 - r^2)^3 dV = S_D h^(6+D) ∫_0^1 (1 - q^2)^3 q^(D-1) dq.
        let radial: f64 = match D {
            1 => 16.0 / 35.0,
            2 => 1.0 / 8.0,
            _ => 16.0 / 315.0,
        };
        let a = 1.0 / (sphere_area::<D>() * radial * h.powi(6 + D as i32));
        Poly6 {
            h: R::of(h),
            h2: R::of(h * h),
            a: R::of(a),
        }
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for Poly6<R> {
    fn support(&self) -> f64 {
        self.h.f64()
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        Kernel::<D, R>::w_of_r2(self, r * r)
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        let d = self.h2 - r * r;
        if d > R::ZERO {
            R::of(-6.0) * self.a * r * d * d
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw_over_r(&self, r: R) -> R {
        let d = self.h2 - r * r;
        if d > R::ZERO {
            R::of(-6.0) * self.a * d * d
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn w_of_r2(&self, r2: R) -> R {
        let d = self.h2 - r2;
        if d > R::ZERO {
            self.a * d * d * d
        } else {
            R::ZERO
        }
    }
}

/// `1 - r/h` for the report's kernels of support `h`.
#[inline(always)]
fn one_minus<R: Real>(r: R, inv_h: R) -> R {
    R::ONE - r * inv_h
}

/// Linear kernel (report eq. 2.4, Clavet et al. 2005): `W = B (1 - r/h)` for `r <= h`,
/// `B = 3 / (π h^2)` in 2-D and `3 / (π h^3)` in 3-D.
#[derive(Clone, Copy, Debug)]
pub struct Linear<R: Real = f64> {
    h: R,
    inv_h: R,
    b: R,
}

impl<R: Real> Linear<R> {
    /// Linear kernel with support radius `h`.
    pub fn new<const D: usize>(h: f64) -> Self {
        Linear {
            h: R::of(1.0 / (1.0 / h)),
            inv_h: R::of(1.0 / h),
            b: R::of(power_norm::<D>(1, h)),
        }
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for Linear<R> {
    fn support(&self) -> f64 {
        1.0 / self.inv_h.f64()
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        let s = one_minus(r, self.inv_h);
        if s > R::ZERO {
            self.b * s
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        if r < self.h {
            -self.b * self.inv_h
        } else {
            R::ZERO
        }
    }
}

/// Clavet et al. (2005) density kernel `W = C (1 - r/h)^2`, `C = 6 / (π h^2)` in 2-D and
/// `15 / (2 π h^3)` in 3-D.
#[derive(Clone, Copy, Debug)]
pub struct Clavet2005Quadratic<R: Real = f64> {
    inv_h: R,
    c: R,
}

impl<R: Real> Clavet2005Quadratic<R> {
    /// Quadratic Clavet kernel with support radius `h`.
    pub fn new<const D: usize>(h: f64) -> Self {
        Clavet2005Quadratic {
            inv_h: R::of(1.0 / h),
            c: R::of(power_norm::<D>(2, h)),
        }
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for Clavet2005Quadratic<R> {
    fn support(&self) -> f64 {
        1.0 / self.inv_h.f64()
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        let s = one_minus(r, self.inv_h);
        if s > R::ZERO {
            self.c * s * s
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        let s = one_minus(r, self.inv_h);
        if s > R::ZERO {
            R::of(-2.0) * self.c * s * self.inv_h
        } else {
            R::ZERO
        }
    }
}

/// Clavet et al. (2005) near-density kernel `W = C (1 - r/h)^3`, `C = 10 / (π h^2)` in 2-D and
/// `15 / (π h^3)` in 3-D.
#[derive(Clone, Copy, Debug)]
pub struct Clavet2005Cubic<R: Real = f64> {
    inv_h: R,
    c: R,
}

impl<R: Real> Clavet2005Cubic<R> {
    /// Cubic Clavet kernel with support radius `h`.
    pub fn new<const D: usize>(h: f64) -> Self {
        Clavet2005Cubic {
            inv_h: R::of(1.0 / h),
            c: R::of(power_norm::<D>(3, h)),
        }
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for Clavet2005Cubic<R> {
    fn support(&self) -> f64 {
        1.0 / self.inv_h.f64()
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        let s = one_minus(r, self.inv_h);
        if s > R::ZERO {
            self.c * s * s * s
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        let s = one_minus(r, self.inv_h);
        if s > R::ZERO {
            R::of(-3.0) * self.c * s * s * self.inv_h
        } else {
            R::ZERO
        }
    }
}

/// Spiky kernel (Desbrun & Gascuel 1996, Müller et al. 2003): `W = C (h - r)^3`,
/// `C = 10 / (π h^5)` in 2-D and `15 / (π h^6)` in 3-D. Its gradient does not vanish at
/// `r = 0`, which keeps particles from clumping under pressure.
#[derive(Clone, Copy, Debug)]
pub struct Spiky<R: Real = f64>(Clavet2005Cubic<R>);

impl<R: Real> Spiky<R> {
    /// Spiky kernel with support radius `h`; `C (h - r)^3 = C h^3 (1 - r/h)^3`.
    pub fn new<const D: usize>(h: f64) -> Self {
        Spiky(Clavet2005Cubic::new::<D>(h))
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for Spiky<R> {
    fn support(&self) -> f64 {
        Kernel::<D, R>::support(&self.0)
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        Kernel::<D, R>::w(&self.0, r)
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        Kernel::<D, R>::dw(&self.0, r)
    }
}

/// Cubic B-spline (Monaghan & Lattanzio 1985; Monaghan 1992), support `2h`, `q = r/h`:
/// `W = σ/h^D (1 - 3/2 q^2 + 3/4 q^3)` for `q < 1`, `σ/h^D (2 - q)^3 / 4` for `1 <= q < 2`,
/// `σ = 10 / (7π)` in 2-D and `1/π` in 3-D.
#[derive(Clone, Copy, Debug)]
pub struct CubicSpline<R: Real = f64> {
    inv_h: R,
    s: R,
}

impl<R: Real> CubicSpline<R> {
    /// Cubic spline with smoothing length `h` (support `2h`).
    pub fn new<const D: usize>(h: f64) -> Self {
        let sigma = match D {
            1 => 2.0 / 3.0,
            2 => 10.0 / (7.0 * PI),
            _ => 1.0 / PI,
        };
        CubicSpline {
            inv_h: R::of(1.0 / h),
            s: R::of(sigma / h.powi(D as i32)),
        }
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for CubicSpline<R> {
    fn support(&self) -> f64 {
        2.0 / self.inv_h.f64()
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        let (c, q) = (R::of, r * self.inv_h);
        if q < R::ONE {
            self.s * (R::ONE - c(1.5) * q * q + c(0.75) * q * q * q)
        } else if q < c(2.0) {
            let t = c(2.0) - q;
            self.s * c(0.25) * t * t * t
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        let (c, q) = (R::of, r * self.inv_h);
        if q < R::ONE {
            self.s * self.inv_h * (c(-3.0) * q + c(2.25) * q * q)
        } else if q < c(2.0) {
            let t = c(2.0) - q;
            -self.s * self.inv_h * c(0.75) * t * t
        } else {
            R::ZERO
        }
    }
}

/// Wendland C2 (Wendland 1995), support `2h`, `q = r/h`: `W = α (1 - q/2)^4 (2q + 1)`,
/// `α = 7 / (4π h^2)` in 2-D and `21 / (16π h^3)` in 3-D (as in DualSPHysics);
/// `dW/dr = -5 α q (1 - q/2)^3 / h`.
#[derive(Clone, Copy, Debug)]
pub struct WendlandC2<R: Real = f64> {
    inv_h: R,
    alpha: R,
}

impl<R: Real> WendlandC2<R> {
    /// Wendland C2 with smoothing length `h` (support `2h`).
    pub fn new<const D: usize>(h: f64) -> Self {
        let alpha = match D {
            1 => 3.0 / (4.0 * h),
            2 => 7.0 / (4.0 * PI * h * h),
            _ => 21.0 / (16.0 * PI * h * h * h),
        };
        WendlandC2 {
            inv_h: R::of(1.0 / h),
            alpha: R::of(alpha),
        }
    }
}

impl<const D: usize, R: Real> Kernel<D, R> for WendlandC2<R> {
    fn support(&self) -> f64 {
        2.0 / self.inv_h.f64()
    }
    #[inline(always)]
    fn w(&self, r: R) -> R {
        let (c, q) = (R::of, r * self.inv_h);
        if q < c(2.0) {
            let t = R::ONE - c(0.5) * q;
            let t2 = t * t;
            self.alpha * t2 * t2 * (c(2.0) * q + R::ONE)
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw(&self, r: R) -> R {
        let (c, q) = (R::of, r * self.inv_h);
        if q < c(2.0) {
            let t = R::ONE - c(0.5) * q;
            c(-5.0) * self.alpha * q * t * t * t * self.inv_h
        } else {
            R::ZERO
        }
    }
    #[inline(always)]
    fn dw_over_r(&self, r: R) -> R {
        let (c, q) = (R::of, r * self.inv_h);
        if q < c(2.0) {
            let t = R::ONE - c(0.5) * q;
            c(-5.0) * self.alpha * t * t * t * self.inv_h * self.inv_h
        } else {
            R::ZERO
        }
    }
}

/// The kernel tag of an experiment definition (`kernel = "wendland_c2"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// [`Poly6`], support `h`.
    Poly6,
    /// [`Linear`], support `h`.
    Linear,
    /// [`Clavet2005Quadratic`], support `h`.
    Clavet2005Quadratic,
    /// [`Clavet2005Cubic`], support `h`.
    Clavet2005Cubic,
    /// [`Spiky`], support `h`.
    Spiky,
    /// [`CubicSpline`], support `2h`.
    CubicSpline,
    /// [`WendlandC2`], support `2h`.
    WendlandC2,
}

impl KernelKind {
    /// Every kernel, for tests and listings.
    pub const ALL: [KernelKind; 7] = [
        KernelKind::Poly6,
        KernelKind::Linear,
        KernelKind::Clavet2005Quadratic,
        KernelKind::Clavet2005Cubic,
        KernelKind::Spiky,
        KernelKind::CubicSpline,
        KernelKind::WendlandC2,
    ];

    /// Support radius over smoothing length: 1 for the report's kernels, 2 for the spline and
    /// Wendland kernels.
    pub fn support_factor(self) -> f64 {
        match self {
            KernelKind::CubicSpline | KernelKind::WendlandC2 => 2.0,
            _ => 1.0,
        }
    }
}

/// Calls `$body` with `$k` bound to the concrete kernel for `$kind`, in the floating-point
/// type `$r` (`f64` when left out), so that generic code is monomorphised once per kernel and
/// the kernel is inlined in the pair loops.
#[macro_export]
macro_rules! with_kernel {
    ($kind:expr, $d:tt, $h:expr, |$k:ident| $body:expr) => {
        $crate::with_kernel!($kind, $d, f64, $h, |$k| $body)
    };
    ($kind:expr, $d:tt, $r:ty, $h:expr, |$k:ident| $body:expr) => {{
        use $crate::sim::kernel::*;
        match $kind {
            KernelKind::Poly6 => {
                let $k = Poly6::<$r>::new::<$d>($h);
                $body
            }
            KernelKind::Linear => {
                let $k = Linear::<$r>::new::<$d>($h);
                $body
            }
            KernelKind::Clavet2005Quadratic => {
                let $k = Clavet2005Quadratic::<$r>::new::<$d>($h);
                $body
            }
            KernelKind::Clavet2005Cubic => {
                let $k = Clavet2005Cubic::<$r>::new::<$d>($h);
                $body
            }
            KernelKind::Spiky => {
                let $k = Spiky::<$r>::new::<$d>($h);
                $body
            }
            KernelKind::CubicSpline => {
                let $k = CubicSpline::<$r>::new::<$d>($h);
                $body
            }
            KernelKind::WendlandC2 => {
                let $k = WendlandC2::<$r>::new::<$d>($h);
                $body
            }
        }
    }};
}
