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
use super::particles::{Kind, Particles, PermuteSpare};
use super::real::Real;
use super::vector::Vector;
use rayon::prelude::*;

/// Counting-sorted cell grid over a [`Domain`].
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize, R: Real = f64> {
    lo: Vector<D>,
    inv_cell: [f64; D],
    dims: [usize; D],
    stride: [usize; D],
    periodic: [bool; D],
    period: Vector<D, R>,
    radius2: R,
    /// `cell_start[c]..cell_start[c + 1]` are the particles of cell `c`.
    cell_start: Vec<u32>,
    /// Cell of each (sorted) particle.
    keys: Vec<u32>,
    scratch_keys: Vec<u32>,
    perm: Vec<u32>,
    next: Vec<u32>,
    /// The spare buffers of the permutation.
    spare: PermuteSpare<D, R>,
}

impl<const D: usize, R: Real> CellGrid<D, R> {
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
            period: size.cast(),
            radius2: R::of(radius * radius),
            cell_start: vec![0; n + 1],
            keys: Vec::new(),
            scratch_keys: Vec::new(),
            perm: Vec::new(),
            next: Vec::new(),
            spare: PermuteSpare::default(),
        }
    }

    #[inline]
    fn cell_coord(&self, x: Vector<D, R>, k: usize) -> usize {
        let c = ((x[k].f64() - self.lo[k]) * self.inv_cell[k]).floor();
        if c <= 0.0 {
            0
        } else {
            (c as usize).min(self.dims[k] - 1)
        }
    }

    #[inline]
    fn key_of(&self, x: Vector<D, R>) -> u32 {
        (0..D)
            .map(|k| self.cell_coord(x, k) * self.stride[k])
            .sum::<usize>() as u32
    }

    /// Sorts `particles` by cell (a stable counting sort) and rebuilds the cell ranges.
    /// Particles outside a non-periodic domain are kept in the nearest edge cell.
    pub fn sort(&mut self, particles: &mut Particles<D, R>) {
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
        particles.permute(&self.perm, &mut self.spare);
    }

    /// [`CellGrid::sort`] with `vectors` lent as the spare of the vector fields (a buffer the
    /// caller is about to overwrite): it comes back holding another allocation of at least
    /// the particle count, its contents unspecified.
    pub fn sort_lending(
        &mut self,
        particles: &mut Particles<D, R>,
        vectors: &mut Vec<Vector<D, R>>,
    ) {
        std::mem::swap(&mut self.spare.vectors, vectors);
        self.sort(particles);
        std::mem::swap(&mut self.spare.vectors, vectors);
    }

    /// Bytes the grid holds (lengths, as [`Particles::heap_bytes`]: cell ranges, keys,
    /// permutation, the sort's spares).
    pub fn heap_bytes(&self) -> usize {
        4 * (self.cell_start.len()
            + self.keys.len()
            + self.scratch_keys.len()
            + self.perm.len()
            + self.next.len())
            + self.spare.heap_bytes()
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
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D, R>, R)>(
        &self,
        pos: &[Vector<D, R>],
        i: usize,
        mut f: F,
    ) {
        self.for_each_around(pos, pos[i], self.keys[i] as usize, &mut |j, rij, r2, _| {
            f(j, rij, r2)
        });
    }

    /// Calls `f(j, x - x_j, |x - x_j|^2)` for every particle `j` within the radius of the point
    /// `x`, which may lie outside the domain (a mirror image): its cell is the nearest one.
    pub fn for_each_near_point<F: FnMut(usize, Vector<D, R>, R)>(
        &self,
        pos: &[Vector<D, R>],
        x: Vector<D, R>,
        mut f: F,
    ) {
        self.for_each_around(pos, x, self.key_of(x) as usize, &mut |j, rij, r2, _| {
            f(j, rij, r2)
        });
    }

    /// The periodic image shift of image code `code` (see [`CellGrid::for_each_around`]):
    /// per axis `k`, digit `(code / 3^k) % 3` is 0 (none), 1 (`+L_k`) or 2 (`-L_k`).
    fn image_shift(&self, code: usize) -> Vector<D, R> {
        let mut shift = Vector::<D, R>::ZERO;
        let mut t = code;
        for k in 0..D {
            match t % 3 {
                1 => shift[k] = self.period[k],
                2 => shift[k] = -self.period[k],
                _ => {}
            }
            t /= 3;
        }
        shift
    }

    /// Calls `f(j, r_ij, r_ij^2, code)` for every particle within the radius of `xi` in the
    /// 3^D cells around cell `key`; `code` names the periodic image of `xi` the difference was
    /// taken from (see [`CellGrid::image_shift`]).
    #[inline(always)]
    fn for_each_around<F: FnMut(usize, Vector<D, R>, R, usize)>(
        &self,
        pos: &[Vector<D, R>],
        xi: Vector<D, R>,
        key: usize,
        f: &mut F,
    ) {
        let c: [usize; D] = std::array::from_fn(|k| (key / self.stride[k]) % self.dims[k]);
        let outer = 3usize.pow(D as u32 - 1);
        'combos: for combo in 0..outer {
            let mut t = combo;
            let mut base = 0usize;
            let mut shift = Vector::<D, R>::ZERO;
            let mut code = 0usize;
            let mut digit = 3usize;
            for k in 1..D {
                let mut ck = c[k] as isize + (t % 3) as isize - 1;
                t /= 3;
                if ck < 0 {
                    if !self.periodic[k] {
                        continue 'combos;
                    }
                    ck += self.dims[k] as isize;
                    shift[k] = self.period[k];
                    code += digit;
                } else if ck >= self.dims[k] as isize {
                    if !self.periodic[k] {
                        continue 'combos;
                    }
                    ck -= self.dims[k] as isize;
                    shift[k] = -self.period[k];
                    code += 2 * digit;
                }
                base += ck as usize * self.stride[k];
                digit *= 3;
            }
            let nx = self.dims[0];
            let cx = c[0];
            if self.periodic[0] {
                let l = self.period[0];
                let (mid_lo, mid_hi) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
                self.scan(pos, xi + shift, base + mid_lo, base + mid_hi, code, f);
                if cx == 0 {
                    let s = shift + Vector::axis(0, l);
                    self.scan(pos, xi + s, base + nx - 1, base + nx - 1, code + 1, f);
                } else if cx == nx - 1 {
                    let s = shift + Vector::axis(0, -l);
                    self.scan(pos, xi + s, base, base, code + 2, f);
                }
            } else {
                let lo = cx.saturating_sub(1);
                let hi = (cx + 1).min(nx - 1);
                self.scan(pos, xi + shift, base + lo, base + hi, code, f);
            }
        }
    }

    #[inline(always)]
    fn scan<F: FnMut(usize, Vector<D, R>, R, usize)>(
        &self,
        pos: &[Vector<D, R>],
        xi: Vector<D, R>,
        first_cell: usize,
        last_cell: usize,
        code: usize,
        f: &mut F,
    ) {
        let a = self.cell_start[first_cell] as usize;
        let b = self.cell_start[last_cell + 1] as usize;
        for (j, &xj) in pos.iter().enumerate().take(b).skip(a) {
            let rij = xi - xj;
            let r2 = rij.norm2();
            if r2 < self.radius2 {
                f(j, rij, r2, code);
            }
        }
    }
}

/// Verlet neighbour lists (Verlet 1967): for every particle, the particles that were within
/// the interaction radius plus a skin when the lists were built, in the order the cell grid
/// found them. While no particle has moved more than half the skin since, every pair within
/// the radius is in the lists, so the evaluations of several steps (and every pass of one)
/// reuse them: the cell grid is sorted and scanned only when the lists are rebuilt. With a
/// skin of zero they are rebuilt at every evaluation and give the cell grid's neighbours in
/// its order, bit for bit.
///
/// Storage is 16-bit words. A particle's list is a sequence of segments: a header of three
/// words (the first neighbour's index `j0` packed with the periodic image its differences are
/// taken from, low half then high half; then the segment's entry count) followed by one word
/// per entry, the offset `j - j0`. The grid finds candidates in increasing index within each
/// image, and the 3^(D-1) rows of cells around a particle are a few thousand particles
/// apart, so a segment usually holds a whole image's neighbours: a 2-D list is one segment,
/// a 3-D one (two planes of cells farther apart than 2^16 particles at 1e6) about three. A
/// new segment starts when the image changes, the index falls back, the offset would pass
/// 65,535 or the count would, so any particle count up to 2^27 is stored exactly. In 3-D at
/// 1e6 particles an entry costs 2 bytes (and 6 per segment) against 4 for a 32-bit index.
/// The words of each block of 1,024 consecutive particles are one buffer, which one worker
/// fills in a single scan of the grid.
///
/// Each difference `r_ij = (x_i + shift) - x_j` is computed exactly as the grid computes it;
/// a difference longer than half a period (one of the two was wrapped across a periodic side
/// since the build) is brought back to the nearest image. The lists index the particles in
/// the order of their build: only [`NeighbourList::update`] may reorder them.
#[derive(Clone, Debug)]
pub struct NeighbourList<const D: usize, R: Real = f64> {
    radius2: R,
    rebuild2: R,
    /// Where particle `i`'s words begin in its block's words (they end where the next
    /// particle's begin, or at the end of the block).
    start: Vec<u32>,
    /// The words of each block of [`LIST_BLOCK`] consecutive particles.
    blocks: Vec<Vec<u16>>,
    /// Positions at the last build.
    built_at: Vec<Vector<D, R>>,
    shifts: Vec<Vector<D, R>>,
    periodic: [bool; D],
    any_periodic: bool,
    period: Vector<D, R>,
    /// Lists built so far.
    builds: u64,
}

/// Which candidates a wall particle's list holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallLists {
    /// Every particle within the radius plus the skin, as for fluid particles.
    All,
    /// Fluid particles only: for wall methods that read no wall-wall pair (Adami et al.
    /// 2012 sums over a wall's fluid neighbours; Lennard-Jones walls read no wall list).
    /// A wall list keeps its fluid candidates in the grid's order, so every sum over it is
    /// the sum over the full list with the wall terms left out, bit for bit.
    FluidOnly,
}

/// Bits of a segment's first index that hold the image code (3^3 = 27 images fit in 5 bits).
const CODE_BITS: u32 = 5;
const INDEX_MASK: u32 = (1 << (32 - CODE_BITS)) - 1;
/// Words of a segment header: the packed first index (two words) and the entry count.
const HEADER: usize = 3;
/// Particles whose lists one buffer of words holds (and one worker builds at a time).
const LIST_BLOCK: usize = 1024;

impl<const D: usize, R: Real> NeighbourList<D, R> {
    /// Lists for interactions up to `radius` with a skin of `skin` (m); the grid must have
    /// been made for `radius + skin`.
    pub fn new(grid: &CellGrid<D, R>, radius: f64, skin: f64) -> Self {
        NeighbourList {
            radius2: R::of(radius * radius),
            rebuild2: R::of(0.25 * skin * skin),
            start: Vec::new(),
            blocks: Vec::new(),
            built_at: Vec::new(),
            shifts: (0..3usize.pow(D as u32))
                .map(|c| grid.image_shift(c))
                .collect(),
            periodic: grid.periodic,
            any_periodic: grid.periodic.iter().any(|&p| p),
            period: grid.period,
            builds: 0,
        }
    }

    /// True when some particle has moved more than half the skin since the last build (or
    /// the lists were never built, or the particle count changed).
    pub fn stale(&self, pos: &[Vector<D, R>]) -> bool {
        if self.built_at.len() != pos.len() || self.builds == 0 {
            return true;
        }
        let limit = self.rebuild2;
        pos.par_iter()
            .zip(&self.built_at)
            .with_min_len(super::MIN_CHUNK)
            .any(|(&x, &x0)| self.nearest(x - x0).norm2() > limit)
    }

    /// The nearest image of a difference along the periodic axes: a component longer than
    /// half its period loses the nearest whole number of periods (two when both particles
    /// of a pair were wrapped across opposite sides since the build).
    #[inline]
    fn nearest(&self, mut d: Vector<D, R>) -> Vector<D, R> {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.period[k];
                if d[k].abs() > R::of(0.5) * l {
                    let n = (d[k] / l).round();
                    d[k] -= l * n;
                }
            }
        }
        d
    }

    /// Rebuilds the lists when they are stale: sorts the particles by cell and records, for
    /// each, the particles within the radius plus the skin (for a wall particle, only the
    /// fluid ones when `walls` is [`WallLists::FluidOnly`]). Returns true when it rebuilt.
    /// The lists are encoded in one scan of the grid, each block of [`LIST_BLOCK`] particles
    /// into its own buffer of words; a buffer that grows is left 1/64 over what the build
    /// needs, so that small growths reuse it (a warm step allocates nothing).
    pub fn update(
        &mut self,
        grid: &mut CellGrid<D, R>,
        particles: &mut Particles<D, R>,
        walls: WallLists,
    ) -> bool {
        if !self.stale(&particles.pos) {
            return false;
        }
        // The positions of the last build are overwritten below: their buffer is the sort's
        // spare.
        grid.sort_lending(particles, &mut self.built_at);
        let pos = &particles.pos[..];
        let kind = (walls == WallLists::FluidOnly).then_some(&particles.kind[..]);
        let n = pos.len();
        assert!(
            n <= INDEX_MASK as usize,
            "too many particles for the neighbour lists"
        );
        // One pass: each block's lists are encoded into its own buffer as the grid finds them.
        let blocks = n.div_ceil(LIST_BLOCK);
        if self.blocks.len() < blocks {
            self.blocks.resize_with(blocks, Vec::new);
        }
        self.start.clear();
        self.start.resize(n, 0);
        self.start
            .par_chunks_mut(LIST_BLOCK)
            .zip(self.blocks.par_iter_mut())
            .enumerate()
            .for_each(|(b, (start, words))| {
                let capacity = words.capacity();
                words.clear();
                for (s, i) in start.iter_mut().zip(b * LIST_BLOCK..) {
                    let base = words.len();
                    *s = base as u32;
                    encode(grid, pos, kind, i, |k, w| {
                        if base + k >= words.len() {
                            words.resize(base + k + 1, 0);
                        }
                        words[base + k] = w;
                    });
                }
                if words.capacity() != capacity {
                    // Grown: keep 1/64 over what this build needs, so small growths reuse it.
                    let len = words.len();
                    words.shrink_to(len + len / 64);
                }
            });
        self.built_at.clear();
        self.built_at.extend_from_slice(pos);
        self.builds += 1;
        true
    }

    /// Bytes the lists hold (lengths, as [`Particles::heap_bytes`]: list starts, words,
    /// positions of the last build).
    pub fn heap_bytes(&self) -> usize {
        4 * self.start.len()
            + 2 * self.blocks.iter().map(Vec::len).sum::<usize>()
            + std::mem::size_of_val(self.built_at.as_slice())
    }

    /// Particle `i`'s words.
    #[inline(always)]
    fn words(&self, i: usize) -> &[u16] {
        let block = &self.blocks[i / LIST_BLOCK];
        let a = self.start[i] as usize;
        let next = i + 1;
        let b = if next.is_multiple_of(LIST_BLOCK) || next == self.start.len() {
            block.len()
        } else {
            self.start[next] as usize
        };
        &block[a..b]
    }

    /// Calls `f(j, r_ij, r_ij^2)` for every particle `j` (including `i` itself) within the
    /// radius of particle `i`, `r_ij = x_i - x_j` the nearest-image difference, in the order
    /// of the lists. Valid after [`NeighbourList::update`] while no particle has moved more
    /// than half the skin.
    #[inline(always)]
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D, R>, R)>(
        &self,
        pos: &[Vector<D, R>],
        i: usize,
        mut f: F,
    ) {
        self.for_each_segment(pos[i], i, |xs, j0, offsets| {
            for &o in offsets {
                let j = j0 + o as usize;
                let mut rij = xs - pos[j];
                if self.any_periodic {
                    // `i` or `j` may have been wrapped across a periodic side since the build.
                    rij = self.nearest(rij);
                }
                let r2 = rij.norm2();
                if r2 < self.radius2 {
                    f(j, rij, r2);
                }
            }
            true
        });
    }

    /// Calls `f(x_i + shift, j0, offsets)` for each segment of particle `i`'s list, in order,
    /// while it returns true: the segment's neighbours are `j0 + offsets[..]`, their
    /// differences taken from `x_i` shifted to the segment's periodic image.
    #[inline(always)]
    fn for_each_segment<F: FnMut(Vector<D, R>, usize, &[u16]) -> bool>(
        &self,
        xi: Vector<D, R>,
        i: usize,
        mut f: F,
    ) {
        let words = self.words(i);
        let mut k = 0;
        while k < words.len() {
            let head = u32::from(words[k]) | u32::from(words[k + 1]) << 16;
            let count = words[k + 2] as usize;
            let j0 = (head & INDEX_MASK) as usize;
            let xs = xi + self.shifts[(head >> (32 - CODE_BITS)) as usize];
            k += HEADER;
            if !f(xs, j0, &words[k..k + count]) {
                return;
            }
            k += count;
        }
    }

    /// True when each list holds its neighbours in increasing index and the difference of a
    /// pair seen from its other side is exactly the negated one, `x_j - x_i = -(x_i - x_j)`:
    /// so without periodic axes (the grid scans the rows of cells around a particle in
    /// increasing index, and no image shift or nearest-image correction enters a difference).
    /// The condition of [`NeighbourList::for_each_neighbour_between`] and of the pair loops
    /// that visit each pair once.
    pub fn ascending_symmetric(&self) -> bool {
        !self.any_periodic
    }

    /// [`NeighbourList::for_each_neighbour`] restricted to the neighbours `j` in `lo..hi`:
    /// the others are passed over before their position is read. Only for lists that are
    /// [`NeighbourList::ascending_symmetric`] (it stops at the first `j >= hi`).
    #[inline(always)]
    pub fn for_each_neighbour_between<F: FnMut(usize, Vector<D, R>, R)>(
        &self,
        pos: &[Vector<D, R>],
        i: usize,
        lo: usize,
        hi: usize,
        mut f: F,
    ) {
        debug_assert!(!self.any_periodic);
        // The shift is zero without periodic axes; added as the full loop adds it.
        self.for_each_segment(pos[i], i, |xs, j0, offsets| {
            for &o in offsets {
                let j = j0 + o as usize;
                if j < lo {
                    continue;
                }
                if j >= hi {
                    return false;
                }
                let rij = xs - pos[j];
                let r2 = rij.norm2();
                if r2 < self.radius2 {
                    f(j, rij, r2);
                }
            }
            true
        });
    }
}

/// Encodes particle `i`'s list (the grid's candidates within its radius, in its order) as
/// segments, handing each word to `put(position, word)`; returns the number of words. With
/// `fluid_only` the kinds, a wall particle's list keeps only its fluid candidates.
#[inline(always)]
fn encode<const D: usize, R: Real>(
    grid: &CellGrid<D, R>,
    pos: &[Vector<D, R>],
    fluid_only: Option<&[Kind]>,
    i: usize,
    mut put: impl FnMut(usize, u16),
) -> usize {
    let skip_walls = fluid_only.filter(|kind| !kind[i].is_fluid());
    let max = u16::MAX as usize;
    let mut k = 0usize;
    // The open segment: its header's position, first index, image code and entry count.
    let mut open: Option<(usize, usize, usize, usize)> = None;
    let mut last = 0usize;
    grid.for_each_around(pos, pos[i], grid.keys[i] as usize, &mut |j, _, _, code| {
        if skip_walls.is_some_and(|kind| !kind[j].is_fluid()) {
            return;
        }
        let fits = matches!(open, Some((_, j0, c, count))
            if c == code && j > last && j - j0 <= max && count < max);
        if !fits {
            if let Some((h, _, _, count)) = open {
                put(h + 2, count as u16);
            }
            let head = j as u32 | (code as u32) << (32 - CODE_BITS);
            put(k, head as u16);
            put(k + 1, (head >> 16) as u16);
            open = Some((k, j, code, 0));
            k += HEADER;
        }
        if let Some((_, j0, _, count)) = open.as_mut() {
            put(k, (j - *j0) as u16);
            *count += 1;
        }
        k += 1;
        last = j;
    });
    if let Some((h, _, _, count)) = open {
        put(h + 2, count as u16);
    }
    k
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
