//! An automaton saved and restored exactly: its whole state as a checkpoint of kind
//! `"automaton"`, so that a restored automaton advances bit for bit as the original would have.
//!
//! State encoding ([`StateWriter`] fields, in order):
//!
//! | field                  | encoding                                                         |
//! |------------------------|------------------------------------------------------------------|
//! | height, columns        | `u64` each                                                       |
//! | lattice                | `u64` slice: row after row, `ceil(columns / 64)` words per row,  |
//! |                        | bit j of word k = column 64k + j, 1 = small, padding bits 0       |
//! | bond probabilities     | `f64` slice, `height - 1` values, bit for bit                    |
//! | rule                   | `u64` 0 for the thesis's rule, else the species S of the mixture |
//! |                        | rule followed by its sieve (`f64` slice, S × S) and remix (`f64`) |
//! | further planes         | only for S > 2: planes 1 to S − 2 of the lattice, each a `u64`   |
//! |                        | slice laid out as the lattice field (bit = species at most p)    |
//! | parity offset, step    | `u64` each                                                       |
//! | column words           | `u64` count, then per word: its 4 stream state words, its quiet  |
//! |                        | half-steps, the step it froze at (`u64::MAX` = not frozen)       |
//! | gates                  | `u64` 0 (none) or 1, then [`Gates::encode`]: the species (0 large, |
//! |                        | 1 small), the share passed (`f64`), the heights (`f64` slice), |
//! |                        | then per gate the count past it and the step it was passed at   |
//! |                        | (`u64::MAX` = not yet); bonds, counts required and reachability |
//! |                        | are rebuilt from these and the lattice, and checked against it  |
//!
//! The lattice field is plane 0 of the lattice: 1 where the site holds the smallest species
//! (small, for two species). A lattice of S > 2 species stores its other cumulative planes
//! after the rule, which says how many there are, so that states of two species are written
//! exactly as before; planes that are not nested (a site in plane p but not in plane p + 1)
//! are refused, naming `checkpoint`. The lattice is kept row-major rather than in the
//! automaton's own word layout, so a file stays readable whatever layout the kernel uses. The column words are those of the
//! automaton's random streams, numbered as [`crate::rng::stream`] numbers them.
//!
//! A save is counted, then written once into a buffer of its exact size ([`save_into`]), the
//! planes read straight from the column words, so it holds the state and one copy of its
//! bytes. A load reads the planes from the file's bytes into the new lattice and allocates
//! through the memory guard: a valid state too large for memory is [`Error::TooLarge`].
//! [`check_start`] checks a front end's start and seed against the state where that is cheap.

use crate::automaton::rule::Mixture;
use crate::automaton::{Automaton, Parts, WordParts};
use crate::checkpoint::{self, bad, Checkpoint, State, StateReader, StateWriter, LOAD_REDUCE};
use crate::error::{Error, Result};
use crate::init::{balanced_total, count_for_fraction};
use crate::init_mixture::cumulative_counts;
use crate::lattice::{Lattice, RowWordsError};
use crate::observe::Gates;
use crate::sieve::Sieve;
use crate::{Species, Start};

/// The checkpoint kind of an automaton.
pub const KIND: &str = "automaton";

/// Marks a column word that has not frozen.
const NOT_FROZEN: u64 = u64::MAX;

/// The parameters behind an automaton checkpoint's size.
pub const SAVE_REDUCE: &str = "columns or height";

/// Bytes of one column word's state in the encoding: 4 stream words, quiet half-steps, frozen at.
const WORD_STATE_BYTES: usize = 48;

/// What a checkpoint holds: the automaton, the gates it is timing (if any), and the front
/// end's description of it.
#[derive(Debug)]
pub struct Saved {
    /// The automaton, watching the bonds of `gates`.
    pub automaton: Automaton,
    /// The gates being timed, as far as they have got.
    pub gates: Option<Gates>,
    /// The front end's spec (UTF-8 JSON for Python).
    pub spec: String,
}

/// An automaton and the gates it times, as the state of a checkpoint.
#[derive(Debug, Clone, Copy)]
pub struct Encoded<'a> {
    /// The automaton.
    pub automaton: &'a Automaton,
    /// The gates it times, if any.
    pub gates: Option<&'a Gates>,
}

impl State for Encoded<'_> {
    fn write(&self, out: &mut StateWriter<'_>) {
        write_state(self.automaton, self.gates, out);
    }
}

/// The size in bytes of the checkpoint [`save`] writes, to allocate it in one piece.
pub fn saved_len(automaton: &Automaton, gates: Option<&Gates>, spec: &str) -> usize {
    checkpoint::encoded_len(KIND, spec, &Encoded { automaton, gates })
}

/// Write the checkpoint of the automaton and its `gates` holding `spec` into `buf`, which is
/// [`saved_len`] bytes long: the lattice is read straight into it, so saving takes the
/// checkpoint's bytes and no other copy of the state.
pub fn save_into(buf: &mut [u8], automaton: &Automaton, gates: Option<&Gates>, spec: &str) {
    checkpoint::write_into(buf, KIND, spec, &Encoded { automaton, gates });
}

/// The automaton's state, with the `gates` it times, as a checkpoint holding `spec`.
pub fn save(automaton: &Automaton, gates: Option<&Gates>, spec: &str) -> Result<Vec<u8>> {
    checkpoint::to_vec(KIND, spec, &Encoded { automaton, gates }, SAVE_REDUCE)
}

/// What a checkpoint of [`save`] holds.
pub fn load(bytes: &[u8]) -> Result<Saved> {
    let checkpoint = Checkpoint::from_bytes(bytes, KIND)?;
    let (automaton, gates) = decode(checkpoint.state).map_err(checkpoint::loading)?;
    Ok(Saved {
        automaton,
        gates,
        spec: checkpoint.spec,
    })
}

/// The state encoding of the table above, as a new vector (allocated fallibly).
pub fn encode(automaton: &Automaton, gates: Option<&Gates>) -> Result<Vec<u8>> {
    let state = Encoded { automaton, gates };
    let mut counter = StateWriter::counting();
    state.write(&mut counter);
    let mut bytes = crate::memory::zeroed_vec("the checkpoint", SAVE_REDUCE, counter.written())?;
    state.write(&mut StateWriter::into_slice(&mut bytes));
    Ok(bytes)
}

/// Write the state encoding of the table above.
pub fn write_state(automaton: &Automaton, gates: Option<&Gates>, out: &mut StateWriter<'_>) {
    let lattice = automaton.lattice();
    out.put_u64(lattice.height() as u64);
    out.put_u64(lattice.columns() as u64);
    put_plane(out, lattice, 0);
    out.put_f64s(automaton.probabilities());
    put_rule(out, automaton.mixture_rule());
    for plane in 1..lattice.planes() {
        put_plane(out, lattice, plane);
    }
    let parts = automaton.parts();
    out.put_u64(parts.parity_offset as u64);
    out.put_u64(parts.step);
    out.put_u64(parts.words.len() as u64);
    for word in &parts.words {
        word.stream.iter().for_each(|&s| out.put_u64(s));
        out.put_u64(u64::from(word.quiet_half_steps));
        out.put_u64(word.frozen_at.unwrap_or(NOT_FROZEN));
    }
    out.put_u64(u64::from(gates.is_some()));
    if let Some(gates) = gates {
        gates.encode(out);
    }
}

/// One cumulative plane of the lattice, row after row, read from the column words as it is
/// written (a counting writer reads nothing).
fn put_plane(out: &mut StateWriter<'_>, lattice: &Lattice, plane: usize) {
    let (rows, per_row) = (lattice.height(), lattice.row_words_per_row());
    out.put_word_rows(rows, per_row, |row| lattice.row_words(row, plane));
}

/// The automaton and gates of a state [`write_state`] wrote; anything inconsistent is an
/// [`Error::Checkpoint`]; a state too large for the memory available is [`Error::TooLarge`].
pub fn decode(state: &[u8]) -> Result<(Automaton, Option<Gates>)> {
    let mut input = StateReader::new(state);
    let (height, columns) = (input.usize()?, input.usize()?);
    Lattice::check_shape(height, columns).map_err(named)?;
    let per_plane = height * columns.div_ceil(crate::lattice::LANES);
    let mut planes = vec![plane_run(&mut input, height, columns, per_plane)?];
    let probabilities = input.f64s()?;
    let mixture = rule(&mut input).map_err(named)?;
    let species = mixture.as_ref().map_or(2, Mixture::species);
    for _ in 1..species - 1 {
        planes.push(plane_run(&mut input, height, columns, per_plane)?);
    }
    let row_bytes = 8 * columns.div_ceil(crate::lattice::LANES);
    let lattice = Lattice::from_row_words(height, columns, species, |plane, row| {
        &planes[plane][row * row_bytes..(row + 1) * row_bytes]
    })
    .map_err(named)?
    .map_err(|why| match why {
        RowWordsError::Padding { row } => bad(format!(
            "its lattice words do not make a {height} × {columns} lattice (row {row} has \
             bits past the last column)"
        )),
        RowWordsError::NotNested { plane } => bad(format!(
            "its lattice planes are not nested: a site of plane {plane} is missing from plane {}",
            plane + 1
        )),
    })?;
    let parity_offset = input.usize()?;
    let step = input.u64()?;
    let words = word_states(&mut input, state.len())?;
    let parts = Parts {
        parity_offset,
        step,
        words,
    };
    let mut automaton =
        Automaton::from_parts(lattice, &probabilities, mixture, parts).map_err(named)?;
    let gates = match input.u64()? {
        0 => None,
        1 => Some(Gates::decode(&mut input, automaton.lattice(), step)?),
        other => return Err(bad(format!("the gates flag is {other}, not 0 or 1"))),
    };
    input.finish()?;
    if let Some(gates) = &gates {
        automaton.watch(&gates.watched_bonds()).map_err(named)?;
    }
    Ok((automaton, gates))
}

/// The raw words of one plane, refused unless they are `height × columns` bits' worth.
fn plane_run<'a>(
    input: &mut StateReader<'a>,
    height: usize,
    columns: usize,
    words: usize,
) -> Result<&'a [u8]> {
    let run = input.word_run()?;
    if run.len() != 8 * words {
        return Err(bad(format!(
            "its lattice words do not make a {height} × {columns} lattice"
        )));
    }
    Ok(run)
}

/// The column words' states: a count, then each word's; bounded by the bytes present and
/// allocated fallibly before anything is read into it.
fn word_states(input: &mut StateReader<'_>, state_len: usize) -> Result<Vec<WordParts>> {
    let count = input.usize()?;
    if count > state_len / WORD_STATE_BYTES {
        return Err(bad("the state ends early"));
    }
    let mut words = crate::memory::empty_vec("loading the checkpoint", LOAD_REDUCE, count)?;
    for _ in 0..count {
        words.push(word_parts(input)?);
    }
    Ok(words)
}

/// A core error about a part of the state, as an error about the checkpoint; running out of
/// memory stays [`Error::TooLarge`], since the file is not at fault.
fn named(error: Error) -> Error {
    match error {
        Error::InvalidParameter { name, reason } => bad(format!("its {name}: {reason}")),
        other => other,
    }
}

/// Refuse a start and seed that the automaton cannot have come from, checked where it is
/// cheap: the amount of every species is conserved (particles only swap places within a
/// column), so the lattice must hold the start's amounts; and at step 0 the random streams
/// must be those the seed gives. (A later state's seed, and a start of the same amounts
/// laid out otherwise, would take a replay of the run to check.) The error names
/// `checkpoint` and the fact that disagrees.
pub fn check_start(automaton: &Automaton, start: &Start, seed: u64) -> Result<()> {
    let lattice = automaton.lattice();
    let expected = start_totals(lattice.height(), lattice.columns(), start)?;
    check_start_totals(automaton, &expected, seed)
}

/// [`check_start`] for a start that puts `expected` sites of the species up to p, for every
/// plane p, on the lattice (see [`start_totals`]; a given start's may be counted without
/// building it, e.g. by [`crate::lattice::packed_small_count`]).
pub fn check_start_totals(automaton: &Automaton, expected: &[u64], seed: u64) -> Result<()> {
    let held = plane_totals(automaton.lattice());
    if expected != held {
        return Err(bad(format!(
            "its lattice holds {held:?} of the smallest species (cumulative, plane by plane); \
             the spec's start gives {expected:?}: its phi0, fractions or init differ"
        )));
    }
    if automaton.step() == 0 && !automaton.streams_are_seeded_by(seed) {
        return Err(bad(format!(
            "its random streams at step 0 are not those of seed {seed}"
        )));
    }
    Ok(())
}

/// Sites of the species up to p, for every plane p, that `start` puts on a `height × columns`
/// lattice (what every later state of it holds too).
pub fn start_totals(height: usize, columns: usize, start: &Start) -> Result<Vec<u64>> {
    let (h, c) = (height as u64, columns as u64);
    Ok(match start {
        Start::Balanced { phi0 } => vec![balanced_total(height, columns, *phi0) as u64],
        Start::Layered { phi0 } => vec![count_for_fraction(*phi0, height) as u64 * c],
        Start::Mixture { fractions } if fractions.len() == 2 => {
            vec![balanced_total(height, columns, fractions[0]) as u64]
        }
        Start::Mixture { fractions } => cumulative_planes(fractions, columns, h),
        Start::MixtureLayered { fractions } => cumulative_planes(fractions, height, c),
        Start::Contaminant { species, rows } => {
            let rows = count_for_fraction(*rows, height) as u64;
            vec![match species {
                Species::Small => rows * c,
                Species::Large => (h - rows) * c,
            }]
        }
        Start::Given(lattice) => plane_totals(lattice),
    })
}

/// The cumulative counts of `fractions` over `n` sites, without the last (all sites), each
/// taken `times` times.
fn cumulative_planes(fractions: &[f64], n: usize, times: u64) -> Vec<u64> {
    let counts = cumulative_counts(fractions, n);
    counts[..counts.len() - 1]
        .iter()
        .map(|&count| count as u64 * times)
        .collect()
}

/// Sites of each cumulative plane of `lattice`.
fn plane_totals(lattice: &Lattice) -> Vec<u64> {
    let rows = lattice.row_counts();
    rows.chunks_exact(lattice.height())
        .map(|plane| plane.iter().sum())
        .collect()
}

/// The rule field: 0 for the thesis's rule, else the mixture's species, sieve and remix.
fn put_rule(out: &mut StateWriter<'_>, mixture: Option<&Mixture>) {
    match mixture {
        None => out.put_u64(0),
        Some(rule) => {
            out.put_u64(rule.species() as u64);
            out.put_f64s(rule.sieve().entries());
            out.put_f64(rule.remix());
        }
    }
}

/// The rule [`put_rule`] wrote, checked as [`Mixture::new`] checks a new one.
fn rule(input: &mut StateReader<'_>) -> Result<Option<Mixture>> {
    match input.usize()? {
        0 => Ok(None),
        species => {
            let sieve = input.f64s()?;
            Mixture::new(Sieve::new(species, &sieve)?, input.f64()?).map(Some)
        }
    }
}

fn word_parts(input: &mut StateReader<'_>) -> Result<WordParts> {
    let stream = [input.u64()?, input.u64()?, input.u64()?, input.u64()?];
    let quiet = input.u64()?;
    let frozen_at = input.u64()?;
    Ok(WordParts {
        stream,
        quiet_half_steps: u8::try_from(quiet).map_err(|_| bad("a quiet count is out of range"))?,
        frozen_at: (frozen_at != NOT_FROZEN).then_some(frozen_at),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{bond_probabilities, BondRule, Shape};
    use crate::spec::{RuleSpec, RunSpec};
    use crate::{initial_lattice, Species, Start};

    fn sample() -> Automaton {
        let lattice = initial_lattice(9, 300, Start::Balanced { phi0: 0.4 }, 3).unwrap();
        let p = bond_probabilities(Shape::Bagnold, 0.7, 9, BondRule::Centred);
        let mut automaton =
            Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 1, 5).unwrap())
                .unwrap();
        automaton.advance(13, &[]);
        automaton
    }

    #[test]
    fn a_state_round_trips_exactly() {
        let automaton = sample();
        let bytes = save(&automaton, None, "{}").unwrap();
        let Saved {
            automaton: restored,
            gates,
            spec,
        } = load(&bytes).unwrap();
        assert_eq!(spec, "{}");
        assert!(gates.is_none());
        assert_eq!(restored.lattice(), automaton.lattice());
        assert_eq!(restored.parts(), automaton.parts());
        assert_eq!(restored.probabilities(), automaton.probabilities());
    }

    #[test]
    fn start_totals_are_what_every_start_puts_on_the_lattice() {
        let starts = || {
            [
                Start::Balanced { phi0: 0.37 },
                Start::Layered { phi0: 0.37 },
                Start::Mixture {
                    fractions: vec![0.4, 0.6],
                },
                Start::Mixture {
                    fractions: vec![0.2, 0.3, 0.5],
                },
                Start::MixtureLayered {
                    fractions: vec![0.4, 0.6],
                },
                Start::MixtureLayered {
                    fractions: vec![0.25, 0.15, 0.6],
                },
                Start::Contaminant {
                    species: Species::Large,
                    rows: 0.1,
                },
                Start::Contaminant {
                    species: Species::Small,
                    rows: 0.2,
                },
            ]
        };
        for (height, columns) in [(13, 150), (16, 128), (7, 33)] {
            for start in starts() {
                let expected = start_totals(height, columns, &start).unwrap();
                let lattice = initial_lattice(height, columns, start.clone(), 9).unwrap();
                assert_eq!(
                    expected,
                    plane_totals(&lattice),
                    "{start:?} {height} × {columns}"
                );
            }
        }
    }

    #[test]
    fn a_start_or_seed_the_state_did_not_come_from_is_refused() {
        let lattice = initial_lattice(9, 300, Start::Balanced { phi0: 0.4 }, 3).unwrap();
        let p = bond_probabilities(Shape::Bagnold, 0.7, 9, BondRule::Centred);
        let fresh =
            Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 1, 5).unwrap())
                .unwrap();
        check_start(&fresh, &Start::Balanced { phi0: 0.4 }, 5).unwrap();
        let err = check_start(&fresh, &Start::Balanced { phi0: 0.5 }, 5).unwrap_err();
        assert!(err.to_string().contains("the spec's start gives"), "{err}");
        let err = check_start(&fresh, &Start::Balanced { phi0: 0.4 }, 6).unwrap_err();
        assert!(err.to_string().contains("seed 6"), "{err}");
        // later the streams have moved on: only the amounts are checked
        let later = sample();
        check_start(&later, &Start::Balanced { phi0: 0.4 }, 99).unwrap();
    }

    #[test]
    fn a_state_large_enough_to_be_written_in_parallel_round_trips_exactly() {
        // 64 rows of 70,001 columns: 64 × 1094 row words, past the parallel threshold
        let (height, columns) = (64, 70_001);
        let lattice =
            Lattice::from_fn(height, columns, |r, c| (r * 7919 + c * 104_729) % 3 == 0).unwrap();
        let p = bond_probabilities(Shape::Bagnold, 0.7, height, BondRule::Centred);
        let automaton =
            Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 0, 5).unwrap())
                .unwrap();
        let restored = load(&save(&automaton, None, "{}").unwrap())
            .unwrap()
            .automaton;
        assert_eq!(restored.lattice(), automaton.lattice());
        assert_eq!(restored.parts(), automaton.parts());
    }

    #[test]
    fn impossible_states_are_refused_by_name() {
        let automaton = sample();
        let mut parts = automaton.parts();
        parts.words[0].quiet_half_steps = 2; // frozen, yet no step it froze at
        let err = Automaton::from_parts(
            automaton.lattice().clone(),
            automaton.probabilities(),
            None,
            parts,
        )
        .unwrap_err();
        assert!(matches!(err, Error::Checkpoint { .. }), "{err}");
        assert!(err.to_string().contains("checkpoint"), "{err}");
        let mut parts = automaton.parts();
        parts.words.pop();
        assert!(Automaton::from_parts(
            automaton.lattice().clone(),
            automaton.probabilities(),
            None,
            parts
        )
        .is_err());
        let err = Automaton::from_parts(
            automaton.lattice().clone(),
            &[0.5; 3],
            None,
            automaton.parts(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("profile"), "{err}");
    }
}
