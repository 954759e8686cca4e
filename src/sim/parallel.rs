//! Deterministic parallel reductions over the particles.
//!
//! A reduction (a sum, a count, a maximum, the first failing particle) splits `0..n` into
//! consecutive ranges of [`CHUNK`] particles, reduces each range serially in index order and
//! combines the partial results pairwise, left before right, in a binary tree whose shape
//! depends on `n` alone. The floating-point result is therefore the same at any number of
//! threads; below one chunk it is the serial loop's.

use std::ops::Range;

/// Particles a leaf of a reduction covers, serially; results depend on it (the order of a
/// floating-point sum), not on the thread count.
pub(crate) const CHUNK: usize = 4096;

/// `leaf` over consecutive ranges of at most [`CHUNK`] indices of `range`, combined by
/// `combine(left, right)` in a tree fixed by the range's length; the halves run in parallel.
pub(crate) fn reduce<T, L, C>(range: Range<usize>, leaf: &L, combine: &C) -> T
where
    T: Send,
    L: Fn(Range<usize>) -> T + Sync,
    C: Fn(T, T) -> T + Sync,
{
    let chunks = range.len().div_ceil(CHUNK);
    if chunks <= 1 {
        return leaf(range);
    }
    let mid = range.start + chunks / 2 * CHUNK;
    let (a, b) = rayon::join(
        || reduce(range.start..mid, leaf, combine),
        || reduce(mid..range.end, leaf, combine),
    );
    combine(a, b)
}

/// The length of the blocks of consecutive particles a pair loop that visits each pair inside
/// a block once splits `n` particles into (the loops of [`crate::sim::evaluate`] and
/// [`crate::sim::forces::density::summation_pass`]): one block on one thread; else about four
/// blocks a thread, to balance the load, of at least 512 particles (a pair crossing a
/// boundary is computed from both sides). Those loops give the same sums for any length.
pub(crate) fn pair_block_len(n: usize) -> usize {
    match rayon::current_num_threads() {
        1 => n.max(1),
        threads => n.div_ceil(4 * threads).max(512),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sum_does_not_depend_on_the_thread_count() {
        let x: Vec<f64> = (0..50_000).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let sum = || {
            reduce(
                0..x.len(),
                &|r: Range<usize>| x[r].iter().sum::<f64>(),
                &|a, b| a + b,
            )
        };
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(sum)
        };
        assert_eq!(on(1).to_bits(), on(2).to_bits());
        let small = reduce(
            0..100,
            &|r: Range<usize>| x[r].iter().sum::<f64>(),
            &|a, b| a + b,
        );
        assert_eq!(small.to_bits(), x[..100].iter().sum::<f64>().to_bits());
    }
}
