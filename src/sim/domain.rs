//! Geometry of a scene: the simulation domain (an axis-aligned box, optionally periodic along
//! some axes), the container polygon that fluid must stay inside, and free-slip mirror planes.

use super::real::Real;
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
    pub fn wrap<R: Real>(&self, mut x: Vector<D, R>) -> Vector<D, R> {
        for k in 0..D {
            if self.periodic[k] {
                let (lo, hi) = (R::of(self.lo[k]), R::of(self.hi[k]));
                let l = R::of(self.hi[k] - self.lo[k]);
                if x[k] < lo {
                    x[k] += l;
                } else if x[k] >= hi {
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
        self.within_span(x) && self.polygon_contains(x)
    }

    /// True in 2-D, and in 3-D when `x` lies within `span` along `z` (or there is none).
    #[inline]
    pub fn within_span(&self, x: Vector<D>) -> bool {
        match self.span {
            Some([lo, hi]) if D > 2 => x[2] >= lo && x[2] <= hi,
            _ => true,
        }
    }

    /// The polygon as a [`Rectangle`] when it is an axis-aligned rectangle: four vertices
    /// whose edges are in turn vertical and horizontal, of positive width and height.
    pub fn rectangle(&self) -> Option<Rectangle> {
        if self.polygon.len() != 4 {
            return None;
        }
        let v = |i: usize| self.polygon[i % 4];
        let vertical = |i: usize| v(i)[0] == v(i + 1)[0] && v(i)[1] != v(i + 1)[1];
        let horizontal = |i: usize| v(i)[1] == v(i + 1)[1] && v(i)[0] != v(i + 1)[0];
        let turns = (vertical(0) && horizontal(1) && vertical(2) && horizontal(3))
            || (horizontal(0) && vertical(1) && horizontal(2) && vertical(3));
        if !turns {
            return None;
        }
        let (xs, ys) = ([v(0)[0], v(2)[0]], [v(0)[1], v(2)[1]]);
        Some(Rectangle {
            lo: [xs[0].min(xs[1]), ys[0].min(ys[1])],
            hi: [xs[0].max(xs[1]), ys[0].max(ys[1])],
        })
    }

    /// The even-odd rule on the first two coordinates.
    fn polygon_contains(&self, x: Vector<D>) -> bool {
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

/// An axis-aligned rectangular container `[lo, hi]` in the `x`-`y` plane, the fast form of
/// [`Walls::contains`] for a rectangular polygon (the tanks of most scenes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectangle {
    /// Lower-left corner (m).
    pub lo: [f64; 2],
    /// Upper-right corner (m).
    pub hi: [f64; 2],
}

impl Rectangle {
    /// The even-odd rule of [`Walls::contains`] on the rectangle, to the bit:
    /// `lo_x <= x < hi_x` and `lo_y <= y < hi_y`. A horizontal edge never crosses the rule's
    /// ray (`(a_y > y) != (b_y > y)` is false); a vertical edge at `x_e` from `lo_y` to `hi_y`
    /// crosses it when `lo_y <= y < hi_y` and `x < x_e + t 0`, that is `x < x_e` (`t` is
    /// finite there and `x_e + ±0 = x_e`). So the count is odd exactly when `lo_x <= x < hi_x`;
    /// a NaN coordinate is outside in both.
    #[inline]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.lo[0] <= x && x < self.hi[0] && self.lo[1] <= y && y < self.hi[1]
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

#[cfg(test)]
mod tests {
    use super::*;

    fn walls(corners: &[[f64; 2]]) -> Walls<2> {
        Walls {
            polygon: corners.iter().map(|&c| Vector(c)).collect(),
            span: None,
        }
    }

    /// Coordinates on, just off and between the edges `a < b`, and the non-finite ones.
    fn probes(a: f64, b: f64) -> Vec<f64> {
        let mut v = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.5 * (a + b)];
        for e in [a, b] {
            v.extend([e, e.next_up(), e.next_down(), e - 1.0, e + 1.0, -e]);
        }
        v
    }

    #[test]
    fn the_rectangle_test_is_the_even_odd_rule_to_the_bit() {
        let (x0, x1, y0, y1) = (-0.3, 4.0, 0.0, 2.7);
        let turns = [
            [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            [[x0, y0], [x0, y1], [x1, y1], [x1, y0]],
            [[x1, y1], [x0, y1], [x0, y0], [x1, y0]],
            [[x0, y1], [x0, y0], [x1, y0], [x1, y1]],
        ];
        for corners in turns {
            let w = walls(&corners);
            let r = w.rectangle().expect("an axis-aligned rectangle");
            assert_eq!((r.lo, r.hi), ([x0, y0], [x1, y1]));
            for &x in &probes(x0, x1) {
                for &y in &probes(y0, y1) {
                    let want = w.contains(Vector([x, y]));
                    assert_eq!(r.contains(x, y), want, "({x}, {y}) in {corners:?}");
                }
            }
        }
    }

    #[test]
    fn other_polygons_are_not_rectangles() {
        let not = [
            walls(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            walls(&[[0.0, 0.0], [2.0, 0.0], [1.5, 1.0], [0.5, 1.0]]),
            walls(&[[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]),
            walls(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]),
            Walls::default(),
        ];
        for w in &not {
            assert_eq!(w.rectangle(), None, "{:?}", w.polygon);
        }
    }
}
