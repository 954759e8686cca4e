//! Sedimentation for down-building (Fernandez & Kaus 2015, "Pattern formation in 3-D
//! numerical models of down-built diapirs initiated by a Rayleigh-Taylor instability",
//! Geophys. J. Int. 202; the report's §3.3-3.4): the sedimentation level rises at a constant
//! rate, `level(t) = level_0 + rate t` (up to the top of the box), and sediment fills the
//! lowest parts of the surface first, as in their models (sediment fills the topography up to
//! the level). The surface is followed in vertical columns one spacing wide; the sediment
//! the level's rise stands for is deposited particle by particle, at rest, each on the
//! lowest column. A diapir that keeps pace with the level stays exposed (passive
//! diapirism); one that does not is buried.

use super::particles::{Kind, Particles};
use super::vector::Vector;

/// Where and what to deposit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sedimentation {
    /// Rise of the sedimentation level (m/s).
    pub rate: f64,
    /// The level at t = 0: the top of the initial fluid (m).
    pub level: f64,
    /// Where the level stops rising: the top of the box (m).
    pub ceiling: f64,
    /// Columns across the width, each `column_width` wide from `x = 0`.
    pub columns: usize,
    /// Column width (m), the lattice's column spacing.
    pub column_width: f64,
    /// Row height of the deposit (m).
    pub row: f64,
    /// Fluid type of the sediment.
    pub kind: u8,
    /// Its rest density (kg/m^D).
    pub rest_density: f64,
    /// Particles deposited so far.
    pub deposited: usize,
}

impl Sedimentation {
    /// The sedimentation level at time `t` (m), at most the ceiling.
    pub fn level_at(&self, t: f64) -> f64 {
        (self.level + self.rate * t).min(self.ceiling)
    }

    /// Deposits, up to time `t`, the sediment the level's rise stands for, `rate t width`
    /// of area in particles of `column_width x row` (counted in `deposited`), each at the
    /// lowest free spot of the surface; returns how many were added. A column's spot is at
    /// its centre, one row above its top particle and at least one row from the top
    /// particles of the neighbouring columns, so that deposits neither overlap particles that
    /// wandered across a column boundary nor leave gaps (creeping flow closes neither).
    pub fn deposit<const D: usize>(&mut self, p: &mut Particles<D>, t: f64) -> usize {
        let rise = self.level_at(t) - self.level;
        // (A hair of tolerance, so a rise of exactly n rows is n rows.)
        let target = (rise * self.columns as f64 / self.row + 1e-9).floor() as usize;
        if target <= self.deposited {
            return 0;
        }
        let mut top: Vec<Option<(f64, f64)>> = vec![None; self.columns];
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                let (x, y) = (p.pos[i][0], p.pos[i][1]);
                if let Some(c) = self.column(x) {
                    if top[c].is_none_or(|t| y > t.1) {
                        top[c] = Some((x, y));
                    }
                }
            }
        }
        let spot = |top: &[Option<(f64, f64)>], c: usize| -> Option<f64> {
            let x = (c as f64 + 0.5) * self.column_width;
            let mut y = top[c]?.1 + self.row;
            // Out of the reach (one row) of the neighbours' top particles: a particle that
            // stands within `δ = sqrt(row² - Δx²)` of height `y_d` pushes the spot to `y_d + δ`.
            for _ in 0..2 {
                for &(xd, yd) in top[c.saturating_sub(1)..(c + 2).min(self.columns)]
                    .iter()
                    .flatten()
                {
                    let dx = x - xd;
                    let reach = (self.row * self.row - dx * dx).max(0.0).sqrt();
                    if (y - yd).abs() < reach {
                        y = yd + reach;
                    }
                }
            }
            Some(y)
        };
        let mass = self.rest_density * self.column_width * self.row;
        let mut added = 0;
        while self.deposited < target {
            let lowest = (0..self.columns)
                .filter_map(|c| Some((spot(&top, c)?, c)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            // A box the fluid has left entirely has no surface to build on.
            let Some((y, c)) = lowest else {
                break;
            };
            let x = (c as f64 + 0.5) * self.column_width;
            let pos = Vector(std::array::from_fn(|a| match a {
                0 => x,
                1 => y,
                _ => 0.0,
            }));
            p.push(pos, mass, self.rest_density, Kind::fluid(self.kind));
            top[c] = Some((x, y));
            self.deposited += 1;
            added += 1;
        }
        added
    }

    fn column(&self, x: f64) -> Option<usize> {
        let c = (x / self.column_width).floor();
        (c >= 0.0 && (c as usize) < self.columns).then_some(c as usize)
    }
}
