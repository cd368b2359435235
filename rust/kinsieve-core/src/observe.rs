//! What a run records: profiles at chosen steps, and 90% gate crossings.
//!
//! Nothing here stores lattices. Profiles are popcounts of rows taken at the record steps;
//! gates are counted from the swaps across one bond per gate, since a swap is the only way a
//! particle crosses a bond and every swap moves a small particle down and a large one up.

use crate::checkpoint::{bad, StateReader, StateWriter};
use crate::error::{short, Error, Result};
use crate::lattice::Lattice;
use crate::memory::{check_size, copied_vec, empty_vec};

/// Largest number of steps a run may take: record steps are handed out as signed 64-bit
/// integers.
pub const MAX_STEPS: u64 = i64::MAX as u64;

/// Bytes one gate takes, in the core and in the arrays handed back per gate.
pub const BYTES_PER_GATE: u128 = 128;

/// Number of records of a run of `steps` steps recording every `record_every` steps: the
/// start, every `record_every` steps, and the last step (at most this many).
pub fn record_count(steps: u64, record_every: u64) -> Result<u64> {
    if record_every == 0 {
        return Err(Error::invalid(
            "record_every",
            "must be at least 1 (record every step)",
        ));
    }
    if steps > MAX_STEPS {
        return Err(Error::invalid(
            "steps",
            format!("must be at most 2**63 - 1 = {MAX_STEPS}, got {steps}"),
        ));
    }
    Ok((steps / record_every).saturating_add(2))
}

/// The steps at which a run of `steps` steps records its state: 0, every `record_every`
/// steps, and the last step. Refused when the records of `height` rows would not fit in memory.
pub fn record_steps(steps: u64, record_every: u64, height: usize) -> Result<Vec<u64>> {
    record_steps_from(0, steps, record_every, height)
}

/// The steps at which a run from step `begin` to `begin + steps` records its state, on an
/// absolute schedule: `begin` itself only when it is 0 (a later run's start is the end of the
/// run before it), every multiple of `record_every` after `begin`, and the last step. So runs
/// that end on multiples of `record_every` join into the records of one run straight through.
pub fn record_steps_from(
    begin: u64,
    steps: u64,
    record_every: u64,
    height: usize,
) -> Result<Vec<u64>> {
    let records = record_count(steps, record_every)?;
    let end = begin
        .checked_add(steps)
        .filter(|&end| end <= MAX_STEPS)
        .ok_or_else(|| {
            Error::invalid(
                "steps",
                format!("step {begin} + {steps} would pass 2**63 - 1 = {MAX_STEPS}"),
            )
        })?;
    check_size(
        "the recorded profiles",
        "record_every",
        records as u128 * (height as u128 + 1) * 8,
    )?;
    let mut out = empty_vec("the record steps", "record_every", records as usize)?;
    let first = if begin == 0 {
        0
    } else {
        (begin / record_every + 1).saturating_mul(record_every)
    };
    if first <= end {
        out.extend((first..=end).step_by(record_every as usize));
    }
    if begin < end && out.last() != Some(&end) || begin == 0 && out.is_empty() {
        out.push(end);
    }
    Ok(out)
}

/// The species whose crossing of a gate is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Species {
    /// Large particles rising: past gate d when their row centre is above d.
    Large,
    /// Small particles sinking: past gate d when their row centre is below d.
    Small,
}

impl Species {
    /// Parse `"large"` or `"small"`.
    pub fn from_name(name: &str) -> Result<Species> {
        match name {
            "large" => Ok(Species::Large),
            "small" => Ok(Species::Small),
            other => Err(Error::invalid(
                "species",
                format!("unknown species {other:?}; expected \"large\" or \"small\""),
            )),
        }
    }
}

/// One gate: where it is counted and how many particles must be past it.
#[derive(Debug, Clone, PartialEq)]
struct Gate {
    /// Bond whose swaps carry particles past the gate; `None` when the gate is beyond a wall.
    bond: Option<usize>,
    /// Position of `bond` among the watched bonds, whose flux this gate reads.
    slot: Option<usize>,
    past: u64,
    required: u64,
    reached_at: Option<u64>,
    reachable: bool,
}

/// A set of gates for one species, advanced by the swap flux of each step.
///
/// Several gates may sit on the same bond (gates closer than a row apart); the bond is then
/// watched once and every one of those gates reads its flux.
#[derive(Debug, Clone, PartialEq)]
pub struct Gates {
    gates: Vec<Gate>,
    /// The distinct bonds the gates sit on, ascending.
    watched: Vec<usize>,
    /// What the gates were made of, kept so that a checkpoint stores them once and rebuilds
    /// everything else from them.
    made_of: GateRequest,
}

/// The request a set of gates was made from: the species timed, the share of it that must be
/// past, and the gates' heights.
#[derive(Debug, Clone, PartialEq)]
pub struct GateRequest {
    /// The species timed.
    pub species: Species,
    /// The share of it that must be past a gate.
    pub passed: f64,
    /// The gates' heights ζ, in the order given.
    pub heights: Vec<f64>,
}

impl Gates {
    /// Gates at heights `heights` (ζ in [0, 1]) for `species`, passed when a fraction `passed`
    /// of that species in `lattice` is past them.
    pub fn new(species: Species, heights: &[f64], passed: f64, lattice: &Lattice) -> Result<Gates> {
        Gates::new_at(species, heights, passed, lattice, 0)
    }

    /// [`Gates::new`] for a lattice at step `step`: a gate already passed is passed at `step`.
    pub fn new_at(
        species: Species,
        heights: &[f64],
        passed: f64,
        lattice: &Lattice,
        step: u64,
    ) -> Result<Gates> {
        if !(passed.is_finite() && passed > 0.0 && passed <= 1.0) {
            return Err(Error::invalid(
                "passed",
                format!("must lie in (0, 1], got {}", short(passed)),
            ));
        }
        check_size(
            "the gates",
            "the number of gates",
            heights.len() as u128 * BYTES_PER_GATE,
        )?;
        let (h, columns) = (lattice.height(), lattice.columns() as u64);
        let small_rows = lattice.row_counts();
        let species_in_row: Vec<u64> = match species {
            Species::Small => small_rows,
            Species::Large => small_rows.iter().map(|s| columns - s).collect(),
        };
        let total: u64 = species_in_row.iter().sum();
        let columns_holding = columns_holding(species, lattice);
        let gates = heights
            .iter()
            .map(|&d| {
                if !(d.is_finite() && (0.0..=1.0).contains(&d)) {
                    return Err(Error::invalid(
                        "gates",
                        format!("gate heights must lie in [0, 1], got {}", short(d)),
                    ));
                }
                // `split` rows lie on the lower side of the gate; the bond just below row
                // `split` is the one particles cross to get past it.
                let (split, past_rows) = match species {
                    Species::Small => {
                        let split = rows_with_centre(h, |c| c < d);
                        (split, 0..split)
                    }
                    Species::Large => {
                        let split = rows_with_centre(h, |c| c <= d);
                        (split, split..h)
                    }
                };
                let required = required_count(passed, total);
                let room = past_rows.len() as u64;
                let most_possible: u64 = (0u64..)
                    .zip(&columns_holding)
                    .map(|(held, &count)| count * held.min(room))
                    .sum();
                Ok(Gate {
                    bond: (split > 0 && split < h).then(|| split - 1),
                    slot: None,
                    past: species_in_row[past_rows].iter().sum(),
                    required,
                    reached_at: None,
                    reachable: most_possible >= required && total > 0,
                })
            })
            .collect::<Result<Vec<Gate>>>()?;
        let made_of = GateRequest {
            species,
            passed,
            heights: heights.to_vec(),
        };
        let mut gates = Gates::watching_each_bond_once(gates, made_of);
        gates.mark_reached(step);
        Ok(gates)
    }

    /// A copy of the gates, allocated fallibly: a million gates copied for a run cannot abort
    /// the process when memory is short.
    pub fn try_clone(&self) -> Result<Gates> {
        const WHAT: &str = "a copy of the gates";
        const REDUCE: &str = "the number of gates";
        Ok(Gates {
            gates: copied_vec(WHAT, REDUCE, &self.gates)?,
            watched: copied_vec(WHAT, REDUCE, &self.watched)?,
            made_of: GateRequest {
                species: self.made_of.species,
                passed: self.made_of.passed,
                heights: copied_vec(WHAT, REDUCE, &self.made_of.heights)?,
            },
        })
    }

    /// Write the gates' state (for a checkpoint): what they were made of (species, 0 = large
    /// and 1 = small; the share passed; the heights) and per gate only what that and the
    /// lattice do not determine: the count past it and the step it was passed at
    /// (`u64::MAX` = not yet).
    pub fn encode(&self, out: &mut StateWriter<'_>) {
        out.put_u64(match self.made_of.species {
            Species::Large => 0,
            Species::Small => 1,
        });
        out.put_f64(self.made_of.passed);
        out.put_f64s(&self.made_of.heights);
        for gate in &self.gates {
            out.put_u64(gate.past);
            out.put_u64(gate.reached_at.unwrap_or(NOT_REACHED));
        }
    }

    /// The gates [`Gates::encode`] wrote for `lattice` at step `step`: rebuilt from their
    /// request as [`Gates::new_at`] builds them, then checked against what was stored. The
    /// count past a gate is the count of the species in the rows past it (particles cross a
    /// bond only by swapping across it), and a gate is passed at a step no later than `step`
    /// exactly when it can be and that count has reached the one required; a state that
    /// says otherwise is refused, naming `checkpoint`.
    pub fn decode(input: &mut StateReader<'_>, lattice: &Lattice, step: u64) -> Result<Gates> {
        let species = match input.u64()? {
            0 => Species::Large,
            1 => Species::Small,
            other => return Err(bad(format!("the gates' species is {other}, not 0 or 1"))),
        };
        let passed = input.f64()?;
        let heights = input.f64s()?;
        let mut gates = Gates::new_at(species, &heights, passed, lattice, step)
            .map_err(|e| bad(format!("its gates: {e}")))?;
        for (i, gate) in gates.gates.iter_mut().enumerate() {
            let (past, reached_at) = (input.u64()?, input.u64()?);
            if past != gate.past {
                return Err(bad(format!(
                    "gate {i} counts {past} particles past it, the lattice {}",
                    gate.past
                )));
            }
            gate.reached_at = stored_passing(i, gate, reached_at, step)?;
        }
        Ok(gates)
    }

    /// Watch every bond that carries a gate exactly once, and point each gate at its slot.
    fn watching_each_bond_once(mut gates: Vec<Gate>, made_of: GateRequest) -> Gates {
        let mut watched: Vec<usize> = gates.iter().filter_map(|g| g.bond).collect();
        watched.sort_unstable();
        watched.dedup();
        for gate in &mut gates {
            gate.slot = gate.bond.map(|b| {
                watched
                    .binary_search(&b)
                    .expect("every gate's bond is watched")
            });
        }
        Gates {
            gates,
            watched,
            made_of,
        }
    }

    /// What the gates were made of.
    pub fn request(&self) -> &GateRequest {
        &self.made_of
    }

    /// The bonds to watch, each once, ascending (gates beyond a wall watch nothing). At most
    /// `height - 1` whatever the number of gates.
    pub fn watched_bonds(&self) -> Vec<usize> {
        self.watched.clone()
    }

    /// Feed the flux of consecutive steps starting after step `first`: `flux` is
    /// `steps × watched_bonds().len()`, as tallied by the automaton.
    pub fn absorb(&mut self, first: u64, flux: &[u64]) {
        let watched = self.watched.len();
        if watched == 0 {
            return;
        }
        for (i, step_flux) in flux.chunks_exact(watched).enumerate() {
            for gate in self.gates.iter_mut() {
                if let Some(slot) = gate.slot {
                    gate.past += step_flux[slot];
                }
            }
            self.mark_reached(first + i as u64 + 1);
        }
    }

    fn mark_reached(&mut self, step: u64) {
        for gate in &mut self.gates {
            if gate.reached_at.is_none() && gate.reachable && gate.past >= gate.required {
                gate.reached_at = Some(step);
            }
        }
    }

    /// True when every gate that can be passed has been.
    pub fn all_settled(&self) -> bool {
        self.gates
            .iter()
            .all(|g| g.reached_at.is_some() || !g.reachable)
    }

    /// Step at which each gate was passed, `None` where it was not (yet).
    pub fn reached_at(&self) -> Vec<Option<u64>> {
        self.gates.iter().map(|g| g.reached_at).collect()
    }

    /// Whether each gate can be passed at all, even by a fully segregated lattice.
    pub fn reachable(&self) -> Vec<bool> {
        self.gates.iter().map(|g| g.reachable).collect()
    }
}

/// Marks a gate not passed yet in a checkpoint.
const NOT_REACHED: u64 = u64::MAX;

/// The stored passing step of gate `i`, rebuilt as `gate` at step `step`, when it is possible:
/// not after `step`, only for a gate that can be passed and whose count has reached the one
/// required (counts only grow: gates are not timed with remixing), and none for a gate whose
/// count has reached it (it would have been marked passed when it did).
fn stored_passing(i: usize, gate: &Gate, stored: u64, step: u64) -> Result<Option<u64>> {
    match (stored, gate.reached_at) {
        (NOT_REACHED, None) => Ok(None),
        (NOT_REACHED, Some(_)) => Err(bad(format!(
            "gate {i} is not marked passed, yet {} of the {} required are past it",
            gate.past, gate.required
        ))),
        (at, _) if at > step => Err(bad(format!(
            "gate {i} is marked passed at step {at}, after the state's step {step}"
        ))),
        (at, _) if !gate.reachable => Err(bad(format!(
            "gate {i} is marked passed at step {at}, yet no lattice can pass it"
        ))),
        (at, None) => Err(bad(format!(
            "gate {i} is marked passed at step {at}, yet only {} of the {} required are past it",
            gate.past, gate.required
        ))),
        (at, _) => Ok(Some(at)),
    }
}

/// Number of rows whose centre (i + ½)/h satisfies `keep` (a prefix of the rows).
fn rows_with_centre(h: usize, keep: impl Fn(f64) -> bool) -> usize {
    (0..h)
        .filter(|&i| keep((i as f64 + 0.5) / h as f64))
        .count()
}

/// Smallest count that is at least a fraction `passed` of `total`, robust to round-off
/// (0.9 · 1000 must ask for 900, not 901).
fn required_count(passed: f64, total: u64) -> u64 {
    let exact = passed * total as f64;
    let nearest = exact.round();
    if (exact - nearest).abs() <= 1e-9 * exact.max(1.0) {
        nearest as u64
    } else {
        exact.ceil() as u64
    }
}

/// How many columns hold 0, 1, …, height particles of `species`: what the reachability of
/// every gate needs, in memory that grows with the height only (not one count per column).
fn columns_holding(species: Species, lattice: &Lattice) -> Vec<u64> {
    let h = lattice.height();
    let mut histogram = vec![0u64; h + 1];
    for column in 0..lattice.columns() {
        let small = (0..h).filter(|&row| lattice.get(row, column)).count();
        let held = match species {
            Species::Small => small,
            Species::Large => h - small,
        };
        histogram[held] += 1;
    }
    histogram
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_steps_cover_start_and_end() {
        assert_eq!(record_steps(10, 4, 3).unwrap(), vec![0, 4, 8, 10]);
        assert_eq!(record_steps(8, 4, 3).unwrap(), vec![0, 4, 8]);
        assert_eq!(record_steps(0, 1, 3).unwrap(), vec![0]);
        assert!(record_steps(5, 0, 3).is_err());
    }

    #[test]
    fn later_runs_record_on_the_absolute_schedule() {
        assert_eq!(record_steps_from(8, 5, 4, 3).unwrap(), vec![12, 13]);
        assert_eq!(record_steps_from(10, 6, 4, 3).unwrap(), vec![12, 16]);
        assert_eq!(record_steps_from(9, 2, 4, 3).unwrap(), vec![11]);
        assert_eq!(record_steps_from(9, 0, 4, 3).unwrap(), Vec::<u64>::new());
        assert!(record_steps_from(MAX_STEPS, 1, 4, 3).is_err());
        // two runs that end on multiples of record_every join into one straight run
        let mut joined = record_steps(8, 4, 3).unwrap();
        joined.extend(record_steps_from(8, 10, 4, 3).unwrap());
        assert_eq!(joined, record_steps(18, 4, 3).unwrap());
    }

    #[test]
    fn required_count_ignores_round_off() {
        assert_eq!(required_count(0.9, 1000), 900);
        assert_eq!(required_count(0.9, 1001), 901);
        assert_eq!(required_count(0.1 * 9.0, 10), 9);
    }

    #[test]
    fn gates_count_the_initial_state() {
        // 10 rows, large in the bottom 2 rows: a gate at 0.1 has half of them past already;
        // past 0.75 at most 2 of 10 rows, short of 90% of 8 particles; row 8's centre 0.85
        // is not above a gate at 0.85.
        let lattice = Lattice::from_fn(10, 4, |r, _| r >= 2).unwrap();
        let gates =
            Gates::new(Species::Large, &[0.0, 0.1, 0.5, 0.75, 0.85], 0.9, &lattice).unwrap();
        assert_eq!(gates.reached_at(), vec![Some(0), None, None, None, None]);
        assert_eq!(gates.reachable(), vec![true, true, true, true, false]);
        assert_eq!(gates.watched_bonds(), vec![0, 4, 7, 8]);
        // small sinking from the top rows: a gate at 0.95 counts rows 0..9 as past.
        let lattice = Lattice::from_fn(10, 4, |r, _| r >= 8).unwrap();
        let gates = Gates::new(Species::Small, &[0.95, 0.5, 0.05], 0.5, &lattice).unwrap();
        assert_eq!(gates.reached_at(), vec![Some(0), None, None]);
        assert_eq!(gates.reachable(), vec![true, true, false]);
    }

    #[test]
    fn gates_sharing_a_bond_each_get_their_own_time() {
        // 20 rows: gates at 0.5 and 0.52 both sit on bond 9 (the row centres 0.475 and 0.525
        // straddle both); the bond is watched once and both gates read its flux.
        let lattice = Lattice::from_fn(20, 8, |r, _| r >= 2).unwrap();
        let mut gates = Gates::new(Species::Large, &[0.5, 0.52, 0.3], 0.5, &lattice).unwrap();
        assert_eq!(gates.watched_bonds(), vec![5, 9]);
        let alone = |d: f64| Gates::new(Species::Large, &[d], 0.5, &lattice).unwrap();
        let (mut at_half, mut at_052) = (alone(0.5), alone(0.52));
        assert_eq!(at_half.watched_bonds(), vec![9]);
        // 8 large particles must cross bond 9 (half of the 16 in the bottom two rows); bond 5
        // carries 9 at step 1, bond 9 carries 4 at steps 2 and 3.
        let shared = [9, 0, 0, 4, 0, 4];
        gates.absorb(0, &shared);
        at_half.absorb(0, &[0, 4, 4]);
        at_052.absorb(0, &[0, 4, 4]);
        assert_eq!(gates.reached_at(), vec![Some(3), Some(3), Some(1)]);
        assert_eq!(at_half.reached_at(), vec![Some(3)]);
        assert_eq!(at_052.reached_at(), vec![Some(3)]);
    }
}
