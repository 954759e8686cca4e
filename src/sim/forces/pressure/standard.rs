//! The report's standard pressure force (eq. 1.9).

use super::{Fields, Pair, PressureForce, Resolve};
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// The report's standard form (eq. 1.9) divided by `ρ_i` to give an acceleration:
/// `a_i = -(1/ρ_i) Σ_j p_j (m_j/ρ_j) ∇_i W_ij`. Not symmetric: momentum is not conserved.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Standard {}

impl Check for Standard {}

impl<const D: usize, R: Real> PressureForce<D, R> for Standard {
    type Ready = ();
    /// `1/ρ_i`.
    type Own = R;

    fn resolve(&self, _: &Resolve) {}

    #[inline(always)]
    fn own(_: &(), i: usize, f: &Fields<D, R>) -> R {
        R::ONE / f.rho[i]
    }

    #[inline(always)]
    fn accel(_: &(), inv_rho_i: &R, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        let j = pair.j;
        pair.grad * (-f.p[j] * f.vol[j] * *inv_rho_i)
    }
}
