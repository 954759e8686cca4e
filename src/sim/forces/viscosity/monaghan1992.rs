//! The artificial viscosity of Monaghan (1992).

use super::{Fields, Pair, Resolve, ViscousForce};
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// Artificial viscosity of Monaghan (1992): for approaching pairs (`v_ij · r_ij < 0`),
/// `Π_ij = (-α c0 μ_ij + β μ_ij^2) / ρ̄_ij`, `μ_ij = h v_ij·r_ij / (r_ij^2 + 0.01 h^2)`,
/// `ρ̄_ij = (ρ_i + ρ_j)/2`, `a_i -= Σ_j m_j Π_ij ∇_i W_ij`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Monaghan1992 {
    /// α; default 0.01 (DualSPHysics).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// β; default 0.
    #[serde(default)]
    pub beta: f64,
}

fn default_alpha() -> f64 {
    0.01
}

impl Check for Monaghan1992 {}

/// The resolved viscosity: the coefficients, `c0` and `h`.
#[derive(Clone, Copy, Debug)]
pub struct Ready<R: Real> {
    alpha: R,
    beta: R,
    c0: R,
    h: R,
}

impl<const D: usize, R: Real> ViscousForce<D, R> for Monaghan1992 {
    type Ready = Ready<R>;
    /// `ρ_i`.
    type Own = R;

    fn resolve(&self, r: &Resolve) -> Ready<R> {
        Ready {
            alpha: R::of(self.alpha),
            beta: R::of(self.beta),
            c0: R::of(r.c0),
            h: R::of(r.h),
        }
    }

    #[inline(always)]
    fn own(_: &Ready<R>, i: usize, f: &Fields<D, R>) -> R {
        f.rho[i]
    }

    #[inline(always)]
    fn accel(ready: &Ready<R>, rho_i: &R, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        match ready.pi(*rho_i, f.rho[pair.j], pair) {
            Some(pi) => pair.grad * (-f.mass[pair.j] * pi),
            None => Vector::ZERO,
        }
    }

    /// `Π_ij` once: it is symmetric to the bit (`v_ji·r_ji` is `v_ij·r_ij`, IEEE addition
    /// commutes), and `∇_j W_ji = -∇_i W_ij` exactly, so `j`'s term is its own side's.
    #[inline(always)]
    fn accel_both(
        ready: &Ready<R>,
        rho_i: &R,
        rho_j: &R,
        f: &Fields<D, R>,
        pair: &Pair<D, R>,
        i: usize,
    ) -> (Vector<D, R>, Vector<D, R>) {
        match ready.pi(*rho_i, *rho_j, pair) {
            Some(pi) => pair.symmetric_terms(f.mass, i, pi),
            None => (Vector::ZERO, Vector::ZERO),
        }
    }
}

impl<R: Real> Ready<R> {
    /// `Π_ij` of an approaching pair, `None` for a receding one.
    #[inline(always)]
    fn pi<const D: usize>(&self, rho_i: R, rho_j: R, pair: &Pair<D, R>) -> Option<R> {
        let v_dot_r = pair.vij.dot(pair.rij);
        if v_dot_r >= R::ZERO {
            return None;
        }
        let mu = self.h * v_dot_r * pair.inv_r2_eta2;
        Some((-self.alpha * self.c0 * mu + self.beta * mu * mu) / (R::of(0.5) * (rho_i + rho_j)))
    }
}
