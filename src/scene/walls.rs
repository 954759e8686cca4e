//! Boundary particles along the walls of a container polygon.

use crate::sim::domain::Walls;
use crate::sim::vector::Vector;
use std::collections::HashMap;

/// How wall particles are laid out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallStyle {
    /// Number of particle layers behind each wall.
    pub layers: usize,
    /// One layer exactly on the wall line (Lennard-Jones walls, as in the report) rather than
    /// layers centred `dx/2, 3dx/2, ...` behind it (particle walls that fill the kernel support).
    pub on_line: bool,
}

/// Wall particles behind the directed segments `(a, b)` of a counter-clockwise container
/// (the fluid is on the left of each segment). Each segment is extended by the wall
/// thickness at both ends so corners are filled; particles inside `container` or closer than
/// `dx/2` to one already placed are dropped.
pub fn wall_particles(
    segments: &[(Vector<2>, Vector<2>)],
    container: &Walls<2>,
    dx: f64,
    style: WallStyle,
) -> Vec<Vector<2>> {
    let mut out: Vec<Vector<2>> = Vec::new();
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let key = |x: Vector<2>| ((x[0] / dx).floor() as i64, (x[1] / dx).floor() as i64);
    let ext = style.layers as f64 * dx;
    for &(a, b) in segments {
        let len = (b - a).norm();
        let dir = (b - a) / len;
        let normal = Vector([dir[1], -dir[0]]);
        let (t0, n_along) = if style.on_line {
            (0.0, (len / dx).round() as usize + 1)
        } else {
            (-ext + 0.5 * dx, ((len + 2.0 * ext) / dx).round() as usize)
        };
        let step = if style.on_line {
            len / (n_along - 1).max(1) as f64
        } else {
            dx
        };
        for l in 0..style.layers {
            let off = if style.on_line {
                l as f64 * dx
            } else {
                (l as f64 + 0.5) * dx
            };
            for k in 0..n_along {
                let x = a + dir * (t0 + k as f64 * step) + normal * off;
                if inside_by(container, x, 0.25 * dx) {
                    continue;
                }
                let (cx, cy) = key(x);
                let clash = (-1..=1).any(|i| {
                    (-1..=1).any(|j| {
                        cells.get(&(cx + i, cy + j)).is_some_and(|v| {
                            v.iter().any(|&q| (out[q] - x).norm2() < 0.25 * dx * dx)
                        })
                    })
                });
                if !clash {
                    cells.entry((cx, cy)).or_default().push(out.len());
                    out.push(x);
                }
            }
        }
    }
    out
}

/// True when `x` and the four points `margin` away from it are all inside the polygon.
pub fn inside_by(container: &Walls<2>, x: Vector<2>, margin: f64) -> bool {
    [
        Vector([0.0, 0.0]),
        Vector([margin, 0.0]),
        Vector([-margin, 0.0]),
        Vector([0.0, margin]),
        Vector([0.0, -margin]),
    ]
    .iter()
    .all(|&d| container.contains(x + d))
}

/// Where a 3-D tank's lattice and walls lie along `z` (the breadth `[0, b]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Across {
    /// The `z` of the fluid's lattice planes and of the side walls' particles across the
    /// breadth (and, with end walls, behind them: the side walls cover the edges).
    pub planes: Vec<f64>,
    /// The `z` of the end walls' layers (at or behind `z = 0` and `z = b`); none when
    /// periodic along `z`.
    pub ends: Vec<f64>,
}

impl Across {
    /// The layout for breadth `b` at spacing `dx`: `round(b / dx)` planes `(k + 1/2) b / n`
    /// and end layers `dx/2, 3dx/2, ...` behind both ends, or with `style.on_line` planes
    /// `k b / n` (`k = 0..=n`) and one end layer on each end plane; no end walls when
    /// `periodic`.
    pub fn new(b: f64, dx: f64, style: WallStyle, periodic: bool) -> Across {
        let n = ((b / dx).round() as usize).max(1);
        let s = b / n as f64;
        if style.on_line && !periodic {
            return Across {
                planes: (0..=n).map(|k| k as f64 * s).collect(),
                ends: vec![0.0, b],
            };
        }
        let interior: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) * s).collect();
        if periodic {
            return Across {
                planes: interior,
                ends: Vec::new(),
            };
        }
        let behind: Vec<f64> = (0..style.layers)
            .flat_map(|l| {
                let off = (l as f64 + 0.5) * dx;
                [-off, b + off]
            })
            .collect();
        let mut planes = interior;
        planes.extend_from_slice(&behind);
        Across {
            planes,
            ends: behind,
        }
    }
}

/// Wall particles of a 3-D tank: the 2-D wall points `sides` (behind the container's edges
/// in the `x`-`y` plane) at every `z` of `across.planes`, and the points `section` (filling
/// the container's cross-section) at every `z` of `across.ends`.
pub fn extrude(sides: &[Vector<2>], section: &[Vector<2>], across: &Across) -> Vec<Vector<3>> {
    let at = |x: Vector<2>, z: f64| Vector([x[0], x[1], z]);
    let mut out: Vec<Vector<3>> = across
        .planes
        .iter()
        .flat_map(|&z| sides.iter().map(move |&x| at(x, z)))
        .collect();
    out.extend(
        across
            .ends
            .iter()
            .flat_map(|&z| section.iter().map(move |&x| at(x, z))),
    );
    out
}
