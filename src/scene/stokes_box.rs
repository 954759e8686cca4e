//! Two fluid layers in a box with free-slip mirror sides and a no-slip floor, for the
//! creeping-flow integrator (`van_keken`, `downbuilding`).

use super::{assembly, distribution, Built, Context, Distribution, Fill, Probe};
use crate::sim::domain::{Domain, Mirror, Walls};
use crate::sim::particles::{Kind, Particles};
use crate::sim::vector::Vector;

/// Two fluid layers in a box with free-slip mirror sides and a no-slip floor, for the
/// creeping-flow integrator: the buoyant layer (type 0) below `y_int(x)`, the dense one above
/// up to `height`, a no-slip lid at `height` or a free surface, the domain up to `top`.
pub struct StokesBox<'a, const D: usize> {
    /// Box width (m).
    pub width: f64,
    /// In 3-D, the box's extent along `z` (m).
    pub breadth: f64,
    /// Height of the fluid (m).
    pub height: f64,
    /// Mean interface height (m).
    pub interface: f64,
    /// Interface height above a point (m; only its horizontal coordinates count).
    pub y_int: &'a dyn Fn(Vector<D>) -> f64,
    /// Rest density of each layer.
    pub rest: Vec<f64>,
    /// A no-slip lid at `height`.
    pub lid: bool,
    /// Stretch the lattice's columns so the interface runs midway between two rows.
    pub fitted: bool,
    /// Top of the domain without a lid (m).
    pub top: f64,
}

impl<const D: usize> StokesBox<'_, D> {
    /// Fills the layers (fitted to the interface, or typed by the side of it each point is
    /// on), lays the floor (and lid) wall rows, and sets the mirror planes at both sides (in
    /// 3-D also at both ends, `z = 0` and `z = breadth`).
    pub fn build(&self, ctx: &Context, fill: &Fill<'_>, probe: Probe) -> Built<D> {
        let (dx, dist, n_random) = (fill.dx, fill.distribution, fill.n_random);
        let three_d = D == 3;
        let (width, height, rest) = (self.width, self.height, &self.rest);
        let y_int = self.y_int;
        // Columns along x, rows along y, planes along z (one in 2-D).
        let n: [usize; D] = std::array::from_fn(|k| match k {
            0 => ((width / dx).round() as usize).max(1),
            1 => ((height / dx).round() as usize).max(2),
            _ => ((self.breadth / dx).round() as usize).max(1),
        });
        let size: [f64; D] = std::array::from_fn(|k| match k {
            0 => width,
            1 => height,
            _ => self.breadth,
        });
        let s: [f64; D] = std::array::from_fn(|k| size[k] / n[k] as f64);
        let (sx, sy) = (s[0], s[1]);
        // The volume (area in 2-D) of a lattice cell's column section: sx (times sz).
        let base_cell = if three_d { sx * s[D - 1] } else { sx };
        // Rows below the interface in a fitted lattice, and the column stretch that puts the
        // row boundary `rows sy` on the interface.
        let rows = ((self.interface / sy).round() as usize).clamp(1, n[1] - 1);
        let base = rows as f64 * sy;
        let mut rng = distribution::named_rng(ctx.seed, "scene.positions");
        let origin = Vector::<D>::ZERO;
        let pts = match dist {
            Distribution::Random {} => {
                distribution::fill_rect(dist, origin, Vector(size), dx, n_random, &mut rng, &|_| {
                    true
                })
            }
            _ => distribution::fill_lattice(dist, origin, n, s, &mut rng),
        };
        let volume: f64 = size.iter().product();
        let cell = volume / pts.len().max(1) as f64;
        let fitted = self.fitted && !matches!(dist, Distribution::Random {});
        let mut particles = Particles::default();
        for x in pts {
            let (x, kind, v) = if fitted {
                // The stretched cell's volume: the column's section times its local row
                // height.
                let yi = y_int(x);
                let mut moved = x;
                if x[1] < base {
                    moved[1] = x[1] * yi / base;
                    (moved, 0u8, base_cell * sy * yi / base)
                } else {
                    let stretch = (height - yi) / (height - base);
                    moved[1] = yi + (x[1] - base) * stretch;
                    (moved, 1, base_cell * sy * stretch)
                }
            } else {
                (x, u8::from(x[1] > y_int(x)), cell)
            };
            let r = rest[kind as usize];
            particles.push(x, r * v, r, Kind::fluid(kind));
        }
        let layers = ctx.walls.layers.max(1);
        let planes = if three_d { n[D - 1] } else { 1 };
        let wall_mass = |r: f64| {
            let m = r * sx * sy;
            if three_d {
                m * s[D - 1]
            } else {
                m
            }
        };
        for l in 0..layers {
            let below = -(l as f64 + 0.5) * sy;
            let above = height + (l as f64 + 0.5) * sy;
            for k in 0..planes {
                for i in 0..n[0] {
                    let mut x = Vector::<D>::ZERO;
                    x[0] = (i as f64 + 0.5) * sx;
                    if three_d {
                        x[D - 1] = (k as f64 + 0.5) * s[D - 1];
                    }
                    x[1] = below;
                    particles.push(x, wall_mass(rest[0]), rest[0], Kind::BOUNDARY);
                    if self.lid {
                        x[1] = above;
                        particles.push(x, wall_mass(rest[1]), rest[1], Kind::BOUNDARY);
                    }
                }
            }
        }
        let thick = (layers as f64 + 1.0) * sy;
        let top = if self.lid { height + thick } else { self.top };
        let mut domain = Domain {
            lo: Vector::ZERO,
            hi: Vector(size),
            periodic: [false; D],
        };
        domain.lo[1] = -thick;
        domain.hi[1] = top;
        // The leak check: through the floor or lid; the sides are mirror planes.
        let ceiling = if self.lid { height } else { top };
        let corner = |x: f64, y: f64| assembly::lift(Vector([x, y]), 0.0);
        let container = Walls {
            polygon: vec![
                corner(-width, 0.0),
                corner(2.0 * width, 0.0),
                corner(2.0 * width, ceiling),
                corner(-width, ceiling),
            ],
            span: three_d.then_some([-self.breadth, 2.0 * self.breadth]),
        };
        let mut mirrors = vec![Mirror { axis: 0, at: 0.0 }, Mirror { axis: 0, at: width }];
        if three_d {
            mirrors.push(Mirror { axis: 2, at: 0.0 });
            mirrors.push(Mirror {
                axis: 2,
                at: self.breadth,
            });
        }
        Built {
            particles,
            domain,
            walls: container,
            spacing: s.iter().copied().fold(f64::INFINITY, f64::min),
            rest_density: rest.clone(),
            probe,
            mirrors,
            sedimentation: None,
        }
    }
}
