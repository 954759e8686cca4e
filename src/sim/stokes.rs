//! Creeping (Stokes) flow on SPH particles: inertia is dropped, and each step solves
//!
//! `∇·(μ (∇v + ∇vᵀ)) - ∇p + (ρ - ρ_ref) g = 0`, `∇·v = 0`
//!
//! for the velocity of every fluid particle at its current position, then moves the particles
//! with it (by default by the midpoint rule: solved again half a step on). The time step is
//! limited by advection only (`dt = C h / |v|_max`), not by the viscous `h^2/ν` or acoustic
//! `h/c` limits of explicit SPH.
//!
//! Discretisation (all sums over neighbours `j` of `i`, `V = 1/Σ_j W_ij` the number-density
//! volume, `F_ij = -(dW/dr)/r ≥ 0`, `e` the unit vector from j to i, `d` the dimension):
//! - viscous stress (Español & Revenga 2003; Monaghan 2005, "Smoothed particle hydrodynamics",
//!   Rep. Prog. Phys. 68, eq. 6.6, derived from the second-moment identities
//!   `Σ_j V_j F_ij r_ij ⊗ r_ij ≈ I`):
//!   `[∇·(μ(∇v + ∇vᵀ))]_i ≈ Σ_j V_j F_ij μ_ij (I + (d + 2) e eᵀ)(v_j - v_i)`, exact for
//!   quadratic velocity fields on a full support, with the pair viscosity the harmonic mean
//!   `μ_ij = 2 μ_i μ_j / (μ_i + μ_j)` so that a stiff and a soft particle couple like two
//!   resistances in series (Cleary 1998);
//! - divergence `(∇·v)_i ≈ Σ_j V_j (v_j - v_i)·∇_i W_ij` (Monaghan 1992), and the pressure
//!   gradient as its negative adjoint in the `V`-weighted product,
//!   `(∇p)_i ≈ Σ_j V_j (p_i + p_j) ∇_i W_ij`, the symmetric form that conserves momentum;
//! - incompressibility with the pressure stabilisation of Brezzi & Pitkäranta (1984), which
//!   collocated (equal-order) velocity and pressure need: `∇·v = ∇·(τ ∇p)`, `τ = α h^2/μ`,
//!   with the compact Laplacian `(∇·(τ∇p))_i ≈ Σ_j 2 V_j F_ij τ_ij (p_j - p_i)` (Brookshaw
//!   1985; Cummins & Rudman 1999 use it for the pressure of incompressible SPH).
//!
//! Solution: with `K` the viscous operator times `V` (symmetric positive definite once a
//! no-slip wall holds the fluid), `D` the divergence, `M = diag(V)` and `L_τ` the
//! stabilisation Laplacian, `K v = M f + Dᵀ M p` and `M D v = M L_τ p`. `K` is factorised
//! once per step by sparse Cholesky (faer; its symbolic analysis is reused while the
//! neighbour lists, built with a Verlet skin, stay valid), and the pressure solves the
//! Schur complement system `(M D K⁻¹ Dᵀ M - M L_τ) p = -M D K⁻¹ M f` by conjugate
//! gradients preconditioned with the diagonal of the approximate Schur complement
//! `Ŝ = M D diag(K)⁻¹ Dᵀ M - M L_τ`, `Ŝ_ii = V_i² Σ_b g_ib·diag(K_bb)⁻¹ g_ib + V_i Σ_j c_ij`
//! (the SIMPLE approximation of Patankar & Spalding 1972, as used to precondition Stokes
//! solvers by Vuik, Saghir & Boerstoel 2000): one pair of triangular solves per iteration,
//! the velocity updated alongside. For a uniform viscosity it is close to the pressure mass
//! matrix `diag(V/μ)` of Elman, Silvester & Wathen (2005), but it sees the pair viscosities
//! of the neighbourhood: in van Keken 1c (contrast 100) at 40 particles per height, `h = 2.5
//! dx`, a solve took 60-80 iterations with `diag(V/μ)` and 24-30 with `Ŝ`, and 1a 18-19
//! either way. The pressure of the previous step starts the next, and the
//! iterations go on to [`Stokes::tolerance`] (a loose one lets the warm start's error build up).
//!
//! Accuracy: the viscous operator's derivation assumes the kernel moments of a full,
//! isotropic support; on a square lattice the fourth moment `Σ V F x²y²/r²` is 20 % below
//! its isotropic 1/4 at `h = 1.3 dx` and 4 % below at `h = 2 dx`, so this solver wants
//! `h_factor >= 2`. Measured in van Keken 1a at t = 0 (with the bounded wall extrapolation
//! described under Boundaries), as the projection of the flow on linear theory's: with a
//! constant reference density 0.80 at 1.3 dx, 0.99 at 1.6 dx, 0.97 at 2 dx; with the
//! smoothed layer mean 1.006-1.010 at 1.6 dx and 1.001-1.010 at 2 dx (40-80 particles per
//! height). Later, at 1.6 dx, vrms dips whenever rows of the sheared lattice
//! pass each other (a 20 % dip at t = 130-150). At 2 dx it still dips once the diapir's
//! rise shears the lattice strongly (t > 115), by more the finer the lattice (at t = 175:
//! -2.4 / -6.5 / -13.4 % against the reference solution at 40 / 60 / 80 particles per
//! height, with the pressure converged to 1e-5 and shifting A = 6); at 2.5 dx, with about
//! 78 neighbours instead of 50, the dips are gone (within 1 % from t = 125 at 60 per
//! height) at about 1.3 times the run's cost and a t = 0 deficit of 3.0 instead of 2.4 %.
//!
//! Buoyancy: each particle weighs `(ρ_k - ρ̄(y)) g V` against the horizontally averaged
//! density `ρ̄` at its height (see [`Stokes::layer_mean_buoyancy`]), or against a constant
//! reference density.
//!
//! Boundaries: wall particles are no-slip with the velocity extrapolation of Morris et al.
//! (1997), `v_w = -(d_w/d_i) v_i`, i.e. `v_i - v_w = β v_i` with `β = 1 + d_w/d_i` and `d` the
//! distances to the wall face (`d_i` at least `h/20`): exact for a shear flow that vanishes on
//! the face. Morris et al. bound β by 1.5 for their explicit time stepping; the implicit solve
//! needs no bound, and the bound weakens the wall (every wall particle beyond the first layer
//! is held at 1.5): measured against the reference solution of van Keken 1a at t = 0
//! (`analysis/van_keken_reference.py`), the buoyant layer between the floor and the interface
//! flowed 11 / 5.5 / 3.3 % fast with it at 40 / 60 / 80 particles per height and flows
//! 1.2 / 0.0 / -0.2 % off without it, and the initial growth rate fell from +8.0 / +4.8 / +4.6
//! to +2.8 / +1.5 % (40 / 60). Mirror planes are free-slip: every particle within
//! reach of a plane has an image across it with the normal velocity reversed (exact for a
//! flow symmetric about the plane, as in the van Keken et al. 1997 benchmark); near the edge
//! where two planes of different axes meet (3-D boxes with mirror sides and ends) also an
//! image across both. A free
//! surface needs no condition: the sums simply end there.

use super::domain::{Mirror, Walls};
use super::kernel::Kernel;
use super::neighbours::CellGrid;
use super::particles::Particles;
use super::vector::Vector;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{MatMut, Side};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Parameters of the creeping-flow solver (`[method.stokes]`, with `integrator = "stokes"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stokes {
    /// Pressure stabilisation α: the constraint is `∇·v = ∇·(τ ∇p)` with `τ = α h^2 / μ`
    /// (Brezzi & Pitkäranta 1984); default 0.005. Without it the collocated constraint
    /// `∇·v = 0` at every particle locks the flow (too many constraints for the velocities).
    #[serde(default = "default_stabilization")]
    pub stabilization: f64,
    /// The pressure iterations stop when the constraint residual
    /// `rms(∇·v - ∇·(τ∇p)) h / |v|_max` falls below this; default 1e-5. The residual weighs
    /// the smooth pressure modes that carry the large-scale flow lightly, and each step
    /// starts from the last step's pressure, so a loose tolerance lets their error build
    /// up: measured in van Keken 1a at 60 particles per height against 1e-6, 1e-4 (2-3
    /// iterations a solve) put vrms 0.6 % high by t = 112 and let it fall back in jumps
    /// of up to 1.5 % whenever a solve happened to converge further; 1e-5 (about 12 a
    /// solve, 2.2 times the solver time) stays within 0.02 %.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Most pressure iterations in a step (ten times as many at the first step, which starts
    /// from zero pressure); default 50.
    #[serde(default = "default_iterations")]
    pub max_iterations: u32,
    /// Verlet skin of the neighbour lists over the support radius; default 0.2. The lists,
    /// and with them the matrix pattern and its symbolic factorisation, are rebuilt when a
    /// particle has moved half the skin.
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// Move with the velocity solved at the midpoint of the step (`x½ = x + v dt/2`, solve,
    /// `x' = x + v½ dt`: second order, two solves per step) instead of the velocity at its
    /// start (forward Euler, first order); default true. Measured in van Keken 1a at 40
    /// particles per height: forward Euler at `dt <= 2` puts the peak at t = 220.0, at
    /// `dt <= 0.5` (4 times the steps) at 216.0.
    #[serde(default = "yes")]
    pub midpoint: bool,
    /// Boussinesq reference density (kg/m^D) subtracted from every particle's weight when
    /// `layer_mean_buoyancy` is false, so only density differences drive the flow (right in
    /// a closed box); default none (0, the full weight, needed with a free surface).
    #[serde(default)]
    pub reference_density: Option<f64>,
    /// Weigh each particle against the horizontally averaged density at its height,
    /// smoothed over the kernel support (see [`layer_mean`]), instead of
    /// `reference_density`; default true. A weight that depends on height only drives no
    /// flow, only a hydrostatic pressure, so this changes the pressure, not the flow, of the
    /// continuous problem (in a closed box); discretely it spares the pressure gradient a
    /// hydrostatic load it balances poorly. Measured in van Keken 1a at t = 0 (mode
    /// coefficient: the flow's projection on linear theory's; with the bounded wall
    /// extrapolation of before, see the module's Boundaries): the full weight drives a
    /// spurious vrms of 0.013, 70 times the true flow; a constant reference of 1005 gives
    /// 1.04 with a 20 % residual; bins one spacing high, without smoothing, 0.95-1.27
    /// depending on resolution; the smoothed mean 1.0007-1.010 with a 4-8 % residual.
    /// At a free surface it removes the weight of the surface's relief: right for a surface
    /// kept flat (down-building's sediment fills the relief up to the sedimentation level),
    /// not for salt standing above it, which then feels no weight; set it false and
    /// `reference_density = 0` for the full weight (whose hydrostatic load the pressure
    /// gradient balances only to within a spurious flow, see above).
    #[serde(default = "yes")]
    pub layer_mean_buoyancy: bool,
    /// Particle shifting coefficient `A` (Lind et al. 2012, see [`Solver::shift`]): after
    /// each step every fluid particle moves by `-A h |v| dt ∇C` towards a uniform spacing;
    /// 0 turns it off. Default 0. The creeping flow is solved afresh from the positions at
    /// every step, so a lattice sheared out of shape changes the operators: in van Keken 1a
    /// at 60 particles per height and `h = 2 dx`, without shifting vrms dips up to 23 %
    /// below the reference and the first peak is not reached by t = 220; `A = 6` puts it at
    /// -4.1 %, `A = 12` at -6.1 %; at `h = 2.5 dx` with `A = 6` it is within 0.5 % from 40 to
    /// 120 per height. With the earlier, bounded wall extrapolation `A = 16` blew up. For
    /// closed boxes only (see [`Solver::shift`]).
    #[serde(default)]
    pub shifting: f64,
}

fn yes() -> bool {
    true
}

fn default_stabilization() -> f64 {
    0.005
}
fn default_tolerance() -> f64 {
    1e-5
}
fn default_iterations() -> u32 {
    50
}
fn default_skin() -> f64 {
    0.2
}

impl Default for Stokes {
    fn default() -> Self {
        Stokes {
            stabilization: default_stabilization(),
            tolerance: default_tolerance(),
            max_iterations: default_iterations(),
            skin: default_skin(),
            midpoint: true,
            reference_density: None,
            layer_mean_buoyancy: true,
            shifting: 0.0,
        }
    }
}

impl Stokes {
    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.stabilization >= 0.0) {
            return Err(format!(
                "method.stokes.stabilization must be >= 0, got {}",
                self.stabilization
            ));
        }
        if !(self.tolerance > 0.0) {
            return Err(format!(
                "method.stokes.tolerance must be > 0, got {}",
                self.tolerance
            ));
        }
        if self.max_iterations == 0 {
            return Err("method.stokes.max_iterations must be >= 1".into());
        }
        if !(self.skin >= 0.0) {
            return Err(format!(
                "method.stokes.skin must be >= 0, got {}",
                self.skin
            ));
        }
        if !(self.shifting >= 0.0) {
            return Err(format!(
                "method.stokes.shifting must be >= 0, got {}",
                self.shifting
            ));
        }
        if let Some(r) = self.reference_density {
            if !(r >= 0.0) {
                return Err(format!(
                    "method.stokes.reference_density must be >= 0, got {r}"
                ));
            }
        }
        Ok(())
    }
}

/// What the solver needs of the simulation's parameters at each solve.
pub struct Context<'a, const D: usize> {
    /// Body force per unit mass (m/s^2).
    pub gravity: Vector<D>,
    /// Rest density of each fluid kind (kg/m^D).
    pub rest_density: &'a [f64],
    /// Smoothing length (m), for the divergence measure and the stabilisation.
    pub h: f64,
    /// Free-slip planes.
    pub mirrors: &'a [Mirror],
    /// With down-building, the sedimentation level (m) and the deposit's row height (m):
    /// above the level lies empty space, where a particle weighs its full weight. The
    /// weight goes over to it across one row, `w = (ρ_k - (1 - φ) ρ̄) g V` with
    /// `φ = clamp((y - level) / row, 0, 1)`: a particle that rises `δ` above the level adds
    /// the load of a layer about `δ` thick, not of a whole row at once. Switching at the
    /// level put a particle there at its full weight as soon as it crossed: in
    /// `downbuilding.toml` without sedimentation vrms jumped 24 times in one step at t = 6
    /// (and with the step's size from the start's velocity, the particles moved 0.15 m in
    /// it, bringing salt to the surface).
    pub level: Option<(f64, f64)>,
}

/// Cost and convergence of the last step's solves (two with `midpoint`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Pressure (conjugate-gradient) iterations, one pair of triangular solves each.
    pub iterations: u32,
    /// `rms(∇·v - ∇·(τ∇p)) h / |v|_max` after the last iteration.
    pub divergence: f64,
    /// Unknowns (velocity components).
    pub unknowns: usize,
    /// Stored entries of the lower triangle of the matrix.
    pub nonzeros: usize,
    /// True when the symbolic factorisation of an earlier step was reused.
    pub symbolic_reused: bool,
    /// Wall time of neighbour lists and assembly (s).
    pub assemble_s: f64,
    /// Wall time of the factorisation, symbolic and numeric (s).
    pub factor_s: f64,
    /// Wall time of the triangular solves and pressure updates (s).
    pub solve_s: f64,
}

impl SolveStats {
    /// Adds the cost of an earlier solve of the same step (the midpoint's): iterations and
    /// times add up; the sizes and the divergence are this solve's.
    pub fn include(&mut self, earlier: &SolveStats) {
        self.iterations += earlier.iterations;
        self.assemble_s += earlier.assemble_s;
        self.factor_s += earlier.factor_s;
        self.solve_s += earlier.solve_s;
    }
}

/// Why a solve failed.
#[derive(Clone, Debug, PartialEq)]
pub enum SolveError {
    /// The matrix was not positive definite (no wall holds the fluid in place, or a
    /// particle has no neighbours).
    NotPositiveDefinite,
}

/// A neighbour of a fluid particle: particle index, and the mirror planes it is seen across
/// (bit `m` set: across plane `m`; `0` for the particle itself).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pair {
    j: u32,
    image: u8,
}

/// The images a particle can have: every non-empty set of mirror planes (as a bit mask) of
/// pairwise different axes (two parallel planes never both reflect one neighbour), in
/// increasing mask order, so single planes come in their order when all are parallel.
fn image_masks(mirrors: &[Mirror]) -> Vec<u8> {
    assert!(mirrors.len() <= 8, "at most eight mirror planes");
    (1..(1u16 << mirrors.len()))
        .map(|m| m as u8)
        .filter(|&mask| {
            let axes: Vec<usize> = planes(mask).map(|m| mirrors[m].axis).collect();
            (1..axes.len()).all(|a| !axes[..a].contains(&axes[a]))
        })
        .collect()
}

/// The planes of an image mask.
fn planes(mask: u8) -> impl Iterator<Item = usize> {
    (0..8).filter(move |m| mask & (1 << m) != 0)
}

/// `x` reflected across every plane of `mask`.
fn reflect_all<const D: usize>(mirrors: &[Mirror], mask: u8, x: Vector<D>) -> Vector<D> {
    planes(mask).fold(x, |x, m| mirrors[m].reflect(x))
}

/// State kept between steps: neighbour lists with skin, the matrix pattern and its symbolic
/// factorisation, and statistics.
pub struct Solver<const D: usize> {
    params: Stokes,
    /// Dynamic viscosity of each fluid kind (Pa s).
    viscosity: Vec<f64>,
    /// The container's edges: the wall faces of the no-slip extrapolation.
    faces: Vec<Face>,
    /// The container, to keep fluid particles inside.
    container: Walls<D>,
    start: Vec<usize>,
    pairs: Vec<Pair>,
    built_at: Vec<Vector<D>>,
    dof: Vec<u32>,
    particle_of: Vec<u32>,
    /// Per particle: distance of a wall particle to its wall face and that face's index.
    wall_face: Vec<(f64, usize)>,
    pattern: Option<(SymbolicSparseColMat<usize>, SymbolicLlt<usize>)>,
    /// Statistics of the last solve.
    pub stats: SolveStats,
}

const NO_DOF: u32 = u32::MAX;

impl<const D: usize> Solver<D> {
    /// A solver with no neighbour lists yet, for fluids of the given dynamic viscosities in
    /// the container `walls`.
    pub fn new(params: Stokes, viscosity: Vec<f64>, walls: &Walls<D>) -> Self {
        Solver {
            params,
            viscosity,
            faces: faces(walls),
            container: walls.clone(),
            start: Vec::new(),
            pairs: Vec::new(),
            built_at: Vec::new(),
            dof: Vec::new(),
            particle_of: Vec::new(),
            wall_face: Vec::new(),
            pattern: None,
            stats: SolveStats::default(),
        }
    }

    /// `x` if it lies inside the container, else its mirror image across the nearest wall
    /// face. An advected particle can creep through a no-slip wall, whose extrapolated
    /// velocities hold the fluid's tangential motion but exert no force against a particle
    /// approaching it (measured at 60 particles per height, h = 2 dx: 34 of 3,300 particles
    /// crossed the floor or lid by t = 240 in van Keken 1a); the wall returns it, as a mirror plane
    /// returns a particle that crossed it.
    pub fn confine(&self, x: Vector<D>) -> Vector<D> {
        if self.faces.is_empty() || self.container.contains(x) {
            return x;
        }
        let nearest = self
            .faces
            .iter()
            .min_by(|a, b| a.distance(x).total_cmp(&b.distance(x)))
            .expect("faces are not empty");
        nearest.reflect(x)
    }

    /// Radius the neighbour grid must cover for a kernel of support `support`.
    pub fn search_radius(params: &Stokes, support: f64) -> f64 {
        support * (1.0 + params.skin)
    }

    fn lists_valid(&self, p: &Particles<D>, support: f64) -> bool {
        if self.built_at.len() != p.len() {
            return false;
        }
        let limit = 0.5 * self.params.skin * support;
        let limit2 = limit * limit;
        p.pos
            .iter()
            .zip(&self.built_at)
            .all(|(&x, &x0)| (x - x0).norm2() <= limit2)
    }

    /// Sorts the particles by cell and rebuilds neighbour lists (with skin) of every fluid
    /// particle, images across mirror planes included, and the wall-face distances.
    fn rebuild(&mut self, p: &mut Particles<D>, grid: &mut CellGrid<D>, mirrors: &[Mirror]) {
        grid.sort(p);
        let n = p.len();
        self.dof.clear();
        self.particle_of.clear();
        for i in 0..n {
            if p.kind[i].is_fluid() {
                self.dof.push(self.particle_of.len() as u32);
                self.particle_of.push(i as u32);
            } else {
                self.dof.push(NO_DOF);
            }
        }
        let masks = image_masks(mirrors);
        let lists: Vec<Vec<Pair>> = self
            .particle_of
            .par_iter()
            .map(|&i| {
                let i = i as usize;
                let mut out = Vec::with_capacity(40);
                grid.for_each_neighbour(&p.pos, i, |j, _, _| {
                    if j != i {
                        out.push(Pair {
                            j: j as u32,
                            image: 0,
                        });
                    }
                });
                for &mask in &masks {
                    let xm = reflect_all(mirrors, mask, p.pos[i]);
                    grid.for_each_near_point(&p.pos, xm, |j, _, _| {
                        out.push(Pair {
                            j: j as u32,
                            image: mask,
                        });
                    });
                }
                out
            })
            .collect();
        self.start.clear();
        self.pairs.clear();
        self.start.push(0);
        for l in lists {
            self.pairs.extend_from_slice(&l);
            self.start.push(self.pairs.len());
        }
        self.built_at.clear();
        self.built_at.extend_from_slice(&p.pos);
        let faces = &self.faces;
        self.wall_face = (0..n)
            .map(|i| {
                if p.kind[i].is_fluid() || faces.is_empty() {
                    (0.0, 0)
                } else {
                    faces
                        .iter()
                        .enumerate()
                        .map(|(s, f)| (f.distance(p.pos[i]), s))
                        .fold((f64::MAX, 0), |a, b| if b.0 < a.0 { b } else { a })
                }
            })
            .collect();
        self.pattern = None;
    }

    /// Mean number of neighbours (walls and mirror images included) within `support` of a
    /// fluid particle, from the current lists; 0 before the first solve.
    pub fn mean_neighbours(&self, p: &Particles<D>, mirrors: &[Mirror], support: f64) -> f64 {
        let nf = self.particle_of.len();
        if nf == 0 || self.built_at.len() != p.len() {
            return 0.0;
        }
        let within: usize = (0..nf)
            .map(|a| {
                let i = self.particle_of[a] as usize;
                self.pairs[self.start[a]..self.start[a + 1]]
                    .iter()
                    .filter(|&&pair| separation(&p.pos, mirrors, i, pair).1.norm() < support)
                    .count()
            })
            .sum();
        within as f64 / nf as f64
    }

    /// Number-density volumes `V_i = 1/Σ_j W_ij` of the fluid particles (images across the
    /// mirror planes included); a wall particle's is its own `m/ρ`.
    fn volumes<K: Kernel<D>>(&self, k: &K, p: &Particles<D>, mirrors: &[Mirror]) -> Vec<f64> {
        let w0 = k.w(0.0);
        (0..p.len())
            .into_par_iter()
            .map(|i| {
                let a = self.dof[i];
                if a == NO_DOF {
                    return p.mass[i] / p.rho[i];
                }
                let a = a as usize;
                let s: f64 = self.pairs[self.start[a]..self.start[a + 1]]
                    .iter()
                    .map(|&pair| k.w(separation(&p.pos, mirrors, i, pair).1.norm()))
                    .sum();
                1.0 / (w0 + s)
            })
            .collect()
    }

    /// Particle shifting (Lind, Xu, Stansby & Rogers 2012, "Incompressible smoothed particle
    /// hydrodynamics for free-surface flows: a generalised diffusion-based algorithm for
    /// stability and validations for impulsive flows and propagating waves", J. Comput.
    /// Phys. 231; their Fickian form): every fluid particle moves by
    ///
    /// `δr_i = -A h |v_i| dt ∇C_i`, `∇C_i = Σ_j V_j ∇_i W_ij`,
    ///
    /// down the gradient of the particle concentration, towards a uniform spacing. Where a
    /// particle has a neighbour of another fluid kind the component along that kind's
    /// concentration gradient is removed, so no particle shifts across a material interface
    /// (the flow alone carries it); where the neighbourhood is incomplete
    /// (`Σ_j V_j F_ij r_ij² < 0.75 d`: the divergence of position, Lind et al.'s surface
    /// indicator, falls from its bulk value `d`, at a void opened by the flow) the component
    /// along `∇C` is removed, so a void's edge is not pushed into it. Neighbours include wall
    /// particles and mirror images, so nothing is pushed into a wall. For closed boxes only:
    /// under a free surface the particles just below it are pushed outwards (in down-building
    /// the mean density error rose from 8 to 29 %), and definitions combining the two are
    /// refused. The shift scales with each particle's own displacement `|v| dt`, so a fluid
    /// at rest stays put and the shifting vanishes with the time step.
    pub fn shift<K: Kernel<D>>(
        &mut self,
        k: K,
        p: &mut Particles<D>,
        grid: &mut CellGrid<D>,
        mirrors: &[Mirror],
        h: f64,
        dt: f64,
    ) {
        let a_coef = self.params.shifting;
        if a_coef == 0.0 {
            return;
        }
        if !self.lists_valid(p, k.support()) {
            self.rebuild(p, grid, mirrors);
        }
        let vol = self.volumes(&k, p, mirrors);
        let surface = 0.75 * D as f64;
        let shifts: Vec<Vector<D>> = (0..self.particle_of.len())
            .into_par_iter()
            .map(|a| {
                let i = self.particle_of[a] as usize;
                let (mut grad_c, mut grad_other) = (Vector::<D>::ZERO, Vector::<D>::ZERO);
                let mut div_r = 0.0;
                for &pair in &self.pairs[self.start[a]..self.start[a + 1]] {
                    let (j, rij) = separation(&p.pos, mirrors, i, pair);
                    let r = rij.norm();
                    if r == 0.0 {
                        continue;
                    }
                    let dw = k.dw_over_r(r) * vol[j];
                    grad_c += rij * dw;
                    div_r -= dw * r * r;
                    if p.kind[j].is_fluid() && p.kind[j] != p.kind[i] {
                        grad_other += rij * dw;
                    }
                }
                let mut d = grad_c * (-a_coef * h * p.vel[i].norm() * dt);
                for normal in [
                    (grad_other.norm() > 0.0).then_some(grad_other),
                    (div_r < surface && grad_c.norm() > 0.0).then_some(grad_c),
                ]
                .into_iter()
                .flatten()
                {
                    let n = normal / normal.norm();
                    d -= n * d.dot(n);
                }
                d
            })
            .collect();
        for (a, d) in shifts.into_iter().enumerate() {
            let i = self.particle_of[a] as usize;
            p.pos[i] = self.confine(p.pos[i] + d);
        }
    }

    /// Solves for the velocity and pressure of every fluid particle at the current
    /// positions; writes `vel`, `p` (warm start of the next solve) and `rho = m/V`.
    pub fn solve<K: Kernel<D>>(
        &mut self,
        k: K,
        p: &mut Particles<D>,
        grid: &mut CellGrid<D>,
        ctx: &Context<'_, D>,
        first: bool,
    ) -> Result<(), SolveError> {
        let t0 = Instant::now();
        let support = k.support();
        if !self.lists_valid(p, support) {
            self.rebuild(p, grid, ctx.mirrors);
        }
        let nf = self.particle_of.len();
        let dim = D as f64;
        let faces = &self.faces;
        let pos = &p.pos;
        let image_of = |i: usize, pair: Pair| separation(pos, ctx.mirrors, i, pair);
        let vol = self.volumes(&k, p, ctx.mirrors);
        // Divergence rows: D_i v = Σ_b g_ib · v_b.
        let mu_of = |i: usize| self.viscosity[p.kind[i].index()];
        let nearest = 0.05 * ctx.h;
        let beta_of = |i: usize, w: usize| -> f64 {
            let (dw, face) = self.wall_face[w];
            match faces.get(face) {
                Some(f) => 1.0 + dw / f.distance(pos[i]).max(nearest),
                None => 1.0,
            }
        };
        let drows: Vec<Vec<(u32, Vector<D>)>> = (0..nf)
            .into_par_iter()
            .map(|a| {
                let i = self.particle_of[a] as usize;
                let mut row: Vec<(u32, Vector<D>)> = Vec::with_capacity(48);
                let mut diag = Vector::<D>::ZERO;
                for &pair in &self.pairs[self.start[a]..self.start[a + 1]] {
                    let (j, rij) = image_of(i, pair);
                    let r = rij.norm();
                    let grad = if r > 0.0 {
                        rij * k.dw_over_r(r)
                    } else {
                        Vector::ZERO
                    };
                    let b = self.dof[j];
                    if b == NO_DOF {
                        diag -= grad * (vol[j] * beta_of(i, j));
                        continue;
                    }
                    diag -= grad * vol[j];
                    let g = reflect_vec(ctx.mirrors, pair.image, grad) * vol[j];
                    push_merge(&mut row, b, g);
                }
                push_merge(&mut row, a as u32, diag);
                row.sort_by_key(|e| e.0);
                row
            })
            .collect();
        let columns: Vec<Vec<(u32, [[f64; D]; D])>> = (0..nf)
            .into_par_iter()
            .map(|a| {
                let i = self.particle_of[a] as usize;
                let mut entries: Vec<(u32, [[f64; D]; D])> = Vec::with_capacity(256);
                let mut diag = [[0.0; D]; D];
                let mu_i = mu_of(i);
                for &pair in &self.pairs[self.start[a]..self.start[a + 1]] {
                    let (j, rij) = image_of(i, pair);
                    let r = rij.norm();
                    if r == 0.0 {
                        continue;
                    }
                    let f = -k.dw_over_r(r);
                    let e = rij / r;
                    let b = self.dof[j];
                    let (mu, scale) = if b == NO_DOF {
                        (mu_i, beta_of(i, j))
                    } else {
                        let mu_j = mu_of(j);
                        (2.0 * mu_i * mu_j / (mu_i + mu_j), 1.0)
                    };
                    let c = vol[i] * vol[j] * f * mu;
                    let mut pm = [[0.0; D]; D];
                    for (r_, row) in pm.iter_mut().enumerate() {
                        for (c_, x) in row.iter_mut().enumerate() {
                            let id = if r_ == c_ { 1.0 } else { 0.0 };
                            *x = c * (id + (dim + 2.0) * e[r_] * e[c_]);
                        }
                    }
                    add_block(&mut diag, &pm, scale);
                    if b != NO_DOF {
                        let mut off = pm;
                        for m in planes(pair.image) {
                            let axis = ctx.mirrors[m].axis;
                            for row in off.iter_mut() {
                                row[axis] = -row[axis];
                            }
                        }
                        let mut neg = [[0.0; D]; D];
                        add_block(&mut neg, &off, -1.0);
                        entries.push((b, neg));
                    }
                }
                entries.push((a as u32, diag));
                entries.sort_by_key(|e| e.0);
                let mut merged: Vec<(u32, [[f64; D]; D])> = Vec::with_capacity(entries.len());
                for (b, blk) in entries {
                    if b < a as u32 {
                        continue;
                    }
                    match merged.last_mut() {
                        Some(last) if last.0 == b => add_block(&mut last.1, &blk, 1.0),
                        _ => merged.push((b, blk)),
                    }
                }
                merged
            })
            .collect();
        // Lower triangle, column by column: column a·D + c, rows b·D + r (r >= c when b = a).
        let n = nf * D;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        col_ptr.push(0usize);
        for (a, col) in columns.iter().enumerate() {
            for c in 0..D {
                for &(b, blk) in col {
                    let b = b as usize;
                    // A[bD + r, aD + c] = block(b, a)[r][c] = block(a, b)[c][r].
                    for (r, &value) in blk[c].iter().enumerate() {
                        if b == a && r < c {
                            continue;
                        }
                        row_idx.push(b * D + r);
                        values.push(value);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let t1 = Instant::now();
        let reused = self.pattern.is_some();
        if self.pattern.is_none() {
            let sym = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
            let llt = SymbolicLlt::try_new(sym.as_ref(), Side::Lower)
                .map_err(|_| SolveError::NotPositiveDefinite)?;
            self.pattern = Some((sym, llt));
        }
        let (sym, symbolic) = self.pattern.as_ref().expect("pattern was just built");
        let mat = SparseColMatRef::new(sym.as_ref(), &values);
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), mat, Side::Lower)
            .map_err(|_| SolveError::NotPositiveDefinite)?;
        let t2 = Instant::now();
        // Body forces.
        let mut force = vec![0.0; n];
        let reference = self.params.reference_density.unwrap_or(0.0);
        let heights: Vec<f64> = self
            .particle_of
            .iter()
            .map(|&i| height_along(ctx.gravity, p.pos[i as usize]))
            .collect();
        let densities: Vec<f64> = self
            .particle_of
            .iter()
            .map(|&i| ctx.rest_density[p.kind[i as usize].index()])
            .collect();
        let vol_f: Vec<f64> = self.particle_of.iter().map(|&i| vol[i as usize]).collect();
        let background: Vec<f64> = if self.params.layer_mean_buoyancy {
            layer_mean(&heights, &densities, &vol_f, ctx.h, reference)
        } else {
            vec![reference; nf]
        };
        for a in 0..nf {
            let i = self.particle_of[a] as usize;
            let above = ctx
                .level
                .map_or(0.0, |(l, row)| ((heights[a] - l) / row).clamp(0.0, 1.0));
            let w = (densities[a] - (1.0 - above) * background[a]) * vol[i];
            for c in 0..D {
                force[a * D + c] = w * ctx.gravity[c];
            }
        }
        // Pressure-stabilisation Laplacian, (L_τ q)_i = Σ_j 2 V_j F_ij τ_ij (q_j - q_i) with
        // τ_ij = α h^2 / μ_ij, fluid neighbours (images included) only.
        let alpha_h2 = self.params.stabilization * ctx.h * ctx.h;
        let lap: Vec<Vec<(u32, f64)>> = (0..nf)
            .into_par_iter()
            .map(|a| {
                let i = self.particle_of[a] as usize;
                let mu_i = mu_of(i);
                let mut row: Vec<(u32, f64)> = Vec::with_capacity(32);
                for &pair in &self.pairs[self.start[a]..self.start[a + 1]] {
                    let (j, rij) = image_of(i, pair);
                    let b = self.dof[j];
                    let r = rij.norm();
                    if b == NO_DOF || b == a as u32 || r == 0.0 {
                        continue;
                    }
                    let mu_j = mu_of(j);
                    let mu = 2.0 * mu_i * mu_j / (mu_i + mu_j);
                    let c = 2.0 * vol[j] * (-k.dw_over_r(r)) * alpha_h2 / mu;
                    row.push((b, c));
                }
                row
            })
            .collect();
        // Helpers: Dᵀ M q (into a velocity vector), D u, and M L_τ q.
        let grad_t = |q: &[f64], out: &mut [f64]| {
            out.iter_mut().for_each(|x| *x = 0.0);
            for (o, row) in drows.iter().enumerate() {
                let s = vol_f[o] * q[o];
                for &(b, g) in row {
                    for c in 0..D {
                        out[b as usize * D + c] += g[c] * s;
                    }
                }
            }
        };
        let div = |u: &[f64], out: &mut [f64]| {
            for (o, row) in drows.iter().enumerate() {
                let mut d = 0.0;
                for &(b, g) in row {
                    for c in 0..D {
                        d += g[c] * u[b as usize * D + c];
                    }
                }
                out[o] = d;
            }
        };
        let lap_m = |q: &[f64], out: &mut [f64]| {
            for (o, row) in lap.iter().enumerate() {
                let s: f64 = row.iter().map(|&(b, c)| c * (q[b as usize] - q[o])).sum();
                out[o] = vol_f[o] * s;
            }
        };
        let solve_k = |x: &mut [f64]| {
            llt.solve_in_place(MatMut::from_column_major_slice_mut(x, n, 1));
        };
        // Preconditioned conjugate gradients on the Schur complement
        // S q = M D K⁻¹ Dᵀ M q - M L_τ q, with S p = -M D K⁻¹ M f.
        let mut pressure: Vec<f64> = if first {
            vec![0.0; nf]
        } else {
            self.particle_of.iter().map(|&i| p.p[i as usize]).collect()
        };
        let max_it = if first {
            10 * self.params.max_iterations
        } else {
            self.params.max_iterations
        };
        let mut x = vec![0.0; n];
        grad_t(&pressure, &mut x);
        for (xi, fi) in x.iter_mut().zip(&force) {
            *xi += fi;
        }
        solve_k(&mut x);
        let (mut dv, mut lq) = (vec![0.0; nf], vec![0.0; nf]);
        div(&x, &mut dv);
        lap_m(&pressure, &mut lq);
        // r = -M D v + M L_τ p.
        let mut r: Vec<f64> = (0..nf).map(|o| -vol_f[o] * dv[o] + lq[o]).collect();
        let measure_of = |r: &[f64], v: &[f64]| -> f64 {
            let vmax2 = (0..nf)
                .map(|a| (0..D).map(|c| v[a * D + c] * v[a * D + c]).sum::<f64>())
                .fold(0.0f64, f64::max);
            let (mut s2, mut sv) = (0.0, 0.0);
            for o in 0..nf {
                let e = r[o] / vol_f[o];
                s2 += vol_f[o] * e * e;
                sv += vol_f[o];
            }
            if vmax2 > 0.0 {
                (s2 / sv).sqrt() * ctx.h / vmax2.sqrt()
            } else {
                0.0
            }
        };
        let mut measure = measure_of(&r, &x);
        // Preconditioner: the diagonal of the approximate Schur complement
        // M D diag(K)⁻¹ Dᵀ M - M L_τ (see the module notes). Column a holds the blocks of
        // rows b >= a in order, so its first block is the diagonal one.
        let kdiag: Vec<[f64; D]> = columns
            .iter()
            .enumerate()
            .map(|(a, col)| {
                debug_assert_eq!(col[0].0 as usize, a);
                std::array::from_fn(|c| col[0].1[c][c])
            })
            .collect();
        let sdiag: Vec<f64> = (0..nf)
            .map(|o| {
                let mut s = 0.0;
                for &(b, g) in &drows[o] {
                    for c in 0..D {
                        s += g[c] * g[c] / kdiag[b as usize][c];
                    }
                }
                let l: f64 = lap[o].iter().map(|e| e.1).sum();
                vol_f[o] * vol_f[o] * s + vol_f[o] * l
            })
            .collect();
        let mut z: Vec<f64> = (0..nf).map(|o| r[o] / sdiag[o]).collect();
        let mut d = z.clone();
        let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let mut iterations = 0;
        let mut u = vec![0.0; n];
        let mut sd = vec![0.0; nf];
        while iterations < max_it && measure >= self.params.tolerance {
            grad_t(&d, &mut u);
            solve_k(&mut u);
            div(&u, &mut dv);
            lap_m(&d, &mut lq);
            for o in 0..nf {
                sd[o] = vol_f[o] * dv[o] - lq[o];
            }
            let dsd: f64 = d.iter().zip(&sd).map(|(a, b)| a * b).sum();
            if !(dsd > 0.0) {
                break;
            }
            let step = rz / dsd;
            for o in 0..nf {
                pressure[o] += step * d[o];
                r[o] -= step * sd[o];
            }
            for (xi, ui) in x.iter_mut().zip(&u) {
                *xi += step * ui;
            }
            iterations += 1;
            measure = measure_of(&r, &x);
            for o in 0..nf {
                z[o] = r[o] / sdiag[o];
            }
            let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
            let beta = rz_new / rz;
            rz = rz_new;
            for o in 0..nf {
                d[o] = z[o] + beta * d[o];
            }
        }
        let t3 = Instant::now();
        for a in 0..nf {
            let i = self.particle_of[a] as usize;
            p.vel[i] = Vector(std::array::from_fn(|c| x[a * D + c]));
            p.p[i] = pressure[a];
            p.rho[i] = p.mass[i] / vol[i];
            p.acc[i] = Vector::ZERO;
            p.drho[i] = 0.0;
        }
        self.stats = SolveStats {
            iterations,
            divergence: measure,
            unknowns: n,
            nonzeros: values.len(),
            symbolic_reused: reused,
            assemble_s: (t1 - t0).as_secs_f64(),
            factor_s: (t2 - t1).as_secs_f64(),
            solve_s: (t3 - t2).as_secs_f64(),
        };
        Ok(())
    }
}

/// Neighbour `pair` of particle `i`: the neighbour's index and `x_i - x_j`, with `x_j`
/// reflected across the mirror planes of its image.
fn separation<const D: usize>(
    pos: &[Vector<D>],
    mirrors: &[Mirror],
    i: usize,
    pair: Pair,
) -> (usize, Vector<D>) {
    let j = pair.j as usize;
    let xj = reflect_all(mirrors, pair.image, pos[j]);
    (j, pos[i] - xj)
}

/// Adds `s` times `b` to `a`.
fn add_block<const D: usize>(a: &mut [[f64; D]; D], b: &[[f64; D]; D], s: f64) {
    for (ra, rb) in a.iter_mut().zip(b) {
        for (x, y) in ra.iter_mut().zip(rb) {
            *x += s * y;
        }
    }
}

/// Adds `g` to the entry of unknown `b` in a short row, or appends it.
fn push_merge<const D: usize>(row: &mut Vec<(u32, Vector<D>)>, b: u32, g: Vector<D>) {
    match row.iter_mut().find(|e| e.0 == b) {
        Some(e) => e.1 += g,
        None => row.push((b, g)),
    }
}

/// A vector seen through the image across the planes of `image` (0: none): since
/// `(S v)·g = v·(S g)`, reflecting the coefficient reflects the neighbour's velocity.
fn reflect_vec<const D: usize>(mirrors: &[Mirror], image: u8, mut g: Vector<D>) -> Vector<D> {
    for m in planes(image) {
        let axis = mirrors[m].axis;
        g[axis] = -g[axis];
    }
    g
}

/// A straight wall face: the segment `a`-`b` in the x-y plane.
struct Face {
    a: [f64; 2],
    b: [f64; 2],
}

impl Face {
    /// Distance from the first two coordinates of `x` to the segment.
    fn distance<const D: usize>(&self, x: Vector<D>) -> f64 {
        let (dx, dy) = (self.b[0] - self.a[0], self.b[1] - self.a[1]);
        let (px, py) = (x[0] - self.a[0], x[1] - self.a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            ((px * dx + py * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (ex, ey) = (px - t * dx, py - t * dy);
        (ex * ex + ey * ey).sqrt()
    }

    /// The mirror image of `x` across the face's line (first two coordinates).
    fn reflect<const D: usize>(&self, mut x: Vector<D>) -> Vector<D> {
        let (dx, dy) = (self.b[0] - self.a[0], self.b[1] - self.a[1]);
        let l = (dx * dx + dy * dy).sqrt();
        if l == 0.0 {
            return x;
        }
        let (nx, ny) = (-dy / l, dx / l);
        let d = (x[0] - self.a[0]) * nx + (x[1] - self.a[1]) * ny;
        x[0] -= 2.0 * d * nx;
        x[1] -= 2.0 * d * ny;
        x
    }
}

fn faces<const D: usize>(walls: &Walls<D>) -> Vec<Face> {
    let n = walls.polygon.len();
    if D < 2 || n < 2 {
        return Vec::new();
    }
    (0..n)
        .map(|s| {
            let (a, b) = (walls.polygon[s], walls.polygon[(s + 1) % n]);
            Face {
                a: [a[0], a[1]],
                b: [b[0], b[1]],
            }
        })
        .collect()
}

/// Height of `x` against gravity (`-x·ĝ`; 0 without gravity).
fn height_along<const D: usize>(gravity: Vector<D>, x: Vector<D>) -> f64 {
    let g = gravity.norm();
    if g > 0.0 {
        -x.dot(gravity) / g
    } else {
        0.0
    }
}

/// The horizontally averaged density at each particle's height: the volume-weighted mean
/// `ρ̄(y) = Σ_j ρ_j V_j w(y - y_j) / Σ_j V_j w(y - y_j)` over all fluid particles, with `w`
/// the 1-D Wendland C2 kernel of support `2h`, evaluated on bins a quarter of `h` high. A
/// function of height only, so its weight is balanced by a hydrostatic pressure and drives
/// no flow; smooth, so the discrete pressure gradient balances it closely. A bin with no
/// fluid within reach (not possible in a connected fluid) falls back to `fallback`.
fn layer_mean(heights: &[f64], density: &[f64], vol: &[f64], h: f64, fallback: f64) -> Vec<f64> {
    let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(hi >= lo) {
        return Vec::new();
    }
    let bin = 0.25 * h;
    let nb = ((hi - lo) / bin).floor() as usize + 1;
    let (mut m, mut v) = (vec![0.0; nb], vec![0.0; nb]);
    for ((&y, &r), &vi) in heights.iter().zip(density).zip(vol) {
        let b = (((y - lo) / bin).floor() as usize).min(nb - 1);
        m[b] += r * vi;
        v[b] += vi;
    }
    let reach = (2.0 * h / bin).ceil() as usize;
    let kernel = |d: f64| {
        let q = (d / (2.0 * h)).abs();
        if q >= 1.0 {
            0.0
        } else {
            (1.0 - q).powi(3) * (1.0 + 3.0 * q)
        }
    };
    let smooth: Vec<f64> = (0..nb)
        .map(|b| {
            let yb = lo + (b as f64 + 0.5) * bin;
            let (mut sm, mut sv) = (0.0, 0.0);
            for c in b.saturating_sub(reach)..(b + reach + 1).min(nb) {
                let w = kernel(lo + (c as f64 + 0.5) * bin - yb);
                sm += w * m[c];
                sv += w * v[c];
            }
            if sv > 0.0 {
                sm / sv
            } else {
                fallback
            }
        })
        .collect();
    heights
        .iter()
        .map(|&y| {
            // Linear interpolation between bin centres.
            let t = ((y - lo) / bin - 0.5).clamp(0.0, (nb - 1) as f64);
            let b = (t.floor() as usize).min(nb.saturating_sub(2));
            let f = t - b as f64;
            if nb == 1 {
                smooth[0]
            } else {
                smooth[b] * (1.0 - f) + smooth[b + 1] * f
            }
        })
        .collect()
}
