//! `layered`: two fluids in a box under a lid, the report's diapir set-up (figs. 3.10-3.11).

use super::assembly::{self, two_layer_pressure, Region, Tank};
use super::{
    across_factor, positive, across_wavenumber, Built, Context, Distribution, Fill, Probe, Scales, SceneKind,
};
use crate::physics::Physics;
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
    /// Dimension, 2 or 3; default 2.
    #[serde(skip_serializing_if = "super::is_2d")]
    pub dim: usize,
    /// Extent along `z` in 3-D (m); default `width` (a square floor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breadth: Option<f64>,
    /// Box width (m); default 2.
    pub width: f64,
    /// Thickness of the light layer (m); default 0.2.
    pub light_thickness: f64,
    /// Thickness of the heavy layer (m); default 0.3.
    pub heavy_thickness: f64,
    /// Heavy over light density (mass) ratio; default 1.3.
    pub density_ratio: f64,
    /// Interface perturbation `a cos(2π x / width)` amplitude (m); default 0. In 3-D with
    /// `modes_z` above 0 the perturbation is `a cos(2π x / width) cos(2π modes_z z / breadth)`.
    pub perturbation: f64,
    /// Periods of the perturbation across the breadth in 3-D; default 0 (the same at every
    /// `z`: the 2-D perturbation extruded).
    #[serde(skip_serializing_if = "super::is_zero")]
    pub modes_z: u32,
    /// Lid on top of the heavy layer; default true.
    pub lid: bool,
}

impl Default for Layered {
    fn default() -> Self {
        Layered {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            dim: 2,
            breadth: None,
            width: 2.0,
            light_thickness: 0.2,
            heavy_thickness: 0.3,
            density_ratio: 1.3,
            perturbation: 0.0,
            modes_z: 0,
            lid: true,
        }
    }
}

/// The growth rate (1/s) of an interface mode of wave number `k` between a light layer of
/// depth `d_l` on a floor and a heavy one of depth `d_h` under a lid, densities `rho_l` and
/// `rho_h` under gravity `g`, by inviscid linear theory (Chandrasekhar 1961, "Hydrodynamic
/// and hydromagnetic stability", ch. X, with potential flow in each layer and no normal flow
/// at the floor and the lid in place of unbounded layers):
/// `σ_i² = g k (ρ_h − ρ_l) / (ρ_h coth(k d_h) + ρ_l coth(k d_l))`, which is `g k A` for deep
/// layers (`A = (ρ_h − ρ_l)/(ρ_h + ρ_l)`). A kinematic viscosity `nu` lowers it by the
/// approximate correction `σ = sqrt(σ_i² + ν² k⁴) − ν k²` (the approximation of
/// Chandrasekhar's viscous dispersion relation for deep layers of equal kinematic viscosity,
/// [`viscous_growth_rate`], also used by `validate --case rayleigh_taylor`),
/// applied here to the finite-depth `σ_i`. 0 for a stable or neutral pair.
pub fn finite_depth_growth_rate(
    k: f64,
    g: f64,
    (rho_l, d_l): (f64, f64),
    (rho_h, d_h): (f64, f64),
    nu: f64,
) -> f64 {
    let coth = |x: f64| 1.0 / x.tanh();
    let inviscid = g * k * (rho_h - rho_l) / (rho_h * coth(k * d_h) + rho_l * coth(k * d_l));
    if !(inviscid > 0.0) {
        return 0.0;
    }
    viscous_growth_rate(inviscid, nu, k)
}

/// An inviscid squared growth rate `sigma_sq` (1/s²) of wave number `k` lowered by a
/// kinematic viscosity `nu`: `σ = sqrt(σ_i² + ν² k⁴) − ν k²` (the deep-layer approximation of
/// Chandrasekhar's viscous dispersion relation, e.g. Mikaelian 1993, Phys. Rev. E 47, 375).
pub fn viscous_growth_rate(sigma_sq: f64, nu: f64, k: f64) -> f64 {
    (sigma_sq + nu * nu * k.powi(4)).sqrt() - nu * k * k
}

impl Layered {
    /// The linear growth rate of this box's seeded mode ([`finite_depth_growth_rate`]):
    /// `k = 2π sqrt(1/width² + (modes_z/breadth)²)` (the second term in 3-D), the light
    /// layer `physics.rest_density`, the heavy one `density_ratio` times it, the viscosity
    /// the density-weighted mean `(μ_l + μ_h)/(ρ_l + ρ_h)` of `physics.viscosity` (light) and
    /// `viscosity_ratio` times it (heavy). `None` without a lid (the theory's upper wall).
    pub fn linear_growth_rate(&self, physics: &Physics) -> Option<f64> {
        if !self.lid {
            return None;
        }
        let mut k2 = (2.0 * PI / self.width).powi(2);
        if self.dim == 3 {
            k2 += (2.0 * PI * self.modes_z as f64 / self.breadth()).powi(2);
        }
        let g = physics.gravity.iter().map(|x| x * x).sum::<f64>().sqrt();
        let rho_l = physics.rest_density;
        let rho_h = rho_l * self.density_ratio;
        let nu = (rho_l + rho_h * physics.viscosity_ratio) * physics.viscosity / (rho_l + rho_h);
        Some(finite_depth_growth_rate(
            k2.sqrt(),
            g,
            (rho_l, self.light_thickness),
            (rho_h, self.heavy_thickness),
            nu,
        ))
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

    fn container_size(&self) -> [f64; 2] {
        [self.width, self.light_thickness + self.heavy_thickness]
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

    /// Buoyancy over the box's width, the light layer buoyant; the thinner layer is the
    /// smallest length.
    fn scales(&self, physics: &Physics) -> Scales {
        let (light, heavy) = (self.light_thickness, self.heavy_thickness);
        Scales::buoyant(
            physics,
            (self.width, light + heavy),
            (self.width, light),
            self.density_ratio,
            (light.min(heavy), "the thinner layer"),
        )
    }

    fn reference_growth_rate(&self, physics: &Physics) -> Option<f64> {
        self.linear_growth_rate(physics)
    }

    fn probe(&self, dx: f64) -> Probe {
        Probe::Interface {
            y0: self.light_thickness,
            bin: (2.0 * dx).max(self.width / 200.0),
            width: self.width,
            breadth: self.breadth(),
            top: self.light_thickness + self.heavy_thickness,
            mode: [
                2.0 * PI / self.width,
                across_wavenumber(self.modes_z, 2.0 * PI, self.breadth()),
            ],
        }
    }

    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
        let (rho0, g) = (ctx.rest_density, ctx.gravity);
        let (width, light, perturbation) = (self.width, self.light_thickness, self.perturbation);
        let top = light + self.heavy_thickness;
        let across = across_factor::<D>(self.modes_z, 2.0 * PI, self.breadth());
        let y_int = move |x: Vector<D>| {
            light + perturbation * (2.0 * PI * x[0] / width).cos() * across(x)
        };
        let kind = move |x: Vector<D>| u8::from(x[1] > y_int(x));
        let rho_h = rho0 * self.density_ratio;
        Tank {
            poly: assembly::rectangle(width, top),
            breadth: self.breadth(),
            lid: self.lid,
            regions: &[Region {
                lo: Vector([0.0, 0.0]),
                hi: Vector([width, top]),
                kind: &kind,
                keep: &assembly::all,
            }],
            rest: vec![rho0, rho_h],
            hydro: &|x| two_layer_pressure(x[1], y_int(x), top, rho0, rho_h, g),
            probe: self.probe(fill.dx),
            periodic: false,
            periodic_z: false,
        }
        .assemble(ctx, fill)
    }
}
