//! The symmetric pressure force of Monaghan (1992).

use super::{Fields, Pair, PressureForce, Resolve};
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// Symmetric form `a_i = -Σ_j m_j (p_i/ρ_i^2 + p_j/ρ_j^2) ∇_i W_ij` (Monaghan 1992):
/// antisymmetric in i and j, so linear momentum is conserved to round-off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Monaghan1992 {}

impl Check for Monaghan1992 {}

impl<const D: usize, R: Real> PressureForce<D, R> for Monaghan1992 {
    type Ready = ();
    /// `p_i/ρ_i^2`.
    type Own = R;

    fn resolve(&self, _: &Resolve) {}

    #[inline(always)]
    fn own(_: &(), i: usize, f: &Fields<D, R>) -> R {
        f.p_rho2[i]
    }

    #[inline(always)]
    fn accel(_: &(), p_rho2_i: &R, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        let j = pair.j;
        pair.grad * (-f.mass[j] * (*p_rho2_i + f.p_rho2[j]))
    }

    /// `p_i/ρ_i^2 + p_j/ρ_j^2` once: IEEE addition commutes, and `∇_j W_ji = -∇_i W_ij`
    /// exactly, so `j`'s term is the one its own side computes.
    #[inline(always)]
    fn accel_both(
        _: &(),
        p_rho2_i: &R,
        p_rho2_j: &R,
        f: &Fields<D, R>,
        pair: &Pair<D, R>,
        i: usize,
    ) -> (Vector<D, R>, Vector<D, R>) {
        pair.symmetric_terms(f.mass, i, *p_rho2_i + *p_rho2_j)
    }
}
