//! The report's Clavet viscosity (eq. 2.2).

use super::{Fields, Pair, Resolve, ViscousForce};
use crate::sim::forces::Check;
use crate::sim::kernel::{Kernel, Linear};
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// The report's Clavet viscosity (eq. 2.2) as a force: for approaching pairs
/// (`u = v_ij · r̂_ij > 0`, `r̂_ij` from i to j) `a_i -= (1/m_i) (σ u + β u^2) L_ij r̂_ij`,
/// with `L` the linear kernel of the support radius. With `integrator = "clavet2005"` the
/// same coefficients give Clavet's velocity impulses instead.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clavet2005 {
    /// Linear coefficient σ (report units); default 0.
    #[serde(default)]
    pub sigma: f64,
    /// Quadratic coefficient β (report units); default 0.
    #[serde(default)]
    pub beta: f64,
}

impl Check for Clavet2005 {}

/// The resolved viscosity: the linear kernel and the coefficients.
#[derive(Clone, Copy, Debug)]
pub struct Ready<R: Real> {
    lin: Linear<R>,
    sigma: R,
    beta: R,
}

impl<const D: usize, R: Real> ViscousForce<D, R> for Clavet2005 {
    type Ready = Ready<R>;
    /// `1 / m_i`.
    type Own = R;

    fn resolve(&self, r: &Resolve) -> Ready<R> {
        Ready {
            lin: Linear::new::<D>(r.support),
            sigma: R::of(self.sigma),
            beta: R::of(self.beta),
        }
    }

    #[inline(always)]
    fn own(_: &Ready<R>, i: usize, f: &Fields<D, R>) -> R {
        f.inv_mass[i]
    }

    #[inline(always)]
    fn accel(ready: &Ready<R>, inv_m_i: &R, _: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        // Receding pairs (`u <= 0`) give a zero term through `max` rather than a branch; the
        // pair's `1/r` and `1/m_i` replace the divisions.
        let u = (-pair.vij.dot(pair.rij) * pair.inv_r).max(R::ZERO);
        let lin = Kernel::<D, R>::w(&ready.lin, pair.r);
        pair.rij * ((ready.sigma * u + ready.beta * u * u) * lin * (*inv_m_i * pair.inv_r))
    }
}
