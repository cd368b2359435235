//! How many random words the thesis's rule draws per candidate word: the price of its exact
//! Bernoulli masks.
//!
//! A candidate word is a column word at a tried bond with at least one small particle above a
//! large one. Its swap mask takes one random word per binary digit of p that its undecided
//! lanes still need (a lane is decided by the first digit of its own uniform that differs from
//! p's, see [`crate::bernoulli`]): exactly one word for p = ½, about log2(lanes) + 1 for a
//! p with no finite binary expansion. The count is fixed by that exact, bit-identical algorithm
//! and by the seed, so no kernel can change it; it is counted here by the scalar rule on a copy
//! of the automaton, which is left as it is.

use std::convert::Infallible;

use rand::{Rng, TryRng};
use rayon::prelude::*;

use crate::automaton::{active_bonds, bond_parity, half_step, Automaton};
use crate::error::{Error, Result};
use crate::pool;
use crate::rng::{from_state_words, StreamRng};

/// Candidate words met and random words drawn for them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawCount {
    /// Swap masks that had at least one candidate lane.
    pub candidate_words: u64,
    /// Random words those masks drew.
    pub random_words: u64,
}

impl DrawCount {
    /// Random words per candidate word (NaN when there was no candidate).
    pub fn words_per_candidate(&self) -> f64 {
        self.random_words as f64 / self.candidate_words as f64
    }

    fn merge(self, other: DrawCount) -> DrawCount {
        DrawCount {
            candidate_words: self.candidate_words + other.candidate_words,
            random_words: self.random_words + other.random_words,
        }
    }
}

/// The draws the next `steps` steps (half-steps of the rule) of `automaton` make (the thesis's rule only: a mixture
/// rule is refused, naming `species`). The automaton is not advanced.
pub fn count_draws(automaton: &Automaton, steps: u64) -> Result<DrawCount> {
    if automaton.mixture_rule().is_some() {
        return Err(Error::invalid(
            "species",
            "draws are counted for the thesis's rule of small and large only",
        ));
    }
    let bonds = active_bonds(automaton.probabilities(), &[]);
    let parts = automaton.parts();
    let mut lattice = automaton.lattice().clone();
    let classes: Vec<usize> = (0..lattice.column_words())
        .map(|w| lattice.class_of_word(w))
        .collect();
    let columns = lattice.column_words_mut().collect::<Vec<_>>();
    let count = pool::parallel(|| {
        columns
            .into_par_iter()
            .zip(&parts.words)
            .zip(&classes)
            .map(|((column, word), &class)| {
                let mut rng = Counting {
                    rng: from_state_words(word.stream),
                    words: 0,
                };
                let mut candidate_words = 0;
                for t in parts.step..parts.step + steps {
                    let bonds = &bonds[bond_parity(class, t, parts.parity_offset)];
                    half_step(
                        column,
                        bonds,
                        |bond, lanes| {
                            candidate_words += 1;
                            bond.threshold.mask(lanes, &mut rng)
                        },
                        |_, _| {},
                    );
                }
                DrawCount {
                    candidate_words,
                    random_words: rng.words,
                }
            })
            .reduce(DrawCount::default, DrawCount::merge)
    });
    Ok(count)
}

/// A stream that counts the words drawn from it.
struct Counting {
    rng: StreamRng,
    words: u64,
}

impl TryRng for Counting {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> std::result::Result<u32, Infallible> {
        Ok((self.try_next_u64()? >> 32) as u32)
    }
    fn try_next_u64(&mut self) -> std::result::Result<u64, Infallible> {
        self.words += 1;
        Ok(self.rng.next_u64())
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> std::result::Result<(), Infallible> {
        dst.iter_mut()
            .for_each(|b| *b = self.try_next_u64().unwrap_or(0) as u8);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::{initial_lattice, Start};
    use crate::spec::{RuleSpec, RunSpec};

    fn automaton(p: f64) -> Automaton {
        let lattice = initial_lattice(40, 256, Start::Balanced { phi0: 0.5 }, 3).unwrap();
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &[p; 39], 0, 11).unwrap())
            .unwrap()
    }

    #[test]
    fn a_dyadic_half_draws_one_word_per_candidate_word() {
        let count = count_draws(&automaton(0.5), 50).unwrap();
        assert!(count.candidate_words > 1000);
        assert_eq!(count.random_words, count.candidate_words);
    }

    #[test]
    fn certain_and_impossible_swaps_draw_nothing() {
        for p in [0.0, 1.0] {
            assert_eq!(count_draws(&automaton(p), 20).unwrap().random_words, 0);
        }
    }

    #[test]
    fn the_count_leaves_the_automaton_as_it_was() {
        let a = automaton(0.3);
        let before = (a.lattice().clone(), a.stream_states());
        count_draws(&a, 10).unwrap();
        assert_eq!((a.lattice().clone(), a.stream_states()), before);
    }

    #[test]
    fn a_full_word_of_candidates_draws_the_rounds_its_last_lane_needs() {
        // Two rows, small on large: in two half-steps every column word tries its one bond once,
        // all 64 lanes candidates. At p = 0.3 (no short binary expansion) each round decides
        // each lane with probability ½, so the words drawn are the rounds R until all 64 are
        // decided, P(R > r) = 1 - (1 - 2^-r)^64.
        let words = 4096;
        let lattice = initial_lattice(2, 64 * words, Start::Layered { phi0: 0.5 }, 1).unwrap();
        let a =
            Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &[0.3], 0, 5).unwrap())
                .unwrap();
        let count = count_draws(&a, 2).unwrap();
        assert_eq!(count.candidate_words, words as u64);
        let above = |r: i32| 1.0 - (1.0 - 0.5f64.powi(r)).powi(64);
        let mean: f64 = (0..60).map(above).sum();
        let square: f64 = (0..60).map(|r| f64::from(2 * r + 1) * above(r)).sum();
        let standard_error = ((square - mean * mean) / words as f64).sqrt();
        let measured = count.words_per_candidate();
        assert!(
            (measured - mean).abs() < 4.0 * standard_error,
            "{measured} against {mean} ± {standard_error}"
        );
    }
}
