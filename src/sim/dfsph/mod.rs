//! Divergence-free SPH (DFSPH; Bender & Koschier 2015, "Divergence-free smoothed particle
//! hydrodynamics", SCA; 2017, "Divergence-free SPH for incompressible and viscous fluids",
//! IEEE TVCG 23): incompressible flow with an implicit pressure, selected with
//! `method.integrator = "dfsph"` and tuned in `[method.dfsph]` ([`Dfsph`]).
//!
//! Each step ([`Solver::prepare`], the step size, [`Solver::step`]):
//! 1. non-pressure accelerations `a_i` (gravity, an explicit viscosity), from which the CFL
//!    step is sized ([`Solver::cfl`]);
//! 2. `v* = v + dt a`, then, with `[method.dfsph] viscosity`, the implicit viscosity solve;
//! 3. the constant-density solve: pressures that make the density predicted at the end of
//!    the step, `C_i + dt Σ_j V_j (v_i - v_j)·∇W_ij`, the rest density;
//! 4. `x' = x + dt v`; neighbour lists (kernel gradients cached for every iteration),
//!    constraints and Jacobi factors at `x'`;
//! 5. the divergence-free solve: pressures that make `Dρ_i/Dt = 0` with the new velocities.
//!
//! Discretisation (`d` the dimension, sums over neighbours `j` within the support):
//! - every particle has the volume `V = 1/δ0` of the lattice it starts on, `δ0 = Σ W(|x_n|)`
//!   over the points `x_n` of a square (cubic) lattice of spacing `dx`, self included, so
//!   that a lattice at rest is exactly at rest density; wall particles take Akinci et al.'s
//!   (2012, "Versatile rigid-fluid coupling for incompressible SPH", ACM TOG 31) volume
//!   `V_b = 1/Σ_b' W_bb'` over the walls, capped at `V`;
//! - the density constraint is on the number density (the volume form of Solenthaler &
//!   Pajarola 2008), the same for every fluid whatever its rest density:
//!   `C_i = Σ_j V_j W_ij - 1` (self and walls included), `ρ_i = ρ0_i (1 + C_i)`;
//! - the pressure force is symmetric,
//!   `a_i = -(κ V_i/m_i) [Σ_f V_f (p_i + p_f) ∇W_if + Σ_b V_b (p_i + p_b) ∇W_ib]`, `f` fluid,
//!   `b` wall, `m_i = ρ0_i V_i`, `κ` the lattice factor that makes it exact for a linear
//!   pressure; in the density solve a wall's pressure is extrapolated from the fluid with
//!   the hydrostatic term (Adami, Hu & Adams 2012), in the divergence-free solve mirrored
//!   (`p_b = p_i`, Akinci et al. 2012);
//! - a Jacobi iteration on the pressures, as Bender & Koschier, with the exact diagonal and
//!   Chebyshev's semi-iterative acceleration (`[method.dfsph] spectral_radius`, [`Dfsph`]):
//!   `ΔC_i = -dt² Δp_i/α_i` with
//!   `1/α_i = κ V_i [(G_i + S_i)·(G_i + 2 S_i)/m_i + Σ_f V_f² |∇W_if|²/m_f]`,
//!   `G_i = Σ_f V_f ∇W_if`, `S_i = Σ_b V_b ∇W_ib`; each iteration sets
//!   `p_i ← max(0, p_i + ω α_i e_i/dt²)` from the remaining error `e_i` (relaxed by `ω`,
//!   see `lists`) and moves the velocities by the change. Pressures never pull (`p >= 0`):
//!   a free surface needs no condition and fluid does not stick to walls;
//! - each solve stops when the mean over the fluid of the complementarity residual (a
//!   compression, or an expansion of a particle whose pressure can still be lowered) is at
//!   most its tolerance; the density solve starts from the fluid's pressure of the previous
//!   step (warm start), the first one from the still-water pressure, the weight of the fluid
//!   above each particle; the divergence-free solve starts from zero;
//! - the fluid's pressure `p` is the sum of the two solves' pressures, the pressure that
//!   acted over the step (both act over `dt`);
//! - the stored density is `ρ0_i max(1 + C_i, 1)`: a particle at a free surface, whose kernel
//!   support is cut, is not an expanded incompressible fluid.
//!
//! Time step: `dt = min(C h / |v|_max, C_f sqrt(h / |a|_max), C_ν h² / ν, max_dt)` with
//! `method.time_step = { cfl = { courant = C, force = C_f, viscous = C_ν, max_dt } }` (or
//! a fixed step), `a` the non-pressure acceleration and the viscous limit only with an
//! explicit viscosity: no sound speed enters.

mod lists;
mod pressure;
mod reference;
mod viscosity;

use super::domain::Domain;
use super::integrate::time_step::Cfl;
use super::kernel::Kernel;
use super::method::{optional_tag, Method, Viscosity};
use super::neighbours::CellGrid;
use super::particles::Particles;
use super::stability::Reason;
use super::step::Params;
use super::vector::Vector;
use lists::Lists;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Smallest work unit handed to a rayon worker; results do not depend on it.
const MIN_CHUNK: usize = 256;

/// Fewest iterations of the constant-density solve in a step (SPlisHSPlasH's): the
/// tolerance bounds the mean error, and a particle compressed while the mean is within it
/// (the corner of a free surface at a wall, the bottom row under a column) would otherwise
/// gather compression over many steps and be pushed out all at once.
const MIN_DENSITY_ITERATIONS: u32 = 2;

/// Fewest iterations of the divergence-free solve in a step (SPlisHSPlasH's).
const MIN_DIVERGENCE_ITERATIONS: u32 = 1;

/// A fluid fills its container when every particle's neighbourhood holds at least this
/// fraction of the rest volume at the start (`Σ_j V_j W_ij >= 0.99`).
const FILLED: f64 = 0.99;

/// Parameters of the DFSPH solver (`[method.dfsph]`, with `integrator = "dfsph"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dfsph {
    /// The constant-density solve stops when the mean predicted compression
    /// `mean(max(ρ*/ρ0 - 1, 0))` is at most this; default 1e-4 (0.01 %, SPlisHSPlasH's
    /// default).
    #[serde(default = "default_density_tolerance")]
    pub density_tolerance: f64,
    /// The divergence-free solve stops when the mean compression rate over one step,
    /// `mean(max(dt Dρ/Dt / ρ0, 0))`, is at most this; default 1e-3 (0.1 %, SPlisHSPlasH's
    /// default).
    #[serde(default = "default_divergence_tolerance")]
    pub divergence_tolerance: f64,
    /// Most iterations of the constant-density solve in a step; default 100. A solve that
    /// has not reached its tolerance by then goes on from its pressure in the next step (the
    /// warm start), as SPlisHSPlasH's does; see `max_unconverged_steps`.
    #[serde(default = "default_iterations")]
    pub max_density_iterations: u32,
    /// Most iterations of the divergence-free solve in a step; default 100 (as above).
    #[serde(default = "default_iterations")]
    pub max_divergence_iterations: u32,
    /// A run ends as unstable (`solver_failed`, naming the solve, its error and tolerance)
    /// when a solve misses its tolerance at its iteration cap in more than this many
    /// consecutive steps; default 20.
    #[serde(default = "default_unconverged")]
    pub max_unconverged_steps: u32,
    /// Start each solve from the pressures of the previous step; default true.
    #[serde(default = "yes")]
    pub warm_start: bool,
    /// Both pressure solves are relaxed Jacobi iterations with Chebyshev semi-iterative
    /// acceleration (Golub & Varga 1961; Wang 2015, "A Chebyshev semi-iterative approach for
    /// accelerating projective and position-based dynamics", ACM TOG 34):
    /// `p_{k+1} = max(0, w_{k+1} (p̂_{k+1} - p_{k-1}) + p_{k-1})`, `p̂` the Jacobi update of
    /// `p_k`, `w_1 = 1`, `w_2 = 2/(2 - ρ²)`, `w_{k+1} = 4/(4 - ρ² w_k)`, with `ρ` this, the
    /// spectral radius assumed for the relaxed Jacobi iteration, in [0, 1); 0 is plain Jacobi
    /// (Bender & Koschier's). Default 0.99 (measured on the standard dam break: 15.6 density
    /// iterations a step against Jacobi's 29.0).
    #[serde(default = "default_spectral_radius")]
    pub spectral_radius: f64,
    /// The implicit viscosity solve; default none. The fluids' viscosities are
    /// `physics.viscosity` (and `viscosity_ratio` for the second fluid) times their rest
    /// densities. An explicit viscosity is `method.viscosity = "morris1997"` instead.
    #[serde(default, deserialize_with = "optional_tag")]
    pub viscosity: Option<ImplicitViscosity>,
    /// Solve for the pressure's departure from the hydrostatic pressure of the initial
    /// layering, whose gradient is taken exactly (the well-balanced form of
    /// [`reference`]): layered fluids of different densities at rest stay at rest, and a
    /// displaced particle feels its buoyancy `g (1 - ρ_r/ρ0_i)` without the SPH
    /// smoothing of the pressure's kink at the interface; default false.
    #[serde(default)]
    pub hydrostatic_reference: bool,
}

/// An implicit viscosity for the DFSPH solver.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ImplicitViscosity {
    /// Weiler, Koschier, Brand & Bender (2018), "A physically consistent implicit viscosity
    /// solver for SPH fluids", CGF 37: the viscous force
    /// `F_i = 2 (d + 2) Σ_j V_i V_j μ_ij (v_ij · r_ij)/(r_ij² + 0.01 h²) ∇W_ij`
    /// (`μ_ij` the harmonic mean of the two dynamic viscosities, a wall particle at rest with
    /// the fluid's: no-slip) taken at the end of the step, `(M - dt F) v = M v*`, solved by
    /// conjugate gradients with a diagonal preconditioner from `v*`. The operator is
    /// symmetric positive definite, so the solve has no step limit.
    Weiler2018 {
        /// The iterations stop when the residual's norm over the right-hand side's is at most
        /// this; default 1e-4.
        #[serde(default = "default_viscosity_tolerance")]
        tolerance: f64,
        /// Most iterations in a step; default 200.
        #[serde(default = "default_viscosity_iterations")]
        max_iterations: u32,
    },
}

fn default_density_tolerance() -> f64 {
    1e-4
}
fn default_divergence_tolerance() -> f64 {
    1e-3
}
fn default_iterations() -> u32 {
    100
}
fn default_unconverged() -> u32 {
    20
}
fn default_viscosity_tolerance() -> f64 {
    1e-4
}
fn default_viscosity_iterations() -> u32 {
    200
}
fn default_spectral_radius() -> f64 {
    0.99
}
fn yes() -> bool {
    true
}

impl Default for Dfsph {
    fn default() -> Self {
        Dfsph {
            density_tolerance: default_density_tolerance(),
            divergence_tolerance: default_divergence_tolerance(),
            max_density_iterations: default_iterations(),
            max_divergence_iterations: default_iterations(),
            max_unconverged_steps: default_unconverged(),
            warm_start: true,
            spectral_radius: default_spectral_radius(),
            viscosity: None,
            hydrostatic_reference: false,
        }
    }
}

impl Dfsph {
    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        for (key, v) in [
            ("density_tolerance", self.density_tolerance),
            ("divergence_tolerance", self.divergence_tolerance),
        ] {
            if !(v > 0.0) {
                return Err(format!("method.dfsph.{key} must be > 0, got {v}"));
            }
        }
        for (key, v) in [
            ("max_density_iterations", self.max_density_iterations),
            ("max_divergence_iterations", self.max_divergence_iterations),
        ] {
            if v == 0 {
                return Err(format!("method.dfsph.{key} must be >= 1"));
            }
        }
        if !(self.spectral_radius >= 0.0 && self.spectral_radius < 1.0) {
            return Err(format!(
                "method.dfsph.spectral_radius must be in [0, 1), got {}",
                self.spectral_radius
            ));
        }
        if let Some(ImplicitViscosity::Weiler2018 {
            tolerance,
            max_iterations,
        }) = self.viscosity
        {
            if !(tolerance > 0.0) {
                return Err(format!(
                    "method.dfsph.viscosity.weiler2018.tolerance must be > 0, got {tolerance}"
                ));
            }
            if max_iterations == 0 {
                return Err("method.dfsph.viscosity.weiler2018.max_iterations must be >= 1".into());
            }
        }
        Ok(())
    }
}

/// What the solver needs of the scene and the physics, fixed for a run.
#[derive(Clone, Debug)]
pub struct Setup<const D: usize> {
    /// Body force per unit mass (m/s^2).
    pub gravity: Vector<D>,
    /// Smoothing length (m).
    pub h: f64,
    /// Particle spacing of the lattice (m).
    pub spacing: f64,
    /// The domain, for nearest-image differences along periodic axes.
    pub domain: Domain<D>,
    /// Rest density of each fluid kind (kg/m^D).
    pub rest_density: Vec<f64>,
    /// Kinematic viscosity of each fluid kind (m^2/s).
    pub viscosity: Vec<f64>,
    /// Apply Morris et al.'s (1997) viscosity explicitly (`method.viscosity = "morris1997"`).
    pub explicit_viscosity: bool,
    /// A speed that bounds the step of a fluid at rest without body forces (m/s): the
    /// reference sound speed.
    pub c0: f64,
}

impl<const D: usize> Setup<D> {
    /// The setup of a simulation's method and numbers.
    pub fn new(method: &Method, params: &Params<D>, domain: Domain<D>) -> Self {
        Setup {
            gravity: params.gravity,
            h: params.h,
            spacing: params.spacing,
            domain,
            rest_density: params.rest_density.clone(),
            viscosity: params.viscosity.clone(),
            explicit_viscosity: matches!(method.viscosity, Some(Viscosity::Morris1997(_))),
            c0: params.c0,
        }
    }
}

/// The weight of the fluid above each fluid particle, `p_i = |g| Σ_j ρ0_j dx (1 - δ_ij/2)`
/// over the fluid particles `j` in the same column (across gravity, one spacing wide) at or
/// above it along `-g`: the still-water pressure of a column at rest, for one fluid or
/// layers of several. Walls are 0.
fn still_water<const D: usize>(p: &mut Particles<D>, setup: &Setup<D>) {
    let g = setup.gravity.norm();
    let dx = setup.spacing;
    let up = if g > 0.0 {
        setup.gravity * (-1.0 / g)
    } else {
        Vector::ZERO
    };
    // (column key, height, weight of one particle, index), sorted by column then height.
    let mut order: Vec<(Vec<i64>, f64, f64, usize)> = (0..p.len())
        .filter(|&i| p.kind[i].is_fluid())
        .map(|i| {
            let x = p.pos[i];
            let height = x.dot(up);
            let across = x - up * height;
            let key = (0..D).map(|a| (across[a] / dx).round() as i64).collect();
            let weight = setup.rest_density[p.kind[i].index()] * g * dx;
            (key, height, weight, i)
        })
        .collect();
    order.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    p.p.iter_mut().for_each(|x| *x = 0.0);
    let mut above = 0.0;
    for (n, (key, _, weight, i)) in order.iter().enumerate() {
        if n == 0 || order[n - 1].0 != *key {
            above = 0.0;
        }
        p.p[*i] = above + 0.5 * weight;
        above += weight;
    }
}

/// The background pressure of a fluid that fills its container (no free surface sets its
/// pressure level, and the pressures never pull), `ρ0 (|g| r + |v|²_max)` with `ρ0` the
/// largest rest density, `r` the kernel support and `v` the initial velocities: the first
/// term so that no wall pushes with less than the fluid's pressure at a lid; the second so
/// that the flow's dynamic pressure, which by Bernoulli varies by about `ρ0 |v|²/2` about
/// its mean (Taylor & Green's by exactly that), can fall below the mean where the flow
/// needs it without meeting the bound `p >= 0`. A uniform pressure exerts no force on a
/// lattice, and the solves keep the level they start from.
fn background_pressure<const D: usize>(p: &Particles<D>, setup: &Setup<D>, support: f64) -> f64 {
    let rho = setup.rest_density.iter().cloned().fold(0.0, f64::max);
    let v2 = (0..p.len())
        .filter(|&i| p.kind[i].is_fluid())
        .map(|i| p.vel[i].norm2())
        .fold(0.0, f64::max);
    rho * (setup.gravity.norm() * support + v2)
}

/// Cost and convergence of the last step's solves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Iterations of the constant-density solve.
    pub density_iterations: u32,
    /// Iterations of the divergence-free solve.
    pub divergence_iterations: u32,
    /// Mean predicted compression `mean(max(ρ*/ρ0 - 1, 0))` after the density solve.
    pub density_error: f64,
    /// Mean compression over one step `mean(max(dt Dρ/Dt / ρ0, 0))` after the divergence solve.
    pub divergence_error: f64,
    /// Conjugate-gradient iterations of the implicit viscosity (none without it).
    pub viscosity_iterations: Option<u32>,
}

/// A solve that did not reach its tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotConverged {
    /// Which solve: `density`, `divergence` or `viscosity`.
    pub solve: &'static str,
    /// Iterations done.
    pub iterations: u32,
    /// The error left.
    pub error: f64,
    /// The tolerance.
    pub tolerance: f64,
}

impl NotConverged {
    /// The stability monitor's reason.
    pub fn reason(&self) -> Reason {
        Reason::NotConverged {
            solve: self.solve,
            iterations: self.iterations,
            error: self.error,
            tolerance: self.tolerance,
        }
    }
}

/// The solver: its parameters, the neighbour lists with cached kernel gradients, and every
/// per-particle buffer (in the particles' order, permuted with them at each sort), so a warm
/// step allocates nothing.
pub struct Solver<const D: usize> {
    params: Dfsph,
    setup: Setup<D>,
    lists: Lists<D>,
    /// Pressure of the divergence-free solve (Pa), moved into the fluid's at the end of the
    /// step (zero between steps; permuted with the particles all the same).
    divergence_pressure: Vec<f64>,
    /// Pressure change of the current iteration (Pa), fluid and walls.
    dp: Vec<f64>,
    /// Extrapolated wall pressure changes of the current iteration (Pa).
    wall_dp: Vec<f64>,
    /// Per-particle error of the current iteration, summed in index order.
    err: Vec<f64>,
    /// Pressures of the previous iteration (Pa), for the Chebyshev acceleration.
    previous: Vec<f64>,
    /// Work vectors of the implicit viscosity.
    cg: viscosity::Work<D>,
    /// The fluid fills its container (no free surface at the start). Its solves then take
    /// their fewest iterations as plain Jacobi before the Chebyshev acceleration: with no
    /// surface to damp them, the error modes that a two-iteration Chebyshev polynomial
    /// leaves (`|P(μ)|` near 1 at `μ` near 0) otherwise grow from round-off by about 1.3x a
    /// step (a closed box at rest, spacing 0.025, `spectral_radius` 0.99: 2e-7 m/s at 0.08 s,
    /// 7e-3 m/s at 0.24 s).
    filled: bool,
    /// The hydrostatic reference (inactive without `hydrostatic_reference`).
    reference: reference::Reference<D>,
    /// `-p_h` at each particle's position of the last build (0 without the reference): the
    /// lowest `p'` the density solve may set, so that `p >= 0`.
    floor: Vec<f64>,
    fluid: usize,
    /// The fluid fills a container without walls (periodic along every axis): its density
    /// constraint is on the mean number density and its mean pressure is held at the
    /// start's (see [`Solver::solve`] and [`Solver::step`]).
    unbounded: bool,
    /// The mean pressure of the fluid at the start (Pa), held when `unbounded`.
    level: f64,
    /// Statistics of the last step.
    pub stats: Stats,
    failed: Option<NotConverged>,
    /// Consecutive steps in which the density and the divergence-free solve missed their
    /// tolerance.
    misses: [u32; 2],
}

impl<const D: usize> Solver<D> {
    /// A solver for `n` particles; [`Solver::start`] builds its lists.
    pub fn new(params: Dfsph, setup: Setup<D>) -> Self {
        Solver {
            params,
            setup,
            lists: Lists::default(),
            divergence_pressure: Vec::new(),
            dp: Vec::new(),
            wall_dp: Vec::new(),
            err: Vec::new(),
            previous: Vec::new(),
            cg: viscosity::Work::default(),
            filled: false,
            reference: reference::Reference::default(),
            floor: Vec::new(),
            fluid: 0,
            unbounded: false,
            level: 0.0,
            stats: Stats::default(),
            failed: None,
            misses: [0; 2],
        }
    }

    /// Prepares the first step: the wall volumes, the lists and densities at the initial
    /// positions, and the initial pressure, the weight of the fluid above each particle
    /// ([`still_water`]): the constant-density solve is warm-started from it, so a column
    /// at rest is near its equilibrium from the first step (a Jacobi iteration from zero
    /// would need of the order of the column's height in particles squared iterations).
    pub fn start<K: Kernel<D>>(&mut self, k: K, p: &mut Particles<D>, grid: &mut CellGrid<D>) {
        let n = p.len();
        still_water(p, &self.setup);
        self.fluid = p.n_fluid();
        self.divergence_pressure = vec![0.0; n];
        self.dp = vec![0.0; n];
        self.wall_dp = vec![0.0; n];
        self.err = vec![0.0; n];
        self.previous = vec![0.0; n];
        self.floor = vec![0.0; n];
        self.lists.start(&k, p, grid, self.setup.spacing);
        self.build(&k, p, grid);
        // A fluid that fills its container (no particle at a free surface) starts with a
        // background pressure ([`background_pressure`]).
        let filled =
            (0..p.len()).all(|i| !p.kind[i].is_fluid() || self.lists.sites[i].c >= FILLED - 1.0);
        self.filled = filled;
        self.unbounded = filled && p.kind.iter().all(|k| k.is_fluid());
        if self.params.hydrostatic_reference {
            let s = &self.setup;
            self.reference =
                reference::Reference::new(p, s.gravity, &s.rest_density, s.spacing, filled);
            self.reference_terms(p);
            // The departure starts at zero: the fluid starts at the reference pressure.
            for i in 0..n {
                if p.kind[i].is_fluid() {
                    p.p[i] = -self.floor[i];
                }
            }
        }
        if filled {
            let background = background_pressure(p, &self.setup, k.support());
            for i in 0..p.len() {
                if p.kind[i].is_fluid() {
                    p.p[i] += background;
                }
            }
            self.level = self.mean_fluid_pressure(p);
        }
    }

    /// Mean pressure over the fluid particles, summed in index order.
    fn mean_fluid_pressure(&self, p: &Particles<D>) -> f64 {
        let total: f64 = (0..p.len())
            .filter(|&i| p.kind[i].is_fluid())
            .map(|i| p.p[i])
            .sum();
        total / self.fluid.max(1) as f64
    }

    /// Mean number of neighbours (walls included, self excluded) of the fluid particles.
    pub fn mean_neighbours(&self, p: &Particles<D>) -> f64 {
        self.lists.mean_neighbours(p)
    }

    /// The failure of the last step's solves, if one did not converge.
    pub fn take_failure(&mut self) -> Option<NotConverged> {
        self.failed.take()
    }

    /// Sorts by cell and rebuilds lists, densities and factors at the current positions.
    fn build<K: Kernel<D>>(&mut self, k: &K, p: &mut Particles<D>, grid: &mut CellGrid<D>) {
        grid.sort(p);
        self.lists
            .permute(grid.permutation(), &mut self.divergence_pressure);
        self.lists.build(k, p, grid, &self.setup);
        self.reference_terms(p);
    }

    /// With the hydrostatic reference, at the positions of the lists: the floors
    /// `-p_h(s_i)`, and each wall's extrapolation term for `p'`: Adami et al.'s hydrostatic
    /// term with the body force of the departure, `g (1 - ρ_r/ρ0_f)`, in place of `g`,
    /// `h'_b = Σ_f w_bf (ρ0_f - ρ_r(s_f)) g·(x_b - x_f)` (zero for a wall beside a layer at
    /// rest, so `p'_b = Σ_f w_bf p'_f`).
    fn reference_terms(&mut self, p: &Particles<D>) {
        if !self.reference.is_active() {
            return;
        }
        let (reference, lists) = (&self.reference, &mut self.lists);
        let (pos, kind) = (&p.pos[..], &p.kind[..]);
        let (stride, count, nbr, shepard) =
            (lists.stride, &lists.count, &lists.nbr, &lists.shepard);
        let (gravity, domain) = (self.setup.gravity, &self.setup.domain);
        self.floor
            .par_iter_mut()
            .zip(lists.hydrostatic.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (floor, h))| {
                *floor = -reference.at(pos[i]).1;
                if !kind[i].is_fluid() {
                    let slots = i * stride..i * stride + count[i] as usize;
                    let mut sum = 0.0;
                    for s in slots {
                        let f = nbr[s] as usize;
                        let rho_r = reference.at(pos[f]).0;
                        sum += shepard[s] * rho_r * gravity.dot(domain.delta(pos[i], pos[f]));
                    }
                    *h -= sum;
                }
            });
    }

    /// The non-pressure accelerations at the current state into `p.acc` (step 1 of the
    /// module documentation), from which [`Solver::cfl`] sizes the step.
    pub fn prepare(&self, p: &mut Particles<D>) {
        viscosity::non_pressure(&self.lists, p, &self.setup);
        if self.reference.is_active() {
            let (reference, rest) = (&self.reference, &self.setup.rest_density);
            let (pos, kind) = (&p.pos[..], &p.kind[..]);
            p.acc
                .par_iter_mut()
                .enumerate()
                .with_min_len(MIN_CHUNK)
                .for_each(|(i, a)| {
                    if kind[i].is_fluid() {
                        *a += reference.buoyancy(pos[i], rest[kind[i].index()]);
                    }
                });
        }
    }

    /// Advances one step of size `dt` after [`Solver::prepare`] (see the module
    /// documentation).
    pub fn step<K: Kernel<D>>(
        &mut self,
        k: K,
        p: &mut Particles<D>,
        grid: &mut CellGrid<D>,
        dt: f64,
    ) {
        let mut stats = Stats::default();
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                let a = p.acc[i];
                p.vel[i] += a * dt;
            }
        }
        if let Some(ImplicitViscosity::Weiler2018 {
            tolerance,
            max_iterations,
        }) = self.params.viscosity
        {
            let (iterations, residual) =
                self.cg
                    .solve(&self.lists, p, &self.setup, dt, tolerance, max_iterations);
            stats.viscosity_iterations = Some(iterations);
            if residual > tolerance {
                self.fail("viscosity", iterations, residual, tolerance);
            }
        }
        let params = self.params;
        // With the hydrostatic reference the density solve works on `p' = p - p_h`.
        let reference = self.reference.is_active();
        if reference {
            for (q, f) in p.p.iter_mut().zip(&self.floor) {
                *q += *f;
            }
        }
        let (iterations, error) = self.solve(p, dt, pressure::Mode::Density);
        if reference {
            for (q, f) in p.p.iter_mut().zip(&self.floor) {
                *q -= *f;
            }
        }
        stats.density_iterations = iterations;
        stats.density_error = error;
        self.count_miss(0, error > params.density_tolerance);
        if self.misses[0] > params.max_unconverged_steps {
            self.fail("density", iterations, error, params.density_tolerance);
        }
        let domain = self.setup.domain;
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                p.pos[i] = domain.wrap(p.pos[i] + p.vel[i] * dt);
            }
        }
        self.build(&k, p, grid);
        let (iterations, error) = self.solve(p, dt, pressure::Mode::Divergence);
        stats.divergence_iterations = iterations;
        stats.divergence_error = error;
        // The pressure that acted over the step is the sum of the two solves' (both act over
        // `dt`): it is the fluid's pressure `p` and the next density solve's warm start; the
        // divergence-free solve starts from zero.
        for (q, d) in p.p.iter_mut().zip(self.divergence_pressure.iter_mut()) {
            *q += *d;
            *d = 0.0;
        }
        // In a filled container without walls a uniform pressure moves nothing and no surface fixes the
        // level, so the solves' pressures (the divergence-free solve's are never below zero)
        // would raise it step after step, and with it the force of the symmetric form on a
        // disordered arrangement, `2 p̄ Σ_j V_j ∇W_ij`; the level is held at the start's
        // (measured on the Taylor-Green vortex: without it the error grew with the number
        // of steps, 56 % after 256 steps at 80 per period).
        if self.unbounded {
            let shift = self.level - self.mean_fluid_pressure(p);
            for (q, k) in p.p.iter_mut().zip(&p.kind) {
                if k.is_fluid() {
                    *q = (*q + shift).max(0.0);
                }
            }
        }
        self.count_miss(1, error > params.divergence_tolerance);
        if self.misses[1] > params.max_unconverged_steps {
            self.fail("divergence", iterations, error, params.divergence_tolerance);
        }
        self.stats = stats;
    }

    /// Counts the consecutive steps in which solve `which` (0 density, 1 divergence) ended at
    /// its iteration cap above its tolerance.
    fn count_miss(&mut self, which: usize, missed: bool) {
        self.misses[which] = if missed { self.misses[which] + 1 } else { 0 };
    }

    fn fail(&mut self, solve: &'static str, iterations: u32, error: f64, tolerance: f64) {
        self.failed.get_or_insert(NotConverged {
            solve,
            iterations,
            error,
            tolerance,
        });
    }

    /// One pressure solve: the warm start, then Chebyshev-accelerated Jacobi iterations until
    /// the mean error is at most the tolerance; returns the iterations and the error left.
    /// The density solve's pressure is the fluid's (`p.p`, with `warm_start` its pressure of
    /// the previous step), the divergence-free solve's its own (zero at the start).
    fn solve(&mut self, p: &mut Particles<D>, dt: f64, mode: pressure::Mode) -> (u32, f64) {
        let (tolerance, min_iterations, max_iterations) = match mode {
            pressure::Mode::Density => (
                self.params.density_tolerance,
                MIN_DENSITY_ITERATIONS,
                self.params.max_density_iterations,
            ),
            pressure::Mode::Divergence => (
                self.params.divergence_tolerance,
                MIN_DIVERGENCE_ITERATIONS,
                self.params.max_divergence_iterations,
            ),
        };
        let warm = if self.params.warm_start { 1.0 } else { 0.0 };
        // In a filled container without walls the density constraint is on the fluid's mean number
        // density: no pressure changes the volume of a fluid that fills its container, and a
        // disordered arrangement's mean `Σ_j V_j W_ij` differs from the lattice's by more
        // than the tolerance (measured on the Taylor-Green vortex: a solve against 1 raises
        // the pressure everywhere at its iteration cap, step after step).
        let offset = if self.unbounded && mode == pressure::Mode::Density {
            let sites = &self.lists.sites;
            let total: f64 = (0..p.len())
                .filter(|&i| p.kind[i].is_fluid())
                .map(|i| sites[i].c)
                .sum();
            total / self.fluid.max(1) as f64
        } else {
            0.0
        };
        let Particles {
            vel,
            kind,
            p: fluid_pressure,
            ..
        } = p;
        let mut solve = pressure::Solve {
            lists: &self.lists,
            floor: match mode {
                pressure::Mode::Density => &self.floor,
                pressure::Mode::Divergence => &[],
            },
            dp: &mut self.dp,
            wall_dp: &mut self.wall_dp,
            err: &mut self.err,
            previous: &mut self.previous,
            weight: 1.0,
            dt,
            mode,
            fluid: self.fluid,
            offset,
        };
        let pres: &mut [f64] = match mode {
            pressure::Mode::Density => fluid_pressure,
            pressure::Mode::Divergence => &mut self.divergence_pressure,
        };
        solve.start(pres, kind, warm);
        solve.extrapolate(pres, kind);
        solve.apply(vel, kind);
        let mut error = solve.residual(pres, vel, kind);
        let mut iterations = 0;
        let rho2 = self.params.spectral_radius.powi(2);
        // In a filled container the first iterations are plain Jacobi (see `filled`).
        let plain = if self.filled { min_iterations } else { 0 };
        while (error > tolerance || iterations < min_iterations) && iterations < max_iterations {
            solve.weight = if iterations < plain {
                1.0
            } else if iterations == plain {
                2.0 / (2.0 - rho2)
            } else {
                4.0 / (4.0 - rho2 * solve.weight)
            };
            solve.extrapolate(pres, kind);
            solve.apply(vel, kind);
            error = solve.residual(pres, vel, kind);
            iterations += 1;
        }
        solve.finish(pres);
        (iterations, error)
    }

    /// The CFL step, `min(C h / |v|_max, C_f sqrt(h / |a|_max), C_ν h² / ν, max_dt)` from
    /// the velocities and the accelerations of [`Solver::prepare`] (the viscous limit only
    /// with an explicit viscosity); a fluid at rest without forces takes `C h / c0`.
    pub fn cfl(&self, p: &Particles<D>, cfl: &Cfl) -> f64 {
        let (mut v2, mut a2) = (0.0f64, 0.0f64);
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                v2 = v2.max(p.vel[i].norm2());
                a2 = a2.max(p.acc[i].norm2());
            }
        }
        let h = self.setup.h;
        let mut dt = cfl.max_dt.unwrap_or(f64::INFINITY);
        if v2 > 0.0 {
            dt = dt.min(cfl.courant * h / v2.sqrt());
        }
        if a2 > 0.0 {
            dt = dt.min(cfl.force * (h / a2.sqrt()).sqrt());
        }
        if self.setup.explicit_viscosity {
            let nu = self.setup.viscosity.iter().cloned().fold(0.0, f64::max);
            if nu > 0.0 {
                dt = dt.min(cfl.viscous * h * h / nu);
            }
        }
        if dt.is_finite() {
            dt
        } else {
            cfl.courant * h / self.setup.c0
        }
    }
}
