//! The sieve of a mixture: how much each pair of sizes percolates, shared by the automaton's
//! mixture rule ([`crate::automaton::rule::Mixture`]) and the continuum's mixture equation
//! ([`crate::continuum`], which adds the methods of its flux).

use crate::error::{short, Error, Result};

/// The S × S sieve: entry [u, l], u < l, scales the swap of the smaller u above the larger l.
#[derive(Debug, Clone, PartialEq)]
pub struct Sieve {
    species: usize,
    /// Row-major S × S entries, as given (only those above the diagonal are used).
    entries: Vec<f64>,
}

impl Sieve {
    /// A sieve from `species` × `species` row-major entries: all finite, those above the
    /// diagonal in [0, 1].
    pub fn new(species: usize, entries: &[f64]) -> Result<Sieve> {
        if species < 2 {
            return Err(Error::invalid(
                "fractions",
                format!("a mixture needs at least 2 species, got {species}"),
            ));
        }
        // a checkpoint may claim any count: its square must not overflow
        if species.checked_mul(species) != Some(entries.len()) {
            return Err(Error::invalid(
                "sieve",
                format!(
                    "the sieve of {species} species needs {species} × {species} entries, got {}",
                    entries.len()
                ),
            ));
        }
        if let Some(v) = entries.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "sieve",
                format!("an entry is {}; every entry must be finite", short(*v)),
            ));
        }
        let sieve = Sieve {
            species,
            entries: entries.to_vec(),
        };
        if let Some((u, l)) = sieve
            .pairs()
            .find(|&(u, l)| !(0.0..=1.0).contains(&sieve.get(u, l)))
        {
            return Err(Error::invalid(
                "sieve",
                format!(
                    "entry [{u}, {l}] is {}; the entries [u, l] with u < l must lie in [0, 1]",
                    short(sieve.get(u, l))
                ),
            ));
        }
        Ok(sieve)
    }

    /// The sieve of `species` sizes with every entry 1.
    pub fn ones(species: usize) -> Result<Sieve> {
        Sieve::new(species, &vec![1.0; species * species])
    }

    /// Number of species S.
    #[inline]
    pub fn species(&self) -> usize {
        self.species
    }

    /// Entry [u, l] (meaningful for u < l).
    #[inline]
    pub fn get(&self, u: usize, l: usize) -> f64 {
        self.entries[u * self.species + l]
    }

    /// The S × S entries, row-major, as given.
    pub fn entries(&self) -> &[f64] {
        &self.entries
    }

    /// Every pair (u, l), u < l.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.species).flat_map(move |u| (u + 1..self.species).map(move |l| (u, l)))
    }

    /// True when every used entry is 1 (the partial sums are then binary problems).
    pub fn all_ones(&self) -> bool {
        self.pairs().all(|(u, l)| self.get(u, l) == 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_entries_above_the_diagonal_are_bounded() {
        let mut entries = [1.0; 9];
        entries[3] = 7.0; // below the diagonal: finite is enough
        assert!(Sieve::new(3, &entries).is_ok());
        entries[1] = 1.5;
        assert!(Sieve::new(3, &entries).is_err());
        entries[1] = 1.0;
        entries[3] = f64::NAN;
        assert!(Sieve::new(3, &entries).is_err());
        assert!(Sieve::new(1, &[1.0]).is_err());
        assert!(Sieve::new(3, &[1.0; 4]).is_err());
        assert!(Sieve::ones(4).unwrap().all_ones());
    }
}
