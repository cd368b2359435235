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
//!
//! The lockstep kernels ([`Kernel::Avx2`], [`Kernel::Avx512`]) run 4 or 8 column words of one
//! class through the same bonds at once, one word per vector lane (a class's last, short group
//! runs word by word). Each word keeps its own stream and draws from it exactly when the scalar
//! kernel would, so every kernel gives the same lattice, records, fluxes and stream states. A
//! frozen word is skipped only once every word of its group is; until then it rides along,
//! drawing nothing and changing nothing.
//!
//! Every kernel runs one generic half-step ([`half_step_rule`]) over a [`SwapRule`], with a
//! plain `u64` as the scalar kernel's one-lane vector. The rule says, per bond, which lanes hold
//! an ordered pair of species that may swap and with which threshold, and how a swap moves the
//! bits of all the lattice's planes (see [`rule`]); monomorphised for the binary rule it
//! is the loop above. Several species ([`Mixture`]) run through the same kernels.

pub mod rule;

use rayon::prelude::*;

use crate::bernoulli::Threshold;
use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::lattice::{add_row_counts, Lattice};
use crate::pool;
use crate::profile::validate_bond_probabilities;
use crate::rng::{stream, LaneStreams, Purpose, StreamRng};
use crate::simd::{Lanes, LockstepJob, MAX_WIDTH};
pub use rule::{active_bonds, ActiveBond};
use rule::{Binary, Decisions, Mixture, MixtureBond, RuleBond, SwapRule};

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
            rule.exchange(window, offers.swap);
            decisions.swapped(bond, offers.swap);
        }
    }
    any_candidate
}

/// The scalar kernel's decisions: one word's stream, and the flux row of the current step.
struct WordDecisions<'a> {
    rng: &'a mut StreamRng,
    flux: &'a mut [u64],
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

/// The lockstep kernels' decisions: every word's stream in its lane, and the flux row of the
/// current step (swaps of all the words added up).
struct LaneDecisions<'a, V: Lanes> {
    streams: &'a mut LaneStreams<V>,
    flux: &'a mut [u64],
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
}

/// Add the swaps of every lane across `bond` to its slot of `flux`, if it is watched.
#[inline(always)]
fn tally_swaps<B: RuleBond, V: Lanes>(flux: &mut [u64], bond: &B, swap: V) {
    if let Some(slot) = bond.watch_slot() {
        let swapped = swap.to_array();
        flux[slot] += swapped
            .iter()
            .map(|w| u64::from(w.count_ones()))
            .sum::<u64>();
    }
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

    /// Count the half-step that ends at step `t + 1`; a word frozen by it records when.
    fn note_half_step(&mut self, had_candidate: bool, t: u64) {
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

/// What one call of [`Automaton::advance`] should tally, besides moving the lattice.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// [`Lattice::row_counts`] at each requested record step, `records × planes × height`,
    /// row-major: with two species, the small particles per row, `records × height`.
    pub row_counts: Vec<u64>,
    /// Swaps across each watched bond at each step of the call, `steps × watched`, row-major.
    pub flux: Vec<u64>,
    /// Column words that can no longer change.
    pub frozen_words: usize,
}

impl Tally {
    /// Zeros for `records` records of `span` counts each (planes × height).
    fn zeros(records: usize, span: usize, steps: usize, watched: usize) -> Tally {
        Tally {
            row_counts: vec![0; records * span],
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

/// The steps of one call of [`Automaton::advance`] and the records it takes.
struct Steps<'a> {
    start: u64,
    steps: u64,
    record_after: &'a [u64],
}

/// The fixed context of one column word's run through a chunk of steps.
struct WordRun<'a, R: SwapRule> {
    rule: &'a R,
    bonds: &'a [Vec<R::Bond>; 2],
    offset: usize,
    class: usize,
    watched: usize,
}

impl<'a, R: SwapRule> WordRun<'a, R> {
    /// The context for class 0; [`WordRun::advance`] sets each group's class.
    fn new(rule: &'a R, bonds: &'a [Vec<R::Bond>; 2], offset: usize, watched: usize) -> Self {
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
    fn advance(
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
        for t in start..start + steps {
            if !words.iter().all(WordState::is_frozen) {
                let bonds = &context.bonds[bond_parity(context.class, t, context.offset)];
                let flux = &mut tally.flux[(t - start) as usize * context.watched..];
                let mut decisions = LaneDecisions {
                    streams: &mut streams,
                    flux,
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
                add_row_counts(&interleaved, V::WIDTH, planes, counts);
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
