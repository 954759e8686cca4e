//! The hydrostatic reference of layered fluids (`[method.dfsph] hydrostatic_reference`): the
//! solves work on the pressure's departure `p' = p - p_h(s)` from the hydrostatic pressure
//! `p_h` of the initial layering, and its gradient is taken exactly, so a layered fluid at
//! rest is at rest to round-off whatever its density jumps (the hydrostatic splitting of
//! well-balanced schemes for stratified flow: Botta, Klein, Langenberg & Lützenkirchen 2004,
//! "Well balanced finite volume methods for nearly hydrostatic flows", J. Comput. Phys. 196).
//!
//! With `s = x · ŝ` the height against gravity (`ŝ = -g/|g|`), `ρ_r(s)` the mean rest density
//! of the initial fluid in horizontal bins one spacing high and `p_h(s) = ∫_s^top ρ_r |g| ds'`
//! (zero at the top of the fluid), the momentum equation
//! `dv/dt = -∇p/ρ0_i + g` is, exactly, `dv/dt = -∇p'/ρ0_i + g (1 - ρ_r(s_i)/ρ0_i)`: the SPH
//! pressure force acts on `p'` and the second term is a body force, zero for a particle in
//! its own layer and the buoyancy of one displaced into the other. The walls' extrapolated
//! pressure (Adami et al. 2012) and the clamp `p >= 0` are the same conditions on the total
//! pressure, written for `p'`.

use crate::sim::particles::Particles;
use crate::sim::vector::Vector;

/// The reference profile: bins of one spacing along the height.
#[derive(Clone, Debug)]
pub(super) struct Reference<const D: usize> {
    /// Unit vector against gravity.
    up: Vector<D>,
    /// `|g|` (m/s^2).
    g: f64,
    /// Height of the lower edge of the first bin (m).
    bottom: f64,
    /// Bin height (m): the spacing.
    dx: f64,
    /// Mean rest density of each bin (kg/m^D).
    rho: Vec<f64>,
    /// `p_h` at each bin's lower edge, and last at the top (zero) (Pa).
    p: Vec<f64>,
    /// Density taken above the top: the top bin's for a filled container, zero above a
    /// free surface (kg/m^D).
    above: f64,
}

impl<const D: usize> Default for Reference<D> {
    /// No profile.
    fn default() -> Self {
        Reference {
            up: Vector::ZERO,
            g: 0.0,
            bottom: 0.0,
            dx: 0.0,
            rho: Vec::new(),
            p: Vec::new(),
            above: 0.0,
        }
    }
}

impl<const D: usize> Reference<D> {
    /// The profile of the fluid particles of `p` with rest densities `rest` in bins of `dx`;
    /// `filled` when the fluid fills its container (a lid above it).
    pub fn new(p: &Particles<D>, gravity: Vector<D>, rest: &[f64], dx: f64, filled: bool) -> Self {
        let g = gravity.norm();
        if !(g > 0.0) {
            return Reference::default();
        }
        let up = gravity * (-1.0 / g);
        let heights = || {
            (0..p.len())
                .filter(|&i| p.kind[i].is_fluid())
                .map(|i| (p.pos[i].dot(up), rest[p.kind[i].index()]))
        };
        let lowest = heights().map(|(s, _)| s).fold(f64::INFINITY, f64::min);
        let highest = heights().map(|(s, _)| s).fold(f64::NEG_INFINITY, f64::max);
        if !lowest.is_finite() {
            return Reference::default();
        }
        let bottom = lowest - 0.5 * dx;
        let bins = (((highest + 0.5 * dx - bottom) / dx).round() as usize).max(1);
        let (mut sum, mut count) = (vec![0.0; bins], vec![0usize; bins]);
        for (s, rho) in heights() {
            let k = (((s - bottom) / dx).floor().max(0.0) as usize).min(bins - 1);
            sum[k] += rho;
            count[k] += 1;
        }
        let rho: Vec<f64> = sum
            .iter()
            .zip(&count)
            .map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
            .collect();
        let mut pressure = vec![0.0; bins + 1];
        for k in (0..bins).rev() {
            pressure[k] = pressure[k + 1] + rho[k] * g * dx;
        }
        Reference {
            up,
            g,
            bottom,
            dx,
            above: if filled { rho[bins - 1] } else { 0.0 },
            rho,
            p: pressure,
        }
    }

    /// True when there is a profile (gravity and fluid).
    pub fn is_active(&self) -> bool {
        !self.rho.is_empty()
    }

    /// `ρ_r` and `p_h` at position `x`: the bin's density and the pressure linear across it;
    /// below the first bin the first bin's density, above the top `above`.
    #[inline]
    pub fn at(&self, x: Vector<D>) -> (f64, f64) {
        let s = x.dot(self.up) - self.bottom;
        let bins = self.rho.len();
        let top = bins as f64 * self.dx;
        if s < 0.0 {
            (self.rho[0], self.p[0] - self.rho[0] * self.g * s)
        } else if s >= top {
            (self.above, -self.above * self.g * (s - top))
        } else {
            let k = ((s / self.dx) as usize).min(bins - 1);
            let within = s - k as f64 * self.dx;
            (self.rho[k], self.p[k] - self.rho[k] * self.g * within)
        }
    }

    /// The body force per unit mass that replaces gravity for a particle of rest density
    /// `rho0` at `x`, `g (1 - ρ_r(s)/ρ0)`, less `g` itself: `-g ρ_r(s)/ρ0`.
    #[inline]
    pub fn buoyancy(&self, x: Vector<D>, rho0: f64) -> Vector<D> {
        let (rho_r, _) = self.at(x);
        self.up * (self.g * rho_r / rho0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::particles::Kind;

    /// Two layers on a lattice of spacing 0.1: four rows of density 2 under two of density 1.
    #[test]
    fn the_profile_is_the_weight_of_the_layers_above() {
        let mut p = Particles::<2>::default();
        for row in 0..6 {
            let kind = Kind::fluid(if row < 4 { 0 } else { 1 });
            for col in 0..3 {
                let x = Vector([0.05 + 0.1 * col as f64, 0.05 + 0.1 * row as f64]);
                p.push(x, 1.0, 1.0, kind);
            }
        }
        let r = Reference::new(&p, Vector([0.0, -10.0]), &[2.0, 1.0], 0.1, false);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // The top at 0.6 m: zero; 0.4 m: the light rows' weight 2 x 0.1 x 10 x 1.
        assert!(close(r.at(Vector([0.0, 0.6])).1, 0.0));
        assert!(close(r.at(Vector([0.0, 0.4])).1, 2.0));
        assert!(close(r.at(Vector([0.0, 0.0])).1, 2.0 + 8.0));
        // Linear within a bin, extended below the floor with the bottom density.
        assert!(close(r.at(Vector([0.0, 0.45])).1, 1.5));
        assert!(close(r.at(Vector([0.0, -0.1])).1, 12.0));
        // Above a free surface nothing; a particle in its own layer feels no net force.
        assert!(close(r.at(Vector([0.0, 0.8])).1, 0.0));
        let g = Vector([0.0, -10.0]);
        assert!(close(
            (g + r.buoyancy(Vector([0.0, 0.15]), 2.0)).norm(),
            0.0
        ));
        assert!(close(
            (g + r.buoyancy(Vector([0.0, 0.55]), 1.0)).norm(),
            0.0
        ));
        // A heavy particle among the light rows sinks at g (1 - 1/2).
        assert!(close((g + r.buoyancy(Vector([0.0, 0.55]), 2.0))[1], -5.0));
    }
}
