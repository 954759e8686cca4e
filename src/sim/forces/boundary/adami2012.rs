//! Generalised wall boundary conditions (Adami et al. 2012).

use super::{WallMethod, WallState};
use crate::sim::forces::Check;
use crate::sim::real::Real;
use crate::sim::kernel::Kernel;
use crate::sim::vector::Vector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Generalised wall boundary of Adami et al. (2012): wall pressure extrapolated from the
/// fluid, `p_w = (Σ_f p_f W_wf + g · Σ_f ρ_f r_wf W_wf) / Σ_f W_wf`, wall density from the
/// inverse equation of state, wall velocity zero; `p_w` is clamped at zero so walls never pull
/// fluid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adami2012 {}

impl Check for Adami2012 {}

impl<const D: usize, R: Real> WallMethod<D, R> for Adami2012 {
    const SPH_WALLS: bool = true;

    fn wall_state<K: Kernel<D, R>>(k: &K, w: &mut WallState<'_, D, R>) {
        let sph = w.sph;
        let (p, rho) = (&*w.p, &*w.rho);
        let gravity = w.gravity;
        w.scratch
            .par_iter_mut()
            .enumerate()
            .with_min_len(crate::sim::MIN_CHUNK)
            .for_each(|(wall, out)| {
                if sph.kind[wall].is_fluid() {
                    return;
                }
                let (mut sw, mut spw, mut srw) = (R::ZERO, R::ZERO, Vector::<D, R>::ZERO);
                sph.list.for_each_neighbour(sph.pos, wall, |f, r_wf, r2| {
                    if sph.kind[f].is_fluid() {
                        let wk = k.w(r2.sqrt());
                        sw += wk;
                        spw += p[f] * wk;
                        srw += r_wf * (rho[f] * wk);
                    }
                });
                *out = pressure(spw, srw, sw, gravity);
            });
        let (eos, rest_density, scratch) = (w.eos, w.rest_density, &w.scratch[..]);
        w.p.par_iter_mut()
            .zip(w.rho.par_iter_mut())
            .enumerate()
            .with_min_len(crate::sim::MIN_CHUNK)
            .for_each(|(i, (p_i, rho_i))| {
                if !sph.kind[i].is_fluid() {
                    *p_i = scratch[i];
                    *rho_i = eos.density(scratch[i], rest_density);
                }
            });
    }
}

/// The wall pressure from the sums over fluid neighbours `f` of wall `w`:
/// `p_w = (Σ p_f W + g · Σ ρ_f r_wf W) / Σ W`, clamped at zero so walls never pull fluid.
#[inline(always)]
pub fn pressure<const D: usize, R: Real>(
    sum_pw: R,
    sum_rho_r_w: Vector<D, R>,
    sum_w: R,
    gravity: Vector<D, R>,
) -> R {
    if sum_w <= R::ZERO {
        return R::ZERO;
    }
    ((sum_pw + gravity.dot(sum_rho_r_w)) / sum_w).max(R::ZERO)
}
