//! How fast the balanced initialiser's Curveball rounds mix on a large lattice: the number of
//! rounds it runs by default ([`TRADES_PER_LINE`]) is justified here, not inherited.
//!
//! Two global statistics, averaged over seeds, are compared with a long reference chain (20
//! trades per line) by a z-score (difference over the combined standard error of the two
//! means):
//! - the sum over pairs of rows of their squared overlap, which equals the same sum over pairs
//!   of columns (both are the squared Frobenius norm of the off-diagonal part of `X Xᵀ` and
//!   `Xᵀ X`), so it sees what is left of the band start in either direction;
//! - the number of vertically adjacent pairs of small particles, 0 in the band start.
//!
//! The test has power: at two trades per line the overlap statistic must be more than 4
//! standard errors off (it is about 13), and at the default it must be within 4.

use kinsieve_core::bitmatrix::BitMatrix;
use kinsieve_core::init::{balanced_with_trades, TRADES_PER_LINE};

const HEIGHT: usize = 200;
const COLUMNS: usize = 8192;
const PHI0: f64 = 0.3;
const SEEDS: u64 = 24;
const REFERENCE_TRADES: usize = 20;
const TOLERANCE_STANDARD_ERRORS: f64 = 4.0;

/// Small particles shared by rows `a` and `b`.
fn overlap(m: &BitMatrix, a: usize, b: usize) -> u64 {
    m.row_words(a)
        .iter()
        .zip(m.row_words(b))
        .map(|(x, y)| u64::from((x & y).count_ones()))
        .sum()
}

/// The sum over row pairs of their squared overlap, and the vertically adjacent small pairs.
fn statistics(m: &BitMatrix) -> [f64; 2] {
    let rows = m.rows();
    let squared_overlaps: f64 = (0..rows)
        .flat_map(|a| (a + 1..rows).map(move |b| (a, b)))
        .map(|(a, b)| (overlap(m, a, b) as f64).powi(2))
        .sum();
    let adjacent: u64 = (1..rows).map(|r| overlap(m, r - 1, r)).sum();
    [squared_overlaps, adjacent as f64]
}

/// Mean and standard error of the mean of each statistic over the seeds.
fn ensemble(trades_per_line: usize) -> [(f64, f64); 2] {
    let samples: Vec<[f64; 2]> = (0..SEEDS)
        .map(|seed| {
            let m = balanced_with_trades(HEIGHT, COLUMNS, PHI0, 500 + seed, trades_per_line);
            statistics(&m.unwrap())
        })
        .collect();
    std::array::from_fn(|k| {
        let n = samples.len() as f64;
        let mean = samples.iter().map(|s| s[k]).sum::<f64>() / n;
        let variance = samples.iter().map(|s| (s[k] - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, (variance / n).sqrt())
    })
}

/// z-scores of each statistic of `trades_per_line` against the reference chain's.
fn z_scores(trades_per_line: usize, reference: &[(f64, f64); 2]) -> [f64; 2] {
    let measured = ensemble(trades_per_line);
    std::array::from_fn(|k| {
        let ((m, se), (r, se_r)) = (measured[k], reference[k]);
        (m - r) / (se * se + se_r * se_r).sqrt()
    })
}

#[test]
fn the_default_rounds_are_mixed_and_fewer_are_seen_not_to_be() {
    let reference = ensemble(REFERENCE_TRADES);
    let default = z_scores(TRADES_PER_LINE, &reference);
    let two = z_scores(2, &reference);
    eprintln!("z at {TRADES_PER_LINE} trades per line: {default:?}; at 2: {two:?}");
    for (name, z) in ["squared overlaps", "adjacent pairs"].iter().zip(default) {
        assert!(
            z.abs() < TOLERANCE_STANDARD_ERRORS,
            "{name}: {z:.2} standard errors from the reference at the default"
        );
    }
    assert!(
        two[0].abs() > TOLERANCE_STANDARD_ERRORS,
        "two trades per line should still show the band start: z = {:.2}",
        two[0]
    );
}
