//! The volume form of the pressure force of Solenthaler & Pajarola (2008).

use super::{Fields, Pair, PressureForce, Resolve};
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};

/// Volume form of Solenthaler & Pajarola (2008) for density contrast:
/// `a_i = -(1/m_i) Σ_j (p_i V_i^2 + p_j V_j^2) ∇_i W_ij`, `V = m/ρ` (with number density,
/// `V = 1/δ`), so a light particle next to heavy ones feels no spurious tension.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolenthalerPajarola2008 {}

impl Check for SolenthalerPajarola2008 {}

/// Particle `i`'s mass, pressure and volume.
#[derive(Clone, Copy)]
pub struct Own<R> {
    m: R,
    p: R,
    vol: R,
}

impl<const D: usize, R: Real> PressureForce<D, R> for SolenthalerPajarola2008 {
    type Ready = ();
    type Own = Own<R>;

    fn resolve(&self, _: &Resolve) {}

    #[inline(always)]
    fn own(_: &(), i: usize, f: &Fields<D, R>) -> Own<R> {
        Own {
            m: f.mass[i],
            p: f.p[i],
            vol: f.vol[i],
        }
    }

    #[inline(always)]
    fn accel(_: &(), own: &Own<R>, f: &Fields<D, R>, pair: &Pair<D, R>) -> Vector<D, R> {
        let j = pair.j;
        let (p_j, v_j) = (f.p[j], f.vol[j]);
        pair.grad * (-(own.p * own.vol * own.vol + p_j * v_j * v_j) / own.m)
    }
}
