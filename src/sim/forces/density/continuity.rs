//! The continuity equation (Monaghan 1992) in the form of Colagrossi & Landrini (2003).

use super::DensityMethod;
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// Continuity equation (Monaghan 1992) in the form of Colagrossi & Landrini (2003),
/// `dρ_i/dt = ρ_i Σ_j (m_j/ρ_j) (v_i - v_j) · ∇_i W_ij`, integrated in time; the choice of
/// weakly compressible SPH. It stays consistent across density contrasts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Continuity {}

impl Check for Continuity {}

impl<const D: usize, R: Real> DensityMethod<D, R> for Continuity {
    const RATE: bool = true;
}

/// The pair's term: `ρ_i V_j v_ij · ∇_i W_ij`, `V_j = m_j/ρ_j`.
#[inline(always)]
pub fn rate<const D: usize, R: Real>(rho_i: R, vol_j: R, vij: Vector<D, R>, grad: Vector<D, R>) -> R {
    rho_i * vol_j * vij.dot(grad)
}

/// The pair's terms of `i` and of `j`: [`rate`] from both sides, to the bit, with
/// `v_ij · ∇_i W_ij` once (`v_ji · ∇_j W_ji` is the same product of negated factors).
#[inline(always)]
pub fn rates<const D: usize, R: Real>(
    (rho_i, vol_i): (R, R),
    (rho_j, vol_j): (R, R),
    vij: Vector<D, R>,
    grad: Vector<D, R>,
) -> (R, R) {
    let v_dot_grad = vij.dot(grad);
    (rho_i * vol_j * v_dot_grad, rho_j * vol_i * v_dot_grad)
}
