//! One half-step of a column word, or of a lockstep group of them, over the bonds of one parity:
//! the generic loop every kernel runs, the decisions each kernel plugs into it, and the state
//! and tallies a half-step updates besides the rows.

use super::rule::{ActiveBond, Binary, Decisions, RuleBond, SwapRule};
use crate::bernoulli::Threshold;
use crate::rng::{LaneStreams, StreamRng};
use crate::simd::Lanes;

/// One half-step of one column word over `bonds` (all of one parity) under the binary rule.
///
/// `decide(bond, candidates)` returns the lanes that swap (a subset of `candidates`);
/// `on_swap(bond, swapped)` sees every non-empty swap mask. Returns whether any lane was a
/// candidate, which is what decides whether the word can still change.
#[inline]
pub fn half_step(
    column: &mut [u64],
    bonds: &[ActiveBond],
    decide: impl FnMut(&ActiveBond, u64) -> u64,
    on_swap: impl FnMut(&ActiveBond, u64),
) -> bool {
    half_step_rule(&Binary, column, bonds, &mut Closures(decide, on_swap)) != 0
}

/// The decisions of [`half_step`]: its two closures.
struct Closures<D, S>(D, S);

impl<D, S> Decisions<ActiveBond, u64> for Closures<D, S>
where
    D: FnMut(&ActiveBond, u64) -> u64,
    S: FnMut(&ActiveBond, u64),
{
    #[inline(always)]
    fn decide(&mut self, bond: &ActiveBond, _: &Threshold, candidates: u64) -> u64 {
        (self.0)(bond, candidates)
    }
    #[inline(always)]
    fn swapped(&mut self, bond: &ActiveBond, swap: u64) {
        (self.1)(bond, swap)
    }
}

/// One half-step of `V::WIDTH` column words side by side (`rows` holds item `k` = plane
/// `k % planes` of row `k / planes` at `k · WIDTH`) over `bonds` (all of one parity) under
/// `rule`.
///
/// `decisions` draws the lanes of each ordered pair's candidates that swap and sees every
/// non-empty swap mask of a bond. Returns the lanes that had a candidate.
#[inline(always)]
pub fn half_step_rule<V: Lanes, R: SwapRule, D: Decisions<R::Bond, V>>(
    rule: &R,
    rows: &mut [u64],
    bonds: &[R::Bond],
    decisions: &mut D,
) -> V {
    let span = rule.planes() * V::WIDTH;
    let mut any_candidate = V::zero();
    for bond in bonds {
        let at = bond.row() * span;
        let window = &mut rows[at..at + 2 * span];
        let offers = rule.offer_pairs(bond, window, decisions);
        any_candidate = any_candidate.or(offers.candidates);
        if !offers.swap.is_zero() {
            if let Some(counts) = decisions.running_counts() {
                keep_counts(rule, bond.row(), window, offers.swap, counts);
            }
            rule.exchange(window, offers.swap);
            decisions.swapped(bond, offers.swap);
        }
    }
    any_candidate
}

/// Move the particles that exchanging `swap` across the bond above row `row` brings down
/// from row `row + 1`'s counts to row `row`'s, plane by plane (before the exchange).
#[inline(always)]
fn keep_counts<V: Lanes, R: SwapRule>(
    rule: &R,
    row: usize,
    window: &[u64],
    swap: V,
    counts: &mut [u64],
) {
    let planes = rule.planes();
    let height = counts.len() / planes;
    for plane in 0..planes {
        let gain = rule.lower_gain(window, swap, plane);
        let at = plane * height + row;
        counts[at] = counts[at].wrapping_add_signed(gain);
        counts[at + 1] = counts[at + 1].wrapping_add_signed(-gain);
    }
}

/// The scalar kernel's decisions: one word's stream, and the flux row of the current step.
pub(super) struct WordDecisions<'a> {
    pub(super) rng: &'a mut StreamRng,
    pub(super) flux: &'a mut [u64],
}

impl<B: RuleBond> Decisions<B, u64> for WordDecisions<'_> {
    #[inline(always)]
    fn decide(&mut self, _: &B, threshold: &Threshold, candidates: u64) -> u64 {
        threshold.mask(candidates, self.rng)
    }
    #[inline(always)]
    fn swapped(&mut self, bond: &B, swap: u64) {
        tally_swaps(self.flux, bond, swap);
    }
}

/// The lockstep kernels' decisions: every word's stream in its lane, the flux row of the
/// current step (swaps of all the words added up), and, in a chunk that records profiles, the
/// group's row counts, kept up to date through the swaps.
pub(super) struct LaneDecisions<'a, V: Lanes> {
    pub(super) streams: &'a mut LaneStreams<V>,
    pub(super) flux: &'a mut [u64],
    pub(super) counts: Option<&'a mut [u64]>,
}

impl<B: RuleBond, V: Lanes> Decisions<B, V> for LaneDecisions<'_, V> {
    #[inline(always)]
    fn decide(&mut self, _: &B, threshold: &Threshold, candidates: V) -> V {
        threshold.mask_lanes(candidates, self.streams)
    }
    #[inline(always)]
    fn swapped(&mut self, bond: &B, swap: V) {
        tally_swaps(self.flux, bond, swap);
    }
    #[inline(always)]
    fn running_counts(&mut self) -> Option<&mut [u64]> {
        self.counts.as_deref_mut()
    }
}

/// Add the swaps of every lane across `bond` to its slot of `flux`, if it is watched.
#[inline(always)]
fn tally_swaps<B: RuleBond, V: Lanes>(flux: &mut [u64], bond: &B, swap: V) {
    if let Some(slot) = bond.watch_slot() {
        flux[slot] += swap.count_ones();
    }
}

/// Per column word: its random stream, how many half-steps in a row it had no candidate, and
/// the step count at which that made it frozen.
#[derive(Debug, Clone)]
pub(super) struct WordState {
    pub(super) rng: StreamRng,
    pub(super) quiet_half_steps: u8,
    pub(super) frozen_at: Option<u64>,
}

impl WordState {
    pub(super) fn is_frozen(&self) -> bool {
        self.quiet_half_steps >= 2
    }

    /// Count the half-step that ends at step `t + 1`; a word frozen by it records when.
    pub(super) fn note_half_step(&mut self, had_candidate: bool, t: u64) {
        self.quiet_half_steps = if had_candidate {
            0
        } else {
            self.quiet_half_steps.saturating_add(1)
        };
        if self.is_frozen() {
            self.frozen_at = Some(t + 1);
        }
    }
}

/// What one call of [`Automaton::advance`](super::Automaton::advance) should tally, besides
/// moving the lattice.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// [`Lattice::row_counts`](crate::lattice::Lattice::row_counts) at each requested record
    /// step, `records × planes × height`, row-major: with two species, the small particles per
    /// row, `records × height`.
    pub row_counts: Vec<u64>,
    /// Swaps across each watched bond at each step of the call, `steps × watched`, row-major.
    pub flux: Vec<u64>,
    /// Column words that can no longer change.
    pub frozen_words: usize,
}

impl Tally {
    /// Zeros for `records` records of `span` counts each (planes × height).
    pub(super) fn zeros(records: usize, span: usize, steps: usize, watched: usize) -> Tally {
        Tally {
            row_counts: vec![0; records * span],
            flux: vec![0; steps * watched],
            frozen_words: 0,
        }
    }

    pub(super) fn merge(mut self, other: Tally) -> Tally {
        for (a, b) in self.row_counts.iter_mut().zip(&other.row_counts) {
            *a += b;
        }
        for (a, b) in self.flux.iter_mut().zip(&other.flux) {
            *a += b;
        }
        self.frozen_words += other.frozen_words;
        self
    }
}
