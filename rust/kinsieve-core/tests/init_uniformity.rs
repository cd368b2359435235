//! The balanced initialiser: exact margins, uniformity over the exactly enumerated state space
//! (chi-square), and determinism in the seed.

use std::collections::HashMap;

use kinsieve_core::bitmatrix::BitMatrix;
use std::ops::ControlFlow;

use kinsieve_core::init::{
    balanced, balanced_margins, balanced_with_progress, balanced_with_trades, count_for_fraction,
    curveball, peak_bytes, InitProgress, Margins, TRADES_PER_LINE,
};
use kinsieve_core::rng::{stream, Purpose};
use kinsieve_core::Error;

/// Significance level of every uniformity test: a correct sampler fails one test in 10^4.
const ALPHA: f64 = 1e-4;

mod chi_square;
use chi_square::chi_square_p;

#[test]
fn chi_square_tail_matches_published_critical_values() {
    // Upper critical values from the NIST/SEMATECH e-Handbook of Statistical Methods,
    // table 1.3.6.7.4 (critical values of the chi-square distribution).
    let table = [
        (4, 0.01, 13.277),
        (5, 0.05, 11.070),
        (5, 0.001, 20.515),
        (10, 0.001, 29.588),
        (89, 0.05, 112.022),
        (89, 0.001, 135.978),
    ];
    for (dof, p, critical) in table {
        let got = chi_square_p(critical, dof);
        assert!((got / p - 1.0).abs() < 2e-3, "dof {dof}: {got} vs {p}");
    }
    // Far beyond the table the Wilson-Hilferty cube-root normal approximation is accurate:
    // P(χ²_k ≥ k) = Φ(-sqrt(2 / 9k)) = 0.49928 for k = 67949.
    let got = chi_square_p(67_949.0, 67_949);
    assert!((got - 0.49928).abs() < 1e-4, "{got}");
}

// ---- exact enumeration ----------------------------------------------------------------------

/// Bits of a small matrix as one integer, bit `r * cols + j` for entry `(r, j)`.
fn key(m: &BitMatrix) -> u64 {
    let mut k = 0;
    for r in 0..m.rows() {
        m.for_each_one(r, |j| k |= 1 << (r * m.cols() + j));
    }
    k
}

fn sorted(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v
}

/// Every `rows × cols` 0/1 matrix (as a [`key`]) whose row sums and column sums are, as
/// multisets, those of `margins`; brute force over all 2^(rows·cols) matrices.
fn enumerate(margins: &Margins) -> Vec<u64> {
    let (rows, cols) = (margins.row_sums.len(), margins.col_sums.len());
    assert!(rows * cols <= 20, "enumeration is for tiny lattices");
    let (want_rows, want_cols) = (
        sorted(margins.row_sums.clone()),
        sorted(margins.col_sums.clone()),
    );
    (0..1u64 << (rows * cols))
        .filter(|&k| {
            let m = BitMatrix::from_fn(rows, cols, |r, j| k >> (r * cols + j) & 1 == 1);
            let row_sums = (0..rows).map(|r| m.row_count(r)).collect();
            sorted(row_sums) == want_rows && sorted(m.col_counts()) == want_cols
        })
        .collect()
}

/// Chi-square statistic and p-value of `samples` drawn by `draw(i)` against the uniform law on
/// `states`; panics on a sample outside the state space.
fn uniformity(states: &[u64], samples: usize, draw: impl Fn(u64) -> BitMatrix) -> (f64, f64) {
    let mut counts: HashMap<u64, usize> = states.iter().map(|&s| (s, 0)).collect();
    for i in 0..samples {
        let k = key(&draw(i as u64));
        *counts.get_mut(&k).expect("sample outside the state space") += 1;
    }
    let expected = samples as f64 / states.len() as f64;
    let statistic: f64 = counts
        .values()
        .map(|&n| (n as f64 - expected).powi(2) / expected)
        .sum();
    (statistic, chi_square_p(statistic, states.len() - 1))
}

fn assert_uniform(name: &str, states: &[u64], samples: usize, draw: impl Fn(u64) -> BitMatrix) {
    let (statistic, p) = uniformity(states, samples, draw);
    eprintln!(
        "{name}: {} states, {samples} samples, chi2 = {statistic:.1} (dof {}), p = {p:.3}",
        states.len(),
        states.len() - 1
    );
    assert!(p > ALPHA, "{name}: chi2 = {statistic}, p = {p} < {ALPHA}");
}

#[test]
fn four_by_four_with_margins_two_is_uniform_over_its_90_matrices() {
    let margins = balanced_margins(4, 4, 0.5);
    assert_eq!(margins.row_sums, vec![2; 4]);
    let states = enumerate(&margins);
    assert_eq!(states.len(), 90);
    assert_uniform("4x4 sums 2", &states, 90 * 1000, |seed| {
        balanced(4, 4, 0.5, seed).unwrap()
    });
}

#[test]
fn three_by_three_with_margins_one_is_uniform_over_the_permutations() {
    let margins = balanced_margins(3, 3, 1.0 / 3.0);
    assert_eq!(margins.col_sums, vec![1; 3]);
    let states = enumerate(&margins);
    assert_eq!(states.len(), 6);
    assert_uniform("3x3 sums 1", &states, 6 * 5000, |seed| {
        balanced(3, 3, 1.0 / 3.0, seed).unwrap()
    });
}

#[test]
fn unequal_margins_are_uniform_including_which_lines_take_the_ceiling() {
    // 3 x 4 at 0.5: rows 2 and columns 2 cannot both hold (6 != 8), so T = 6 ones with
    // rows (2, 2, 2) and columns {2, 2, 1, 1}: 6 placements of the 2s times 15 matrices each.
    let wide = balanced_margins(3, 4, 0.5);
    assert_eq!(
        (wide.row_sums.clone(), wide.col_sums.clone()),
        (vec![2; 3], vec![2, 2, 1, 1])
    );
    let states = enumerate(&wide);
    assert_eq!(states.len(), 90);
    assert_uniform("3x4 cols 2,2,1,1", &states, 90 * 1000, |seed| {
        balanced(3, 4, 0.5, seed).unwrap()
    });
    // The transpose exercises unequal row sums.
    let tall = balanced_margins(4, 3, 0.5);
    assert_eq!(tall.row_sums, vec![2, 2, 1, 1]);
    let states = enumerate(&tall);
    assert_eq!(states.len(), 90);
    assert_uniform("4x3 rows 2,2,1,1", &states, 90 * 1000, |seed| {
        balanced(4, 3, 0.5, seed).unwrap()
    });
}

#[test]
fn curveball_is_uniform_on_fixed_margins_one_two_one() {
    // Rows and columns (1, 2, 1): exactly 5 matrices; start from one of them.
    let start = BitMatrix::from_fn(3, 3, |r, j| {
        matches!((r, j), (0, 1) | (1, 0) | (1, 2) | (2, 1))
    });
    let fixed = Margins {
        row_sums: vec![1, 2, 1],
        col_sums: vec![1, 2, 1],
    };
    let states: Vec<u64> = enumerate(&fixed)
        .into_iter()
        .filter(|&k| {
            let m = BitMatrix::from_fn(3, 3, |r, j| k >> (r * 3 + j) & 1 == 1);
            (0..3).all(|r| m.row_count(r) == fixed.row_sums[r]) && m.col_counts() == fixed.col_sums
        })
        .collect();
    assert_eq!(states.len(), 5);
    assert_uniform("3x3 sums 1,2,1", &states, 5 * 5000, |seed| {
        let mut m = start.clone();
        curveball(&mut m, TRADES_PER_LINE, &mut stream(seed, Purpose::Init, 0)).unwrap();
        m
    });
}

/// Every 0/1 matrix with exactly these row and column sums (as [`key`]s), row by row with the
/// remaining column capacities pruning the search.
fn enumerate_fixed(row_sums: &[usize], col_sums: &[usize]) -> Vec<u64> {
    fn rec(row: usize, prefix: u64, left: &mut [usize], rows: &[usize], out: &mut Vec<u64>) {
        let cols = left.len();
        if row == rows.len() {
            if left.iter().all(|&c| c == 0) {
                out.push(prefix);
            }
            return;
        }
        for pattern in 0..1u64 << cols {
            let fits = (0..cols).all(|j| pattern >> j & 1 == 0 || left[j] > 0);
            if pattern.count_ones() as usize != rows[row] || !fits {
                continue;
            }
            (0..cols)
                .filter(|j| pattern >> j & 1 == 1)
                .for_each(|j| left[j] -= 1);
            rec(row + 1, prefix | pattern << (row * cols), left, rows, out);
            (0..cols)
                .filter(|j| pattern >> j & 1 == 1)
                .for_each(|j| left[j] += 1);
        }
    }
    let mut out = Vec::new();
    rec(0, 0, &mut col_sums.to_vec(), row_sums, &mut out);
    out
}

#[test]
fn six_by_six_with_margins_two_is_uniform_over_its_67950_matrices() {
    let states = enumerate_fixed(&[2; 6], &[2; 6]);
    assert_eq!(states.len(), 67_950);
    assert_uniform("6x6 sums 2", &states, 67_950 * 10, |seed| {
        balanced(6, 6, 1.0 / 3.0, seed).unwrap()
    });
}

#[test]
fn the_uniformity_test_rejects_the_start_without_trades() {
    // Without Curveball trades only permuted bands come out; the test must notice.
    let states = enumerate(&balanced_margins(4, 4, 0.5));
    let (statistic, p) = uniformity(&states, 9000, |seed| {
        balanced_with_trades(4, 4, 0.5, seed, 0).unwrap()
    });
    assert!(p < ALPHA, "chi2 = {statistic}, p = {p}");
}

// ---- exact margins --------------------------------------------------------------------------

fn check_margins(height: usize, columns: usize, phi0: f64, seed: u64) {
    let margins = balanced_margins(height, columns, phi0);
    let m = balanced(height, columns, phi0, seed).unwrap();
    let rows: Vec<usize> = (0..height).map(|r| m.row_count(r)).collect();
    let context = format!("{height}x{columns} at {phi0}");
    assert_eq!(sorted(rows), sorted(margins.row_sums.clone()), "{context}");
    assert_eq!(
        sorted(m.col_counts()),
        sorted(margins.col_sums.clone()),
        "{context}"
    );
    assert_eq!(m.count_ones(), margins.total(), "{context}");
    assert_eq!(
        margins.col_sums.iter().sum::<usize>(),
        margins.total(),
        "{context}"
    );
    let (r, c) = (
        count_for_fraction(phi0, columns),
        count_for_fraction(phi0, height),
    );
    if height * r == columns * c {
        assert!(margins.row_sums.iter().all(|&s| s == r), "{context}");
        assert!(margins.col_sums.iter().all(|&s| s == c), "{context}");
    } else {
        assert_eq!(margins.total(), count_for_fraction(phi0, height * columns));
        for sums in [&margins.row_sums, &margins.col_sums] {
            let spread = sums.iter().max().unwrap() - sums.iter().min().unwrap();
            assert!(spread <= 1, "{context}: {sums:?}");
        }
    }
}

#[test]
fn margins_are_exact_for_many_shapes_and_fractions() {
    let phis = [0.0, 0.1 * 3.0, 0.25, 1.0 / 3.0, 0.5, 0.77, 1.0];
    for (i, (&height, &columns)) in [1, 2, 3, 7, 10, 64, 65, 100]
        .iter()
        .flat_map(|h| [1, 3, 63, 64, 100, 129].iter().map(move |c| (h, c)))
        .enumerate()
    {
        for &phi0 in &phis {
            check_margins(height, columns, phi0, i as u64);
        }
    }
}

#[test]
fn three_tenths_is_exactly_thirty_percent() {
    let phi0 = 0.1 * 3.0;
    assert_eq!(phi0, 0.30000000000000004);
    let m = balanced(10, 2000, phi0, 1).unwrap();
    assert!((0..10).all(|r| m.row_count(r) == 600));
    assert!(m.col_counts().iter().all(|&c| c == 3));
    assert_eq!(m.count_ones(), 6000);
}

#[test]
fn non_divisible_shapes_get_the_nearest_even_margins() {
    // 7 x 10 at 0.5: 5 per row but 3.5 per column, so 35 ones with columns 4 or 3.
    let margins = balanced_margins(7, 10, 0.5);
    assert_eq!(margins.row_sums, vec![5; 7]);
    assert_eq!(margins.col_sums, [vec![4; 5], vec![3; 5]].concat());
    assert_eq!(margins.fraction(), 0.5);
    // 5 x 7 at 0.3: 2.1 per row, 1.5 per column; 10.5 cells round up to 11.
    let margins = balanced_margins(5, 7, 0.3);
    assert_eq!(margins.row_sums, vec![3, 2, 2, 2, 2]);
    assert_eq!(margins.col_sums, vec![2, 2, 2, 2, 1, 1, 1]);
    check_margins(5, 7, 0.3, 4);
    check_margins(7, 10, 0.5, 4);
}

#[test]
fn zero_and_one_give_the_empty_and_full_lattice() {
    assert_eq!(balanced(20, 130, 0.0, 3).unwrap().count_ones(), 0);
    let full = balanced(20, 130, 1.0, 3).unwrap();
    assert_eq!(full.count_ones(), 20 * 130);
    assert_eq!(full, BitMatrix::from_fn(20, 130, |_, _| true));
}

#[test]
fn bad_parameters_are_refused_with_their_name() {
    for phi0 in [f64::NAN, f64::INFINITY, -0.01, 1.01] {
        let err = balanced(4, 4, phi0, 0).unwrap_err();
        assert!(
            matches!(err, Error::InvalidParameter { name: "phi0", .. }),
            "{err}"
        );
    }
    let err = balanced(0, 4, 0.5, 0).unwrap_err();
    assert!(matches!(
        err,
        Error::InvalidParameter { name: "height", .. }
    ));
    let err = balanced(4, 0, 0.5, 0).unwrap_err();
    assert!(matches!(
        err,
        Error::InvalidParameter {
            name: "columns",
            ..
        }
    ));
    let err = balanced(1 << 20, 1 << 20, 0.5, 0).unwrap_err();
    assert!(matches!(err, Error::TooLarge { .. }), "{err}");
}

// ---- determinism ----------------------------------------------------------------------------

#[test]
fn a_seed_fixes_the_lattice_and_other_seeds_differ() {
    let a = balanced(50, 300, 0.4, 11).unwrap();
    assert_eq!(a, balanced(50, 300, 0.4, 11).unwrap());
    for seed in [10, 12, 11 + (1 << 40)] {
        assert_ne!(a, balanced(50, 300, 0.4, seed).unwrap(), "seed {seed}");
    }
}

#[test]
fn lattices_stay_the_same_across_releases() {
    // Pinned values: a change here changes every seeded run the package has produced.
    let m = balanced(6, 70, 0.3, 7).unwrap();
    let fingerprint = m
        .words()
        .iter()
        .fold(0u64, |h, &w| kinsieve_core::rng::mix64(h ^ w));
    assert_eq!(fingerprint, 13_049_300_817_920_483_274);
}

#[test]
fn lattices_stay_the_same_on_every_trading_path() {
    // Pinned at four trades per line with the fair-bit deals (re-pinned when the measured
    // mixing set the default down from ten, and again when the deals changed how they draw):
    // long rows traded in place, short lines moved with their order, each on the calling
    // thread and on the pool, must keep giving these lattices.
    let pinned = [
        ((200, 8192), 12_945_350_407_075_840_233u64),
        ((20, 70000), 14_633_399_805_269_629_535),
        ((3, 200_000), 10_221_516_020_023_048_075),
        ((1000, 70), 10_180_645_671_510_668_644),
        ((129, 4097), 8_308_758_961_073_080_166),
    ];
    for ((height, columns), expected) in pinned {
        let m = balanced(height, columns, 0.3, 17).unwrap();
        let fingerprint = m
            .words()
            .iter()
            .fold(0u64, |h, &w| kinsieve_core::rng::mix64(h ^ w));
        assert_eq!(fingerprint, expected, "{height} x {columns}");
    }
}

// ---- progress, interruption, memory ----------------------------------------------------------

/// Every report the initialiser makes for a `height × columns` start, and its result.
fn reports(height: usize, columns: usize) -> (Vec<InitProgress>, BitMatrix) {
    let mut seen = Vec::new();
    let m = balanced_with_progress(height, columns, 0.3, 4, TRADES_PER_LINE, |p| {
        seen.push(p);
        ControlFlow::Continue(())
    })
    .unwrap();
    (seen, m)
}

#[test]
fn progress_reports_every_curveball_round_and_changes_nothing() {
    let (seen, m) = reports(30, 200);
    // Row rounds and column rounds, 2 per trade per line each, after a report at the start.
    let rounds = 2 * 2 * TRADES_PER_LINE as u64;
    let expected: Vec<InitProgress> = (0..=rounds)
        .map(|rounds_done| InitProgress {
            rounds_done,
            rounds,
        })
        .collect();
    assert_eq!(seen, expected);
    assert_eq!(m, balanced(30, 200, 0.3, 4).unwrap());
    // One row: only the column rounds happen.
    let (seen, _) = reports(1, 200);
    assert_eq!(seen.last().unwrap().rounds, rounds / 2);
}

#[test]
fn a_break_from_progress_stops_the_initialiser_with_interrupted() {
    let mut calls = 0;
    let outcome = balanced_with_progress(40, 5000, 0.3, 1, TRADES_PER_LINE, |p| {
        calls += 1;
        if p.rounds_done == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!(outcome.unwrap_err(), Error::Interrupted);
    assert_eq!(calls, 4, "no round runs after the break");
}

#[test]
fn the_memory_estimate_refuses_what_cannot_be_allocated() {
    // 2^33 columns at height 2 would need far more than the lattice's 2 GiB: refused by size.
    let err = balanced(2, 1 << 33, 0.5, 0).unwrap_err();
    assert!(matches!(err, Error::TooLarge { .. }), "{err}");
    let estimate = peak_bytes(2, 1 << 33, 2);
    assert!(estimate > 16 << 33, "{estimate}");
}
