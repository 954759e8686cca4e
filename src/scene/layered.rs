//! `layered`: two fluids in a box under a lid, the report's diapir set-up (figs. 3.10-3.11).

use super::assembly::{self, two_layer_pressure, Region, Tank};
use super::{positive, Built, Context, Distribution, Fill, Probe, SceneKind};
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Two fluids in a box under a lid: a light layer under a heavy one, heavy rest density
/// `density_ratio` times the light one (the report's mass ratio at equal spacing), optionally
/// seeded with a cosine of the interface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Layered {
    /// Fluid particles; default 2300 (the report's count).
    pub n_particles: Option<usize>,
    /// Particle spacing (m); overrides `n_particles`.
    pub spacing: Option<f64>,
    /// Initial distribution; default lattice.
    #[serde(deserialize_with = "crate::sim::method::tag_or_table")]
    pub distribution: Distribution,
    /// Box width (m); default 2.
    pub width: f64,
    /// Thickness of the light layer (m); default 0.2.
    pub light_thickness: f64,
    /// Thickness of the heavy layer (m); default 0.3.
    pub heavy_thickness: f64,
    /// Heavy over light density (mass) ratio; default 1.3.
    pub density_ratio: f64,
    /// Interface perturbation `a cos(2π x / width)` amplitude (m); default 0.
    pub perturbation: f64,
    /// Lid on top of the heavy layer; default true.
    pub lid: bool,
}

impl Default for Layered {
    fn default() -> Self {
        Layered {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            width: 2.0,
            light_thickness: 0.2,
            heavy_thickness: 0.3,
            density_ratio: 1.3,
            perturbation: 0.0,
            lid: true,
        }
    }
}

impl SceneKind for Layered {
    sizing!(2300);

    fn fluid_height(&self) -> f64 {
        self.light_thickness + self.heavy_thickness
    }

    fn fit_width(&self) -> f64 {
        self.width
    }

    fn length(&self) -> f64 {
        self.width
    }

    fn validate(&self) -> Result<(), String> {
        positive(&[
            ("width", self.width),
            ("light_thickness", self.light_thickness),
            ("heavy_thickness", self.heavy_thickness),
            ("density_ratio", self.density_ratio),
        ])
    }

    fn probe(&self, dx: f64) -> Probe {
        Probe::Interface {
            y0: self.light_thickness,
            bin: (2.0 * dx).max(self.width / 200.0),
            width: self.width,
            top: self.light_thickness + self.heavy_thickness,
        }
    }

    fn build(&self, ctx: &Context, fill: &Fill<'_>) -> Built<2> {
        let (rho0, g) = (ctx.rest_density, ctx.gravity);
        let (width, light, perturbation) = (self.width, self.light_thickness, self.perturbation);
        let top = light + self.heavy_thickness;
        let y_int = move |x: f64| light + perturbation * (2.0 * PI * x / width).cos();
        let kind = move |x: Vector<2>| u8::from(x[1] > y_int(x[0]));
        let rho_h = rho0 * self.density_ratio;
        Tank {
            poly: assembly::rectangle(width, top),
            lid: self.lid,
            regions: &[Region {
                lo: Vector([0.0, 0.0]),
                hi: Vector([width, top]),
                kind: &kind,
                keep: &assembly::all,
            }],
            rest: vec![rho0, rho_h],
            hydro: &|x| two_layer_pressure(x[1], y_int(x[0]), top, rho0, rho_h, g),
            probe: self.probe(fill.dx),
            periodic_x: false,
        }
        .assemble(ctx, fill)
    }
}
