//! The automaton: a lattice advanced by half-step checkerboard updates of bit-packed column words.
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
//!
//! The lockstep kernels ([`Kernel::Avx2`], [`Kernel::Avx512`]) run 4 or 8 column words of one
//! class through the same bonds at once, one word per vector lane (a class's last, short group
//! runs word by word). Each word keeps its own stream and draws from it exactly when the scalar
//! kernel would, so every kernel gives the same lattice, records, fluxes and stream states. A
//! frozen word is skipped only once every word of its group is; until then it rides along,
//! drawing nothing and changing nothing.
//!
//! Every kernel runs one generic half-step ([`half_step_rule`]) over a
//! [`SwapRule`](rule::SwapRule), with a plain `u64` as the scalar kernel's one-lane vector. The
//! rule says, per bond, which lanes hold an ordered pair of species that may swap and with which
//! threshold, and how a swap moves the bits of all the lattice's planes (see [`rule`]);
//! monomorphised for the binary rule it is the loop above. Several species ([`Mixture`]) run
//! through the same kernels.
//!
//! Here are the [`Automaton`] and its saved state; [`rule`] holds the swap rules, `half_step`
//! one half-step of a word or a lockstep group with the word state and tallies it updates, and
//! `schedule` which bonds a word tries at each step and the iteration over the column words.

mod half_step;
pub mod rule;
mod schedule;

pub use half_step::{half_step, half_step_rule, Tally};
pub use rule::{active_bonds, ActiveBond};
pub use schedule::bond_parity;

use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::lattice::Lattice;
use crate::pool;
use crate::profile::validate_bond_probabilities;
use crate::rng::{stream, Purpose};
use half_step::WordState;
use rule::{Binary, Mixture, MixtureBond};
use schedule::{Steps, WordRun};

/// A swap rule together with its bonds that can swap, by parity.
#[derive(Debug, Clone)]
enum Rule {
    /// Small and large: the thesis's rule.
    Binary([Vec<ActiveBond>; 2]),
    /// Several sizes with remixing: the basis of mixture runs.
    Mixture(Mixture, [Vec<MixtureBond>; 2]),
}

impl Rule {
    /// The rule `mixture` (None: the thesis's rule) over bonds of `probabilities`, watching
    /// none.
    fn new(mixture: Option<Mixture>, probabilities: &[f64]) -> Result<Rule> {
        Ok(match mixture {
            None => Rule::Binary(active_bonds(probabilities, &[])),
            Some(mixture) => {
                let bonds = mixture.bonds(probabilities, &[])?;
                Rule::Mixture(mixture, bonds)
            }
        })
    }

    /// The same rule over bonds of probabilities `probabilities`, watching `watched`.
    fn watching(&self, probabilities: &[f64], watched: &[usize]) -> Result<Rule> {
        Ok(match self {
            Rule::Binary(_) => Rule::Binary(active_bonds(probabilities, watched)),
            Rule::Mixture(rule, _) => {
                Rule::Mixture(rule.clone(), rule.bonds(probabilities, watched)?)
            }
        })
    }
}

/// The lattice together with its rule and random state, advanced in parallel over column words.
#[derive(Debug, Clone)]
pub struct Automaton {
    lattice: Lattice,
    /// Swap probability f of every bond, as given (the source of the rule's bonds).
    probabilities: Vec<f64>,
    rule: Rule,
    watched: usize,
    parity_offset: usize,
    words: Vec<WordState>,
    step: u64,
    kernel: Kernel,
}

impl Automaton {
    /// The automaton at step 0 over its start `lattice` under `mixture` (None: the thesis's
    /// rule) with the bond probabilities of a checked spec, every column word's stream fresh
    /// from `seed` (what [`Automaton::from_spec`] builds).
    pub(crate) fn at_start(
        lattice: Lattice,
        probabilities: &[f64],
        mixture: Option<Mixture>,
        parity_offset: usize,
        seed: u64,
    ) -> Result<Automaton> {
        let rule = Rule::new(mixture, probabilities)?;
        let words = (0..lattice.column_words() as u64)
            .map(|w| WordState {
                rng: stream(seed, Purpose::Swaps, w),
                quiet_half_steps: 0,
                frozen_at: None,
            })
            .collect();
        Automaton::assemble(lattice, probabilities, rule, parity_offset, words, 0)
    }

    /// The automaton of these parts, watching no bond, advanced by the kernel
    /// `KINSIEVE_KERNEL` asks for (the one place an automaton asks).
    fn assemble(
        lattice: Lattice,
        probabilities: &[f64],
        rule: Rule,
        parity_offset: usize,
        words: Vec<WordState>,
        step: u64,
    ) -> Result<Automaton> {
        Ok(Automaton {
            probabilities: probabilities.to_vec(),
            rule,
            watched: 0,
            parity_offset: parity_offset & 1,
            lattice,
            words,
            step,
            kernel: Kernel::from_env()?,
        })
    }

    /// The same automaton, advanced by `kernel` from now on (results do not change).
    pub fn with_kernel(mut self, kernel: Kernel) -> Automaton {
        self.kernel = kernel;
        self
    }

    /// The kernel that advances the lattice.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The state words of every column word's random stream, in word order.
    pub fn stream_states(&self) -> Vec<[u64; 4]> {
        self.words
            .iter()
            .map(|w| crate::rng::state_words(&w.rng))
            .collect()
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
        let steps = Steps {
            start: self.step,
            steps,
            record_after,
        };
        let (offset, watched, kernel) = (self.parity_offset, self.watched, self.kernel);
        let (lattice, words) = (&mut self.lattice, &mut self.words[..]);
        let rule = &self.rule;
        let tally = pool::parallel(|| match rule {
            Rule::Binary(bonds) => {
                let context = WordRun::new(&Binary, bonds, offset, watched);
                context.advance(kernel, lattice, words, &steps)
            }
            Rule::Mixture(rule, bonds) => {
                let context = WordRun::new(rule, bonds, offset, watched);
                context.advance(kernel, lattice, words, &steps)
            }
        });
        self.step += steps.steps;
        tally
    }
}

/// Refuse a lattice that does not hold the species of `mixture`.
fn check_species(lattice: &Lattice, mixture: &Mixture) -> Result<()> {
    if lattice.species() == mixture.species() {
        return Ok(());
    }
    Err(Error::invalid(
        "init",
        format!(
            "the lattice holds {} species but the rule has {}",
            lattice.species(),
            mixture.species()
        ),
    ))
}

/// Refuse watched bonds that do not exist in `height` rows.
fn check_watched(watched: &[usize], height: usize) -> Result<()> {
    // bonds are 0..height - 1 (height is at least 2); `b + 1` would overflow on usize::MAX
    match watched.iter().find(|&&b| b >= height - 1) {
        Some(&bad) => Err(Error::invalid(
            "watched",
            format!("bond {bad} does not exist in {height} rows"),
        )),
        None => Ok(()),
    }
}

/// What a saved state keeps of one column word: its stream, and how near it is to frozen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WordParts {
    /// The state words of its random stream ([`crate::rng::state_words`]).
    pub stream: [u64; 4],
    /// Half-steps in a row without a candidate (2 = frozen).
    pub quiet_half_steps: u8,
    /// The step count at which it froze, if it has.
    pub frozen_at: Option<u64>,
}

/// The state of an automaton apart from its lattice and probabilities, for
/// [`Automaton::from_parts`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Parts {
    /// 0, or 1 for the seed script's parity.
    pub parity_offset: usize,
    /// Steps taken.
    pub step: u64,
    /// Every column word, in word order.
    pub words: Vec<WordParts>,
}

/// Access to the whole state, so that it can be saved and restored exactly (see
/// [`crate::resume`]); these never touch the kernel.
impl Automaton {
    /// The swap probability of every bond, as given.
    pub fn probabilities(&self) -> &[f64] {
        &self.probabilities
    }

    /// The mixture rule the automaton runs, or None for the thesis's rule.
    pub fn mixture_rule(&self) -> Option<&Mixture> {
        match &self.rule {
            Rule::Binary(_) => None,
            Rule::Mixture(rule, _) => Some(rule),
        }
    }

    /// True when every column word's random stream is where `seed` starts it, as a new
    /// automaton's are (what a checkpoint of step 0 must hold for the seed it claims).
    pub fn streams_are_seeded_by(&self, seed: u64) -> bool {
        (0u64..).zip(&self.words).all(|(w, word)| {
            crate::rng::state_words(&word.rng)
                == crate::rng::state_words(&stream(seed, Purpose::Swaps, w))
        })
    }

    /// Everything but the lattice and the probabilities.
    pub fn parts(&self) -> Parts {
        let words = self
            .words
            .iter()
            .map(|w| WordParts {
                stream: crate::rng::state_words(&w.rng),
                quiet_half_steps: w.quiet_half_steps,
                frozen_at: w.frozen_at,
            })
            .collect();
        Parts {
            parity_offset: self.parity_offset,
            step: self.step,
            words,
        }
    }

    /// The automaton [`Automaton::parts`] and its lattice, probabilities and rule (`None`: the
    /// thesis's rule, see [`Automaton::mixture_rule`]) describe, watching no bond; parts that
    /// no automaton can have are refused (`checkpoint` names them).
    pub fn from_parts(
        lattice: Lattice,
        probabilities: &[f64],
        mixture: Option<Mixture>,
        parts: Parts,
    ) -> Result<Automaton> {
        validate_bond_probabilities(probabilities, lattice.height())?;
        if let Some(mixture) = &mixture {
            check_species(&lattice, mixture)?;
        }
        let rule = Rule::new(mixture, probabilities)?;
        let bad = crate::checkpoint::bad;
        if parts.words.len() != lattice.column_words() {
            return Err(bad(format!(
                "{} column word states for a lattice of {} column words",
                parts.words.len(),
                lattice.column_words()
            )));
        }
        if parts.parity_offset > 1 {
            return Err(bad(format!(
                "parity offset {} is not 0 or 1",
                parts.parity_offset
            )));
        }
        let words = parts
            .words
            .iter()
            .map(|w| {
                let frozen = w.quiet_half_steps >= 2;
                if w.quiet_half_steps > 2
                    || frozen != w.frozen_at.is_some()
                    || w.frozen_at.is_some_and(|at| at > parts.step)
                    || w.stream == [0; 4]
                {
                    return Err(bad(format!("an impossible column word state {w:?}")));
                }
                Ok(WordState {
                    rng: crate::rng::from_state_words(w.stream),
                    quiet_half_steps: w.quiet_half_steps,
                    frozen_at: w.frozen_at,
                })
            })
            .collect::<Result<Vec<WordState>>>()?;
        let (parity_offset, step) = (parts.parity_offset, parts.step);
        Automaton::assemble(lattice, probabilities, rule, parity_offset, words, step)
    }

    /// Refuse timing gates where they would not count crossings: gates time small and
    /// large, so not a lattice of more species, and a gate counts every swap across its bond
    /// as one particle passing it, which only the thesis's rule (no remixing) makes true.
    pub fn check_gates_allowed(&self) -> Result<()> {
        match self.mixture_rule() {
            Some(rule) if rule.species() > 2 => Err(Error::invalid(
                "gates",
                format!(
                    "gates time small and large particles; this mixture run has {} species",
                    rule.species()
                ),
            )),
            Some(rule) if rule.remix() > 0.0 => Err(Error::invalid(
                "gates",
                "gates count every swap as a one-way crossing, but with remix > 0 particles \
                 swap back; time gates with remix = 0",
            )),
            _ => Ok(()),
        }
    }

    /// True when the swaps across some bond are tallied.
    pub fn watches_any(&self) -> bool {
        self.watched > 0
    }

    /// Tally the swaps across `watched` from now on (and no longer those watched before).
    pub fn watch(&mut self, watched: &[usize]) -> Result<()> {
        check_watched(watched, self.lattice.height())?;
        self.rule = self.rule.watching(&self.probabilities, watched)?;
        self.watched = watched.len();
        Ok(())
    }

    /// Move a frozen automaton to step `step` (later than now) without computing: its words
    /// draw nothing and change nothing, so this is exactly where advancing would leave it.
    /// An automaton that is not frozen, or a step in the past, is left as it is.
    pub fn skip_frozen_to(&mut self, step: u64) {
        if self.is_frozen() && step > self.step {
            self.step = step;
        }
    }
}
