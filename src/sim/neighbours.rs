//! Neighbour search: a cell-linked grid with particles counting-sorted by cell, and the
//! all-pairs O(N^2) oracle it is tested against.
//!
//! The grid divides the domain into cells no narrower than the support radius (report §2.3,
//! Liu & Liu 2003), so every neighbour of a particle lies in its own or an adjacent cell
//! (3^D cells). After [`CellGrid::sort`] the particles of each cell are stored contiguously
//! and, because cells are numbered with `x` fastest, the three cells of a row form one
//! contiguous index range: a 2-D query scans three ranges, a 3-D query nine. No lists are
//! built per particle and a warm sort allocates nothing.

use super::domain::Domain;
use super::particles::Particles;
use super::vector::Vector;

/// Counting-sorted cell grid over a [`Domain`].
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    lo: Vector<D>,
    inv_cell: [f64; D],
    dims: [usize; D],
    stride: [usize; D],
    periodic: [bool; D],
    period: Vector<D>,
    radius2: f64,
    /// `cell_start[c]..cell_start[c + 1]` are the particles of cell `c`.
    cell_start: Vec<u32>,
    /// Cell of each (sorted) particle.
    keys: Vec<u32>,
    scratch_keys: Vec<u32>,
    perm: Vec<u32>,
    next: Vec<u32>,
    back: Particles<D>,
}

impl<const D: usize> CellGrid<D> {
    /// A grid over `domain` for interactions up to `radius`. Cells are a hair wider than
    /// the radius (by 1e-9 relative), so two particles closer than the radius never land two
    /// cells apart through rounding. Along periodic axes the cell count is rounded down so
    /// cells tile the period exactly.
    ///
    /// # Panics
    /// When a periodic axis is shorter than three radii: the 3-cell stencil and the nearest
    /// image would then no longer hold (scenes are validated against this).
    pub fn new(domain: &Domain<D>, radius: f64) -> Self {
        assert!(radius > 0.0, "neighbour radius must be positive");
        let size = domain.size();
        let cell = radius * (1.0 + 1e-9);
        let mut dims = [1usize; D];
        let mut inv_cell = [0.0; D];
        let mut stride = [0usize; D];
        let mut n = 1usize;
        for k in 0..D {
            let cells = if domain.periodic[k] {
                let c = (size[k] / cell).floor() as usize;
                assert!(
                    c >= 3,
                    "periodic axis {k} of length {} is shorter than three neighbour radii ({radius})",
                    size[k]
                );
                c
            } else {
                ((size[k] / cell).ceil() as usize).max(1)
            };
            dims[k] = cells;
            inv_cell[k] = if domain.periodic[k] {
                cells as f64 / size[k]
            } else {
                1.0 / cell
            };
            stride[k] = n;
            n *= cells;
        }
        CellGrid {
            lo: domain.lo,
            inv_cell,
            dims,
            stride,
            periodic: domain.periodic,
            period: size,
            radius2: radius * radius,
            cell_start: vec![0; n + 1],
            keys: Vec::new(),
            scratch_keys: Vec::new(),
            perm: Vec::new(),
            next: Vec::new(),
            back: Particles::default(),
        }
    }

    #[inline]
    fn cell_coord(&self, x: Vector<D>, k: usize) -> usize {
        let c = ((x[k] - self.lo[k]) * self.inv_cell[k]).floor();
        if c <= 0.0 {
            0
        } else {
            (c as usize).min(self.dims[k] - 1)
        }
    }

    #[inline]
    fn key_of(&self, x: Vector<D>) -> u32 {
        (0..D)
            .map(|k| self.cell_coord(x, k) * self.stride[k])
            .sum::<usize>() as u32
    }

    /// Sorts `particles` by cell (a stable counting sort) and rebuilds the cell ranges.
    /// Particles outside a non-periodic domain are kept in the nearest edge cell.
    pub fn sort(&mut self, particles: &mut Particles<D>) {
        let n = particles.len();
        let mut keys = std::mem::take(&mut self.scratch_keys);
        keys.clear();
        keys.extend(particles.pos.iter().map(|&x| self.key_of(x)));
        self.scratch_keys = keys;
        self.cell_start.iter_mut().for_each(|c| *c = 0);
        for &k in &self.scratch_keys {
            self.cell_start[k as usize + 1] += 1;
        }
        for c in 1..self.cell_start.len() {
            self.cell_start[c] += self.cell_start[c - 1];
        }
        self.perm.clear();
        self.perm.resize(n, 0);
        self.keys.clear();
        self.keys.resize(n, 0);
        // Fill each cell in increasing old index: the sort is stable, hence deterministic.
        self.next.clear();
        self.next
            .extend_from_slice(&self.cell_start[..self.cell_start.len() - 1]);
        for (i, &k) in self.scratch_keys.iter().enumerate() {
            let slot = self.next[k as usize] as usize;
            self.next[k as usize] += 1;
            self.perm[slot] = i as u32;
            self.keys[slot] = k;
        }
        particles.permute_into(&self.perm, &mut self.back);
        std::mem::swap(particles, &mut self.back);
    }

    /// The permutation of the last [`CellGrid::sort`]: new index `n` holds the particle that
    /// had index `perm[n]` before it, for quantities kept outside [`Particles`].
    pub fn permutation(&self) -> &[u32] {
        &self.perm
    }

    /// Calls `f(j, r_ij, r_ij^2)` for every particle `j` (including `i` itself) within the
    /// radius of particle `i`, where `r_ij = x_i - x_j` is the nearest-image difference.
    /// Valid after [`CellGrid::sort`] while positions have not moved since.
    #[inline(always)]
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        pos: &[Vector<D>],
        i: usize,
        mut f: F,
    ) {
        self.for_each_around(pos, pos[i], self.keys[i] as usize, &mut f);
    }

    /// Calls `f(j, x - x_j, |x - x_j|^2)` for every particle `j` within the radius of the point
    /// `x`, which may lie outside the domain (a mirror image): its cell is the nearest one.
    pub fn for_each_near_point<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        pos: &[Vector<D>],
        x: Vector<D>,
        mut f: F,
    ) {
        self.for_each_around(pos, x, self.key_of(x) as usize, &mut f);
    }

    #[inline(always)]
    fn for_each_around<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        pos: &[Vector<D>],
        xi: Vector<D>,
        key: usize,
        mut f: F,
    ) {
        let c: [usize; D] = std::array::from_fn(|k| (key / self.stride[k]) % self.dims[k]);
        let outer = 3usize.pow(D as u32 - 1);
        'combos: for combo in 0..outer {
            let mut t = combo;
            let mut base = 0usize;
            let mut shift = Vector::<D>::ZERO;
            for k in 1..D {
                let mut ck = c[k] as isize + (t % 3) as isize - 1;
                t /= 3;
                if ck < 0 {
                    if !self.periodic[k] {
                        continue 'combos;
                    }
                    ck += self.dims[k] as isize;
                    shift[k] = self.period[k];
                } else if ck >= self.dims[k] as isize {
                    if !self.periodic[k] {
                        continue 'combos;
                    }
                    ck -= self.dims[k] as isize;
                    shift[k] = -self.period[k];
                }
                base += ck as usize * self.stride[k];
            }
            let nx = self.dims[0];
            let cx = c[0];
            if self.periodic[0] {
                let l = self.period[0];
                let (mid_lo, mid_hi) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
                self.scan(pos, xi + shift, base + mid_lo, base + mid_hi, &mut f);
                if cx == 0 {
                    let s = shift + Vector::axis(0, l);
                    self.scan(pos, xi + s, base + nx - 1, base + nx - 1, &mut f);
                } else if cx == nx - 1 {
                    let s = shift + Vector::axis(0, -l);
                    self.scan(pos, xi + s, base, base, &mut f);
                }
            } else {
                let lo = cx.saturating_sub(1);
                let hi = (cx + 1).min(nx - 1);
                self.scan(pos, xi + shift, base + lo, base + hi, &mut f);
            }
        }
    }

    #[inline(always)]
    fn scan<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        pos: &[Vector<D>],
        xi: Vector<D>,
        first_cell: usize,
        last_cell: usize,
        f: &mut F,
    ) {
        let a = self.cell_start[first_cell] as usize;
        let b = self.cell_start[last_cell + 1] as usize;
        for (j, &xj) in pos.iter().enumerate().take(b).skip(a) {
            let rij = xi - xj;
            let r2 = rij.norm2();
            if r2 < self.radius2 {
                f(j, rij, r2);
            }
        }
    }
}

/// The all-pairs O(N^2) search: for each particle, the sorted indices of every particle
/// (itself included) closer than `radius`, by nearest image. The oracle for [`CellGrid`].
pub fn all_pairs<const D: usize>(
    pos: &[Vector<D>],
    domain: &Domain<D>,
    radius: f64,
) -> Vec<Vec<usize>> {
    let r2 = radius * radius;
    (0..pos.len())
        .map(|i| {
            (0..pos.len())
                .filter(|&j| domain.delta(pos[i], pos[j]).norm2() < r2)
                .collect()
        })
        .collect()
}
