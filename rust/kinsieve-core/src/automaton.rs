//! The swap rule: half-step checkerboard updates of bit-packed column words.
//!
//! At step `t` column `x` updates the bonds of parity `(x + t + offset) % 2`, i.e. the row pairs
//! (2i, 2i+1) when that is 0 and (2i+1, 2i+2) when it is 1 (`offset` is 0, or 1 to match the seed
//! script's first step). On each bond, a small particle above a large one swaps with it with the
//! bond's probability. Two consecutive steps try every bond of a column exactly once.
//!
//! In a column word every lane belongs to the same parity class, so one half-step is, per bond,
//! `cand = up & !down`, one Bernoulli mask `m` over the candidate lanes, `up ^= m; down ^= m`.
//! Bonds with p = 0 are never visited, words without candidates draw no random numbers, and a
//! column word that has had no candidate for two half-steps in a row (one of each parity) can
//! never change again and is skipped from then on.

use rayon::prelude::*;

use crate::bernoulli::Threshold;
use crate::error::{Error, Result};
use crate::lattice::{add_row_counts, Lattice};
use crate::profile::validate_bond_probabilities;
use crate::rng::{stream, Purpose, StreamRng};

/// Marks a bond whose swaps nobody counts.
const UNWATCHED: u32 = u32::MAX;

/// A bond that can swap: its index, its probability, and where its swaps are tallied.
#[derive(Debug, Clone, Copy)]
pub struct ActiveBond {
    /// Bond index: joins rows `bond` and `bond + 1`.
    pub bond: u32,
    /// The bond's swap probability.
    pub threshold: Threshold,
    /// Slot of this bond among the watched bonds, or `u32::MAX`.
    watch: u32,
}

impl ActiveBond {
    /// Slot of this bond among the watched bonds, if it is watched.
    pub fn watch_slot(&self) -> Option<usize> {
        (self.watch != UNWATCHED).then_some(self.watch as usize)
    }
}

/// The bonds with p > 0 of each parity, in ascending order.
pub fn active_bonds(probabilities: &[f64], watched: &[usize]) -> [Vec<ActiveBond>; 2] {
    let mut by_parity = [Vec::new(), Vec::new()];
    for (bond, &p) in probabilities.iter().enumerate() {
        let threshold = Threshold::new(p);
        if threshold.is_never() {
            continue;
        }
        let watch = watched
            .iter()
            .position(|&w| w == bond)
            .map_or(UNWATCHED, |slot| slot as u32);
        by_parity[bond % 2].push(ActiveBond {
            bond: bond as u32,
            threshold,
            watch,
        });
    }
    by_parity
}

/// One half-step of one column word over `bonds` (all of one parity).
///
/// `decide(bond, candidates)` returns the lanes that swap (a subset of `candidates`);
/// `on_swap(bond, swapped)` sees every non-empty swap mask. Returns whether any lane was a
/// candidate, which is what decides whether the word can still change.
#[inline]
pub fn half_step(
    column: &mut [u64],
    bonds: &[ActiveBond],
    mut decide: impl FnMut(&ActiveBond, u64) -> u64,
    mut on_swap: impl FnMut(&ActiveBond, u64),
) -> bool {
    let mut any_candidate = 0u64;
    for bond in bonds {
        let pair = &mut column[bond.bond as usize..bond.bond as usize + 2];
        let candidates = pair[1] & !pair[0];
        if candidates == 0 {
            continue;
        }
        any_candidate |= candidates;
        let swap = decide(bond, candidates) & candidates;
        if swap != 0 {
            pair[0] ^= swap;
            pair[1] ^= swap;
            on_swap(bond, swap);
        }
    }
    any_candidate != 0
}

/// Bond parity updated by a column word of class `class` at step `step`.
#[inline]
pub fn bond_parity(class: usize, step: u64, offset: usize) -> usize {
    ((class as u64 + step + offset as u64) & 1) as usize
}

/// Per column word: its random stream, how many half-steps in a row it had no candidate, and
/// the step count at which that made it frozen.
#[derive(Debug, Clone)]
struct WordState {
    rng: StreamRng,
    quiet_half_steps: u8,
    frozen_at: Option<u64>,
}

impl WordState {
    fn is_frozen(&self) -> bool {
        self.quiet_half_steps >= 2
    }
}

/// What one call of [`Automaton::advance`] should tally, besides moving the lattice.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// Small particles per row at each requested record step, `records × height`, row-major.
    pub row_counts: Vec<u64>,
    /// Swaps across each watched bond at each step of the call, `steps × watched`, row-major.
    pub flux: Vec<u64>,
    /// Column words that can no longer change.
    pub frozen_words: usize,
}

impl Tally {
    fn zeros(records: usize, height: usize, steps: usize, watched: usize) -> Tally {
        Tally {
            row_counts: vec![0; records * height],
            flux: vec![0; steps * watched],
            frozen_words: 0,
        }
    }

    fn merge(mut self, other: Tally) -> Tally {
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

/// The lattice together with its rule and random state, advanced in parallel over column words.
#[derive(Debug, Clone)]
pub struct Automaton {
    lattice: Lattice,
    bonds: [Vec<ActiveBond>; 2],
    watched: usize,
    parity_offset: usize,
    words: Vec<WordState>,
    step: u64,
}

impl Automaton {
    /// An automaton over `lattice` with one swap probability per bond (`height - 1` values in
    /// [0, 1]). Swaps across the bonds listed in `watched` are tallied per step.
    /// `parity_offset` 1 reproduces the seed script's column/step parity.
    pub fn new(
        lattice: Lattice,
        probabilities: &[f64],
        watched: &[usize],
        parity_offset: usize,
        seed: u64,
    ) -> Result<Automaton> {
        validate_bond_probabilities(probabilities, lattice.height())?;
        if let Some(&bad) = watched.iter().find(|&&b| b + 1 >= lattice.height()) {
            return Err(Error::invalid(
                "watched",
                format!("bond {bad} does not exist in {} rows", lattice.height()),
            ));
        }
        let words = (0..lattice.column_words() as u64)
            .map(|w| WordState {
                rng: stream(seed, Purpose::Swaps, w),
                quiet_half_steps: 0,
                frozen_at: None,
            })
            .collect();
        Ok(Automaton {
            bonds: active_bonds(probabilities, watched),
            watched: watched.len(),
            parity_offset: parity_offset & 1,
            lattice,
            words,
            step: 0,
        })
    }

    /// The current lattice.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// Give the lattice back.
    pub fn into_lattice(self) -> Lattice {
        self.lattice
    }

    /// Steps taken so far.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// True when no column can change any more.
    pub fn is_frozen(&self) -> bool {
        self.words.iter().all(WordState::is_frozen)
    }

    /// When no column can change any more: the step count at which the last column word was
    /// seen to be frozen (the lattice has not changed since at least two steps before).
    pub fn frozen_since(&self) -> Option<u64> {
        self.words
            .iter()
            .map(|w| w.frozen_at)
            .try_fold(0, |latest, at| at.map(|a| a.max(latest)))
    }

    /// Take `steps` steps. Row counts are tallied after each step listed in `record_after`
    /// (absolute step numbers in `(step, step + steps]`, ascending); the flux across the
    /// watched bonds is tallied for every step.
    pub fn advance(&mut self, steps: u64, record_after: &[u64]) -> Tally {
        let height = self.lattice.height();
        let start = self.step;
        let classes: Vec<usize> = (0..self.lattice.column_words())
            .map(|w| self.lattice.class_of_word(w))
            .collect();
        let (bonds, offset, watched) = (&self.bonds, self.parity_offset, self.watched);
        let new_tally = || Tally::zeros(record_after.len(), height, steps as usize, watched);
        let tally = self
            .lattice
            .column_words_par_mut()
            .zip(self.words.par_iter_mut())
            .zip(classes.par_iter())
            .fold(new_tally, |mut tally, ((column, state), &class)| {
                let words = WordRun {
                    bonds,
                    offset,
                    class,
                    watched,
                };
                words.run(column, state, start, steps, record_after, &mut tally);
                tally
            })
            .reduce(new_tally, Tally::merge);
        self.step += steps;
        tally
    }
}

/// The fixed context of one column word's run through a chunk of steps.
struct WordRun<'a> {
    bonds: &'a [Vec<ActiveBond>; 2],
    offset: usize,
    class: usize,
    watched: usize,
}

impl WordRun<'_> {
    fn run(
        &self,
        column: &mut [u64],
        state: &mut WordState,
        start: u64,
        steps: u64,
        record_after: &[u64],
        tally: &mut Tally,
    ) {
        let height = column.len();
        let mut records = record_after.iter().enumerate().peekable();
        for t in start..start + steps {
            if !state.is_frozen() {
                let bonds = &self.bonds[bond_parity(self.class, t, self.offset)];
                let flux_row = (t - start) as usize * self.watched;
                let rng = &mut state.rng;
                let flux = &mut tally.flux;
                let had_candidate = half_step(
                    column,
                    bonds,
                    |bond, lanes| bond.threshold.mask(lanes, rng),
                    |bond, swapped| {
                        if let Some(slot) = bond.watch_slot() {
                            flux[flux_row + slot] += u64::from(swapped.count_ones());
                        }
                    },
                );
                state.quiet_half_steps = if had_candidate {
                    0
                } else {
                    state.quiet_half_steps.saturating_add(1)
                };
                if state.is_frozen() {
                    state.frozen_at = Some(t + 1);
                }
            }
            while let Some((r, _)) = records.next_if(|(_, &s)| s == t + 1) {
                add_row_counts(column, &mut tally.row_counts[r * height..(r + 1) * height]);
            }
        }
        tally.frozen_words += usize::from(state.is_frozen());
    }
}
