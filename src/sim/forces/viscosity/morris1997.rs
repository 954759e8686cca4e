//! The laminar viscosity of Morris et al. (1997).

use super::{Fields, Pair, Resolve, ViscousForce};
use crate::sim::forces::{Check, MAX_KINDS};
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// Laminar viscosity of Morris et al. (1997):
/// `a_i = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) (r_ij · ∇_i W_ij)/(r_ij^2 + 0.01 h^2) v_ij`,
/// `μ = ρ0 ν` from each fluid's rest density and kinematic viscosity (a wall neighbour takes
/// the fluid particle's μ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Morris1997 {}

impl Check for Morris1997 {}

/// Particle `i`'s `μ_i` and `ρ_i`.
#[derive(Clone, Copy)]
pub struct Own<R> {
    mu: R,
    rho: R,
}

impl<const D: usize, R: Real> ViscousForce<D, R> for Morris1997 {
    /// `μ` of each fluid kind.
    type Ready = [R; MAX_KINDS];
    type Own = Own<R>;
    const PHYSICAL: bool = true;

    fn resolve(&self, r: &Resolve) -> [R; MAX_KINDS] {
        r.dynamic_viscosity().map(R::of)
    }

    #[inline(always)]
    fn own(mu: &[R; MAX_KINDS], i: usize, f: &Fields<D, R>) -> Own<R> {
        Own {
            mu: mu[f.kind[i].index()],
            rho: f.rho[i],
        }
    }

    #[inline(always)]
    fn accel(mu: &[R; MAX_KINDS], own: &Own<R>, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        let j = pair.j;
        let mu_j = if f.kind[j].is_fluid() {
            mu[f.kind[j].index()]
        } else {
            own.mu
        };
        let c = f.mass[j] * (own.mu + mu_j) / (own.rho * f.rho[j]);
        pair.vij * (c * pair.r_dot_grad * pair.inv_r2_eta2)
    }
}
