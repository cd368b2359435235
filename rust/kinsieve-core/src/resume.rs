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
//! | gates                  | `u64` 0 (none) or 1, then [`Gates::encode`]: per gate its bond,  |
//! |                        | the count past it and the count required, the step it was passed |
//! |                        | at (`u64::MAX` = not yet) and whether it can be passed           |
//!
//! The lattice field is plane 0 of the lattice: 1 where the site holds the smallest species
//! (small, for two species). A lattice of S > 2 species stores its other cumulative planes
//! after the rule, which says how many there are, so that states of two species are written
//! exactly as before; planes that are not nested (a site in plane p but not in plane p + 1)
//! are refused, naming `checkpoint`. The lattice is kept row-major rather than in the
//! automaton's own word layout, so a file stays readable whatever layout the kernel uses. The column words are those of the
//! automaton's random streams, numbered as [`crate::rng::stream`] numbers them.

use crate::automaton::{Automaton, Parts, WordParts};
use crate::bitmatrix::BitMatrix;
use crate::checkpoint::{bad, Checkpoint, StateReader, StateWriter};
use crate::error::Result;
use crate::lattice::{Lattice, LANES};
use crate::observe::Gates;
use crate::rule::Mixture;

/// The checkpoint kind of an automaton.
pub const KIND: &str = "automaton";

/// Marks a column word that has not frozen.
const NOT_FROZEN: u64 = u64::MAX;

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

/// The automaton's state, with the `gates` it times, as a checkpoint holding `spec`.
pub fn save(automaton: &Automaton, gates: Option<&Gates>, spec: &str) -> Result<Vec<u8>> {
    let checkpoint = Checkpoint {
        kind: KIND.into(),
        spec: spec.into(),
        state: encode(automaton, gates)?,
    };
    Ok(checkpoint.to_bytes())
}

/// What a checkpoint of [`save`] holds.
pub fn load(bytes: &[u8]) -> Result<Saved> {
    let checkpoint = Checkpoint::from_bytes(bytes, KIND)?;
    let (automaton, gates) = decode(&checkpoint.state)?;
    Ok(Saved {
        automaton,
        gates,
        spec: checkpoint.spec,
    })
}

/// The state encoding of the table above.
pub fn encode(automaton: &Automaton, gates: Option<&Gates>) -> Result<Vec<u8>> {
    let lattice = automaton.lattice();
    let mut out = StateWriter::default();
    out.put_u64(lattice.height() as u64);
    out.put_u64(lattice.columns() as u64);
    let planes = plane_words(lattice)?;
    out.put_u64s(&planes[0]);
    out.put_f64s(automaton.probabilities());
    put_rule(&mut out, automaton.mixture_rule());
    for plane in &planes[1..] {
        out.put_u64s(plane);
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
        gates.encode(&mut out);
    }
    Ok(out.into_bytes())
}

/// The automaton and gates of a state [`encode`] wrote; anything inconsistent is refused,
/// naming `checkpoint`.
pub fn decode(state: &[u8]) -> Result<(Automaton, Option<Gates>)> {
    let mut input = StateReader::new(state);
    let (height, columns) = (input.usize()?, input.usize()?);
    Lattice::check_shape(height, columns).map_err(|e| bad(format!("its lattice: {e}")))?;
    let first = plane_matrix(height, columns, input.u64s()?)?;
    let probabilities = input.f64s()?;
    let mixture = rule(&mut input).map_err(named)?;
    let species = mixture.as_ref().map_or(2, Mixture::species);
    let lattice = if species == 2 {
        Lattice::from_bitmatrix(&first)?
    } else {
        let mut planes = vec![first];
        for _ in 1..species - 1 {
            planes.push(plane_matrix(height, columns, input.u64s()?)?);
        }
        lattice_of_planes(&planes)?
    };
    let parity_offset = input.usize()?;
    let step = input.u64()?;
    let count = input.usize()?;
    // Bounded by the bytes present before anything is allocated for it.
    let words = (0..count.min(state.len() / 48))
        .map(|_| word_parts(&mut input))
        .collect::<Result<Vec<WordParts>>>()?;
    if words.len() != count {
        return Err(bad("the state ends early"));
    }
    let gates = match input.u64()? {
        0 => None,
        1 => Some(Gates::decode(&mut input)?),
        other => return Err(bad(format!("the gates flag is {other}, not 0 or 1"))),
    };
    input.finish()?;
    let parts = Parts {
        parity_offset,
        step,
        words,
    };
    let mut automaton =
        Automaton::from_parts(lattice, &probabilities, mixture, parts).map_err(named)?;
    if let Some(gates) = &gates {
        automaton.watch(&gates.watched_bonds()).map_err(named)?;
    }
    Ok((automaton, gates))
}

/// A core error about a part of the state, as an error about the checkpoint.
fn named(error: crate::Error) -> crate::Error {
    match error {
        crate::Error::InvalidParameter { name, reason } if name != "checkpoint" => {
            bad(format!("its {name}: {reason}"))
        }
        other => other,
    }
}

/// The rule field: 0 for the thesis's rule, else the mixture's species, sieve and remix.
fn put_rule(out: &mut StateWriter, mixture: Option<&Mixture>) {
    match mixture {
        None => out.put_u64(0),
        Some(rule) => {
            out.put_u64(rule.species() as u64);
            out.put_f64s(rule.sieve());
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
            Mixture::new(species, &sieve, input.f64()?).map(Some)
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

/// The lattice's cumulative planes row-major, 64 columns per word (bit j of word k = column
/// 64k + j): plane p is 1 where the species index is at most p (plane 0: 1 = small).
fn plane_words(lattice: &Lattice) -> Result<Vec<Vec<u64>>> {
    let sites = if lattice.species() == 2 {
        lattice.try_to_bytes()?
    } else {
        lattice.try_to_species()?
    };
    let columns = lattice.columns();
    let in_plane = |site: u8, plane: usize| {
        if lattice.species() == 2 {
            site == 1
        } else {
            usize::from(site) <= plane
        }
    };
    (0..lattice.planes())
        .map(|plane| {
            let mut words = Vec::new();
            words
                .try_reserve_exact(lattice.height() * columns.div_ceil(LANES))
                .map_err(|_| crate::Error::TooLarge {
                    what: "the checkpoint",
                    reduce: "columns",
                    bytes: (lattice.height() * columns.div_ceil(LANES) * 8) as u128,
                    available: crate::memory::available_bytes(),
                })?;
            for row in sites.chunks_exact(columns) {
                words.extend(row.chunks(LANES).map(|block| {
                    block.iter().enumerate().fold(0u64, |word, (j, &site)| {
                        word | u64::from(in_plane(site, plane)) << j
                    })
                }));
            }
            Ok(words)
        })
        .collect()
}

/// One plane's row words as a `height × columns` bit matrix, refused naming `checkpoint` when
/// they do not make one.
fn plane_matrix(height: usize, columns: usize, words: Vec<u64>) -> Result<BitMatrix> {
    BitMatrix::from_words(height, columns, words).ok_or_else(|| {
        bad(format!(
            "its lattice words do not make a {height} × {columns} lattice"
        ))
    })
}

/// The lattice of `planes.len() + 1` species whose cumulative planes these are; planes that
/// are not nested are refused, naming `checkpoint`.
fn lattice_of_planes(planes: &[BitMatrix]) -> Result<Lattice> {
    let (height, columns) = (planes[0].rows(), planes[0].cols());
    for (p, pair) in planes.windows(2).enumerate() {
        let nested = (0..height).all(|row| {
            let (lower, upper) = (pair[0].row_words(row), pair[1].row_words(row));
            lower.iter().zip(upper).all(|(a, b)| a & !b == 0)
        });
        if !nested {
            return Err(bad(format!(
                "its lattice planes are not nested: a site of plane {p} is missing from plane {}",
                p + 1
            )));
        }
    }
    let mut sites = crate::memory::zeroed_vec::<u8>("the checkpoint", "columns", height * columns)?;
    for (row, line) in sites.chunks_exact_mut(columns).enumerate() {
        for (column, site) in line.iter_mut().enumerate() {
            // the species is the number of planes the site is not in (they are nested)
            let outside = planes.iter().filter(|m| !m.get(row, column)).count();
            *site = outside as u8;
        }
    }
    Lattice::from_species(height, columns, planes.len() + 1, &sites)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{bond_probabilities, BondRule, Shape};
    use crate::{initial_lattice, Start};

    fn sample() -> Automaton {
        let lattice = initial_lattice(9, 300, Start::Balanced { phi0: 0.4 }, 3).unwrap();
        let p = bond_probabilities(Shape::Bagnold, 0.7, 9, BondRule::Centred);
        let mut automaton = Automaton::new(lattice, &p, &[], 1, 5).unwrap();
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
