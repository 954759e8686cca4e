//! A running simulation: the particle state, the resolved method and its buffers. Each step
//! is taken by the method's integration scheme ([`crate::sim::integrate`]), which calls the
//! evaluation of the method's forces ([`crate::sim::evaluate`]); [`Simulation`] owns every
//! buffer, so a warm step allocates nothing.

use super::dfsph;
use super::domain::{Domain, Mirror, Walls};
use super::eos::EquationOfState;
use super::evaluate::{self, Compiled, Evaluate, Work};
use super::integrate::time_step::Cfl;
use super::method::{LennardJones, Method, TimeStep};
use super::particles::Particles;
use super::real::Real;
use super::sedimentation::Sedimentation;
use super::stability::{Failure, Limits, Monitor, Reason};
use super::stokes;
use super::vector::Vector;
use std::any::Any;
use std::borrow::Cow;

/// Numbers resolved from the definition and the scene.
#[derive(Clone, Debug)]
pub struct Params<const D: usize> {
    /// Body force per unit mass, gravity included (m/s^2).
    pub gravity: Vector<D>,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Smoothing length (m).
    pub h: f64,
    /// Reference sound speed (m/s), used by the CFL step, δ-SPH and artificial viscosity.
    pub c0: f64,
    /// Rest density of each fluid kind (kg/m^D); walls use the first.
    pub rest_density: Vec<f64>,
    /// Kinematic viscosity of each fluid kind (m^2/s).
    pub viscosity: Vec<f64>,
    /// The resolved equation of state.
    pub eos: EquationOfState,
    /// The resolved Lennard-Jones wall force, with `liu2003` walls.
    pub lj: Option<LennardJones>,
    /// Free-slip mirror planes of the scene (used by the creeping-flow integrator).
    pub mirrors: Vec<Mirror>,
    /// Sediment deposited during the run (down-building; creeping flow only).
    pub sedimentation: Option<Sedimentation>,
}

/// A running simulation: state, method, and all work buffers, with the particle state and
/// the explicit step in the floating-point type `R` (`method.precision`).
pub struct Simulation<const D: usize, R: Real = f64> {
    /// Particle state (fluid and boundary), in cell order.
    pub particles: Particles<D, R>,
    /// Resolved numbers.
    pub params: Params<D>,
    /// The method.
    pub method: Method,
    /// The domain.
    pub domain: Domain<D>,
    /// Stability checks run after every step.
    pub monitor: Monitor<D>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last step size (s).
    pub dt: f64,
    /// The cell grid and the evaluation's buffers.
    pub(crate) work: Work<D, R>,
    /// The evaluation of the method's forces, for the schemes that step it.
    forces: Option<Box<dyn Evaluate<D, R>>>,
    /// The creeping-flow solver, with `integrator = "stokes"`.
    pub stokes: Option<stokes::Solver<D>>,
    /// A failure of an implicit solve, reported by [`Simulation::advance`].
    pub(crate) solver_error: Option<stokes::SolveError>,
    /// The incompressible solver, with `integrator = "dfsph"`.
    pub dfsph: Option<dfsph::Solver<D>>,
}

impl<const D: usize, R: Compiled> Simulation<D, R> {
    /// A simulation of `particles` in `domain` with the given method and parameters.
    /// `walls` describes the container for the leak check.
    pub fn new(
        particles: Particles<D, R>,
        domain: Domain<D>,
        params: Params<D>,
        method: Method,
        walls: Walls<D>,
        monitor_limits: Limits,
    ) -> Self {
        let support = method.kernel.support_factor() * params.h;
        // The creeping-flow solver's viscosities are dynamic: the kinematic ones times the
        // first fluid's rest density.
        let stokes = (method.integrator == super::method::Integrator::Stokes).then(|| {
            let mu = params
                .viscosity
                .iter()
                .map(|nu| nu * params.rest_density[0])
                .collect();
            stokes::Solver::new(method.stokes_params(), mu, &walls)
        });
        let radius = match stokes {
            Some(_) => stokes::Solver::<D>::search_radius(&method.stokes_params(), support),
            None => params
                .lj
                .map(|lj| lj.range().max(support))
                .unwrap_or(support),
        };
        let dfsph = (method.integrator == super::method::Integrator::Dfsph).then(|| {
            dfsph::Solver::new(
                method.dfsph_params(),
                dfsph::Setup::new(&method, &params, domain),
            )
        });
        // Neighbour lists with a skin for the schemes that step the SPH evaluation, cut to
        // what leaves three cells of the radius plus the skin along each periodic axis (the
        // cell grid's stencil; any skin gives the same neighbours).
        let skin = if method.integrator.evaluates() {
            let room = (0..D)
                .filter(|&k| domain.periodic[k])
                .map(|k| domain.size()[k] / 3.0 * (1.0 - 1e-6) - radius)
                .fold(f64::INFINITY, f64::min);
            (method.neighbour_skin * support).min(room).max(0.0)
        } else {
            0.0
        };
        let n = particles.len();
        let has_walls = particles.kind.iter().any(|k| !k.is_fluid());
        let forces = method
            .integrator
            .evaluates()
            .then(|| evaluate::build(&method, &params, has_walls));
        let monitor = Monitor::new(
            walls,
            domain,
            monitor_limits,
            params.c0,
            params.rest_density.clone(),
        );
        let mut sim = Simulation {
            particles,
            params,
            method,
            domain,
            monitor,
            time: 0.0,
            step: 0,
            dt: 0.0,
            work: Work::new(&domain, radius, skin, n),
            forces,
            stokes,
            solver_error: None,
            dfsph,
        };
        // Densities, pressures and rates (or the creeping-flow velocity) of the initial state,
        // so step 0 is measured like every other.
        sim.method.integrator.start(&mut sim);
        sim
    }
}

impl<const D: usize, R: Real> Simulation<D, R> {
    /// Support radius of the kernel (m).
    pub fn support(&self) -> f64 {
        self.method.kernel.support_factor() * self.params.h
    }

    /// Mean number of neighbours (self excluded) of fluid particles at the last evaluation;
    /// with the creeping-flow solver, within the support in its neighbour lists (walls and
    /// mirror images included).
    pub fn mean_neighbours(&self) -> f64 {
        if let Some(solver) = &self.stokes {
            let particles = &self.in_f64_ref().particles;
            return solver.mean_neighbours(particles, &self.params.mirrors, self.support());
        }
        if let Some(solver) = &self.dfsph {
            return solver.mean_neighbours(&self.in_f64_ref().particles);
        }
        let (mut s, mut n) = (0u64, 0u64);
        for (k, &c) in self.particles.kind.iter().zip(&self.work.neighbours) {
            if k.is_fluid() {
                s += c as u64;
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            s as f64 / n as f64
        }
    }

    /// Advances one step; a failure of the stability monitor is returned, not panicked.
    pub fn advance(&mut self) -> Result<(), Failure> {
        self.method.integrator.advance(self);
        self.step += 1;
        if let Some(e) = self.solver_error.take() {
            let what = match e {
                stokes::SolveError::NotPositiveDefinite => {
                    "the Stokes matrix is not positive definite"
                }
            };
            return Err(Failure {
                reason: Reason::SolverFailed { what },
                step: self.step,
                time: self.time,
            });
        }
        if let Some(e) = self.dfsph.as_mut().and_then(|s| s.take_failure()) {
            return Err(Failure {
                reason: e.reason(),
                step: self.step,
                time: self.time,
            });
        }
        self.monitor.check(&self.particles, self.step, self.time)
    }

    /// Evaluates the method's forces at the current state (sorting the particles by cell):
    /// densities, pressures, wall state, accelerations and density rates.
    pub(crate) fn evaluate(&mut self) {
        if let Some(forces) = &self.forces {
            forces.evaluate(&mut self.particles, &mut self.work, &self.params);
        }
    }

    /// This simulation as the `f64` one it is, for the schemes that run in `f64` only
    /// ([`crate::sim::integrate::Scheme::F32`]).
    ///
    /// # Panics
    /// When `R` is not `f64`: a definition asking for such a scheme in another precision is
    /// refused before any run starts ([`Method::validate`]).
    pub(crate) fn in_f64(&mut self) -> &mut Simulation<D> {
        let any: &mut dyn Any = self;
        any.downcast_mut()
            .expect("this integrator runs in f64 only (method.precision is validated)")
    }

    /// The particle state widened to `f64` (borrowed when it is `f64`), for diagnostics and
    /// outputs.
    pub fn state_f64(&self) -> Cow<'_, Particles<D>> {
        let any: &dyn Any = self;
        match any.downcast_ref::<Simulation<D>>() {
            Some(sim) => Cow::Borrowed(&sim.particles),
            None => Cow::Owned(self.particles.cast()),
        }
    }

    /// [`Simulation::in_f64`] for reading.
    pub(crate) fn in_f64_ref(&self) -> &Simulation<D> {
        let any: &dyn Any = self;
        any.downcast_ref()
            .expect("this integrator runs in f64 only (method.precision is validated)")
    }

    /// Ends a step of size `dt`.
    pub(crate) fn finish(&mut self, dt: f64) {
        self.dt = dt;
        self.time += dt;
    }

    /// True when the density follows the continuity equation.
    pub(crate) fn continuity(&self) -> bool {
        self.method.density.is_rate()
    }

    /// The step size by the policy (the CFL limits use the last evaluation).
    pub(crate) fn time_step(&self) -> f64 {
        match self.method.time_step {
            TimeStep::Fixed { dt } => dt,
            TimeStep::Cfl {
                courant,
                viscous,
                force,
                max_dt,
            } => {
                let cfl = Cfl {
                    courant,
                    viscous,
                    force,
                    max_dt,
                };
                self.method.integrator.cfl(self, &cfl)
            }
        }
    }
}
