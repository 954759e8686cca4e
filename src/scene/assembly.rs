//! A walled tank: fluid regions filled by a distribution, wall particles along the container
//! polygon (its top edge only with a lid), masses and hydrostatic initial densities, and the
//! domain and leak-check container around them.

use super::{distribution, walls, Built, Context, Distribution, Fill, Probe};
use crate::sim::domain::{Domain, Walls};
use crate::sim::particles::{Kind, Particles};
use crate::sim::vector::Vector;

/// A region of fluid: rectangle, particle type as a function of position, filter.
pub struct Region<'a> {
    /// Lower corner (m).
    pub lo: Vector<2>,
    /// Upper corner (m).
    pub hi: Vector<2>,
    /// Fluid type at a position.
    pub kind: &'a dyn Fn(Vector<2>) -> u8,
    /// Which lattice points to keep (e.g. above a sloped bed).
    pub keep: &'a dyn Fn(Vector<2>) -> bool,
}

/// Every point: the filter of a region that keeps all of them.
pub fn all(_: Vector<2>) -> bool {
    true
}

/// A tank and its fluid.
pub struct Tank<'a> {
    /// The container, counter-clockwise (m).
    pub poly: Vec<Vector<2>>,
    /// A wall along the top edge.
    pub lid: bool,
    /// The fluid.
    pub regions: &'a [Region<'a>],
    /// Rest density of each fluid type.
    pub rest: Vec<f64>,
    /// Hydrostatic pressure at a position (Pa), for the initial densities.
    pub hydro: &'a dyn Fn(Vector<2>) -> f64,
    /// Scene-specific diagnostics.
    pub probe: Probe,
    /// Periodic in x (no side walls).
    pub periodic_x: bool,
}

impl Tank<'_> {
    /// Fills the regions, adds wall particles along the container (its top edge only with a
    /// lid), and sets masses and hydrostatic initial densities.
    pub fn assemble(&self, ctx: &Context, fill: &Fill<'_>) -> Built<2> {
        let (dx, dist, n_random) = (fill.dx, fill.distribution, fill.n_random);
        let (poly, lid, periodic_x, rest) = (&self.poly, self.lid, self.periodic_x, &self.rest);
        let hydro = self.hydro;
        let mut rng = distribution::named_rng(ctx.seed, "scene.positions");
        let mut particles = Particles::default();
        let total_area: f64 = self
            .regions
            .iter()
            .map(|r| (r.hi[0] - r.lo[0]) * (r.hi[1] - r.lo[1]))
            .sum();
        for r in self.regions {
            let area = (r.hi[0] - r.lo[0]) * (r.hi[1] - r.lo[1]);
            let n_here = ((n_random as f64) * area / total_area).round() as usize;
            let pts = distribution::fill_rect(dist, r.lo, r.hi, dx, n_here, &mut rng, r.keep);
            let cell_area = match dist {
                Distribution::Random {} => area / pts.len().max(1) as f64,
                _ => dx * dx,
            };
            for x in pts {
                let k = (r.kind)(x);
                let rho0 = rest[k as usize];
                let rho = ctx.eos.density(hydro(x), rho0);
                particles.push(x, rho0 * cell_area, rho, Kind::fluid(k));
            }
        }
        // Container and walls.
        let n = poly.len();
        let top_edges: Vec<usize> = (0..n)
            .filter(|&i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                a[1] == b[1] && a[1] >= poly.iter().map(|p| p[1]).fold(f64::MIN, f64::max)
            })
            .collect();
        let segments: Vec<(Vector<2>, Vector<2>)> = (0..n)
            .filter(|i| lid || !top_edges.contains(i))
            .filter(|&i| {
                // Periodic sides carry no wall.
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                !(periodic_x && a[0] == b[0])
            })
            .map(|i| (poly[i], poly[(i + 1) % n]))
            .collect();
        let lo = poly.iter().fold(Vector([f64::MAX; 2]), |m, &p| m.min(p));
        let hi = poly.iter().fold(Vector([f64::MIN; 2]), |m, &p| m.max(p));
        let thick = (ctx.walls.layers as f64 + 1.0) * dx;
        let headroom = if lid { 0.0 } else { 0.5 * (hi[1] - lo[1]) };
        let mut domain = Domain {
            lo: lo - Vector([thick, thick]),
            hi: hi + Vector([thick, thick + headroom]),
            periodic: [periodic_x, false],
        };
        if periodic_x {
            domain.lo[0] = lo[0];
            domain.hi[0] = hi[0];
        }
        // The leak check: with an open top the container reaches the domain top.
        let mut container_poly = poly.to_vec();
        if !lid {
            for p in container_poly.iter_mut() {
                if p[1] >= hi[1] {
                    p[1] = domain.hi[1];
                }
            }
        }
        if periodic_x {
            for p in container_poly.iter_mut() {
                if p[0] <= lo[0] {
                    p[0] = lo[0] - 1.0;
                }
                if p[0] >= hi[0] {
                    p[0] = hi[0] + 1.0;
                }
            }
        }
        let container = Walls {
            polygon: container_poly,
        };
        let shape = Walls {
            polygon: poly.to_vec(),
        };
        let mut wall_pts = walls::wall_particles(&segments, &shape, dx, ctx.walls);
        if periodic_x {
            wall_pts.retain(|x| x[0] >= lo[0] && x[0] < hi[0]);
        }
        for x in wall_pts {
            let rho = ctx.eos.density(hydro(x).max(0.0), rest[0]);
            particles.push(x, rest[0] * dx * dx, rho, Kind::BOUNDARY);
        }
        Built {
            particles,
            domain,
            walls: container,
            spacing: dx,
            rest_density: rest.clone(),
            probe: self.probe,
            mirrors: Vec::new(),
            sedimentation: None,
        }
    }
}

/// One fluid at rest in the tank `poly`: it fills `[0, width] x [0, depth]` at the
/// hydrostatic pressure `ρ0 g (depth - y)`.
pub fn still_water(
    ctx: &Context,
    fill: &Fill<'_>,
    poly: Vec<Vector<2>>,
    lid: bool,
    [width, depth]: [f64; 2],
    probe: Probe,
) -> Built<2> {
    let (rho0, g) = (ctx.rest_density, ctx.gravity);
    let fluid = |_: Vector<2>| 0u8;
    Tank {
        poly,
        lid,
        regions: &[Region {
            lo: Vector([0.0, 0.0]),
            hi: Vector([width, depth]),
            kind: &fluid,
            keep: &all,
        }],
        rest: vec![rho0],
        hydro: &|x| rho0 * g * (depth - x[1]).max(0.0),
        probe,
        periodic_x: false,
    }
    .assemble(ctx, fill)
}

/// The rectangle `[0, width] x [0, height]`, counter-clockwise.
pub fn rectangle(width: f64, height: f64) -> Vec<Vector<2>> {
    vec![
        Vector([0.0, 0.0]),
        Vector([width, 0.0]),
        Vector([width, height]),
        Vector([0.0, height]),
    ]
}

/// Hydrostatic pressure at height `y` under a heavy layer (density `rho_h`) reaching `top`
/// over a light one (`rho_l`) below the interface `y_i`.
pub fn two_layer_pressure(y: f64, y_i: f64, top: f64, rho_l: f64, rho_h: f64, g: f64) -> f64 {
    if y >= y_i {
        rho_h * g * (top - y).max(0.0)
    } else {
        rho_h * g * (top - y_i).max(0.0) + rho_l * g * (y_i - y)
    }
}
