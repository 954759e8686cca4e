//! The report's Clavet pressure force with near-pressure (eq. 2.1).

use super::{Fields, Pair, PressureForce, Resolve};
use crate::sim::forces::Check;
use crate::sim::kernel::{Kernel, Linear};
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
pub struct Ready {
    lin: Linear,
    k_near: f64,
}

impl<const D: usize> PressureForce<D> for Clavet2005 {
    type Ready = Ready;
    /// `1 / m_i`.
    type Own = f64;

    fn resolve(&self, r: &Resolve) -> Ready {
        Ready {
            lin: Linear::new::<D>(r.support),
            k_near: self.k_near,
        }
    }

    #[inline(always)]
    fn near(ready: &Ready) -> Option<f64> {
        (ready.k_near != 0.0).then_some(ready.k_near)
    }

    #[inline(always)]
    fn own(_: &Ready, i: usize, f: &Fields<D>) -> f64 {
        f.inv_mass[i]
    }

    #[inline(always)]
    fn accel(ready: &Ready, inv_m_i: &f64, f: &Fields<D>, pair: &Pair<D>) -> Vector<D> {
        let j = pair.j;
        let lin = Kernel::<D>::w(&ready.lin, pair.r);
        // `r̂_ji / m_i = r_ij (1/m_i) (1/r)`: products of reciprocals, no division per pair.
        pair.rij * ((f.p[j] * lin + f.near[j] * lin * lin) * (inv_m_i * pair.inv_r))
    }
}
