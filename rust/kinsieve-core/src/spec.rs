//! The run spec: every input of an automaton run, checked once, where it is made.
//!
//! A [`RunSpec`] is the lattice size, the start, the swap rule, the bond probabilities, the
//! seed and the column/step parity. [`RunSpec::new`] is the one place these are checked, each
//! against the others (a start of as many species as the rule has, a rule that swaps with
//! probability at most 1 on every bond); [`crate::Automaton::from_spec`] then builds the run
//! without checking anything again.

use std::ops::ControlFlow;

use crate::automaton::rule::Mixture;
use crate::automaton::Automaton;
use crate::error::{Error, Result};
use crate::init::InitProgress;
use crate::init_mixture::check_fractions;
use crate::lattice::Lattice;
use crate::observe::Species;
use crate::pool;
use crate::profile::validate_bond_probabilities;
use crate::sieve::Sieve;
use crate::simulate::{
    check_fraction, check_given, initial_lattice, initial_lattice_with_progress, Start,
};

/// The swap rule of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum RuleSpec {
    /// Small and large: a small particle above a large one swaps with probability f + q, a
    /// large one above a small one with q (`remix` = q; 0 is the thesis's rule).
    Binary {
        /// The remixing probability q, in [0, 1].
        remix: f64,
    },
    /// A mixture of several sizes (see [`Mixture`]).
    Mixture(Mixture),
}

impl RuleSpec {
    /// The thesis's rule: small and large, no remixing.
    pub const THESIS: RuleSpec = RuleSpec::Binary { remix: 0.0 };

    /// The rule of small and large with remixing `remix` (in [0, 1]).
    pub fn binary(remix: f64) -> Result<RuleSpec> {
        Mixture::remixing_pair(remix)?;
        Ok(RuleSpec::Binary { remix })
    }

    /// The rule of a run: of a mixture of `species` sizes (None: small and large) with the
    /// S × S row-major `sieve` (None: all ones) and remixing `remix`. A sieve needs a mixture.
    pub fn new(species: Option<usize>, sieve: Option<Sieve>, remix: f64) -> Result<RuleSpec> {
        match (species, sieve) {
            (None, None) => RuleSpec::binary(remix),
            (None, Some(_)) => Err(Error::invalid(
                "sieve",
                "a sieve needs a mixture run (fractions)",
            )),
            (Some(species), None) => Ok(RuleSpec::Mixture(Mixture::new(
                Sieve::ones(species)?,
                remix,
            )?)),
            (Some(species), Some(sieve)) if sieve.species() != species => Err(Error::invalid(
                "sieve",
                format!(
                    "must be {species} × {species}, one entry per pair of the {species} \
                     species, got {0} × {0}",
                    sieve.species()
                ),
            )),
            (Some(_), Some(sieve)) => Ok(RuleSpec::Mixture(Mixture::new(sieve, remix)?)),
        }
    }

    /// Number of species the rule moves.
    pub fn species(&self) -> usize {
        match self {
            RuleSpec::Binary { .. } => 2,
            RuleSpec::Mixture(mixture) => mixture.species(),
        }
    }

    /// The remixing probability q.
    pub fn remix(&self) -> f64 {
        match self {
            RuleSpec::Binary { remix } => *remix,
            RuleSpec::Mixture(mixture) => mixture.remix(),
        }
    }

    /// Refuse bond probabilities at which some pair would swap with probability above 1.
    fn check_probabilities(&self, probabilities: &[f64]) -> Result<()> {
        match self.automaton_rule() {
            None => Ok(()),
            Some(rule) => rule.check_probabilities(probabilities),
        }
    }

    /// The cheapest rule the automaton can run that makes the same draws: None for the
    /// thesis's rule (small and large without remixing, and two species of sieve 1 without
    /// remixing, so such a mixture run is a binary run bit for bit), two species of sieve 1
    /// for remixing of small and large, else the mixture itself.
    pub fn automaton_rule(&self) -> Option<Mixture> {
        let remixing_pair = |remix: f64| {
            Mixture::remixing_pair(remix).expect("q was checked when the rule was made")
        };
        match self {
            RuleSpec::Binary { remix } => remixing_pair(*remix),
            // entry [0, 1] is the only one two species use
            RuleSpec::Mixture(m) if m.species() == 2 && m.sieve().get(0, 1) == 1.0 => {
                remixing_pair(m.remix())
            }
            RuleSpec::Mixture(m) => Some(m.clone()),
        }
    }
}

/// The start a front end names: `"balanced"`, `"layered"` (of small and large at `phi0`, or
/// of the species shares `fractions`, smallest first, which replace `phi0`), or the gate
/// race's `"large_bottom"` and `"small_top"` (a contaminant layer filling a share `phi0` of
/// the rows). A given lattice is [`Start::Given`].
pub fn named_start(name: &str, phi0: Option<f64>, fractions: Option<Vec<f64>>) -> Result<Start> {
    let binary = |name: &str| {
        phi0.ok_or_else(|| {
            Error::invalid(
                "phi0",
                format!("the start {name:?} of small and large needs phi0 (or fractions)"),
            )
        })
    };
    let contaminant = |species| -> Result<Start> {
        Ok(Start::Contaminant {
            species,
            rows: binary(name)?,
        })
    };
    match (name, fractions) {
        ("balanced", Some(fractions)) => Ok(Start::Mixture { fractions }),
        ("layered", Some(fractions)) => Ok(Start::MixtureLayered { fractions }),
        ("balanced", None) => Ok(Start::Balanced {
            phi0: binary(name)?,
        }),
        ("layered", None) => Ok(Start::Layered {
            phi0: binary(name)?,
        }),
        ("large_bottom", None) => contaminant(Species::Large),
        ("small_top", None) => contaminant(Species::Small),
        (name @ ("large_bottom" | "small_top"), Some(_)) => Err(Error::invalid(
            "init",
            format!("the start {name:?} is one of small and large; it takes no fractions"),
        )),
        (other, _) => Err(Error::invalid(
            "init",
            format!(
                "unknown start {other:?}; use balanced, layered, large_bottom, small_top or a \
                 given lattice"
            ),
        )),
    }
}

/// Every input of an automaton run, checked (see the module notes).
#[derive(Debug, Clone)]
pub struct RunSpec {
    height: usize,
    columns: usize,
    start: Start,
    rule: RuleSpec,
    probabilities: Vec<f64>,
    seed: Option<u64>,
    parity_offset: usize,
}

impl RunSpec {
    /// The spec of a `height × columns` run from `start` under `rule`, with one swap
    /// probability f per bond (`height - 1` values in [0, 1]), the master `seed` (None: not
    /// drawn yet; [`RunSpec::with_seed`] gives it) and, with `seed_compat`, the seed script's
    /// column/step parity. Refused (naming the parameter to change) when the shape is no
    /// lattice's (fewer than 2 rows or 1 column; the memory a run needs is asked when it is
    /// built), a probability is outside [0, 1], the rule would swap some pair with
    /// probability above 1, or the start does not fit the shape or the rule's species.
    pub fn new(
        height: usize,
        columns: usize,
        start: Start,
        rule: RuleSpec,
        probabilities: Vec<f64>,
        seed: Option<u64>,
        seed_compat: bool,
    ) -> Result<RunSpec> {
        // the memory a run needs is asked where it is allocated, not where its spec is made
        Lattice::check_dimensions(height, columns)?;
        validate_bond_probabilities(&probabilities, height)?;
        rule.check_probabilities(&probabilities)?;
        check_start(&start, height, columns, rule.species())?;
        Ok(RunSpec {
            height,
            columns,
            start,
            rule,
            probabilities,
            seed,
            parity_offset: usize::from(seed_compat),
        })
    }

    /// The spec of a run from the given `lattice` (its size is the run's), with the parity
    /// `parity_offset` (1: the seed script's, else 0).
    pub fn given(
        lattice: Lattice,
        rule: RuleSpec,
        probabilities: &[f64],
        parity_offset: usize,
        seed: u64,
    ) -> Result<RunSpec> {
        let (height, columns) = (lattice.height(), lattice.columns());
        let start = Start::Given(lattice);
        let compat = parity_offset & 1 == 1;
        RunSpec::new(
            height,
            columns,
            start,
            rule,
            probabilities.to_vec(),
            Some(seed),
            compat,
        )
    }

    /// The same spec with the master seed `seed` (nothing else needs checking again).
    pub fn with_seed(&self, seed: u64) -> RunSpec {
        RunSpec {
            seed: Some(seed),
            ..self.clone()
        }
    }

    /// Rows of the lattice.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Columns of the lattice.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// How the lattice starts.
    pub fn start(&self) -> &Start {
        &self.start
    }

    /// The swap rule.
    pub fn rule(&self) -> &RuleSpec {
        &self.rule
    }

    /// Swap probability f of every bond.
    pub fn probabilities(&self) -> &[f64] {
        &self.probabilities
    }

    /// The master seed, or None when it is still to be drawn.
    pub fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// The master seed a run needs: refused (naming `seed`) when it is still to be drawn.
    pub fn run_seed(&self) -> Result<u64> {
        self.seed.ok_or_else(|| {
            Error::invalid(
                "seed",
                "a run needs a seed; this spec's is still to be drawn (give one)",
            )
        })
    }

    /// 1 for the seed script's column/step parity, else 0.
    pub fn parity_offset(&self) -> usize {
        self.parity_offset
    }

    /// Number of species of the run.
    pub fn species(&self) -> usize {
        self.rule.species()
    }

    /// True for a mixture run (its lattices are read as species indices), false for a run
    /// of small and large.
    pub fn is_mixture(&self) -> bool {
        matches!(self.rule, RuleSpec::Mixture(_))
    }
}

impl Automaton {
    /// The automaton of `spec` at step 0: its start built, every column word's stream fresh
    /// from its seed (a spec whose seed is still to be drawn is refused, naming `seed`),
    /// watching no bond ([`Automaton::watch`] adds some), under the cheapest rule that makes
    /// the spec's draws ([`RuleSpec::automaton_rule`]). Nothing is checked again: the spec
    /// was checked when it was made. The kernel is the one `KINSIEVE_KERNEL` asks for (see
    /// [`crate::Kernel::from_env`]), else the fastest.
    pub fn from_spec(spec: &RunSpec) -> Result<Automaton> {
        let (height, columns, seed) = (spec.height, spec.columns, spec.run_seed()?);
        let lattice = initial_lattice(height, columns, spec.start.clone(), seed)?;
        spec.automaton_over(lattice, seed)
    }

    /// [`Automaton::from_spec`] on `threads` workers (None: all cores), calling `progress`
    /// between the balanced initialiser's rounds (see [`initial_lattice_with_progress`]); a
    /// `Break` stops the work with [`Error::Interrupted`].
    pub fn from_spec_with_progress(
        spec: &RunSpec,
        threads: Option<usize>,
        progress: impl FnMut(InitProgress) -> ControlFlow<()>,
    ) -> Result<Automaton> {
        let (height, columns, seed) = (spec.height, spec.columns, spec.run_seed()?);
        pool::with_threads(threads, || {
            let start = spec.start.clone();
            let lattice = initial_lattice_with_progress(height, columns, start, seed, progress)?;
            spec.automaton_over(lattice, seed)
        })
    }
}

impl RunSpec {
    /// The automaton of this spec at step 0 over its start `lattice`.
    fn automaton_over(&self, lattice: Lattice, seed: u64) -> Result<Automaton> {
        let rule = self.rule.automaton_rule();
        Automaton::at_start(lattice, &self.probabilities, rule, self.parity_offset, seed)
    }
}

/// Refuse a start that a `height × columns` run of `species` species cannot have.
fn check_start(start: &Start, height: usize, columns: usize, species: usize) -> Result<()> {
    let held = match start {
        Start::Balanced { phi0 } | Start::Layered { phi0 } => {
            check_fraction("phi0", *phi0)?;
            2
        }
        Start::Contaminant { rows, .. } => {
            check_fraction("contaminant", *rows)?;
            2
        }
        Start::Mixture { fractions } | Start::MixtureLayered { fractions } => {
            check_fractions(fractions)?;
            fractions.len()
        }
        Start::Given(lattice) => {
            check_given(lattice, height, columns)?;
            lattice.species()
        }
    };
    if held != species {
        return Err(Error::invalid(
            "init",
            format!("the start holds {held} species but the rule has {species}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(start: Start, rule: RuleSpec, p: f64) -> Result<RunSpec> {
        RunSpec::new(6, 10, start, rule, vec![p; 5], Some(1), false)
    }

    #[test]
    fn a_spec_is_checked_where_it_is_made() {
        let balanced = || Start::Balanced { phi0: 0.5 };
        assert!(spec(balanced(), RuleSpec::THESIS, 0.5).is_ok());
        let shape = RunSpec::new(1, 10, balanced(), RuleSpec::THESIS, vec![], None, false);
        assert!(shape.unwrap_err().to_string().starts_with("height:"));
        let err = spec(balanced(), RuleSpec::binary(0.6).unwrap(), 0.5).unwrap_err();
        assert!(err.to_string().starts_with("remix:"), "{err}");
        let err = spec(Start::Balanced { phi0: 1.5 }, RuleSpec::THESIS, 0.5).unwrap_err();
        assert!(err.to_string().starts_with("phi0:"), "{err}");
        let three = Start::Mixture {
            fractions: vec![0.2, 0.3, 0.5],
        };
        let err = spec(three.clone(), RuleSpec::THESIS, 0.5).unwrap_err();
        assert!(err.to_string().contains("3 species"), "{err}");
        let rule = RuleSpec::new(Some(3), None, 0.0).unwrap();
        assert!(spec(three, rule, 0.5).is_ok());
        assert!(RuleSpec::new(None, Some(Sieve::ones(2).unwrap()), 0.0).is_err());
    }

    #[test]
    fn named_starts_are_the_front_ends_names() {
        assert!(matches!(
            named_start("layered", Some(0.3), None).unwrap(),
            Start::Layered { phi0 } if phi0 == 0.3
        ));
        assert!(named_start("small_top", Some(0.3), Some(vec![0.5, 0.5])).is_err());
        assert!(named_start("stacked", Some(0.3), None).is_err());
        assert!(named_start("balanced", None, None).is_err());
    }

    #[test]
    fn the_automaton_runs_the_cheapest_rule_with_the_same_draws() {
        let two = RuleSpec::new(Some(2), None, 0.0).unwrap();
        assert_eq!(two.automaton_rule(), None);
        let remixing = RuleSpec::binary(0.2).unwrap().automaton_rule().unwrap();
        assert_eq!((remixing.species(), remixing.remix()), (2, 0.2));
        let sieve = Sieve::new(2, &[1.0, 0.5, 1.0, 1.0]).unwrap();
        let sieved = RuleSpec::new(Some(2), Some(sieve.clone()), 0.0).unwrap();
        assert_eq!(sieved.automaton_rule().unwrap().sieve(), &sieve);
    }
}
