//! Two fluid layers in a box with free-slip mirror sides and a no-slip floor, for the
//! creeping-flow integrator (`van_keken`, `downbuilding`).

use super::{distribution, Built, Context, Distribution, Fill, Probe};
use crate::sim::domain::{Domain, Mirror, Walls};
use crate::sim::particles::{Kind, Particles};
use crate::sim::vector::Vector;

/// Two fluid layers in a box with free-slip mirror sides and a no-slip floor, for the
/// creeping-flow integrator: the buoyant layer (type 0) below `y_int(x)`, the dense one above
/// up to `height`, a no-slip lid at `height` or a free surface, the domain up to `top`.
pub struct StokesBox<'a> {
    /// Box width (m).
    pub width: f64,
    /// Height of the fluid (m).
    pub height: f64,
    /// Mean interface height (m).
    pub interface: f64,
    /// Interface height at `x` (m).
    pub y_int: &'a dyn Fn(f64) -> f64,
    /// Rest density of each layer.
    pub rest: Vec<f64>,
    /// A no-slip lid at `height`.
    pub lid: bool,
    /// Stretch the lattice's columns so the interface runs midway between two rows.
    pub fitted: bool,
    /// Top of the domain without a lid (m).
    pub top: f64,
}

impl StokesBox<'_> {
    /// Fills the layers (fitted to the interface, or typed by the side of it each point is
    /// on), lays the floor (and lid) wall rows, and sets the mirror planes at both sides.
    pub fn build(&self, ctx: &Context, fill: &Fill<'_>, probe: Probe) -> Built<2> {
        let (dx, dist, n_random) = (fill.dx, fill.distribution, fill.n_random);
        let v = |x: f64, y: f64| Vector([x, y]);
        let (width, height, rest) = (self.width, self.height, &self.rest);
        let y_int = self.y_int;
        let (nx, ny) = (
            ((width / dx).round() as usize).max(1),
            ((height / dx).round() as usize).max(2),
        );
        let (sx, sy) = (width / nx as f64, height / ny as f64);
        // Rows below the interface in a fitted lattice, and the column stretch that puts the
        // row boundary `rows sy` on the interface.
        let rows = ((self.interface / sy).round() as usize).clamp(1, ny - 1);
        let base = rows as f64 * sy;
        let mut rng = distribution::named_rng(ctx.seed, "scene.positions");
        let pts = match dist {
            Distribution::Random {} => distribution::fill_rect(
                dist,
                v(0.0, 0.0),
                v(width, height),
                dx,
                n_random,
                &mut rng,
                &|_| true,
            ),
            _ => distribution::fill_lattice(dist, v(0.0, 0.0), [nx, ny], [sx, sy], &mut rng),
        };
        let cell = width * height / pts.len().max(1) as f64;
        let fitted = self.fitted && !matches!(dist, Distribution::Random {});
        let mut particles = Particles::default();
        for x in pts {
            let (x, kind, area) = if fitted {
                // The stretched cell's area: sx times the column's local row height.
                let yi = y_int(x[0]);
                if x[1] < base {
                    (v(x[0], x[1] * yi / base), 0u8, sx * sy * yi / base)
                } else {
                    let stretch = (height - yi) / (height - base);
                    (v(x[0], yi + (x[1] - base) * stretch), 1, sx * sy * stretch)
                }
            } else {
                (x, u8::from(x[1] > y_int(x[0])), cell)
            };
            let r = rest[kind as usize];
            particles.push(x, r * area, r, Kind::fluid(kind));
        }
        let layers = ctx.walls.layers.max(1);
        for l in 0..layers {
            let below = -(l as f64 + 0.5) * sy;
            let above = height + (l as f64 + 0.5) * sy;
            for i in 0..nx {
                let x = (i as f64 + 0.5) * sx;
                particles.push(v(x, below), rest[0] * sx * sy, rest[0], Kind::BOUNDARY);
                if self.lid {
                    particles.push(v(x, above), rest[1] * sx * sy, rest[1], Kind::BOUNDARY);
                }
            }
        }
        let thick = (layers as f64 + 1.0) * sy;
        let top = if self.lid { height + thick } else { self.top };
        let domain = Domain {
            lo: v(0.0, -thick),
            hi: v(width, top),
            periodic: [false, false],
        };
        // The leak check: through the floor or lid; the sides are mirror planes.
        let ceiling = if self.lid { height } else { top };
        let container = Walls {
            polygon: vec![
                v(-width, 0.0),
                v(2.0 * width, 0.0),
                v(2.0 * width, ceiling),
                v(-width, ceiling),
            ],
        };
        Built {
            particles,
            domain,
            walls: container,
            spacing: sx.min(sy),
            rest_density: rest.clone(),
            probe,
            mirrors: vec![Mirror { axis: 0, at: 0.0 }, Mirror { axis: 0, at: width }],
            sedimentation: None,
        }
    }
}
