//! `dam_break`: the collapse of a water column (report figs. 3.6-3.7; Martin & Moyce 1952).

use super::assembly;
use super::{fits, positive, Built, Context, Distribution, Fill, Probe, SceneKind};
use serde::{Deserialize, Serialize};

/// Dam break: a water column against the left wall of a wider tank with an open top.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DamBreak {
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
    /// Tank breadth along `z` in 3-D, which the column spans (m); default `column_width`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breadth: Option<f64>,
    /// Tank width (m); default 4.
    pub tank_width: f64,
    /// Tank height (m); default 3.
    pub tank_height: f64,
    /// Column width a (m); default 1.
    pub column_width: f64,
    /// Column height (m); default 2 (n^2 = 2).
    pub column_height: f64,
}

impl Default for DamBreak {
    fn default() -> Self {
        DamBreak {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            dim: 2,
            breadth: None,
            tank_width: 4.0,
            tank_height: 3.0,
            column_width: 1.0,
            column_height: 2.0,
        }
    }
}

impl SceneKind for DamBreak {
    sizing!(5000);

    fn fluid_height(&self) -> f64 {
        self.column_height
    }

    fn fit_width(&self) -> f64 {
        self.column_width
    }

    fn container_size(&self) -> [f64; 2] {
        [self.tank_width, self.tank_height]
    }

    fn length(&self) -> f64 {
        self.column_width
    }

    fn validate(&self) -> Result<(), String> {
        positive(&[
            ("tank_width", self.tank_width),
            ("tank_height", self.tank_height),
            ("column_width", self.column_width),
            ("column_height", self.column_height),
        ])?;
        fits(
            self.column_width,
            self.tank_width,
            "column_width",
            "tank_width",
        )?;
        fits(
            self.column_height,
            self.tank_height,
            "column_height",
            "tank_height",
        )
    }

    fn probe(&self, _dx: f64) -> Probe {
        Probe::DamBreak {
            a: self.column_width,
        }
    }

    fn build<const D: usize>(&self, ctx: &Context, fill: &Fill<'_>) -> Built<D> {
        let poly = assembly::rectangle(self.tank_width, self.tank_height);
        let fluid = [self.column_width, self.column_height];
        assembly::still_water(ctx, fill, poly, self.breadth(), false, fluid, self.probe(fill.dx))
    }
}
