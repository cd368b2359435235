//! What a run records: profiles at chosen steps, and 90% gate crossings.
//!
//! Nothing here stores lattices. Profiles are popcounts of rows taken at the record steps;
//! gates are counted from the swaps across one bond per gate, since a swap is the only way a
//! particle crosses a bond and every swap moves a small particle down and a large one up.

use crate::error::{check_size, Error, Result};
use crate::lattice::Lattice;

/// The steps at which a run of `steps` steps records its state: 0, every `record_every`
/// steps, and the last step.
pub fn record_steps(steps: u64, record_every: u64, height: usize) -> Result<Vec<u64>> {
    if record_every == 0 {
        return Err(Error::invalid(
            "record_every",
            "must be at least 1 (record every step)",
        ));
    }
    let records = (steps / record_every).saturating_add(2);
    check_size(
        "the recorded profiles",
        records as u128 * height as u128 * 8,
    )?;
    let mut out: Vec<u64> = (0..=steps).step_by(record_every as usize).collect();
    if out.last() != Some(&steps) {
        out.push(steps);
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
    past: u64,
    required: u64,
    reached_at: Option<u64>,
    reachable: bool,
}

/// A set of gates for one species, advanced by the swap flux of each step.
#[derive(Debug, Clone, PartialEq)]
pub struct Gates {
    gates: Vec<Gate>,
}

impl Gates {
    /// Gates at heights `heights` (ζ in [0, 1]) for `species`, passed when a fraction `passed`
    /// of that species in `lattice` is past them.
    pub fn new(species: Species, heights: &[f64], passed: f64, lattice: &Lattice) -> Result<Gates> {
        if !(passed.is_finite() && passed > 0.0 && passed <= 1.0) {
            return Err(Error::invalid(
                "passed",
                format!("must lie in (0, 1], got {passed}"),
            ));
        }
        let (h, columns) = (lattice.height(), lattice.columns() as u64);
        let small_rows = lattice.row_counts();
        let species_in_row: Vec<u64> = match species {
            Species::Small => small_rows,
            Species::Large => small_rows.iter().map(|s| columns - s).collect(),
        };
        let total: u64 = species_in_row.iter().sum();
        let per_column = species_per_column(species, lattice);
        let gates = heights
            .iter()
            .map(|&d| {
                if !(d.is_finite() && (0.0..=1.0).contains(&d)) {
                    return Err(Error::invalid(
                        "gates",
                        format!("gate heights must lie in [0, 1], got {d}"),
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
                let most_possible: u64 = per_column
                    .iter()
                    .map(|&c| c.min(past_rows.len() as u64))
                    .sum();
                Ok(Gate {
                    bond: (split > 0 && split < h).then(|| split - 1),
                    past: species_in_row[past_rows].iter().sum(),
                    required,
                    reached_at: None,
                    reachable: most_possible >= required && total > 0,
                })
            })
            .collect::<Result<Vec<Gate>>>()?;
        let mut gates = Gates { gates };
        gates.mark_reached(0);
        Ok(gates)
    }

    /// The bonds to watch, one per gate (gates beyond a wall watch nothing).
    pub fn watched_bonds(&self) -> Vec<usize> {
        self.gates.iter().filter_map(|g| g.bond).collect()
    }

    /// Feed the flux of consecutive steps starting after step `first`: `flux` is
    /// `steps × watched_bonds().len()`, as tallied by the automaton.
    pub fn absorb(&mut self, first: u64, flux: &[u64]) {
        let watched = self.watched_bonds().len();
        if watched == 0 {
            return;
        }
        for (i, step_flux) in flux.chunks_exact(watched).enumerate() {
            let mut slot = 0;
            for gate in self.gates.iter_mut() {
                if gate.bond.is_some() {
                    gate.past += step_flux[slot];
                    slot += 1;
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

fn species_per_column(species: Species, lattice: &Lattice) -> Vec<u64> {
    let h = lattice.height() as u64;
    lattice
        .column_counts()
        .into_iter()
        .map(|small| match species {
            Species::Small => small,
            Species::Large => h - small,
        })
        .collect()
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
}
