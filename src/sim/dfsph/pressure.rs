//! The two pressure solves of DFSPH as Jacobi iterations on the cached lists: the error of
//! every fluid particle from the current velocities and the pressure change it asks for,
//! the wall pressures extrapolated from the new fluid pressures, and the velocity change of
//! all the pressure changes (see the module documentation of [`crate::sim::dfsph`]).

use super::lists::Lists;
use super::MIN_CHUNK;
use crate::sim::particles::Kind;
use crate::sim::vector::Vector;
use rayon::prelude::*;

/// Which constraint a solve holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    /// The density does not change (`Dρ/Dt = 0`): the divergence-free solve, whose
    /// pressure is the fluid's, in the difference form
    /// `a_i = -(κ V_i/m_i) Σ_j V_j (p_j - p_i) ∇W_ij`, walls and free-surface particles
    /// extrapolated with the hydrostatic term.
    Divergence,
    /// The density predicted at the end of the step is the rest density: the density
    /// correction, in the symmetric form `a_i = -(κ V_i/m_i) Σ_j V_j (p_i + p_j) ∇W_ij`.
    Density,
}

/// One solve's view of the lists and its work buffers.
pub(super) struct Solve<'a, const D: usize> {
    pub lists: &'a Lists<D>,
    /// Pressure change of each particle (Pa).
    pub dp: &'a mut [f64],
    /// The extrapolated changes, before they are moved into `dp`.
    pub extrapolated: &'a mut [f64],
    /// Error left at each particle (`max(e_i, 0)`).
    pub err: &'a mut [f64],
    pub dt: f64,
    pub mode: Mode,
    /// Number of fluid particles.
    pub fluid: usize,
}

impl<const D: usize> Solve<'_, D> {
    /// In the divergence-free solve, the pressures of walls and of fluid particles without
    /// an active constraint that follow from the active fluid's `pres + dp`, as changes in
    /// `dp`: `p_e = max(0, Σ_f w_ef p_f + h_e)` (Adami et al. 2012) with the Shepard weights
    /// `w_ef` and the hydrostatic term `h_e`. Nothing in the density solve, whose walls are
    /// mirrored.
    pub fn extrapolate(&mut self, pres: &[f64], kind: &[Kind]) {
        if self.mode == Mode::Density {
            return;
        }
        let lists = self.lists;
        let dp: &[f64] = self.dp;
        self.extrapolated
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(e, out)| {
                *out = 0.0;
                if kind[e].is_fluid() && lists.sites[e].active {
                    return;
                }
                let mut p = lists.hydrostatic[e];
                for s in lists.range(e) {
                    let f = lists.nbr[s] as usize;
                    p += lists.shepard[s] * (pres[f] + dp[f]);
                }
                *out = p.max(0.0) - pres[e];
            });
        let extrapolated: &[f64] = self.extrapolated;
        self.dp
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(e, d)| {
                if !(kind[e].is_fluid() && lists.sites[e].active) {
                    *d = extrapolated[e];
                }
            });
    }

    /// Adds the pressure force of the changes `dp` over `dt` to the fluid velocities
    /// (`m_i = ρ0_i V_i`): in the divergence-free solve the difference form over fluid and
    /// walls, in the density solve the symmetric form with mirrored walls (`p_b = p_i`);
    /// then the changes to the pressures `pres`.
    pub fn apply(&mut self, pres: &mut [f64], vel: &mut [Vector<D>], kind: &[Kind]) {
        let lists = self.lists;
        let dp: &[f64] = self.dp;
        let (vol, scale) = (&lists.vol[..], self.dt * lists.kappa);
        let divergence = self.mode == Mode::Divergence;
        vel.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, v)| {
                if !kind[i].is_fluid() {
                    return;
                }
                let own = if divergence { -dp[i] } else { dp[i] };
                let mut sum = Vector::<D>::ZERO;
                for s in lists.range(i) {
                    let j = lists.nbr[s] as usize;
                    sum += lists.grad[s] * (vol[j] * (dp[j] + own));
                }
                for s in lists.wall_range(i) {
                    let b = lists.nbr[s] as usize;
                    let wall = if divergence { dp[b] } else { dp[i] };
                    sum += lists.grad[s] * (vol[b] * (wall + own));
                }
                *v -= sum * (scale * vol[i] / lists.inertia[i]);
            });
        pres.par_iter_mut()
            .zip(dp.par_iter())
            .with_min_len(MIN_CHUNK)
            .for_each(|(p, d)| *p += d);
    }

    /// The error of every fluid particle with a constraint at the current velocities, and
    /// the pressure change that cancels it, relaxed, `Δp_i = max(0, p_i + ω α_i e_i/dt²) -
    /// p_i`; returns the mean error over the fluid.
    pub fn residual(&mut self, pres: &[f64], vel: &[Vector<D>], kind: &[Kind]) -> f64 {
        let lists = self.lists;
        let (vol, dt, mode) = (&lists.vol[..], self.dt, self.mode);
        let scale = lists.omega / (dt * dt);
        self.dp
            .par_iter_mut()
            .zip(self.err.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (dp, err))| {
                *dp = 0.0;
                *err = 0.0;
                let site = &lists.sites[i];
                if !kind[i].is_fluid() || mode == Mode::Divergence && !site.active {
                    return;
                }
                let vi = vel[i];
                let mut rate = 0.0;
                for s in lists.range(i) {
                    let j = lists.nbr[s] as usize;
                    rate += vol[j] * (vi - vel[j]).dot(lists.grad[s]);
                }
                for s in lists.wall_range(i) {
                    rate += vol[lists.nbr[s] as usize] * vi.dot(lists.grad[s]);
                }
                let (e, alpha) = match mode {
                    Mode::Density => (site.c + dt * rate, site.alpha),
                    Mode::Divergence => (dt * rate, site.alpha_divergence),
                };
                *err = e.max(0.0);
                *dp = (pres[i] + alpha * e * scale).max(0.0) - pres[i];
            });
        let total: f64 = self.err.iter().sum();
        total / self.fluid.max(1) as f64
    }
}
