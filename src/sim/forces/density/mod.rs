//! Density: by summation over the neighbours before the forces, or by the continuity
//! equation, integrated in time (with optional diffusion).

use super::pressure::SphNeighbours;
use super::{method_family, Check};
use crate::sim::kernel::Kernel;
use crate::sim::real::Real;
use rayon::prelude::*;

/// A density method.
pub trait DensityMethod<const D: usize, R: Real = f64>: Check + Send + Sync {
    /// True when the density follows a rate equation (integrated by the integrator), false
    /// when it is summed at every evaluation.
    const RATE: bool;
    /// The summand of particle `j` for a kernel value `w` (summation methods).
    #[inline(always)]
    fn term(_m_j: R, _w: R) -> R {
        R::ZERO
    }
    /// The density of particle `i` from its sum (summation methods).
    #[inline(always)]
    fn density(_m_i: R, _sum: R) -> R {
        R::ZERO
    }
}

/// Sums the density of every fluid particle, `ρ_i = M::density(m_i, Σ_j M::term(m_j, W_ij))`,
/// self term included (nothing for a rate method), and in the same neighbour loop, when
/// `near_coef` is `Some(c)`, the near-pressure `near_i = c m_i Σ_j W_ij^2` of the pressure
/// force (zero for wall particles). With `block`, over blocks of that many consecutive
/// particles, each pair inside a block computed once (where the lists are
/// [`crate::sim::neighbours::NeighbourList::ascending_symmetric`]; the same sums to the bit,
/// see `summation_block`); with `None`, every pair from both of its sides.
pub fn summation_pass<const D: usize, R: Real, M: DensityMethod<D, R>, K: Kernel<D, R>>(
    k: &K,
    sph: &SphNeighbours<'_, D, R>,
    rho: &mut [R],
    near: &mut [R],
    near_coef: Option<R>,
    block: Option<usize>,
) {
    if M::RATE && near_coef.is_none() {
        return;
    }
    if let Some(len) = block.filter(|_| sph.list.ascending_symmetric()) {
        // Each pair inside a block computed once; the sums do not depend on the blocks (see
        // `summation_block`).
        rho.par_chunks_mut(len)
            .zip(near.par_chunks_mut(len))
            .enumerate()
            .for_each(|(b, (rho, near))| {
                summation_block::<D, R, M, K>(k, sph, b * len, rho, near, near_coef)
            });
        return;
    }
    rho.par_iter_mut()
        .zip(near.par_iter_mut())
        .enumerate()
        .with_min_len(crate::sim::MIN_CHUNK)
        .for_each(|(i, (rho_i, near_i))| {
            let (mut s, mut s2) = (R::ZERO, R::ZERO);
            if sph.kind[i].is_fluid() {
                sph.list.for_each_neighbour(sph.pos, i, |j, _, r2| {
                    if sph.counts(j) {
                        let w = k.w_of_r2(r2);
                        if !M::RATE {
                            s += M::term(sph.mass[j], w);
                        }
                        if near_coef.is_some() {
                            s2 += w * w;
                        }
                    }
                });
                if !M::RATE {
                    *rho_i = M::density(sph.mass[i], s);
                }
            }
            if let Some(c) = near_coef {
                *near_i = c * sph.mass[i] * s2;
            }
        });
}

/// [`summation_pass`] over the particles `lo..lo + rho.len()` (a block), for lists that are
/// [`crate::sim::neighbours::NeighbourList::ascending_symmetric`]: `W_ij` of each pair inside
/// the block is computed once and added to both particles' sums. The sums are accumulated in
/// `rho` and `near` and each is the one-sided pass's to the bit, for any block: a list is in
/// increasing index, so a particle's sum takes the neighbours below the block first (a pass
/// over the block), then those in the block below it (added by their own passes, which run
/// in increasing index before its own), then itself and those above it (see
/// `PairLoop::block` in `crate::sim::evaluate`).
fn summation_block<const D: usize, R: Real, M: DensityMethod<D, R>, K: Kernel<D, R>>(
    k: &K,
    sph: &SphNeighbours<'_, D, R>,
    lo: usize,
    rho: &mut [R],
    near: &mut [R],
    near_coef: Option<R>,
) {
    let hi = lo + rho.len();
    let fluid = |i: usize| sph.kind[i].is_fluid();
    // Neighbour `j`'s terms in a fluid particle's sums `s` (density) and `s2` (near-density).
    let add = |j: usize, w: R, s: &mut R, s2: &mut R| {
        if !M::RATE {
            *s += M::term(sph.mass[j], w);
        }
        if near_coef.is_some() {
            *s2 += w * w;
        }
    };
    for i in (lo..hi).filter(|&i| fluid(i)) {
        let (mut s, mut s2) = (R::ZERO, R::ZERO);
        sph.list
            .for_each_neighbour_between(sph.pos, i, 0, lo, |j, _, r2| {
                if sph.counts(j) {
                    add(j, k.w_of_r2(r2), &mut s, &mut s2);
                }
            });
        if !M::RATE {
            rho[i - lo] = s;
        }
        if near_coef.is_some() {
            near[i - lo] = s2;
        }
    }
    for i in lo..hi {
        let own = i - lo;
        let fluid_i = fluid(i);
        let (mut s, mut s2) = (R::ZERO, R::ZERO);
        if fluid_i {
            if !M::RATE {
                s = rho[own];
            }
            if near_coef.is_some() {
                s2 = near[own];
            }
        }
        // A wall particle only adds its terms to the fluid sums above it in the block.
        let upto = if fluid_i { usize::MAX } else { hi };
        if sph.counts(i) {
            sph.list
                .for_each_neighbour_between(sph.pos, i, i, upto, |j, _, r2| {
                    let push = j != i && j < hi && fluid(j);
                    let own_term = fluid_i && sph.counts(j);
                    if !(push || own_term) {
                        return;
                    }
                    let w = k.w_of_r2(r2);
                    if own_term {
                        add(j, w, &mut s, &mut s2);
                    }
                    if push {
                        add(i, w, &mut rho[j - lo], &mut near[j - lo]);
                    }
                });
        }
        if fluid_i && !M::RATE {
            rho[own] = M::density(sph.mass[i], s);
        }
        if let Some(c) = near_coef {
            near[own] = c * sph.mass[i] * s2;
        }
    }
}

method_family! {
    /// How density is obtained (`method.density`); default `continuity`.
    enum Density: DensityMethod, DensityVisitor {
        summation::Summation,
        number_density::NumberDensity,
        continuity::Continuity,
    }
}

impl Density {
    /// True for the continuity equation.
    pub fn is_rate(&self) -> bool {
        matches!(self, Density::Continuity(_))
    }
}

impl Default for Density {
    fn default() -> Self {
        Density::Continuity(Continuity {})
    }
}

/// Density diffusion added to the continuity equation (`method.density_diffusion`); default
/// none.
pub mod diffusion {
    pub use super::molteni_colagrossi2009::MolteniColagrossi2009;
    use serde::{Deserialize, Serialize};

    /// The diffusion term; one method so far.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum DensityDiffusion {
        /// [`MolteniColagrossi2009`].
        MolteniColagrossi2009(MolteniColagrossi2009),
    }

    impl DensityDiffusion {
        /// The coefficient δ.
        pub fn delta(&self) -> f64 {
            match self {
                DensityDiffusion::MolteniColagrossi2009(m) => m.delta,
            }
        }

        /// The method's own validation.
        pub fn check(&self) -> Result<(), String> {
            match self {
                DensityDiffusion::MolteniColagrossi2009(m) => super::Check::check(m),
            }
        }
    }
}

pub mod molteni_colagrossi2009;
