//! Initial particle distributions: lattice, jittered lattice, and uniform random (report
//! §2.6), drawn from a seeded, named random stream so that runs are reproducible.

use crate::sim::vector::Vector;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// How fluid particles are first placed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// A square lattice of spacing `dx`, the first row and column `dx/2` from the walls.
    Lattice {},
    /// The lattice with each coordinate moved by a uniform random amount in
    /// `[-amplitude dx, amplitude dx]`.
    Jittered {
        /// Jitter over spacing; default 0.1.
        #[serde(default = "default_amplitude")]
        amplitude: f64,
    },
    /// Uniform random `x` and `y` in the fluid region (kept half a spacing from its edges), as
    /// the report did; mass per particle is the region's mass over the particle count.
    Random {},
}

fn default_amplitude() -> f64 {
    0.1
}

impl Default for Distribution {
    fn default() -> Self {
        Distribution::Lattice {}
    }
}

/// A random stream named after its use, so adding a stream never shifts another:
/// the seed is combined with the FNV-1a hash of `name`.
pub fn named_rng(seed: u64, name: &str) -> Pcg64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    Pcg64::seed_from_u64(seed ^ hash)
}

/// Points filling the box `[lo, hi]` with spacing `dx` (lattice or jittered), or `n`
/// uniform random points when the distribution is random. `keep` filters points (e.g. below
/// a sloped bed).
pub fn fill_rect<const D: usize>(
    dist: &Distribution,
    lo: Vector<D>,
    hi: Vector<D>,
    dx: f64,
    n_random: usize,
    rng: &mut Pcg64,
    keep: &dyn Fn(Vector<D>) -> bool,
) -> Vec<Vector<D>> {
    let mut out = Vec::new();
    match dist {
        Distribution::Random {} => {
            while out.len() < n_random {
                let mut x = Vector::ZERO;
                for k in 0..D {
                    x[k] = rng.random_range(lo[k]..hi[k]);
                }
                if keep(x) {
                    out.push(x);
                }
            }
        }
        Distribution::Lattice {} | Distribution::Jittered { .. } => {
            let n = std::array::from_fn(|k| ((hi[k] - lo[k]) / dx).round() as usize);
            out = fill_lattice(dist, lo, n, [dx; D], rng);
            out.retain(|&x| keep(x));
        }
    }
    out
}

/// A lattice of `n[0] x n[1] (x n[2])` points at `lo + ((i + 1/2) s[0], (j + 1/2) s[1], ...)`,
/// `x` fastest, each coordinate then moved by a uniform random amount up to `amplitude` times
/// the smallest spacing when jittered: it fills `[lo, lo + n s]` exactly.
pub fn fill_lattice<const D: usize>(
    dist: &Distribution,
    lo: Vector<D>,
    n: [usize; D],
    s: [f64; D],
    rng: &mut Pcg64,
) -> Vec<Vector<D>> {
    let amp = match dist {
        Distribution::Jittered { amplitude } => {
            *amplitude * s.iter().copied().fold(f64::INFINITY, f64::min)
        }
        _ => 0.0,
    };
    let total: usize = n.iter().product();
    let mut out = Vec::with_capacity(total);
    for index in 0..total {
        let mut rest = index;
        let mut x = Vector::ZERO;
        for k in 0..D {
            x[k] = lo[k] + ((rest % n[k]) as f64 + 0.5) * s[k];
            rest /= n[k];
        }
        if amp > 0.0 {
            for k in 0..D {
                x[k] += rng.random_range(-amp..=amp);
            }
        }
        out.push(x);
    }
    out
}
