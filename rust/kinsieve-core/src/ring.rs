//! Periodic rings at fixed composition: the stationary current of the automaton's own rule for
//! any sieve (and remixing), measured, and its table over the simplex of shares.
//!
//! # The ring
//!
//! A ring of `length` sites (even) is a column whose top row is joined to its bottom row: bond
//! `b` joins rows `b` and `b + 1` for `b < length - 1`, and bond `length - 1` joins the top row
//! (below) and row 0 (above). Half-steps alternate the two parities of bonds as in a column,
//! every bond with the same probability f, and each half-step is the automaton's own
//! [`half_step_rule`] under the mixture rule ([`Mixture`]): one swap rule for columns and rings.
//! The wrap bond runs on a copy of row 0 stored above the top row, copied back afterwards (no
//! other bond of that parity touches row 0). The 64 lanes of a word are 64 rings.
//!
//! # The current
//!
//! Within a half-step every row belongs to one bond, so the net number of sites of species
//! `≤ i` that crossed bonds downwards is the change of the lower rows' counts in bit plane `i`.
//! The current of partial sum `i` per bond per full step is those crossings over the measured
//! full steps, the ring's bonds and the lanes. Each word's rings are an independent block: the
//! estimate is the mean over the words, its standard error the spread of the words' means over
//! √words.
//!
//! # Starts and burn-in
//!
//! Every ring starts from a uniformly random arrangement of its counts (Fisher–Yates from its
//! word's stream) and runs `burn_in` full steps before `steps` measured ones. Streams are one
//! per composition and word ([`Purpose::Ring`]), so a seed gives one result on any thread count.
//!
//! A ring of L sites at fixed counts is a canonical ensemble: its current differs from the
//! infinite system's by O(1/L) (for the binary rule [`canonical_ring_current`] is exact).

use crate::automaton::half_step_rule;
use crate::automaton::rule::{Decisions, Mixture, MixtureBond, SwapRule};
use crate::bernoulli::Threshold;
use crate::error::{short, Error, Result};
use crate::pool;
use crate::rng::{stream, Purpose, StreamRng};
use crate::sieve::Sieve;
use rand::RngExt;
use rayon::prelude::*;

/// Lanes (rings) per column word.
const LANES: usize = 64;

/// Compositions measured between two progress reports.
const NODES_PER_CHECK: usize = 8;

/// How the rings of one measurement run: sites, words, steps and seed.
#[derive(Debug, Clone, PartialEq)]
pub struct RingPlan {
    /// Sites per ring (even, ≥ 4).
    pub length: usize,
    /// Column words of 64 rings each (≥ 2: their spread is the standard error).
    pub words: usize,
    /// Unmeasured full steps first.
    pub burn_in: u64,
    /// Measured full steps (≥ 1).
    pub steps: u64,
    /// Master seed.
    pub seed: u64,
}

impl RingPlan {
    fn check(&self) -> Result<()> {
        if self.length < 4 || !self.length.is_multiple_of(2) {
            return Err(Error::invalid(
                "length",
                format!(
                    "a ring has an even number of sites, at least 4; got {}",
                    self.length
                ),
            ));
        }
        if self.words < 2 {
            return Err(Error::invalid(
                "words",
                format!(
                    "the standard error needs at least 2 words of 64 rings; got {}",
                    self.words
                ),
            ));
        }
        if self.steps == 0 {
            return Err(Error::invalid("steps", "at least one measured full step"));
        }
        Ok(())
    }
}

/// The measured current of every partial sum `x_0 + … + x_i`, `i < S - 1`, per bond per full
/// step (downwards), with its standard error.
#[derive(Debug, Clone, PartialEq)]
pub struct RingCurrent {
    /// Mean over the words, one per partial sum.
    pub mean: Vec<f64>,
    /// Standard error of each mean.
    pub stderr: Vec<f64>,
}

/// The rule and bonds of a ring of `length` sites with bond probability `f`.
fn ring_rule(
    sieve: &Sieve,
    remix: f64,
    f: f64,
    length: usize,
) -> Result<(Mixture, [Vec<MixtureBond>; 2])> {
    if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
        return Err(Error::invalid(
            "f",
            format!("f = {}; a bond probability lies in [0, 1]", short(f)),
        ));
    }
    let rule = Mixture::new(sieve.clone(), remix)?;
    let bonds = rule.bonds(&vec![f; length], &[])?;
    Ok((rule, bonds))
}

/// The current of rings holding `counts[s]` sites of species s (summing to `plan.length`) under
/// the mixture rule with `sieve`, `remix` and bond probability `f`.
pub fn ring_current(
    counts: &[usize],
    sieve: &Sieve,
    remix: f64,
    f: f64,
    plan: &RingPlan,
) -> Result<RingCurrent> {
    plan.check()?;
    check_counts(counts, sieve.species(), plan.length)?;
    let (rule, bonds) = ring_rule(sieve, remix, f, plan.length)?;
    let words: Vec<Vec<f64>> = pool::parallel(|| {
        (0..plan.words)
            .into_par_iter()
            .map(|w| {
                word_current(
                    &rule,
                    &bonds,
                    counts,
                    plan,
                    stream(plan.seed, Purpose::Ring, w as u64),
                )
            })
            .collect()
    });
    Ok(summarise(&words, sieve.species() - 1))
}

/// The counts must be one per species and fill the ring.
fn check_counts(counts: &[usize], species: usize, length: usize) -> Result<()> {
    if counts.len() != species {
        return Err(Error::invalid(
            "fractions",
            format!("{} counts for a sieve of {species} species", counts.len()),
        ));
    }
    let total: usize = counts.iter().sum();
    if total != length {
        return Err(Error::invalid(
            "fractions",
            format!("the counts sum to {total}, the ring has {length} sites"),
        ));
    }
    Ok(())
}

/// Mean and standard error over the words of each partial sum's current.
fn summarise(words: &[Vec<f64>], sums: usize) -> RingCurrent {
    let n = words.len() as f64;
    let mean: Vec<f64> = (0..sums)
        .map(|i| words.iter().map(|w| w[i]).sum::<f64>() / n)
        .collect();
    let stderr = (0..sums)
        .map(|i| {
            let spread: f64 = words.iter().map(|w| (w[i] - mean[i]).powi(2)).sum();
            (spread / (n - 1.0) / n).sqrt()
        })
        .collect();
    RingCurrent { mean, stderr }
}

/// The swap decisions of a ring word: its stream, nothing tallied (the current is read from
/// the rows' counts).
struct RingDecisions<'a>(&'a mut StreamRng);

impl Decisions<MixtureBond, u64> for RingDecisions<'_> {
    #[inline(always)]
    fn decide(&mut self, _: &MixtureBond, threshold: &Threshold, candidates: u64) -> u64 {
        threshold.mask(candidates, self.0)
    }
    #[inline(always)]
    fn swapped(&mut self, _: &MixtureBond, _: u64) {}
}

/// One word's 64 rings: the current of each partial sum per bond per full step.
fn word_current(
    rule: &Mixture,
    bonds: &[Vec<MixtureBond>; 2],
    counts: &[usize],
    plan: &RingPlan,
    mut rng: StreamRng,
) -> Vec<f64> {
    let planes = rule.planes();
    let length = plan.length;
    let mut rows = random_rings(counts, length, planes, &mut rng);
    let mut crossings = vec![0i64; planes];
    for step in 0..plan.burn_in + plan.steps {
        let measured = step >= plan.burn_in;
        for (parity, bonds) in bonds.iter().enumerate() {
            let before = measured.then(|| lower_counts(&rows, planes, length, parity));
            let wraps = parity == 1;
            if wraps {
                rows.copy_within(0..planes, length * planes);
            }
            half_step_rule::<u64, _, _>(rule, &mut rows, bonds, &mut RingDecisions(&mut rng));
            if wraps {
                rows.copy_within(length * planes..(length + 1) * planes, 0);
            }
            if let Some(before) = before {
                let after = lower_counts(&rows, planes, length, parity);
                for (c, (a, b)) in crossings.iter_mut().zip(after.iter().zip(&before)) {
                    *c += a - b;
                }
            }
        }
    }
    let trials = (plan.steps as f64) * (length as f64) * LANES as f64;
    crossings.iter().map(|&c| c as f64 / trials).collect()
}

/// The sites of the lower rows of the bonds of `parity`, counted per bit plane (every row of
/// that parity: the top row is the wrap bond's lower row).
fn lower_counts(rows: &[u64], planes: usize, length: usize, parity: usize) -> Vec<i64> {
    let mut counts = vec![0i64; planes];
    for row in (parity..length).step_by(2) {
        for (p, c) in counts.iter_mut().enumerate() {
            *c += i64::from(rows[row * planes + p].count_ones());
        }
    }
    counts
}

/// `length + 1` rows of bit planes (the last a spare for the wrap), every lane a uniformly
/// random arrangement of `counts`.
fn random_rings(counts: &[usize], length: usize, planes: usize, rng: &mut StreamRng) -> Vec<u64> {
    let mut sites: Vec<usize> = counts
        .iter()
        .enumerate()
        .flat_map(|(s, &c)| std::iter::repeat_n(s, c))
        .collect();
    let mut rows = vec![0u64; (length + 1) * planes];
    for lane in 0..LANES {
        for i in (1..sites.len()).rev() {
            sites.swap(i, rng.random_range(0..=i));
        }
        for (row, &s) in sites.iter().enumerate() {
            // plane p holds the species up to p
            for p in s..planes {
                rows[row * planes + p] |= 1 << lane;
            }
        }
    }
    rows
}

/// The compositions of a table: every `c = (c_1 ≤ … ≤ c_{S-1})` in `[0, grid]`, the partial
/// sums `x_0 + … + x_{i-1} = c_i / grid`, in lexicographic order of `c`.
pub fn table_nodes(species: usize, grid: usize) -> Vec<Vec<usize>> {
    let mut nodes = Vec::new();
    let mut c = vec![0usize; species - 1];
    loop {
        nodes.push(c.clone());
        // next non-decreasing vector: raise the last entry that can rise, level the rest
        let Some(i) = (0..c.len()).rev().find(|&i| c[i] < grid) else {
            return nodes;
        };
        let v = c[i] + 1;
        c[i..].iter_mut().for_each(|x| *x = v);
    }
}

/// The fractions of table node `c` (partial sums `c_i / grid`).
pub fn node_fractions(c: &[usize], grid: usize) -> Vec<f64> {
    let mut x = Vec::with_capacity(c.len() + 1);
    let mut below = 0;
    for &ci in c.iter().chain(std::iter::once(&grid)) {
        x.push((ci - below) as f64 / grid as f64);
        below = ci;
    }
    x
}

/// The site counts of table node `c` on a ring of `length` sites (a multiple of `grid`).
fn node_counts(c: &[usize], grid: usize, length: usize) -> Vec<usize> {
    let unit = length / grid;
    let mut counts = Vec::with_capacity(c.len() + 1);
    let mut below = 0;
    for &ci in c.iter().chain(std::iter::once(&grid)) {
        counts.push((ci - below) * unit);
        below = ci;
    }
    counts
}

/// The current at every node of [`table_nodes`] (`nodes × (S − 1)` means and standard errors,
/// row-major) for one bond probability f. `plan.length` must be a multiple of `grid`.
/// `progress(done)` is called after every few nodes; `false` stops with [`Error::Interrupted`].
pub fn current_table(
    sieve: &Sieve,
    remix: f64,
    f: f64,
    grid: usize,
    plan: &RingPlan,
    progress: &mut dyn FnMut(usize) -> bool,
) -> Result<(Vec<f64>, Vec<f64>)> {
    plan.check()?;
    if grid == 0 || !plan.length.is_multiple_of(grid) {
        return Err(Error::invalid(
            "grid",
            format!(
                "grid = {grid}: it must be positive and divide the ring length {}",
                plan.length
            ),
        ));
    }
    let (rule, bonds) = ring_rule(sieve, remix, f, plan.length)?;
    let nodes = table_nodes(sieve.species(), grid);
    let (mut mean, mut stderr) = (Vec::new(), Vec::new());
    for (chunk_index, chunk) in nodes.chunks(NODES_PER_CHECK).enumerate() {
        let first = chunk_index * NODES_PER_CHECK;
        let jobs: Vec<(usize, usize)> = (0..chunk.len())
            .flat_map(|n| (0..plan.words).map(move |w| (n, w)))
            .collect();
        let words: Vec<Vec<f64>> = pool::parallel(|| {
            jobs.par_iter()
                .map(|&(n, w)| {
                    let counts = node_counts(&chunk[n], grid, plan.length);
                    let index = ((first + n) * plan.words + w) as u64;
                    word_current(
                        &rule,
                        &bonds,
                        &counts,
                        plan,
                        stream(plan.seed, Purpose::Ring, index),
                    )
                })
                .collect()
        });
        for node_words in words.chunks(plan.words) {
            let current = summarise(node_words, sieve.species() - 1);
            mean.extend(current.mean);
            stderr.extend(current.stderr);
        }
        if !progress(first + chunk.len()) {
            return Err(Error::Interrupted);
        }
    }
    Ok((mean, stderr))
}

/// The exact stationary current per bond per full step of the binary rule (the
/// sublattice-parallel TASEP) on one ring of `length` sites holding `particles` small ones,
/// with hop probability `p`: the canonical form of the rule's pair product measure,
/// `p · P(pair = small above large)`.
///
/// Before a half-step the state is a product over its `length/2` pairs with weights
/// w(10) = 1, w(01) = 1 − p, w(00) w(11) = 1 − p; at fixed count the pair's probability is a
/// ratio of coefficients of `(a + (2 − p) z + a z²)^n`, `a = √(1 − p)`.
pub fn canonical_ring_current(length: usize, particles: usize, p: f64) -> Result<f64> {
    if length < 4 || !length.is_multiple_of(2) || particles > length {
        return Err(Error::invalid(
            "length",
            format!("a ring of even length >= 4 and at most that many particles; got {length}, {particles}"),
        ));
    }
    if !(p.is_finite() && p > 0.0 && p < 1.0) {
        return Err(Error::invalid(
            "p",
            format!("p = {}; it must lie in (0, 1)", short(p)),
        ));
    }
    if particles == 0 || particles == length {
        return Ok(0.0);
    }
    let a = (1.0 - p).sqrt();
    let b = 2.0 - p;
    // Tilt z by λ so that the pair's mean count is the ring's density: the coefficients near
    // the count are then the largest ones and nothing that matters underflows.
    let rho = particles as f64 / length as f64;
    let (qa, qb, qc) = (a * (2.0 - 2.0 * rho), b * (1.0 - 2.0 * rho), -2.0 * rho * a);
    let lambda = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let pair = [a, b * lambda, a * lambda * lambda];
    // coefficients of pair^(n-1), rescaled at every product (the ratio is scale-free)
    let mut c = vec![1.0f64];
    for _ in 0..length / 2 - 1 {
        let mut next = vec![0.0; c.len() + 2];
        for (i, &v) in c.iter().enumerate() {
            for (j, &w) in pair.iter().enumerate() {
                next[i + j] += v * w;
            }
        }
        let top = next.iter().copied().fold(0.0, f64::max);
        c = next.into_iter().map(|v| v / top).collect();
    }
    let at = |i: usize| c.get(i).copied().unwrap_or(0.0);
    // Z = [z^M] c·pair; P(10) = [z^{M-1}] c · λ / Z (the pair holds one particle, weight 1)
    let m = particles;
    let z = (0..3)
        .filter(|&j| j <= m)
        .map(|j| pair[j] * at(m - j))
        .sum::<f64>();
    Ok(p * lambda * at(m - 1) / z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::flux::tasep_current;

    fn plan(length: usize, words: usize, steps: u64, seed: u64) -> RingPlan {
        RingPlan {
            length,
            words,
            burn_in: 200,
            steps,
            seed,
        }
    }

    #[test]
    fn binary_rings_carry_the_exact_canonical_current() {
        // 16 words of 64 rings of 200 sites, 2000 measured full steps, seeds 1 and 2
        for (particles, p, seed) in [(60, 0.5, 1), (100, 0.3, 2), (140, 0.9, 3)] {
            let sieve = Sieve::ones(2).unwrap();
            let counts = [particles, 200 - particles];
            let got = ring_current(&counts, &sieve, 0.0, p, &plan(200, 16, 2000, seed)).unwrap();
            let exact = canonical_ring_current(200, particles, p).unwrap();
            let z = (got.mean[0] - exact) / got.stderr[0];
            assert!(
                z.abs() < 4.0,
                "rho {particles}/200 p {p}: {} vs {exact}, z = {z}",
                got.mean[0]
            );
        }
    }

    #[test]
    fn the_canonical_current_tends_to_the_tasep_current() {
        for (rho, p) in [(0.3, 0.5), (0.5, 0.2), (0.8, 0.9)] {
            let length = 2000;
            let exact = canonical_ring_current(length, (rho * length as f64) as usize, p).unwrap();
            let limit = tasep_current(rho, p);
            // the canonical correction is O(1/L)
            assert!(
                (exact - limit).abs() < 2.0 / length as f64,
                "{exact} vs {limit}"
            );
        }
    }

    #[test]
    fn the_remixing_pair_conserves_and_a_seed_repeats() {
        let sieve = Sieve::new(3, &[0.0, 0.5, 1.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0]).unwrap();
        let plan = plan(60, 4, 50, 9);
        let one = ring_current(&[18, 18, 24], &sieve, 0.1, 0.5, &plan).unwrap();
        let again = pool::with_threads(Some(1), || {
            ring_current(&[18, 18, 24], &sieve, 0.1, 0.5, &plan)
        })
        .unwrap();
        assert_eq!(one, again);
        assert!(one.mean.iter().all(|&j| j > 0.0));
        // a ring of one species carries nothing
        let none = ring_current(&[0, 60, 0], &sieve, 0.1, 0.5, &plan).unwrap();
        assert_eq!(none.mean, vec![0.0, 0.0]);
    }

    #[test]
    fn table_nodes_cover_the_simplex() {
        assert_eq!(table_nodes(3, 2).len(), 6);
        assert_eq!(table_nodes(4, 4).len(), 35);
        assert_eq!(table_nodes(2, 3), vec![vec![0], vec![1], vec![2], vec![3]]);
        assert_eq!(node_counts(&[1, 3], 4, 8), vec![2, 4, 2]);
    }

    #[test]
    fn refuses_bad_plans() {
        let sieve = Sieve::ones(2).unwrap();
        assert!(ring_current(&[3, 2], &sieve, 0.0, 0.5, &plan(5, 4, 1, 0)).is_err());
        assert!(ring_current(&[3, 3], &sieve, 0.0, 0.5, &plan(6, 1, 1, 0)).is_err());
        assert!(ring_current(&[3, 2], &sieve, 0.0, 0.5, &plan(6, 4, 1, 0)).is_err());
        assert!(ring_current(&[3, 3], &sieve, 0.0, 1.5, &plan(6, 4, 1, 0)).is_err());
        assert!(current_table(&sieve, 0.0, 0.5, 4, &plan(6, 4, 1, 0), &mut |_| true).is_err());
    }
}
