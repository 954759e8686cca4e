//! Neighbour lists of the DFSPH solver, built once per step at the step's positions: for
//! each fluid particle its fluid and wall neighbours with the kernel gradient `∇_i W_ij`,
//! and its constraint `C_i`, Jacobi factor and whether its divergence constraint is
//! active; for each wall particle its fluid neighbours with their Shepard weights, for the
//! extrapolation of the wall pressure.

use super::{Setup, MIN_CHUNK};
use crate::sim::kernel::Kernel;
use crate::sim::neighbours::CellGrid;
use crate::sim::particles::Particles;
use crate::sim::vector::Vector;
use rayon::prelude::*;

/// A divergence constraint is active where a particle's neighbourhood holds at least this
/// fraction of the rest volume, `Σ_j V_j W_ij >= 0.6`.
const ACTIVE_FRACTION: f64 = 0.6;

/// The Jacobi relaxation is this over the largest eigenvalue of the diagonally scaled
/// pressure operator on the lattice (see [`lattice_spectral_radius`]).
const RELAXATION: f64 = 1.5;

/// Wave numbers sampled per axis over `[0, π/dx]` for [`lattice_spectral_radius`].
const WAVE_SAMPLES: usize = 48;

/// What one particle's iterations need of its own neighbourhood.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Site {
    /// `C_i = Σ_j V_j W_ij - 1`.
    pub c: f64,
    /// The Jacobi factor `α_i` of both solves (see the module documentation); 0 for a
    /// particle alone.
    pub alpha: f64,
    /// The divergence constraint is active.
    pub active: bool,
}

/// The lists: a fixed number of slots per particle (`stride`), grown when a particle has
/// more neighbours.
#[derive(Debug, Default)]
pub(super) struct Lists<const D: usize> {
    /// Volume of every fluid particle, `1/δ0` (m^D).
    pub v0: f64,
    /// Relaxation `ω` of the Jacobi iterations.
    pub omega: f64,
    /// The lattice factor `κ` of the pressure force (see [`lattice_gradient_factor`]).
    pub kappa: f64,
    /// Mass of each particle in the dynamics, `ρ0_i V_i` (0 for walls).
    pub inertia: Vec<f64>,
    /// Volume of each particle (fluid `v0`, walls their own).
    pub vol: Vec<f64>,
    pub stride: usize,
    /// Fluid neighbours of each particle (self excluded), in the first slots.
    pub count: Vec<u32>,
    /// Wall neighbours of each particle, in the last slots.
    pub walls: Vec<u32>,
    pub nbr: Vec<u32>,
    /// The neighbour's volume times the kernel gradient, `V_j ∇_i W_ij` (the volumes are
    /// fixed over a step, so every pass of the solves reads one vector per slot).
    pub grad: Vec<Vector<D>>,
    /// For the slots of a wall particle, the Shepard weights `W_bf / Σ_f W_bf` over its
    /// fluid neighbours `f`; for a fluid particle the kernel values.
    pub shepard: Vec<f64>,
    /// For a wall particle `b`, `Σ_f W_bf ρ0_f g·(x_b - x_f) / Σ_f W_bf` (Adami et al. 2012).
    pub hydrostatic: Vec<f64>,
    pub sites: Vec<Site>,
    scratch: Vec<f64>,
}

/// The lattice sum `Σ W(|x_n|)` over the points `x_n` of a square (cubic) lattice of spacing
/// `dx` within the support, self included, with the points other than self and their
/// kernel gradients.
fn lattice<const D: usize, K: Kernel<D>>(k: &K, dx: f64) -> (f64, Vec<(Vector<D>, Vector<D>)>) {
    let reach = (k.support() / dx).ceil() as i64;
    let side = 2 * reach + 1;
    let mut sum = 0.0;
    let mut points = Vec::new();
    for cell in 0..side.pow(D as u32) {
        let mut t = cell;
        let mut x = Vector::<D>::ZERO;
        for a in 0..D {
            x[a] = (t % side - reach) as f64 * dx;
            t /= side;
        }
        let r = x.norm();
        if r < k.support() {
            sum += k.w(r);
            if r > 0.0 {
                points.push((x, x * k.dw_over_r(r)));
            }
        }
    }
    (sum, points)
}

/// The largest eigenvalue of `D⁻¹ A`, `A = J M⁻¹ Jᵀ` the pressure operator of the density
/// constraints `C_i = Σ_j V W_ij - 1` on an infinite square (cubic) lattice and `D` its
/// diagonal, from the lattice's points `x_n` and gradients `∇W(x_n)`. A displacement
/// `û e^{ik·x}` changes every constraint by `û · b(k)`,
/// `b(k) = -i V Σ_n ∇W(x_n) sin(k·x_n)`, so the operator's eigenvalues are
/// `λ(k) = |Σ_n ∇W(x_n) sin(k·x_n)|² / Σ_n |∇W(x_n)|²`, sampled here over the Brillouin
/// zone. Jacobi iteration converges for a relaxation `ω < 2/λ_max`; `λ_max` is 2.12, 2.60,
/// 3.34 and 5.67 for Wendland C2 at `h` = 1, 1.3, 1.5 and 2 `dx`, so the plain iteration
/// (`ω = 1`, Bender & Koschier with their support of 2 `dx`) diverges at the usual smoothing
/// lengths.
fn lattice_spectral_radius<const D: usize>(points: &[(Vector<D>, Vector<D>)], dx: f64) -> f64 {
    let norm: f64 = points.iter().map(|(_, g)| g.norm2()).sum();
    if !(norm > 0.0) {
        return 1.0;
    }
    let mut largest = 0.0f64;
    for sample in 0..WAVE_SAMPLES.pow(D as u32) {
        let mut t = sample;
        let mut wave = Vector::<D>::ZERO;
        for a in 0..D {
            wave[a] =
                (t % WAVE_SAMPLES) as f64 * std::f64::consts::PI / ((WAVE_SAMPLES - 1) as f64 * dx);
            t /= WAVE_SAMPLES;
        }
        let b = points
            .iter()
            .fold(Vector::<D>::ZERO, |b, &(x, g)| b + g * wave.dot(x).sin());
        largest = largest.max(b.norm2() / norm);
    }
    largest
}

/// `κ = 1 / (V Σ_n x_{n,1}² |dW/dr|(r_n)/r_n)` over the lattice's points: the pressure force
/// `-κ V Σ_j V (p_i + p_j) ∇W_ij` is then exact for a linear pressure on the lattice, so a
/// lattice in its hydrostatic pressure is at rest. The sum is the discrete form of
/// `-∫ x ⊗ ∇W dV = I`, which the lattice misses by a few per cent at the usual smoothing
/// lengths: κ is 1.037 for Wendland C2 at `h` = 1.3 `dx`, 1.018 at 1.5 `dx`, 1.002 at 2 `dx`
/// (without it the hydrostatic pressure of such a lattice carries 96 % of the weight at
/// 1.3 `dx` and the column sinks into its bottom row).
fn lattice_gradient_factor<const D: usize>(points: &[(Vector<D>, Vector<D>)], v0: f64) -> f64 {
    // With ∇W(x) = x (dW/dr)/r, x_1 ∇W_1 = x_1² (dW/dr)/r.
    let s: f64 = points.iter().map(|(x, g)| -x[0] * g[0]).sum();
    if s > 0.0 {
        1.0 / (v0 * s)
    } else {
        1.0
    }
}

impl<const D: usize> Lists<D> {
    /// Sizes the buffers for the particles and computes the volumes: `v0` from the lattice,
    /// the walls' by Akinci et al. capped at `v0` (the grid is sorted here).
    pub fn start<K: Kernel<D>>(
        &mut self,
        k: &K,
        p: &mut Particles<D>,
        grid: &mut CellGrid<D>,
        dx: f64,
    ) {
        let n = p.len();
        let (sum, points) = lattice::<D, K>(k, dx);
        self.v0 = 1.0 / sum;
        self.omega = RELAXATION / lattice_spectral_radius(&points, dx).max(1.0);
        self.kappa = lattice_gradient_factor(&points, self.v0);
        self.stride = (1.5 * points.len() as f64).ceil() as usize + 8;
        grid.sort(p);
        let v0 = self.v0;
        let (pos, kind) = (&p.pos, &p.kind);
        self.vol = (0..n)
            .into_par_iter()
            .with_min_len(MIN_CHUNK)
            .map(|b| {
                let mut s = 0.0;
                if !kind[b].is_fluid() {
                    grid.for_each_neighbour(pos, b, |j, _, r2| {
                        if !kind[j].is_fluid() {
                            s += k.w(r2.sqrt());
                        }
                    });
                }
                if s > 0.0 {
                    v0.min(1.0 / s)
                } else {
                    v0
                }
            })
            .collect();
        self.count = vec![0; n];
        self.walls = vec![0; n];
        self.inertia = vec![0.0; n];
        self.sites = vec![Site::default(); n];
        self.scratch = vec![0.0; n];
        self.nbr = vec![0; n * self.stride];
        self.grad = vec![Vector::ZERO; n * self.stride];
        self.shepard = vec![0.0; n * self.stride];
        self.hydrostatic = vec![0.0; n];
    }

    /// After a sort by `perm` (new index `n` holds old index `perm[n]`): permutes the
    /// volumes and `other`, a per-particle quantity of the solver.
    pub fn permute(&mut self, perm: &[u32], other: &mut Vec<f64>) {
        for values in [&mut self.vol, other] {
            self.scratch.clear();
            self.scratch
                .extend(perm.iter().map(|&old| values[old as usize]));
            std::mem::swap(values, &mut self.scratch);
        }
    }

    /// Builds the lists, sites and densities at the current (sorted) positions.
    pub fn build<K: Kernel<D>>(
        &mut self,
        k: &K,
        p: &mut Particles<D>,
        grid: &CellGrid<D>,
        setup: &Setup<D>,
    ) {
        let rest = &setup.rest_density;
        for i in 0..p.len() {
            self.inertia[i] = if p.kind[i].is_fluid() {
                rest[p.kind[i].index()] * self.vol[i]
            } else {
                0.0
            };
        }
        loop {
            let longest = self.fill(k, p, grid);
            if longest <= self.stride {
                break;
            }
            // More neighbours than slots: grow (and allocate, rarely) and build again.
            self.stride = longest + 8;
            let n = p.len();
            self.nbr.resize(n * self.stride, 0);
            self.grad.resize(n * self.stride, Vector::ZERO);
            self.shepard.resize(n * self.stride, 0.0);
        }
        self.extrapolation(p, setup);
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                p.rho[i] = rest[p.kind[i].index()] * (1.0 + self.sites[i].c).max(1.0);
            }
        }
    }

    /// One pass over the grid; returns the longest list (which may exceed `stride`, and then
    /// not every entry was stored).
    fn fill<K: Kernel<D>>(&mut self, k: &K, p: &Particles<D>, grid: &CellGrid<D>) -> usize {
        let stride = self.stride;
        let w0 = k.w(0.0);
        let (pos, kind, vol, inertia) = (&p.pos[..], &p.kind[..], &self.vol[..], &self.inertia[..]);
        let kappa = self.kappa;
        self.sites
            .par_iter_mut()
            .zip(self.count.par_iter_mut())
            .zip(self.walls.par_iter_mut())
            .zip(self.nbr.par_chunks_mut(stride))
            .zip(self.grad.par_chunks_mut(stride))
            .zip(self.shepard.par_chunks_mut(stride))
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (((((site, count), walls), nbr), grad), shepard))| {
                *site = Site::default();
                *count = 0;
                *walls = 0;
                let fluid_i = kind[i].is_fluid();
                let mut sum_w = vol[i] * w0;
                let (mut g, mut wall_g, mut sq) = (Vector::<D>::ZERO, Vector::<D>::ZERO, 0.0);
                let (mut nf, mut nw) = (0usize, 0usize);
                grid.for_each_neighbour(pos, i, |j, rij, r2| {
                    let fluid_j = kind[j].is_fluid();
                    // A wall particle lists its fluid neighbours only.
                    if j == i || !(fluid_i || fluid_j) {
                        return;
                    }
                    let r = r2.sqrt();
                    let w = k.w(r);
                    sum_w += vol[j] * w;
                    if r2 == 0.0 && fluid_i {
                        return;
                    }
                    let gr = if r2 > 0.0 {
                        rij * k.dw_over_r(r)
                    } else {
                        Vector::ZERO
                    };
                    // Fluid neighbours fill the slots from the front, walls from the back.
                    let slot = if fluid_j {
                        g += gr * vol[j];
                        sq += vol[j] * vol[j] * gr.norm2() / inertia[j];
                        nf += 1;
                        nf - 1
                    } else {
                        wall_g += gr * vol[j];
                        nw += 1;
                        stride.wrapping_sub(nw)
                    };
                    if nf + nw <= stride {
                        nbr[slot] = j as u32;
                        grad[slot] = gr * vol[j];
                        shepard[slot] = w;
                    }
                });
                *count = nf as u32;
                *walls = nw as u32;
                if !fluid_i {
                    return;
                }
                site.c = sum_w - 1.0;
                // 1/α_i = κ V_i ((G_i + S_i)·(G_i + 2 S_i)/m_i + Σ_f V_f² |∇W_if|²/m_f): a
                // wall particle's pressure counted as following the particle's (mirrored).
                let own = (g + wall_g).dot(g + wall_g * 2.0).max(0.0) / inertia[i];
                let d = own + sq;
                site.alpha = if d > 0.0 {
                    1.0 / (kappa * vol[i] * d)
                } else {
                    0.0
                };
                site.active = sum_w >= ACTIVE_FRACTION;
            });
        self.count
            .iter()
            .zip(&self.walls)
            .map(|(&f, &w)| (f + w) as usize)
            .max()
            .unwrap_or(0)
    }

    /// The Shepard weights and hydrostatic terms of the wall particles over their fluid
    /// neighbours, for the extrapolated wall pressure of the density solve.
    fn extrapolation(&mut self, p: &Particles<D>, setup: &Setup<D>) {
        let stride = self.stride;
        let (pos, kind) = (&p.pos[..], &p.kind[..]);
        let (count, nbr) = (&self.count[..], &self.nbr[..]);
        let (gravity, rest, domain) = (setup.gravity, &setup.rest_density[..], &setup.domain);
        self.hydrostatic
            .par_iter_mut()
            .zip(self.shepard.par_chunks_mut(stride))
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(b, (hydrostatic, shepard))| {
                *hydrostatic = 0.0;
                if kind[b].is_fluid() {
                    return;
                }
                let slots = &mut shepard[..count[b] as usize];
                let (mut sum, mut hyd) = (0.0, 0.0);
                for (s, w) in slots.iter().enumerate() {
                    let f = nbr[b * stride + s] as usize;
                    sum += *w;
                    hyd += *w * rest[kind[f].index()] * gravity.dot(domain.delta(pos[b], pos[f]));
                }
                if sum > 0.0 {
                    slots.iter_mut().for_each(|w| *w /= sum);
                    *hydrostatic = hyd / sum;
                }
            });
    }

    /// Particle `i`'s fluid neighbours and their `V_j ∇_i W_ij`.
    #[inline(always)]
    pub fn fluid_slots(&self, i: usize) -> (&[u32], &[Vector<D>]) {
        let r = self.range(i);
        (&self.nbr[r.clone()], &self.grad[r])
    }

    /// Particle `i`'s wall neighbours and their `V_b ∇_i W_ib`.
    #[inline(always)]
    pub fn wall_slots(&self, i: usize) -> (&[u32], &[Vector<D>]) {
        let r = self.wall_range(i);
        (&self.nbr[r.clone()], &self.grad[r])
    }

    /// The slots of particle `i`'s fluid neighbours.
    #[inline(always)]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        let base = i * self.stride;
        base..base + self.count[i] as usize
    }

    /// The slots of particle `i`'s wall neighbours.
    #[inline(always)]
    pub fn wall_range(&self, i: usize) -> std::ops::Range<usize> {
        let end = (i + 1) * self.stride;
        end - self.walls[i] as usize..end
    }

    /// Mean number of neighbours (walls included, self excluded) of the fluid particles.
    pub fn mean_neighbours(&self, p: &Particles<D>) -> f64 {
        let (mut s, mut n) = (0u64, 0u64);
        for i in 0..p.len().min(self.count.len()) {
            if p.kind[i].is_fluid() {
                s += u64::from(self.count[i] + self.walls[i]);
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            s as f64 / n as f64
        }
    }
}
