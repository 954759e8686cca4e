//! The report's Clavet pressure force with near-pressure (eq. 2.1).

use super::{Fields, Pair, PressureForce, Resolve};
use crate::sim::forces::Check;
use crate::sim::kernel::{Kernel, Linear};
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// The report's Clavet pressure (eq. 2.1) with near-pressure, as a force:
/// `a_i = (1/m_i) Σ_j (p_j L_ij + p_j^near L_ij^2) r̂_ji`, with `L` the linear kernel
/// (eq. 2.4) of the support radius and `r̂_ji` the unit vector from j to i, so positive
/// pressure repels (the sign of Clavet et al. 2005). Near-pressure `p^near_i = k_near ρ^near_i`,
/// `ρ^near_i = m_i Σ_j W_ij^2` with the density kernel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clavet2005 {
    /// Near-pressure stiffness (report units); default 0 (no near-pressure).
    #[serde(default)]
    pub k_near: f64,
}

impl Check for Clavet2005 {}

/// The resolved force: the linear kernel and the near stiffness.
#[derive(Clone, Copy, Debug)]
pub struct Ready<R: Real> {
    lin: Linear<R>,
    k_near: R,
}

impl<const D: usize, R: Real> PressureForce<D, R> for Clavet2005 {
    type Ready = Ready<R>;
    /// `1 / m_i`.
    type Own = R;

    fn resolve(&self, r: &Resolve) -> Ready<R> {
        Ready {
            lin: Linear::new::<D>(r.support),
            k_near: R::of(self.k_near),
        }
    }

    #[inline(always)]
    fn near(ready: &Ready<R>) -> Option<R> {
        (ready.k_near != R::ZERO).then_some(ready.k_near)
    }

    #[inline(always)]
    fn own(_: &Ready<R>, i: usize, f: &Fields<D, R>) -> R {
        f.inv_mass[i]
    }

    #[inline(always)]
    fn accel(ready: &Ready<R>, inv_m_i: &R, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        let j = pair.j;
        let lin = Kernel::<D, R>::w(&ready.lin, pair.r);
        // `r̂_ji / m_i = r_ij (1/m_i) (1/r)`: products of reciprocals, no division per pair.
        pair.rij * ((f.p[j] * lin + f.near[j] * lin * lin) * (*inv_m_i * pair.inv_r))
    }
}
