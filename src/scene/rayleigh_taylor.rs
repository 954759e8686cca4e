//! `rayleigh_taylor`: heavy fluid over light in a periodic box (He et al. 1999).

use super::assembly::{self, two_layer_pressure, Region, Tank};
use super::{
    across_factor, fits, positive, across_wavenumber, Built, Context, Distribution, Fill, Probe, Scales, SceneKind,
};
use crate::physics::Physics;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Rayleigh-Taylor box: heavy fluid over light, interface
/// `y = interface + amplitude width cos(2π x / width)`, periodic in x, walls top and bottom.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RayleighTaylor {
    /// Fluid particles; default 4000.
    pub n_particles: Option<usize>,
    /// Particle spacing (m); overrides `n_particles`.
    pub spacing: Option<f64>,
    /// Initial distribution; default lattice.
    #[serde(deserialize_with = "crate::sim::method::tag_or_table")]
    pub distribution: Distribution,
    /// Dimension, 2 or 3; default 2.
    #[serde(skip_serializing_if = "super::is_2d")]
    pub dim: usize,
    /// Period along `z` in 3-D (m); default `width`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breadth: Option<f64>,
    /// Box width W (m); default 0.25.
    pub width: f64,
    /// Box height (m); default 1 (= 4 W).
    pub height: f64,
    /// Mean interface height (m); default 0.5.
    pub interface: f64,
    /// Perturbation amplitude over width; default 0.1. In 3-D with `modes_z` above 0 the
    /// interface is `interface + amplitude width cos(2π x / width) cos(2π modes_z z / breadth)`.
    pub amplitude: f64,
    /// Periods of the perturbation across the breadth in 3-D; default 0 (the 2-D interface
    /// extruded).
    #[serde(skip_serializing_if = "super::is_zero")]
    pub modes_z: u32,
    /// Heavy over light density ratio; default 3 (Atwood number 0.5).
    pub density_ratio: f64,
}

impl Default for RayleighTaylor {
    fn default() -> Self {
        RayleighTaylor {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            dim: 2,
            breadth: None,
            width: 0.25,
            height: 1.0,
            interface: 0.5,
            amplitude: 0.1,
            modes_z: 0,
            density_ratio: 3.0,
        }
    }
}

impl SceneKind for RayleighTaylor {
    sizing!(4000);

    fn fluid_height(&self) -> f64 {
        self.height
    }

    fn fit_width(&self) -> f64 {
        self.width
    }

    fn container_size(&self) -> [f64; 2] {
        [self.width, self.height]
    }

    fn length(&self) -> f64 {
        self.width
    }

    fn validate(&self) -> Result<(), String> {
        positive(&[
            ("width", self.width),
            ("height", self.height),
            ("interface", self.interface),
            ("density_ratio", self.density_ratio),
        ])?;
        fits(self.interface, self.height, "interface", "height")
    }

    /// A periodic width (and, in 3-D, breadth) must hold three support radii.
    fn check_support(&self, support: f64) -> Result<(), String> {
        let mut periods = vec![("width", self.width)];
        if self.dim == 3 {
            periods.push(("breadth", self.breadth()));
        }
        for (key, length) in periods {
            if length < 3.0 * support * (1.0 + 1e-9) {
                return Err(format!(
                    "scene.{key} ({length} m) must be at least three kernel support radii \
                     ({:.4} m) along the periodic axis: refine the spacing or shrink h",
                    3.0 * support
                ));
            }
        }
        Ok(())
    }

    /// Buoyancy at the period's wavelength, the light layer below the interface; the thinner
    /// layer is the smallest length.
    fn scales(&self, physics: &Physics) -> Scales {
        let (below, above) = (self.interface, self.height - self.interface);
        Scales::buoyant(
            physics,
            (self.width, self.height),
            (self.width, below),
            self.density_ratio,
            (below.min(above), "the thinner layer"),
        )
    }

    fn probe(&self, dx: f64) -> Probe {
        Probe::Interface {
            y0: self.interface,
            bin: (2.0 * dx).max(self.width / 200.0),
            width: self.width,
            breadth: self.breadth(),
            top: self.height,
            mode: [
                2.0 * PI / self.width,
                across_wavenumber(self.modes_z, 2.0 * PI, self.breadth()),
            ],
        }
    }

    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
        let (rho0, g) = (ctx.rest_density, ctx.gravity);
        let (width, height, interface, amplitude) =
            (self.width, self.height, self.interface, self.amplitude);
        let across = across_factor::<D>(self.modes_z, 2.0 * PI, self.breadth());
        let y_int = move |x: Vector<D>| {
            interface + amplitude * width * (2.0 * PI * x[0] / width).cos() * across(x)
        };
        let kind = move |x: Vector<D>| u8::from(x[1] > y_int(x));
        let rho_h = rho0 * self.density_ratio;
        Tank {
            poly: assembly::rectangle(width, height),
            breadth: self.breadth(),
            lid: true,
            regions: &[Region {
                lo: Vector([0.0, 0.0]),
                hi: Vector([width, height]),
                kind: &kind,
                keep: &assembly::all,
            }],
            rest: vec![rho0, rho_h],
            hydro: &|x| two_layer_pressure(x[1], y_int(x), height, rho0, rho_h, g),
            probe: self.probe(fill.dx),
            periodic: true,
            periodic_z: false,
        }
        .assemble(ctx, fill)
    }
}
