//! The Laplacian viscosity of Müller et al. (2003), the report's eq. 1.13.

use super::{Fields, Pair, Resolve, ViscousForce};
use crate::sim::forces::{Check, MAX_KINDS};
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Laplacian viscosity of Müller et al. (2003) (report eq. 1.13, made Galilean invariant):
/// `a_i = (μ_i/ρ_i) Σ_j m_j (v_j - v_i)/ρ_j ∇²W_visc(r_ij)`, `∇²W_visc = 40 (H - r)/(π H^5)`
/// in 2-D and `45 (H - r)/(π H^6)` in 3-D (H the support radius); `μ = ρ0 ν` from each
/// fluid's viscosity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mueller2003 {}

impl Check for Mueller2003 {}

/// `∇²W_visc(r)` of Müller et al. (2003) for support `H`: `40 (H - r)/(π H^5)` in 2-D,
/// `45 (H - r)/(π H^6)` in 3-D. The constant makes `Σ_j V_j (A_j - A_i) ∇²W` exact for
/// quadratic fields.
#[derive(Clone, Copy, Debug)]
pub struct MuellerLaplacian<R: Real = f64> {
    support: R,
    c: R,
}

impl<R: Real> MuellerLaplacian<R> {
    /// The Laplacian for support radius `support` in `D` dimensions.
    pub fn new<const D: usize>(support: f64) -> Self {
        let c = match D {
            2 => 40.0 / (PI * support.powi(5)),
            3 => 45.0 / (PI * support.powi(6)),
            _ => 2.0 * 3.0 / support.powi(3),
        };
        MuellerLaplacian {
            support: R::of(support),
            c: R::of(c),
        }
    }

    /// `∇²W_visc(r)`.
    #[inline(always)]
    pub fn at(&self, r: R) -> R {
        (self.c * (self.support - r)).max(R::ZERO)
    }
}

/// The resolved viscosity: the Laplacian and `μ` of each fluid kind.
#[derive(Clone, Copy, Debug)]
pub struct Ready<R: Real> {
    lap: MuellerLaplacian<R>,
    mu: [R; MAX_KINDS],
}

/// Particle `i`'s `μ_i` and `ρ_i`.
#[derive(Clone, Copy)]
pub struct Own<R> {
    mu: R,
    rho: R,
}

impl<const D: usize, R: Real> ViscousForce<D, R> for Mueller2003 {
    type Ready = Ready<R>;
    type Own = Own<R>;
    const PHYSICAL: bool = true;

    fn resolve(&self, r: &Resolve) -> Ready<R> {
        Ready {
            lap: MuellerLaplacian::new::<D>(r.support),
            mu: r.dynamic_viscosity().map(R::of),
        }
    }

    #[inline(always)]
    fn own(ready: &Ready<R>, i: usize, f: &Fields<D, R>) -> Own<R> {
        Own {
            mu: ready.mu[f.kind[i].index()],
            rho: f.rho[i],
        }
    }

    #[inline(always)]
    fn accel(ready: &Ready<R>, own: &Own<R>, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        let j = pair.j;
        let lap = ready.lap.at(pair.r);
        pair.vij * (-own.mu * f.mass[j] * lap / (own.rho * f.rho[j]))
    }
}
