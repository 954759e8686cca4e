//! From a scene, a method and the physics to a ready [`Simulation`]: resolves the smoothing
//! length, sound speed, equation of state, wall layout and wall force, then builds the scene.

use crate::physics::Physics;
use crate::scene::{Built, Context, Probe, Scene, WallStyle};
use crate::sim::eos::EquationOfState;
use crate::sim::evaluate::Compiled;
use crate::sim::forces::boundary::{LennardJones, Liu2003};
use crate::sim::method::{Boundary, Method};
use crate::sim::real::Real;
use crate::sim::stability::Limits;
use crate::sim::step::{Params, Simulation};
use crate::sim::vector::Vector;

/// A simulation ready to step, with the scene's diagnostics probe.
pub struct Setup<const D: usize, R: Real = f64> {
    /// The simulation.
    pub sim: Simulation<D, R>,
    /// Scene-specific diagnostics.
    pub probe: Probe,
    /// Number of fluid particles.
    pub n_fluid: usize,
}

/// The reference sound speed c0 (m/s): `physics.sound_speed`, or `sound_speed_factor` times
/// the scene's reference speed (the free-fall speed `sqrt(2 g H)` unless the scene knows
/// better, [`crate::scene::SceneKind::sound_reference`]).
pub fn sound_speed(scene: &Scene, physics: &Physics) -> f64 {
    let g = crate::scene::scales::gravity(physics);
    physics
        .sound_speed
        .unwrap_or(physics.sound_speed_factor * scene.kind().sound_reference(g).max(1e-12))
}

/// What the scene builder needs of the method and physics: the equation of state with the
/// sound speed of [`sound_speed`], and the wall layout (one layer on the line for
/// Lennard-Jones walls, else enough layers `ceil(support / dx)` to fill the kernel support).
pub fn context(scene: &Scene, method: &Method, physics: &Physics, seed: u64) -> Context {
    let dx = scene.spacing();
    let h = method.h.unwrap_or(method.h_factor * dx);
    let support = method.kernel.support_factor() * h;
    let g = crate::scene::scales::gravity(physics);
    let c0 = sound_speed(scene, physics);
    let walls = match method.boundary {
        Boundary::Liu2003(_) => WallStyle {
            layers: 1,
            on_line: true,
        },
        _ => WallStyle {
            layers: (support / dx).ceil() as usize,
            on_line: false,
        },
    };
    Context {
        rest_density: physics.rest_density,
        gravity: g,
        eos: EquationOfState::new(&method.eos, c0),
        walls,
        seed,
    }
}

/// Builds the simulation in `D = scene.dim` dimensions, in `f64`. Inputs are assumed
/// validated. In 3-D a two-component `physics.gravity` `[gx, gy]` is `[gx, gy, 0]` (`y` is up
/// in both).
pub fn build<const D: usize>(
    scene: &Scene,
    method: &Method,
    physics: &Physics,
    limits: &Limits,
    seed: u64,
) -> Setup<D> {
    build_in::<D, f64>(scene, method, physics, limits, seed)
}

/// [`build`] with the particle state in the floating-point type `R` (the scene is built in
/// `f64` and rounded to `R`; `method.precision` names `R`).
pub fn build_in<const D: usize, R: Compiled>(
    scene: &Scene,
    method: &Method,
    physics: &Physics,
    limits: &Limits,
    seed: u64,
) -> Setup<D, R> {
    let ctx = context(scene, method, physics, seed);
    let (g, fluid_height) = (ctx.gravity, scene.fluid_height());
    let gravity = Vector(std::array::from_fn(|k| {
        physics.gravity.get(k).copied().unwrap_or(0.0)
    }));
    let h = method.h.unwrap_or(method.h_factor * scene.spacing());
    let support = method.kernel.support_factor() * h;
    let c0 = sound_speed(scene, physics);
    let eos = ctx.eos;
    let Built {
        particles,
        domain,
        walls,
        spacing,
        rest_density,
        probe,
        mirrors,
        sedimentation,
    } = scene.build::<D>(&ctx);
    let lj = match method.boundary {
        Boundary::Liu2003(Liu2003 {
            n1,
            n2,
            d,
            r0,
            cutoff,
        }) => Some(LennardJones {
            d: d.unwrap_or(5.0 * g * fluid_height),
            r0: r0.unwrap_or(0.5 * spacing),
            n1,
            n2,
            cutoff,
            h: support,
        }),
        _ => None,
    };
    let viscosity = vec![
        physics.viscosity,
        physics.viscosity * physics.viscosity_ratio,
    ];
    let params = Params {
        gravity,
        spacing,
        h,
        c0,
        rest_density,
        viscosity,
        eos,
        lj,
        mirrors,
        sedimentation,
    };
    let n_fluid = particles.n_fluid();
    let sim = Simulation::new(
        particles.cast(),
        domain,
        params,
        method.clone(),
        walls,
        limits.clone(),
    );
    Setup {
        sim,
        probe,
        n_fluid,
    }
}
