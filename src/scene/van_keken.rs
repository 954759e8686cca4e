//! `van_keken`: the Stokes-regime Rayleigh-Taylor box of van Keken et al. (1997).

use super::stokes_box::StokesBox;
use super::{
    across_factor, check_stokes, fits, positive, across_wavenumber, Built, Context, Distribution, Fill, Probe, Scales,
    SceneKind,
};
use crate::physics::Physics;
use crate::sim::method::Method;
use crate::sim::vector::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Stokes-regime Rayleigh-Taylor box of van Keken et al. (1997): a buoyant layer (fluid 0)
/// below the interface `y = interface + amplitude cos(modes π x / width)` under a dense one
/// (fluid 1), no-slip walls at the bottom and (with `lid`) the top, free-slip mirror planes
/// at both sides. Defaults are case 1a. With `lid = false` the top is a free surface. The
/// lattice is stretched (by less than half a spacing over the box) so that whole numbers of
/// rows and columns fill the width and height: a particle and its mirror image are then
/// exactly one spacing apart. Only `integrator = "stokes"` models free-slip sides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VanKeken {
    /// Fluid particles; default 5000.
    pub n_particles: Option<usize>,
    /// Particle spacing (m); overrides `n_particles`.
    pub spacing: Option<f64>,
    /// Initial distribution; default lattice.
    #[serde(deserialize_with = "crate::sim::method::tag_or_table")]
    pub distribution: Distribution,
    /// Dimension, 2 or 3; default 2.
    #[serde(skip_serializing_if = "super::is_2d")]
    pub dim: usize,
    /// Extent along `z` in 3-D, between free-slip mirror planes (m); default `width`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breadth: Option<f64>,
    /// Box width, half the perturbation's wavelength (m); default 0.9142.
    pub width: f64,
    /// Height of the fluid (m); default 1.
    pub height: f64,
    /// Mean interface height (m); default 0.2.
    pub interface: f64,
    /// Perturbation amplitude (m); default 0.02.
    pub amplitude: f64,
    /// Half-wavelengths of the perturbation across the width; default 1.
    pub modes: u32,
    /// Half-wavelengths of the perturbation across the breadth in 3-D; default 0 (the 2-D
    /// interface extruded). With `modes_z` above 0 the interface is
    /// `interface + amplitude cos(modes π x / width) cos(modes_z π z / breadth)`.
    #[serde(skip_serializing_if = "super::is_zero")]
    pub modes_z: u32,
    /// Dense over buoyant density ratio; default 1.01 (1010 over 1000 kg/m^3).
    pub density_ratio: f64,
    /// A no-slip lid at `height`; default true.
    pub lid: bool,
    /// Fit the lattice to the interface; default true. Each column of the lattice is
    /// stretched, linearly below and above, so that the interface runs exactly midway
    /// between two rows: the layers then have the benchmark's smooth interface, not a
    /// staircase one row high (measured at 40 particles per height, h = 2 dx: the staircase
    /// starts the flow at vrms 2.54e-4, the fitted lattice at 1.877e-4, against the 1.853e-4
    /// of linear theory). Applies to the lattice and jittered distributions.
    pub fitted: bool,
}

impl Default for VanKeken {
    fn default() -> Self {
        VanKeken {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            dim: 2,
            breadth: None,
            width: 0.9142,
            height: 1.0,
            interface: 0.2,
            amplitude: 0.02,
            modes: 1,
            modes_z: 0,
            density_ratio: 1.01,
            lid: true,
            fitted: true,
        }
    }
}

impl SceneKind for VanKeken {
    sizing!(5000);

    fn fluid_height(&self) -> f64 {
        self.height
    }

    fn fit_width(&self) -> f64 {
        self.width
    }

    fn container_size(&self) -> [f64; 2] {
        [self.width, if self.lid { self.height } else { 2.0 * self.height }]
    }

    fn length(&self) -> f64 {
        self.height
    }

    fn validate(&self) -> Result<(), String> {
        let (height, interface, amplitude) = (self.height, self.interface, self.amplitude);
        positive(&[
            ("width", self.width),
            ("height", height),
            ("interface", interface),
            ("density_ratio", self.density_ratio),
            ("modes", self.modes as f64),
        ])?;
        fits(interface, height, "interface", "height")?;
        if interface - amplitude.abs() <= 0.0 || interface + amplitude.abs() >= height {
            return Err(format!(
                "scene.amplitude ({amplitude}) must keep the interface inside the \
                 box: interface ± |amplitude| within (0, height = {height})"
            ));
        }
        Ok(())
    }

    fn reference_growth_rate(&self, physics: &crate::physics::Physics) -> Option<f64> {
        self.linear_growth_rate(physics)
    }

    fn check_method(&self, method: &Method) -> Result<(), String> {
        check_stokes("van_keken", method, !self.lid)
    }

    /// Buoyancy of the layer below the interface, at the perturbation's wavelength
    /// `2 width / modes`; the smallest length is the buoyant layer where it is thinnest (the
    /// kernel must fit in it: at 30 particles per height, h = 2.5 dx, the support of 0.17
    /// nearly spans the 0.18 and the peak comes 4.8 % late).
    fn scales(&self, physics: &Physics) -> Scales {
        Scales::buoyant(
            physics,
            (self.height, self.height),
            (2.0 * self.width / self.modes as f64, self.interface),
            self.density_ratio,
            (
                self.interface - self.amplitude.abs(),
                "the buoyant layer at its thinnest",
            ),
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
                self.modes as f64 * PI / self.width,
                across_wavenumber(self.modes_z, PI, self.breadth()),
            ],
        }
    }

    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
        let rho0 = ctx.rest_density;
        let (interface, amplitude) = (self.interface, self.amplitude);
        let k = self.modes as f64 * PI / self.width;
        let across = across_factor::<D>(self.modes_z, PI, self.breadth());
        let y_int = move |x: Vector<D>| interface + amplitude * (k * x[0]).cos() * across(x);
        StokesBox {
            width: self.width,
            breadth: self.breadth(),
            height: self.height,
            interface,
            y_int: &y_int,
            rest: vec![rho0, rho0 * self.density_ratio],
            lid: self.lid,
            fitted: self.fitted,
            top: if self.lid {
                self.height
            } else {
                2.0 * self.height
            },
        }
        .build(ctx, fill, self.probe(fill.dx))
    }
}

/// The growth rate of the interface mode of wavenumber `k` in the two-layer Stokes problem of
/// this box (as `analysis/van_keken_linear.py`; the viscous Rayleigh-Taylor problem of
/// Chandrasekhar 1961, ch. X, without inertia): no-slip walls at `y = 0` and `y = height`,
/// the interface at `y0`, the lower layer `lower_over_upper` times as viscous as the upper,
/// in the time unit `η_upper / (Δρ g height)`. With the stream function
/// `ψ = f(y) sin(k x)`, `f = (a + b y) cosh ky + (c + d y) sinh ky` in each layer; `f` and
/// `f'` vanish at both walls; at `y0` `f`, `f'` and the shear stress `η (f'' + k² f)` are
/// continuous and the normal stress `η (f''' - 3 k² f') / k` jumps by the displaced sheet's
/// buoyancy; the growth rate is `-k f(y0) / A`. A 3-D mode `cos(kx x) cos(kz z)` obeys the
/// same equation in `y` with `k² = kx² + kz²`. Cases 1a, 1b, 1c: 0.01094019, 0.04705484,
/// 0.10383462.
pub fn two_layer_growth_rate(k: f64, height: f64, y0: f64, lower_over_upper: f64) -> f64 {
    // Row n: the n-th derivatives of cosh, y cosh, sinh, y sinh at y.
    let basis = |y: f64| -> [[f64; 4]; 4] {
        let (ch, sh) = ((k * y).cosh(), (k * y).sinh());
        let dc = |n: usize| k.powi(n as i32) * if n.is_multiple_of(2) { ch } else { sh };
        let ds = |n: usize| k.powi(n as i32) * if n.is_multiple_of(2) { sh } else { ch };
        std::array::from_fn(|n| {
            let lower = |d: &dyn Fn(usize) -> f64| if n > 0 { n as f64 * d(n - 1) } else { 0.0 };
            [dc(n), y * dc(n) + lower(&dc), ds(n), y * ds(n) + lower(&ds)]
        })
    };
    // Unknowns: the lower layer's a, b, c, d, then the upper's; an amplitude of 1 and
    // Δρ g / η_upper = 1 / height² (velocities in Δρ g height² / η_upper).
    let mut m = [[0.0f64; 9]; 8];
    let (bottom, top, mid) = (basis(0.0), basis(height), basis(y0));
    let k2 = k * k;
    for c in 0..4 {
        m[0][c] = bottom[0][c];
        m[1][c] = bottom[1][c];
        m[2][4 + c] = top[0][c];
        m[3][4 + c] = top[1][c];
        let shear = mid[2][c] + k2 * mid[0][c];
        let normal = mid[3][c] - 3.0 * k2 * mid[1][c];
        let rows = [mid[0][c], mid[1][c], shear, normal];
        for (n, &r) in rows.iter().enumerate() {
            let below = if n >= 2 { lower_over_upper * r } else { r };
            m[4 + n][c] = below;
            m[4 + n][4 + c] = -r;
        }
    }
    m[7][8] = k / (height * height);
    // Gaussian elimination with partial pivoting on the augmented matrix.
    for col in 0..8 {
        let pivot = (col..8)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .expect("eight rows");
        m.swap(col, pivot);
        let pivot_row = m[col];
        for (row, r) in m.iter_mut().enumerate() {
            if row != col {
                let f = r[col] / pivot_row[col];
                for (a, b) in r.iter_mut().zip(&pivot_row).skip(col) {
                    *a -= f * b;
                }
            }
        }
    }
    let f_y0: f64 = (0..4).map(|c| mid[0][c] * m[c][8] / m[c][c]).sum();
    -k * f_y0 * height
}

impl VanKeken {
    /// The growth rate (1/s) of this box's interface perturbation by the two-layer linear
    /// theory ([`two_layer_growth_rate`]): `k = π sqrt((modes / width)² + (modes_z /
    /// breadth)²)` (the second term in 3-D), the buoyant layer `1 / viscosity_ratio` times as
    /// viscous as the dense one, the time unit `η_dense / (Δρ g height)` with
    /// `η_dense = ρ0 ν viscosity_ratio` and `Δρ = ρ0 (density_ratio - 1)`. `None` without a
    /// lid (the theory's upper wall).
    pub fn linear_growth_rate(&self, physics: &crate::physics::Physics) -> Option<f64> {
        if !self.lid {
            return None;
        }
        let mut k2 = (self.modes as f64 * PI / self.width).powi(2);
        if self.dim == 3 {
            k2 += (self.modes_z as f64 * PI / self.breadth()).powi(2);
        }
        let g = physics.gravity.iter().map(|x| x * x).sum::<f64>().sqrt();
        let rho0 = physics.rest_density;
        let eta_dense = rho0 * physics.viscosity * physics.viscosity_ratio;
        let scale = rho0 * (self.density_ratio - 1.0) * g * self.height / eta_dense;
        let s = two_layer_growth_rate(k2.sqrt(), self.height, self.interface, {
            1.0 / physics.viscosity_ratio
        });
        Some(s * scale)
    }
}
