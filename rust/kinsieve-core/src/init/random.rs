//! Random integers drawn from the raw 64-bit output of the init stream by explicit code
//! (Lemire's multiply-and-reject, Fisher–Yates), not through `rand`'s distribution helpers, so
//! that a seed keeps giving the same lattice across `rand` releases.

use rand::Rng;

use crate::rng::StreamRng;

/// A uniform integer in `0..n` (`n >= 1`), exact: Lemire's multiply-and-reject method, which
/// needs a division only in the rare draws that land near a rejection.
pub(crate) fn below(rng: &mut StreamRng, n: usize) -> usize {
    let n = n as u64;
    let mut wide = u128::from(rng.next_u64()) * u128::from(n);
    if (wide as u64) < n {
        // Low halves below `2^64 mod n` (< n) are the few that would bias the result.
        let threshold = n.wrapping_neg() % n;
        while (wide as u64) < threshold {
            wide = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (wide >> 64) as usize
}

/// Fisher–Yates shuffle with [`below`].
pub(crate) fn shuffle<T>(items: &mut [T], rng: &mut StreamRng) {
    fisher_yates(items.len(), rng, |i, j| items.swap(i, j));
}

/// The swaps of a Fisher–Yates shuffle of `n` items: `swap(i, below(rng, i + 1))` for `i`
/// from `n - 1` down to 1, in that order.
///
/// The draws are made a batch at a time before the batch's swaps: the same numbers in the
/// same order, but the swaps' scattered memory accesses no longer wait behind the generator,
/// so many of them are in flight at once.
pub(super) fn fisher_yates(n: usize, rng: &mut StreamRng, mut swap: impl FnMut(usize, usize)) {
    const BATCH: usize = 64;
    let mut partners = [0usize; BATCH];
    // Items above `top` are settled.
    let mut top = n;
    while top > 1 {
        let count = (top - 1).min(BATCH);
        for (k, partner) in partners[..count].iter_mut().enumerate() {
            *partner = below(rng, top - k);
        }
        for (k, &partner) in partners[..count].iter().enumerate() {
            swap(top - 1 - k, partner);
        }
        top -= count;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Purpose};

    #[test]
    fn batched_fisher_yates_is_the_plain_shuffle() {
        // The plain loop the batches must reproduce, draw for draw.
        fn plain(items: &mut [u32], rng: &mut StreamRng) {
            for i in (1..items.len()).rev() {
                items.swap(i, below(rng, i + 1));
            }
        }
        for n in [0, 1, 2, 63, 64, 65, 66, 129, 1000] {
            let (mut a, mut b): (Vec<u32>, Vec<u32>) = ((0..n).collect(), (0..n).collect());
            let (mut ra, mut rb) = (
                stream(5, Purpose::Init, n.into()),
                stream(5, Purpose::Init, n.into()),
            );
            shuffle(&mut a, &mut ra);
            plain(&mut b, &mut rb);
            assert_eq!(a, b, "n = {n}");
            assert_eq!(ra.next_u64(), rb.next_u64(), "n = {n}: same draws consumed");
        }
    }

    #[test]
    fn below_is_in_range_and_hits_every_value() {
        let mut rng = stream(1, Purpose::Init, 9);
        let mut seen = [0usize; 7];
        for _ in 0..7000 {
            seen[below(&mut rng, 7)] += 1;
        }
        assert!(seen.iter().all(|&s| (850..1150).contains(&s)), "{seen:?}");
        assert_eq!(below(&mut rng, 1), 0);
    }
}
