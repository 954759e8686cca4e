//! `taylor_green`: the decaying Taylor-Green vortex in a doubly periodic square (Taylor &
//! Green 1937), an exact solution of the incompressible Navier-Stokes equations.

use super::{distribution, positive, Built, Context, Distribution, Fill, Probe, SceneKind};
use crate::physics::Physics;
use crate::scene::Scales;
use crate::sim::domain::{Domain, Walls};
use crate::sim::particles::{Kind, Particles};
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The Taylor-Green vortex: a square of side `L`, periodic along both axes, no walls, with
/// the velocity field (`k = 2π/L`, `ν` the kinematic viscosity)
/// `u = -U e^(-2νk²t) cos(kx) sin(ky)`, `v = U e^(-2νk²t) sin(kx) cos(ky)` and the pressure
/// `p = -ρ0 U²/4 e^(-4νk²t) (cos 2kx + cos 2ky)`, which solve the incompressible
/// Navier-Stokes equations exactly (Taylor & Green 1937). The particles start at `t = 0` with
/// that velocity and the density of that pressure by the equation of state; the
/// `velocity_l2_error` diagnostic measures the flow against the decaying field. Gravity must
/// be zero (a body force would accelerate the whole periodic fluid), and the default sound
/// speed is `physics.sound_speed_factor` times `U`. The lattice spacing is `L / round(L/dx)`,
/// so whole rows and columns fill the period.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaylorGreen {
    /// Fluid particles; default 2500 (50 x 50).
    pub n_particles: Option<usize>,
    /// Particle spacing (m); overrides `n_particles`.
    pub spacing: Option<f64>,
    /// Initial distribution; default lattice.
    #[serde(deserialize_with = "crate::sim::method::tag_or_table")]
    pub distribution: Distribution,
    /// Dimension: only 2 (the vortex is the 2-D solution).
    #[serde(skip_serializing_if = "super::is_2d")]
    pub dim: usize,
    /// Refused, as `dim = 3` is: the vortex has no 3-D form here.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breadth: Option<f64>,
    /// Side of the periodic square, one wavelength of the vortices (m); default 1.
    pub length: f64,
    /// Velocity amplitude U at `t = 0` (m/s); default 1.
    pub velocity: f64,
}

impl Default for TaylorGreen {
    fn default() -> Self {
        TaylorGreen {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            dim: 2,
            breadth: None,
            length: 1.0,
            velocity: 1.0,
        }
    }
}

impl TaylorGreen {
    /// The analytical velocity at `x` and time `t` for kinematic viscosity `nu` (in the
    /// x-y plane; the scene is 2-D only, so `D = 2` wherever it runs).
    pub fn velocity_at<const D: usize>(
        length: f64,
        amplitude: f64,
        nu: f64,
        x: Vector<D>,
        t: f64,
    ) -> Vector<D> {
        let k = 2.0 * PI / length;
        let u = amplitude * (-2.0 * nu * k * k * t).exp();
        let (sx, cx) = (k * x[0]).sin_cos();
        let (sy, cy) = (k * x[1]).sin_cos();
        let mut v = Vector::<D>::ZERO;
        v[0] = -u * cx * sy;
        v[1] = u * sx * cy;
        v
    }
}

impl SceneKind for TaylorGreen {
    sizing!(2500);

    fn fluid_height(&self) -> f64 {
        self.length
    }

    fn fit_width(&self) -> f64 {
        self.length
    }

    fn length(&self) -> f64 {
        self.length
    }

    fn validate(&self) -> Result<(), String> {
        positive(&[("length", self.length), ("velocity", self.velocity)])
    }

    /// Each periodic side must hold three support radii.
    fn check_support(&self, support: f64) -> Result<(), String> {
        let length = self.length;
        if length < 3.0 * support * (1.0 + 1e-9) {
            return Err(format!(
                "scene.length ({length} m) must be at least three kernel support radii \
                 ({:.4} m) along each periodic axis: refine the spacing or shrink h",
                3.0 * support
            ));
        }
        Ok(())
    }

    fn check_physics(&self, physics: &Physics) -> Result<(), String> {
        if physics.gravity.iter().any(|&g| g != 0.0) {
            return Err(format!(
                "physics.gravity must be zero with scene.kind = \"taylor_green\", got {:?}: \
                 a body force accelerates the whole doubly periodic fluid",
                physics.gravity
            ));
        }
        Ok(())
    }

    fn sound_reference(&self, _g: f64) -> f64 {
        self.velocity
    }

    /// The vortex's speed `U` over its wavelength; the smallest length asked about is a
    /// vortex, half the wavelength. No gravity, so no hydrostatic compression.
    fn scales(&self, physics: &Physics) -> Scales {
        Scales {
            length: self.length,
            velocity: self.velocity,
            velocity_basis: "the vortex amplitude U",
            depth: 0.0,
            smallest: 0.5 * self.length,
            smallest_name: "a vortex (half the period)",
            density_ratio: None,
            viscosity: physics.viscosity,
        }
    }

    fn probe(&self, _dx: f64) -> Probe {
        Probe::TaylorGreen {
            length: self.length,
            velocity: self.velocity,
        }
    }

    fn container_size(&self) -> [f64; 2] {
        [self.length, self.length]
    }

    fn no_3d_form(&self) -> Option<&'static str> {
        Some("the vortex is the 2-D solution of Taylor & Green")
    }

    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
        let (length, rho0) = (self.length, ctx.rest_density);
        let n = ((length / fill.dx).round() as usize).max(1);
        let s = length / n as f64;
        let lo = Vector::<D>::ZERO;
        let hi = Vector::<D>([length; D]);
        let mut rng = distribution::named_rng(ctx.seed, "scene.positions");
        let pts = match fill.distribution {
            Distribution::Random {} => distribution::fill_rect(
                fill.distribution,
                lo,
                hi,
                s,
                fill.n_random,
                &mut rng,
                &|_| true,
            ),
            dist => distribution::fill_lattice(dist, lo, [n; D], [s; D], &mut rng),
        };
        let u = self.velocity;
        let mass = rho0 * length * length / pts.len().max(1) as f64;
        let k = 2.0 * PI / length;
        let mut particles = Particles::default();
        for x in pts {
            let p = -0.25 * rho0 * u * u * ((2.0 * k * x[0]).cos() + (2.0 * k * x[1]).cos());
            let rho = ctx.eos.density(p, rho0);
            particles.push(x, mass, rho, Kind::fluid(0));
            let i = particles.len() - 1;
            particles.vel[i] = Self::velocity_at(length, u, 0.0, x, 0.0);
        }
        Built {
            particles,
            domain: Domain {
                lo,
                hi,
                periodic: [true; D],
            },
            walls: Walls::default(),
            spacing: s,
            rest_density: vec![rho0],
            probe: self.probe(s),
            mirrors: Vec::new(),
            sedimentation: None,
        }
    }
}
