//! One Curveball trade between two lines: the positions where exactly one of them has a one
//! (the disputed positions) are dealt again, so that the first line receives a uniformly random
//! subset of them of the size it held.
//!
//! # The deal
//!
//! Let `D` be the `d` disputed positions and `k` the number of them the first line holds. The
//! trade makes a first deal `S₀ ⊆ D` and then corrects its size:
//!
//! 1. *First deal.* Either a fair random bit on every disputed position (`random_word & D`,
//!    64 positions per random word), or none of `D`, or all of `D`; which of the three depends
//!    only on `(d, k)` ([`first_deal`]).
//! 2. *Correction.* With `c = |S₀|`: if `c > k`, a uniformly random `(c − k)`-subset of `S₀`
//!    leaves it; if `c < k`, a uniformly random `(k − c)`-subset of `D \ S₀` joins it. The
//!    subset is chosen by Floyd's algorithm over ranks with exact bounded draws
//!    ([`below`]), and the chosen ranks are deposited at the positions they name
//!    (`pdep`, [`deposit_bits`]) in one pass.
//!
//! The first line receives the corrected `S`, the second `D \ S`; the common ones stay.
//!
//! *Why `S` is uniform among the `k`-subsets of `D`.* Relabel the disputed positions by any
//! permutation `σ` of `D`. The first deal's law is invariant under `σ` (independent fair bits,
//! or a fixed empty or full set), and the correction chooses a uniform subset of a given size
//! of a set that `σ` maps to the corresponding set, so `σ(S)` has the law of `S`. A law on the
//! `k`-subsets of `D` that every permutation of `D` preserves gives every `k`-subset the same
//! probability. Hence each trade is the Curveball move exactly (Strona et al. 2014), whatever
//! the random bits cost: the chain, and so the mixing, is the one of the uniform deal.
//!
//! The cost is the correction: for the balanced start's lines `k` is within one of `d / 2`, and
//! `|c − k|` is about `0.4 √d`, so a trade of two rows of 262,144 columns takes 4,096 random
//! words and about 150 bounded draws rather than one bounded draw per position dealt.

use rand::Rng;

use super::lockstep::FairWords;
use super::random::below;
use crate::kernel::Kernel;
use crate::rng::{stream, Purpose, StreamRng};
use crate::simd::{deposit_bits, DrawingJob, MAX_WIDTH};

/// The working memory of one thread's trades, reused from trade to trade.
#[derive(Default)]
pub(super) struct Scratch {
    /// The ranks Floyd's algorithm chose, as bits (rank `r` at bit `r % 64` of word `r / 64`);
    /// all zero between trades.
    chosen: Vec<u64>,
    /// A group's trades: the ones the first line holds and the disputed positions of each.
    disputes: Vec<(usize, usize)>,
    /// Whether each trade of the group deals fair bits first.
    fair: Vec<bool>,
    /// The group's fair words, word `w` of trade `k` at `w * MAX_WIDTH + k`.
    words: Vec<u64>,
    /// Each trade's stream, past its fair words.
    streams: Vec<StreamRng>,
}

impl Scratch {
    /// The bytes a thread's scratch holds for lines of `line_bits` positions traded in groups
    /// of at most [`MAX_WIDTH`].
    pub(super) fn bytes_for(line_bits: u128) -> u128 {
        let (line_words, width) = (line_bits.div_ceil(64), MAX_WIDTH as u128);
        line_words * 8 + width * (16 + 1 + 32) + line_words * width * 8
    }
}

/// How a trade's first deal is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FirstDeal {
    /// A fair random bit on every disputed position.
    FairBits,
    /// Every disputed position to the second line.
    None,
    /// Every disputed position to the first line.
    All,
}

/// The first deal for `disputed` positions of which the first line takes `k`: fair bits
/// unless the split is so uneven that correcting an empty or full deal draws fewer ranks than
/// correcting fair bits would (about `|d/2 − k| + 0.4 √d`).
fn first_deal(disputed: usize, k: usize) -> FirstDeal {
    let smaller = k.min(disputed - k);
    // 4 · smaller ≤ d means the smaller share is at most d/4, at most the |d/2 − k| that fair
    // bits would have to correct on top of their own spread.
    if 4 * smaller > disputed {
        FirstDeal::FairBits
    } else if k == smaller {
        FirstDeal::None
    } else {
        FirstDeal::All
    }
}

/// Whether a trade of `disputed` positions, `k` of them the first line's, changes anything:
/// not when one line owns every disputed position (every deal reproduces the lines).
fn deals(k: usize, disputed: usize) -> bool {
    k != 0 && k != disputed
}

/// One Curveball trade between lines `a` and `b` (of equal length) with the draws of `rng`:
/// the common ones stay, and the disputed positions are dealt again uniformly in the old
/// counts (see the module notes for why the deal is uniform).
///
/// `rng` gives first the fair words, one per word of the lines when the first deal is fair
/// bits (none otherwise), then the bounded draws of the correction.
#[inline(always)]
pub(super) fn trade(a: &mut [u64], b: &mut [u64], rng: &mut StreamRng, scratch: &mut Scratch) {
    let (k, disputed) = dispute(a, b);
    if !deals(k, disputed) {
        return;
    }
    // The generator in a local: the hot loop keeps its state in registers.
    let mut local = rng.clone();
    let dealt = deal_first(a, b, first_deal(disputed, k), |_| local.next_u64());
    correct(a, b, k, disputed, dealt, &mut local, &mut scratch.chosen);
    *rng = local;
}

/// Trade the adjacent lines of `group` (lines of `w` words; at most `kernel.width()` pairs and
/// perhaps a last unpaired line, which stays), pair `k` with stream `first + k` of
/// `round_key`: the lines [`trade`] gives with those streams, with the fair words of all pairs
/// drawn in lockstep on `kernel`.
#[inline(always)]
pub(super) fn trade_group(
    group: &mut [u64],
    w: usize,
    first: usize,
    round_key: u64,
    kernel: Kernel,
    scratch: &mut Scratch,
) {
    let pairs = group.len() / (2 * w);
    if pairs == 0 {
        return;
    }
    scratch.disputes.clear();
    scratch.fair.clear();
    for pair in group.chunks_exact(2 * w) {
        let (a, b) = pair.split_at(w);
        let (k, disputed) = dispute(a, b);
        scratch.disputes.push((k, disputed));
        let fair = deals(k, disputed) && first_deal(disputed, k) == FirstDeal::FairBits;
        scratch.fair.push(fair);
    }
    scratch.words.resize(w * MAX_WIDTH, 0);
    if scratch.streams.len() != pairs {
        // Placeholders, overwritten by the job.
        scratch.streams.resize(pairs, stream(0, Purpose::Init, 0));
    }
    let job = FairWords {
        key: round_key,
        first: first as u64,
        words: w,
        fair: &scratch.fair,
        out: &mut scratch.words,
        streams: &mut scratch.streams,
    };
    match kernel {
        Kernel::Scalar => job.run::<u64>(),
        Kernel::Avx2(avx2) => avx2.run_drawing(job),
        Kernel::Avx512(avx512) => avx512.run_drawing(job),
    }
    for (i, pair) in group.chunks_exact_mut(2 * w).enumerate() {
        let (k, disputed) = scratch.disputes[i];
        if !deals(k, disputed) {
            continue;
        }
        let (a, b) = pair.split_at_mut(w);
        let words = &scratch.words;
        let dealt = deal_first(a, b, first_deal(disputed, k), |word| {
            words[word * MAX_WIDTH + i]
        });
        // The stream in a local, as in `trade`: the correction's draws keep its state in
        // registers (the stream is not needed after the trade).
        let mut rng = scratch.streams[i].clone();
        correct(a, b, k, disputed, dealt, &mut rng, &mut scratch.chosen);
    }
}

/// The correction of a first deal that gave `dealt` of the `disputed` positions to `a`, which
/// must end with `k`: the excess, or the shortfall, moves at random positions.
#[inline(always)]
fn correct(
    a: &mut [u64],
    b: &mut [u64],
    k: usize,
    disputed: usize,
    dealt: usize,
    rng: &mut StreamRng,
    chosen: &mut Vec<u64>,
) {
    if dealt > k {
        move_random(a, b, dealt, dealt - k, rng, chosen);
    } else if dealt < k {
        move_random(b, a, disputed - dealt, k - dealt, rng, chosen);
    }
}

/// Ones only `a` has, and the positions where exactly one of `a`, `b` has a one.
#[inline(always)]
fn dispute(a: &[u64], b: &[u64]) -> (usize, usize) {
    a.iter().zip(b).fold((0, 0), |(only_a, disputed), (x, y)| {
        (
            only_a + (x & !y).count_ones() as usize,
            disputed + (x ^ y).count_ones() as usize,
        )
    })
}

/// Deal the disputed positions of `a` and `b` as `how` says, fair bits from `fair_word(w)`
/// for word `w` (called once per word, in order, for fair bits only); the number dealt to `a`.
#[inline(always)]
fn deal_first(
    a: &mut [u64],
    b: &mut [u64],
    how: FirstDeal,
    mut fair_word: impl FnMut(usize) -> u64,
) -> usize {
    let mut dealt = 0;
    for (w, (x, y)) in a.iter_mut().zip(b.iter_mut()).enumerate() {
        let (disputed, common) = (*x ^ *y, *x & *y);
        let to_a = match how {
            FirstDeal::FairBits => fair_word(w) & disputed,
            FirstDeal::None => 0,
            FirstDeal::All => disputed,
        };
        dealt += to_a.count_ones() as usize;
        (*x, *y) = (common | to_a, common | (disputed ^ to_a));
    }
    dealt
}

/// Move a uniformly random `count`-subset of the `held` positions that `from` holds and `to`
/// does not over to `to` (`0 < count <= held`).
#[inline(always)]
fn move_random(
    from: &mut [u64],
    to: &mut [u64],
    held: usize,
    count: usize,
    rng: &mut StreamRng,
    chosen: &mut Vec<u64>,
) {
    if held <= 64 {
        // One word of ranks: chosen in a register, no scratch to clear.
        let mut ranks = [0u64];
        choose_ranks(held, count, rng, &mut ranks);
        deposit_ranks(from, to, &ranks);
        return;
    }
    let words = held.div_ceil(64);
    if chosen.len() < words {
        chosen.resize(words, 0);
    }
    choose_ranks(held, count, rng, &mut chosen[..words]);
    deposit_ranks(from, to, &chosen[..words]);
    chosen[..words].fill(0);
}

/// Move the positions that `from` holds and `to` does not whose ranks (in increasing order of
/// position) are set in `ranks` over to `to`.
#[inline(always)]
fn deposit_ranks(from: &mut [u64], to: &mut [u64], ranks: &[u64]) {
    let mut rank = 0;
    for (x, y) in from.iter_mut().zip(to.iter_mut()) {
        let own = *x & !*y;
        if own == 0 {
            continue;
        }
        let ranks_here = bits_at(ranks, rank);
        rank += own.count_ones() as usize;
        if ranks_here != 0 {
            // The ranks beyond this word's share are masked off by the deposit itself.
            let moved = deposit_bits(ranks_here, own);
            *x ^= moved;
            *y ^= moved;
        }
    }
}

/// Floyd's algorithm: set `count` bits of `chosen` (all zero, at least `n` bits long) at a
/// uniformly random `count`-subset of `0..n`, with `count` exact bounded draws.
///
/// Step `j` (from `n - count` to `n - 1`) draws `t` uniform in `0..=j` and takes `t`, or `j`
/// itself when `t` is taken already; by induction on `j` the taken set is then a uniform
/// subset of `0..=j` of its size (Bentley & Floyd 1987).
#[inline(always)]
fn choose_ranks(n: usize, count: usize, rng: &mut StreamRng, chosen: &mut [u64]) {
    for j in n - count..n {
        let t = below(rng, j + 1);
        let pick = if chosen[t / 64] >> (t % 64) & 1 == 1 {
            j
        } else {
            t
        };
        chosen[pick / 64] |= 1 << (pick % 64);
    }
}

/// The 64 bits of `words` (a bit string, word 0 first) from bit `offset` on, zeros past the
/// end.
#[inline(always)]
fn bits_at(words: &[u64], offset: usize) -> u64 {
    let (word, shift) = (offset / 64, offset % 64);
    let low = words.get(word).map_or(0, |w| w >> shift);
    if shift == 0 {
        low
    } else {
        low | words.get(word + 1).map_or(0, |w| w << (64 - shift))
    }
}

#[cfg(test)]
#[path = "../../tests/chi_square/mod.rs"]
mod chi_square;

#[cfg(test)]
mod tests {
    use super::chi_square::chi_square_p;
    use super::*;
    use crate::rng::{mix64, stream, Purpose};

    /// Significance level of the uniformity tests: a uniform deal fails one in 10^4.
    const ALPHA: f64 = 1e-4;

    /// Two lines of three words whose `d` disputed positions are spread over all three words
    /// (so that ranks cross word boundaries), the first holding `k` of them, and a few common
    /// ones; and the disputed positions, lowest first.
    fn lines(d: usize, k: usize) -> ([u64; 3], [u64; 3], Vec<usize>) {
        let positions: Vec<usize> = (0..d).map(|i| (i * 181 + 5) % 192).collect();
        let (mut a, mut b) = ([0u64; 3], [0u64; 3]);
        for (i, &p) in positions.iter().enumerate() {
            let line = if i < k { &mut a } else { &mut b };
            line[p / 64] |= 1 << (p % 64);
        }
        for p in [0, 70, 191] {
            a[p / 64] |= 1 << (p % 64);
            b[p / 64] |= 1 << (p % 64);
        }
        let mut sorted = positions;
        sorted.sort_unstable();
        (a, b, sorted)
    }

    /// The subset of `positions` line `a` holds, as bits of the positions' ranks.
    fn subset(a: &[u64; 3], positions: &[usize]) -> u32 {
        positions
            .iter()
            .enumerate()
            .filter(|(_, &p)| a[p / 64] >> (p % 64) & 1 == 1)
            .fold(0, |s, (rank, _)| s | 1 << rank)
    }

    /// Chi-square p-value of `samples` deals by `deal` (each from a fresh stream) against the
    /// uniform law on the `k`-subsets of `d` positions.
    fn deal_uniformity(
        d: usize,
        k: usize,
        samples: usize,
        mut deal: impl FnMut(&mut [u64; 3], &mut [u64; 3], &mut StreamRng),
    ) -> f64 {
        let (a0, b0, positions) = lines(d, k);
        let mut counts = std::collections::HashMap::new();
        for i in 0..samples {
            let (mut a, mut b) = (a0, b0);
            deal(&mut a, &mut b, &mut stream(77, Purpose::Init, i as u64));
            assert_eq!(subset(&a, &positions).count_ones() as usize, k);
            *counts.entry(subset(&a, &positions)).or_insert(0usize) += 1;
        }
        let states = (0..k).fold(1usize, |c, i| c * (d - i) / (i + 1));
        let expected = samples as f64 / states as f64;
        let seen: f64 = counts
            .values()
            .map(|&n| (n as f64 - expected).powi(2) / expected)
            .sum();
        // Subsets never dealt count (0 - expected)^2 / expected each.
        let statistic = seen + (states - counts.len()) as f64 * expected;
        let p = chi_square_p(statistic, states - 1);
        eprintln!("d = {d}, k = {k}: {states} subsets, chi2 = {statistic:.1}, p = {p:.3}");
        p
    }

    #[test]
    fn the_deal_is_uniform_over_the_subsets_of_its_size() {
        // k near d/2 takes fair bits and a correction either way; 2 of 12 an empty first
        // deal; 10 of 12 a full one; 1 of 3 is the smallest uneven case.
        let mut scratch = Scratch::default();
        for (d, k) in [(12, 6), (13, 6), (12, 5), (12, 2), (12, 10), (3, 1), (9, 4)] {
            let states = (0..k).fold(1usize, |c, i| c * (d - i) / (i + 1));
            let p = deal_uniformity(d, k, states * 2000, |a, b, rng| {
                trade(a, b, rng, &mut scratch);
            });
            assert!(p > ALPHA, "d = {d}, k = {k}: p = {p}");
        }
    }

    #[test]
    fn the_uniformity_test_sees_a_biased_correction() {
        // Fair bits corrected by always moving the lowest positions: every position is still
        // dealt, but the law is not uniform, and the test must say so.
        let p = deal_uniformity(12, 6, 924 * 200, |a, b, rng| {
            let (k, _) = dispute(a, b);
            let dealt = deal_first(a, b, FirstDeal::FairBits, |_| rng.next_u64());
            let (from, to, count) = if dealt > k {
                (&mut *a, &mut *b, dealt - k)
            } else {
                (&mut *b, &mut *a, k - dealt)
            };
            for _ in 0..count {
                let word = from.iter().zip(to.iter()).position(|(x, y)| x & !y != 0);
                let w = word.expect("enough positions to move");
                let lowest = from[w] & !to[w] & (from[w] & !to[w]).wrapping_neg();
                from[w] ^= lowest;
                to[w] ^= lowest;
            }
        });
        assert!(p < ALPHA, "p = {p}");
    }

    #[test]
    fn trade_keeps_counts_and_common_ones() {
        let mut rng = stream(3, Purpose::Init, 0);
        let mut scratch = Scratch::default();
        let (a0, b0) = ([0b1011_0110u64, 0xF0F0], [0b0110_1101u64, 0x0FF0]);
        let (mut a, mut b) = (a0, b0);
        let mut outcomes = std::collections::HashSet::new();
        for _ in 0..200 {
            trade(&mut a, &mut b, &mut rng, &mut scratch);
            for k in 0..2 {
                assert_eq!(a[k] & b[k], a0[k] & b0[k], "common ones stay");
                assert_eq!(a[k] | b[k], a0[k] | b0[k], "no column gains or loses");
            }
            let ones = |w: &[u64; 2]| w[0].count_ones() + w[1].count_ones();
            assert_eq!((ones(&a), ones(&b)), (ones(&a0), ones(&b0)));
            assert!(scratch.chosen.iter().all(|&w| w == 0), "scratch left clean");
            outcomes.insert(a);
        }
        assert!(outcomes.len() > 50, "trades explore the deals");
    }

    #[test]
    fn the_first_deal_is_fair_bits_unless_the_split_is_uneven() {
        assert_eq!(first_deal(100, 50), FirstDeal::FairBits);
        assert_eq!(first_deal(100, 26), FirstDeal::FairBits);
        assert_eq!(first_deal(100, 25), FirstDeal::None);
        assert_eq!(first_deal(100, 75), FirstDeal::All);
        assert_eq!(first_deal(100, 74), FirstDeal::FairBits);
        assert_eq!(first_deal(3, 1), FirstDeal::FairBits);
        assert_eq!(first_deal(4, 1), FirstDeal::None);
    }

    #[test]
    fn floyd_chooses_distinct_ranks_in_range() {
        let mut rng = stream(8, Purpose::Init, 1);
        for (n, count) in [(1usize, 1usize), (64, 64), (65, 3), (1000, 999), (200, 7)] {
            let mut chosen = vec![0u64; n.div_ceil(64)];
            choose_ranks(n, count, &mut rng, &mut chosen);
            let total: u32 = chosen.iter().map(|w| w.count_ones()).sum();
            assert_eq!(total as usize, count, "n = {n}");
            let past_end = (n..chosen.len() * 64).any(|r| chosen[r / 64] >> (r % 64) & 1 == 1);
            assert!(!past_end, "n = {n}: a rank at or past n");
        }
    }

    #[test]
    fn ranks_are_read_back_bit_for_bit() {
        let words = [mix64(1), mix64(2), mix64(3)];
        for offset in [0, 1, 63, 64, 65, 100, 128, 150, 191] {
            let want = (0..64).fold(0u64, |w, k| {
                let p = offset + k;
                let bit = p < 192 && words[p / 64] >> (p % 64) & 1 == 1;
                w | u64::from(bit) << k
            });
            assert_eq!(bits_at(&words, offset), want, "offset {offset}");
        }
        for k in 0..1000u64 {
            let (value, mask) = (mix64(k), mix64(k + 5000) & mix64(k + 9000));
            // The t-th set bit of the mask (lowest first) takes bit t of the value.
            let reference = (0..64)
                .filter(|&p| mask >> p & 1 == 1)
                .enumerate()
                .fold(0u64, |w, (t, p)| w | (value >> t & 1) << p);
            assert_eq!(crate::simd::deposit_bits_portable(value, mask), reference);
            assert_eq!(deposit_bits(value, mask), reference);
        }
    }
}
