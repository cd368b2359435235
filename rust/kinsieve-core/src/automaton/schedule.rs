//! Which bonds a column word tries at each step, and the iteration over the column words of a
//! lattice through a chunk of steps: in parallel over groups of one class, each group word by
//! word (the scalar kernel) or in lockstep (the SIMD kernels).

use rayon::prelude::*;

use super::half_step::{half_step_rule, LaneDecisions, Tally, WordDecisions, WordState};
use super::rule::SwapRule;
use crate::kernel::Kernel;
use crate::lattice::{add_row_counts, Lattice};
use crate::rng::LaneStreams;
use crate::simd::{Lanes, LockstepJob, MAX_WIDTH};

/// Bond parity updated by a column word of class `class` at step `step`.
#[inline]
pub fn bond_parity(class: usize, step: u64, offset: usize) -> usize {
    ((class as u64 + step + offset as u64) & 1) as usize
}

/// The words of one class in groups of `group` (the last one may be short), with the class.
fn groups<'a>(
    rows: &'a mut [u64],
    words: &'a mut [WordState],
    group: usize,
    class: usize,
) -> impl IndexedParallelIterator<Item = (&'a mut [u64], &'a mut [WordState], usize)> {
    let span = rows.len() / words.len().max(1);
    rows.par_chunks_mut((group * span).max(1))
        .zip(words.par_chunks_mut(group))
        .map(move |(rows, words)| (rows, words, class))
}

/// The steps of one call of [`Automaton::advance`](super::Automaton::advance) and the records
/// it takes.
pub(super) struct Steps<'a> {
    pub(super) start: u64,
    pub(super) steps: u64,
    pub(super) record_after: &'a [u64],
}

/// The fixed context of one column word's run through a chunk of steps.
pub(super) struct WordRun<'a, R: SwapRule> {
    rule: &'a R,
    bonds: &'a [Vec<R::Bond>; 2],
    offset: usize,
    class: usize,
    watched: usize,
}

impl<'a, R: SwapRule> WordRun<'a, R> {
    /// The context for class 0; [`WordRun::advance`] sets each group's class.
    pub(super) fn new(
        rule: &'a R,
        bonds: &'a [Vec<R::Bond>; 2],
        offset: usize,
        watched: usize,
    ) -> Self {
        WordRun {
            rule,
            bonds,
            offset,
            class: 0,
            watched,
        }
    }

    /// Take the steps on every column word of `lattice`, in parallel over groups of
    /// `kernel.width()` words of one class.
    pub(super) fn advance(
        &self,
        kernel: Kernel,
        lattice: &mut Lattice,
        words: &mut [WordState],
        steps: &Steps<'_>,
    ) -> Tally {
        let span = lattice.height() * lattice.planes();
        let group = kernel.width();
        let new_tally = || {
            let records = steps.record_after.len();
            Tally::zeros(records, span, steps.steps as usize, self.watched)
        };
        let [even_rows, odd_rows] = lattice.class_words_mut();
        let (even_words, odd_words) = words.split_at_mut(even_rows.len() / span);
        // Groups never mix the classes: every word of a group must try the same bonds.
        groups(even_rows, even_words, group, 0)
            .chain(groups(odd_rows, odd_words, group, 1))
            .fold(new_tally, |mut tally, (rows, words, class)| {
                let context = WordRun { class, ..*self };
                context.run_group(kernel, rows, words, steps, &mut tally);
                tally
            })
            .reduce(new_tally, Tally::merge)
    }

    /// Advance a group of column words (`words.len()` of them, one after another in `rows`):
    /// in lockstep when the kernel is a SIMD one and the group is full, else word by word.
    fn run_group(
        &self,
        kernel: Kernel,
        rows: &mut [u64],
        words: &mut [WordState],
        steps: &Steps<'_>,
        tally: &mut Tally,
    ) {
        let full = words.len() == kernel.width();
        let lockstep = Lockstep {
            context: self,
            rows: &mut *rows,
            words: &mut *words,
            steps,
            tally: &mut *tally,
        };
        match kernel {
            Kernel::Avx512(cpu) if full => return cpu.run(lockstep),
            Kernel::Avx2(cpu) if full => return cpu.run(lockstep),
            _ => {}
        }
        let span = rows.len() / words.len();
        for (column, state) in rows.chunks_exact_mut(span).zip(words) {
            self.run(column, state, steps, tally);
        }
    }

    /// The scalar kernel: one column word through the steps.
    fn run(&self, column: &mut [u64], state: &mut WordState, steps: &Steps<'_>, tally: &mut Tally) {
        let (span, planes) = (column.len(), self.rule.planes());
        let Steps {
            start,
            steps,
            record_after,
        } = *steps;
        let mut records = record_after.iter().enumerate().peekable();
        for t in start..start + steps {
            if !state.is_frozen() {
                let bonds = &self.bonds[bond_parity(self.class, t, self.offset)];
                let mut decisions = WordDecisions {
                    rng: &mut state.rng,
                    flux: &mut tally.flux[(t - start) as usize * self.watched..],
                };
                let had_candidate: u64 = half_step_rule(self.rule, column, bonds, &mut decisions);
                state.note_half_step(had_candidate != 0, t);
            }
            while let Some((r, _)) = records.next_if(|(_, &s)| s == t + 1) {
                let counts = &mut tally.row_counts[r * span..(r + 1) * span];
                add_row_counts(column, 1, planes, counts);
            }
        }
        tally.frozen_words += usize::from(state.is_frozen());
    }
}

/// A full group of column words, advanced in lockstep: lane j of every vector is word j.
struct Lockstep<'a, R: SwapRule> {
    context: &'a WordRun<'a, R>,
    rows: &'a mut [u64],
    words: &'a mut [WordState],
    steps: &'a Steps<'a>,
    tally: &'a mut Tally,
}

impl<R: SwapRule> LockstepJob for Lockstep<'_, R> {
    /// The lockstep kernel: the scalar kernel's loop with a vector in place of each word.
    /// Frozen words need no skipping: they have no candidates, so they draw nothing and do not
    /// change; only their bookkeeping stands still, as in the scalar kernel.
    #[inline(always)]
    fn run<V: Lanes>(self) {
        let Lockstep {
            context,
            rows,
            words,
            steps,
            tally,
        } = self;
        let (span, planes) = (rows.len() / V::WIDTH, context.rule.planes());
        // Item k (plane k % planes of row k / planes) of word j at `interleaved[k * WIDTH + j]`:
        // one vector per item.
        let mut interleaved = interleave(rows, V::WIDTH);
        let mut streams = LaneStreams::<V>::load(words.iter().map(|w| &w.rng));
        let Steps {
            start,
            steps,
            record_after,
        } = *steps;
        let mut records = record_after.iter().enumerate().peekable();
        // A chunk that records at least every other step counts its rows once and then
        // follows the swaps (a half-step's swaps touch each row once, a recount counts every
        // row); sparser records recount the rows when they fall due.
        let mut running = (2 * record_after.len() as u64 >= steps).then(|| {
            let mut counts = vec![0u64; span];
            add_row_counts(&interleaved, V::WIDTH, planes, &mut counts);
            counts
        });
        for t in start..start + steps {
            if !words.iter().all(WordState::is_frozen) {
                let bonds = &context.bonds[bond_parity(context.class, t, context.offset)];
                let flux = &mut tally.flux[(t - start) as usize * context.watched..];
                let mut decisions = LaneDecisions {
                    streams: &mut streams,
                    flux,
                    counts: running.as_deref_mut(),
                };
                let had_candidate: [u64; MAX_WIDTH] =
                    half_step_rule(context.rule, &mut interleaved, bonds, &mut decisions)
                        .to_array();
                for (state, &lanes) in words.iter_mut().zip(&had_candidate) {
                    if !state.is_frozen() {
                        state.note_half_step(lanes != 0, t);
                    }
                }
            }
            while let Some((r, _)) = records.next_if(|(_, &s)| s == t + 1) {
                let counts = &mut tally.row_counts[r * span..(r + 1) * span];
                match &running {
                    Some(now) => counts.iter_mut().zip(now).for_each(|(c, &n)| *c += n),
                    None => add_row_counts(&interleaved, V::WIDTH, planes, counts),
                }
            }
        }
        streams.store(words.iter_mut().map(|w| &mut w.rng));
        deinterleave(&interleaved, rows, V::WIDTH);
        tally.frozen_words += words.iter().filter(|w| w.is_frozen()).count();
    }
}

/// Column words stored one after another (`width` of them) → row by row, word j of row r at
/// `r * width + j`.
fn interleave(rows: &[u64], width: usize) -> Vec<u64> {
    debug_assert!(width <= MAX_WIDTH);
    let height = rows.len() / width;
    let mut out = vec![0u64; rows.len()];
    for (j, column) in rows.chunks_exact(height).enumerate() {
        for (r, &bits) in column.iter().enumerate() {
            out[r * width + j] = bits;
        }
    }
    out
}

/// The inverse of [`interleave`].
fn deinterleave(interleaved: &[u64], rows: &mut [u64], width: usize) {
    let height = rows.len() / width;
    for (j, column) in rows.chunks_exact_mut(height).enumerate() {
        for (r, bits) in column.iter_mut().enumerate() {
            *bits = interleaved[r * width + j];
        }
    }
}
