//! The two pressure solves of DFSPH as Jacobi iterations on the cached lists: the error of
//! every fluid particle from the current velocities and the pressure change it asks for,
//! and the velocity change of all the pressure changes (see the module documentation of [`crate::sim::dfsph`]).

use super::lists::Lists;
use super::MIN_CHUNK;
use crate::sim::particles::Kind;
use crate::sim::vector::Vector;
use rayon::prelude::*;

/// Which constraint a solve holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    /// The density does not change (`Dρ/Dt = 0`): the divergence-free solve, at the end of
    /// the step.
    Divergence,
    /// The density predicted at the end of the step is the rest density: the constant-density
    /// solve, whose pressure is the fluid's.
    Density,
}

/// One solve's view of the lists and its work buffers.
pub(super) struct Solve<'a, const D: usize> {
    pub lists: &'a Lists<D>,
    /// The lowest pressure of each particle, `-p_h` under the hydrostatic reference of the
    /// density solve ([`super::reference`]); empty for zero.
    pub floor: &'a [f64],
    /// Pressure change of each particle (Pa).
    pub dp: &'a mut [f64],
    /// The extrapolated wall changes, before they are moved into `dp`.
    pub wall_dp: &'a mut [f64],
    /// Error left at each particle (`max(e_i, 0)`).
    pub err: &'a mut [f64],
    /// The pressures of the previous iteration (fluid), for the Chebyshev acceleration.
    pub previous: &'a mut [f64],
    /// The Chebyshev weight `w_k` of the next update; 1 is plain Jacobi.
    pub weight: f64,
    pub dt: f64,
    pub mode: Mode,
    /// Number of fluid particles.
    pub fluid: usize,
    /// Subtracted from every constraint `C_i` of the density solve: the fluid's mean
    /// `C` when it fills its container, else 0.
    pub offset: f64,
}

impl<const D: usize> Solve<'_, D> {
    /// The warm start: the pressures `warm * pres` of the fluid, applied as the first change
    /// from zero; the wall pressures start from zero.
    pub fn start(&mut self, pres: &mut [f64], kind: &[Kind], warm: f64) {
        self.dp
            .par_iter_mut()
            .zip(pres.par_iter_mut())
            .zip(kind.par_iter())
            .with_min_len(MIN_CHUNK)
            .for_each(|((d, x), k)| {
                *d = if k.is_fluid() { warm * *x } else { 0.0 };
                *x = *d;
            });
        self.previous.iter_mut().for_each(|q| *q = 0.0);
        self.wall_dp.iter_mut().for_each(|w| *w = 0.0);
    }

    /// In the density solve, the wall pressures that follow from the fluid's `pres`
    /// (Adami et al. 2012), `p_b = max(0, Σ_f w_bf p_f + h_b)` with the Shepard weights
    /// `w_bf` and the hydrostatic term `h_b`, as changes in `wall_dp` (added to the wall
    /// pressures by the next [`Solve::residual`]); nothing in the divergence-free solve,
    /// whose walls mirror the fluid.
    pub fn extrapolate(&mut self, pres: &[f64], kind: &[Kind]) {
        if self.mode == Mode::Divergence {
            return;
        }
        let lists = self.lists;
        let floors = self.floor;
        let floor = |i: usize| floors.get(i).copied().unwrap_or(0.0);
        self.wall_dp
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(b, out)| {
                *out = 0.0;
                if kind[b].is_fluid() {
                    return;
                }
                let mut p = lists.hydrostatic[b];
                for s in lists.range(b) {
                    p += lists.shepard[s] * pres[lists.nbr[s] as usize];
                }
                *out = p.max(floor(b)) - pres[b];
            });
    }

    /// Adds the pressure force of the changes `dp` (fluid) and `wall_dp` (walls) over `dt`
    /// to the fluid velocities (`m_i = ρ0_i V_i`) in the symmetric form
    /// `Δv_i = -dt (κ V_i/m_i) [Σ_f V_f (Δp_i + Δp_f) ∇W_if + Σ_b V_b (Δp_i + Δp_b) ∇W_ib]`,
    /// the walls extrapolated in the density solve and mirrored (`p_b = p_i`) in the
    /// divergence-free solve.
    pub fn apply(&mut self, vel: &mut [Vector<D>], kind: &[Kind]) {
        let lists = self.lists;
        let (dp, wall_dp): (&[f64], &[f64]) = (self.dp, self.wall_dp);
        let (vol, scale) = (&lists.vol[..], self.dt * lists.kappa);
        let mirrored = self.mode == Mode::Divergence;
        vel.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, v)| {
                if !kind[i].is_fluid() {
                    return;
                }
                let own = dp[i];
                let mut sum = Vector::<D>::ZERO;
                let (nbr, grad) = lists.fluid_slots(i);
                for (&j, &g) in nbr.iter().zip(grad) {
                    sum += g * (dp[j as usize] + own);
                }
                let (nbr, grad) = lists.wall_slots(i);
                for (&b, &g) in nbr.iter().zip(grad) {
                    let wall = if mirrored { own } else { wall_dp[b as usize] };
                    sum += g * (wall + own);
                }
                *v -= sum * (scale * vol[i] / lists.inertia[i]);
            });
    }

    /// The error of every fluid particle with a constraint at the current velocities, and
    /// the relaxed pressure that cancels it, `p_i ← max(0, p_i + ω α_i e_i/dt²)`, with its
    /// change in `dp` (the wall pressures take their changes of [`Solve::extrapolate`]);
    /// returns the mean error over the fluid.
    pub fn residual(&mut self, pres: &mut [f64], vel: &[Vector<D>], kind: &[Kind]) -> f64 {
        let lists = self.lists;
        let (dt, mode) = (self.dt, self.mode);
        let scale = lists.omega / (dt * dt);
        let wall_dp: &[f64] = self.wall_dp;
        let (weight, offset) = (self.weight, self.offset);
        let floors = self.floor;
        self.dp
            .par_iter_mut()
            .zip(self.err.par_iter_mut())
            .zip(pres.par_iter_mut())
            .zip(self.previous.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (((dp, err), pi), prev))| {
                *dp = 0.0;
                *err = 0.0;
                if !kind[i].is_fluid() {
                    *pi += wall_dp[i];
                    return;
                }
                let site = &lists.sites[i];
                if mode == Mode::Divergence && !site.active {
                    return;
                }
                let vi = vel[i];
                let mut rate = 0.0;
                let (nbr, grad) = lists.fluid_slots(i);
                for (&j, &g) in nbr.iter().zip(grad) {
                    rate += (vi - vel[j as usize]).dot(g);
                }
                let (_, grad) = lists.wall_slots(i);
                for &g in grad {
                    rate += vi.dot(g);
                }
                let e = match mode {
                    Mode::Density => site.c - offset + dt * rate,
                    Mode::Divergence => dt * rate,
                };
                // A compression is an error; so is an expansion while the particle has a
                // pressure to give up (the part of it that its pressure can undo): the error of
                // the complementarity `p >= 0, e >= 0, p e = 0`.
                let step = site.alpha * scale;
                let floor = floors.get(i).copied().unwrap_or(0.0);
                *err = if e >= 0.0 {
                    e
                } else if step > 0.0 {
                    (-e).min((*pi - floor) / step)
                } else {
                    0.0
                };
                let jacobi = *pi + step * e;
                let next = (weight * (jacobi - *prev) + *prev).max(floor);
                *prev = *pi;
                *dp = next - *pi;
                *pi = next;
            });
        let total: f64 = self.err.iter().sum();
        total / self.fluid.max(1) as f64
    }

    /// Takes back the pressure changes of the last [`Solve::residual`], which no velocity
    /// has seen: the solve ends with the pressures its velocities hold.
    pub fn finish(&mut self, pres: &mut [f64]) {
        pres.par_iter_mut()
            .zip(self.dp.par_iter())
            .with_min_len(MIN_CHUNK)
            .for_each(|(p, d)| *p -= d);
    }
}
