//! Divergence-free SPH (DFSPH): the step of the incompressible solver in
//! [`crate::sim::dfsph`].

use super::time_step::Cfl;
use super::Scheme;
use crate::sim::method::{Boundary, Method, Viscosity};
use crate::sim::real::Real;
use crate::sim::step::Simulation;

/// Divergence-free SPH (Bender & Koschier 2015, 2017; [`crate::sim::dfsph`], parameters in
/// `[method.dfsph]`): incompressible, with an implicit pressure from a divergence-free and a
/// constant-density solve each step, and a CFL step from the flow speed and the body force
/// (no sound speed). `density`, `eos`, `pressure` and `density_diffusion` are not used; walls
/// are the scene's wall particles with Akinci et al.'s (2012) volumes (`boundary` must not be
/// `liu2003`); `viscosity` is none or `morris1997` (explicit), or set
/// `[method.dfsph] viscosity = "weiler2018"` (implicit).
#[derive(Clone, Copy, Debug)]
pub struct BenderKoschier2015;

impl Scheme for BenderKoschier2015 {
    const F32: bool = false;
    const EVALUATES: bool = false;

    fn check(self, method: &Method) -> Result<(), String> {
        let d = method.dfsph_params();
        d.validate()?;
        if matches!(method.boundary, Boundary::Liu2003(_)) {
            return Err("method.boundary = \"liu2003\" cannot hold an incompressible fluid: \
                        method.integrator = \"dfsph\" needs wall particles (\"adami2012\", \
                        the default)"
                .into());
        }
        match (&method.viscosity, d.viscosity) {
            (None, _) | (Some(Viscosity::Morris1997(_)), None) => Ok(()),
            (Some(Viscosity::Morris1997(_)), Some(_)) => Err(
                "method.viscosity = \"morris1997\" and method.dfsph.viscosity are both set: \
                 give the explicit or the implicit viscosity"
                    .into(),
            ),
            (Some(v), _) => Err(format!(
                "method.viscosity = \"{}\" is not a physical viscosity: method.integrator = \
                 \"dfsph\" takes none, \"morris1997\" (explicit) or \
                 method.dfsph.viscosity = \"weiler2018\" (implicit)",
                crate::sim::method::tag_of(v)
            )),
        }
    }

    /// Volumes, lists, densities and the initial pressure of the initial state.
    fn start<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let sim = sim.in_f64();
        let (kind, h) = (sim.method.kernel, sim.params.h);
        if let Some(solver) = sim.dfsph.as_mut() {
            let (p, grid) = (&mut sim.particles, &mut sim.work.grid);
            crate::with_kernel!(kind, D, h, |k| solver.start(k, p, grid));
        }
    }

    /// The non-pressure forces, the step size, then the solver's step.
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let sim = sim.in_f64();
        let (kind, h) = (sim.method.kernel, sim.params.h);
        if let Some(solver) = sim.dfsph.as_ref() {
            solver.prepare(&mut sim.particles);
        }
        let dt = sim.time_step();
        if let Some(solver) = sim.dfsph.as_mut() {
            let (p, grid) = (&mut sim.particles, &mut sim.work.grid);
            crate::with_kernel!(kind, D, h, |k| solver.step(k, p, grid, dt));
        }
        sim.finish(dt);
    }

    /// See [`crate::sim::dfsph::Solver::cfl`].
    fn cfl<const D: usize, R: Real>(self, sim: &Simulation<D, R>, cfl: &Cfl) -> f64 {
        let sim = sim.in_f64_ref();
        match &sim.dfsph {
            Some(solver) => solver.cfl(&sim.particles, cfl),
            None => super::time_step::explicit(sim, cfl),
        }
    }
}
