//! Geometry of a scene: the simulation domain (an axis-aligned box, optionally periodic along
//! some axes), the container polygon that fluid must stay inside, and free-slip mirror planes.

use super::vector::Vector;

/// Axis-aligned box `[lo, hi]` that holds every particle. Along a periodic axis particles
/// leaving at `hi` re-enter at `lo` and distances use the nearest image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain<const D: usize> {
    /// Lower corner (m).
    pub lo: Vector<D>,
    /// Upper corner (m).
    pub hi: Vector<D>,
    /// Periodicity per axis.
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    /// Domain extent `hi - lo`.
    pub fn size(&self) -> Vector<D> {
        self.hi - self.lo
    }

    /// True when `x` lies inside the box (periodic axes always count as inside).
    pub fn contains(&self, x: Vector<D>) -> bool {
        (0..D).all(|k| self.periodic[k] || (x[k] >= self.lo[k] && x[k] <= self.hi[k]))
    }

    /// Maps `x` back into `[lo, hi)` along the periodic axes.
    #[inline]
    pub fn wrap(&self, mut x: Vector<D>) -> Vector<D> {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                if x[k] < self.lo[k] {
                    x[k] += l;
                } else if x[k] >= self.hi[k] {
                    x[k] -= l;
                }
            }
        }
        x
    }

    /// The nearest-image difference `a - b`.
    #[inline]
    pub fn delta(&self, a: Vector<D>, b: Vector<D>) -> Vector<D> {
        let mut d = a - b;
        for k in 0..D {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }
}

/// The container: a closed polygon in the `x`-`y` plane (counter-clockwise) that fluid
/// particles must stay inside, or none for scenes without walls; in 3-D the polygon is
/// extruded along `z` over `span`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Walls<const D: usize> {
    /// Polygon vertices; empty means no container check.
    pub polygon: Vec<Vector<D>>,
    /// In 3-D, the extent `[lo, hi]` along `z` (m); none: unbounded along `z`.
    pub span: Option<[f64; 2]>,
}

impl<const D: usize> Walls<D> {
    /// True when `x` lies inside the polygon (even-odd rule on the first two coordinates) and,
    /// in 3-D, within `span` along `z`.
    pub fn contains(&self, x: Vector<D>) -> bool {
        if let Some([lo, hi]) = self.span {
            if D > 2 && !(x[2] >= lo && x[2] <= hi) {
                return false;
            }
        }
        let n = self.polygon.len();
        if n < 3 {
            return true;
        }
        let (px, py) = (x[0], x[1]);
        let mut inside = false;
        let mut j = n - 1;
        for i in 0..n {
            let (a, b) = (self.polygon[i], self.polygon[j]);
            if (a[1] > py) != (b[1] > py) {
                let t = (py - a[1]) / (b[1] - a[1]);
                if px < a[0] + t * (b[0] - a[0]) {
                    inside = !inside;
                }
            }
            j = i;
        }
        inside
    }
}

/// A free-slip mirror plane `x[axis] = at`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// The axis normal to the plane.
    pub axis: usize,
    /// Its position (m).
    pub at: f64,
}

impl Mirror {
    /// The mirror image of `x` across the plane.
    pub fn reflect<const D: usize>(&self, mut x: Vector<D>) -> Vector<D> {
        x[self.axis] = 2.0 * self.at - x[self.axis];
        x
    }
}
