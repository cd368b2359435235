//! The balanced start of several species: its margins, uniformity over exactly enumerated
//! classes (chi-square), that two species are the binary start, determinism in the seed and
//! the thread count, the layered start, and refusals.

mod chi_square;

use std::collections::HashMap;
use std::ops::ControlFlow;

use chi_square::chi_square_p;
use kinsieve_core::init::{InitProgress, TRADES_PER_LINE};
use kinsieve_core::init_mixture::{
    balanced_mixture, balanced_mixture_with_progress, cumulative_counts, layered_mixture,
    row_counts,
};
use kinsieve_core::{initial_lattice, Error, Lattice, Start};

/// Significance level of every uniformity test: a correct sampler fails one test in 10^4.
const ALPHA: f64 = 1e-4;

/// `counts[line][species]` of a row-major `height × columns` lattice of species indices,
/// along rows (`by_rows`) or columns.
fn histograms(lattice: &Lattice, by_rows: bool) -> Vec<Vec<usize>> {
    let sites = lattice.try_to_species().unwrap();
    let (height, columns) = (lattice.height(), lattice.columns());
    let lines = if by_rows { height } else { columns };
    let mut counts = vec![vec![0; lattice.species()]; lines];
    for (i, &s) in sites.iter().enumerate() {
        let line = if by_rows { i / columns } else { i % columns };
        counts[line][usize::from(s)] += 1;
    }
    counts
}

/// The documented margins: every row exactly `n_j`; every column ⌊H n_j / C⌋ or ⌈H n_j / C⌉
/// of species j and ⌊H R_j / C⌋ or ⌈…⌉ of the species 0..=j.
fn check_margins(height: usize, columns: usize, fractions: &[f64], seed: u64) {
    let lattice = balanced_mixture(height, columns, fractions, seed).unwrap();
    assert_eq!(lattice.species(), fractions.len());
    let n = row_counts(fractions, columns);
    for row in histograms(&lattice, true) {
        assert_eq!(row, n, "{height} × {columns} {fractions:?}: a row");
    }
    let cumulative = cumulative_counts(fractions, columns);
    let within = |count: usize, per_row: usize| {
        let (h, c) = (height * per_row, columns);
        count == h / c || count == h.div_ceil(c)
    };
    for (column, counts) in histograms(&lattice, false).iter().enumerate() {
        let mut below = 0;
        for j in 0..fractions.len() {
            below += counts[j];
            assert!(
                within(counts[j], n[j]) && within(below, cumulative[j]),
                "{height} × {columns} {fractions:?}: column {column} holds {counts:?}"
            );
        }
        if (0..fractions.len()).all(|j| (height * n[j]).is_multiple_of(columns)) {
            let exact: Vec<usize> = n.iter().map(|&nj| height * nj / columns).collect();
            assert_eq!(counts, &exact, "divisible: exact column counts");
        }
    }
}

#[test]
fn divisible_margins_give_exact_counts_in_every_row_and_column() {
    // 30 × 90 at (0.2, 0.3, 0.5): 18, 27, 45 per row, 6, 9, 15 per column
    check_margins(30, 90, &[0.2, 0.3, 0.5], 1);
    check_margins(12, 9, &[1.0 / 3.0; 3], 2);
    check_margins(40, 200, &[0.1, 0.2, 0.3, 0.4], 3);
    check_margins(16, 64, &[0.125; 8], 4);
    let lattice = balanced_mixture(30, 90, &[0.2, 0.3, 0.5], 1).unwrap();
    for column in histograms(&lattice, false) {
        assert_eq!(column, [6, 9, 15]);
    }
}

#[test]
fn other_shapes_get_exact_rows_and_columns_within_one_of_even() {
    for (height, columns, fractions) in [
        (17, 50, vec![0.25, 0.35, 0.4]),
        (7, 300, vec![0.3, 0.3, 0.4]),
        (101, 33, vec![0.5, 0.25, 0.25]),
        (9, 5, vec![0.2, 0.2, 0.2, 0.2, 0.2]),
        (64, 129, vec![0.0, 0.6, 0.0, 0.4]),
        (3, 2, vec![0.1, 0.1, 0.8]),
    ] {
        for seed in 0..3 {
            check_margins(height, columns, &fractions, seed);
        }
    }
}

/// Every distinct arrangement of the multiset with `counts[j]` copies of j.
fn arrangements(counts: &[usize]) -> Vec<Vec<u8>> {
    let total: usize = counts.iter().sum();
    if total == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    for (j, &n) in counts.iter().enumerate() {
        if n > 0 {
            let mut rest = counts.to_vec();
            rest[j] -= 1;
            for mut tail in arrangements(&rest) {
                tail.insert(0, j as u8);
                out.push(tail);
            }
        }
    }
    out
}

/// Every `height × columns` lattice whose rows hold `counts` and whose columns hold
/// ⌊height · n_j / columns⌋ or ⌈…⌉ of each species j (the class of the balanced start).
fn enumerate(height: usize, columns: usize, counts: &[usize]) -> Vec<Vec<u8>> {
    let rows = arrangements(counts);
    let mut out = Vec::new();
    let mut choice = vec![0usize; height];
    'all: loop {
        let sites: Vec<u8> = choice.iter().flat_map(|&r| rows[r].clone()).collect();
        let fits = (0..columns).all(|c| {
            counts.iter().enumerate().all(|(j, &n)| {
                let held = (0..height)
                    .filter(|&r| usize::from(sites[r * columns + c]) == j)
                    .count();
                held == height * n / columns || held == (height * n).div_ceil(columns)
            })
        });
        if fits {
            out.push(sites);
        }
        for digit in choice.iter_mut() {
            *digit += 1;
            if *digit < rows.len() {
                continue 'all;
            }
            *digit = 0;
        }
        break;
    }
    out
}

/// Chi-square p-value of `samples` draws (seeds 0, 1, …) against the uniform distribution on
/// `states`; every draw must be one of them.
fn uniformity_p(states: &[Vec<u8>], samples: u64, draw: impl Fn(u64) -> Lattice) -> f64 {
    let index: HashMap<&[u8], usize> = states
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_slice(), i))
        .collect();
    let mut counts = vec![0u64; states.len()];
    for seed in 0..samples {
        let sites = draw(seed).try_to_species().unwrap();
        let i = index[sites.as_slice()];
        counts[i] += 1;
    }
    let expected = samples as f64 / states.len() as f64;
    let statistic: f64 = counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum();
    chi_square_p(statistic, states.len() - 1)
}

fn assert_uniform(height: usize, columns: usize, fractions: &[f64], classes: usize) {
    let counts = row_counts(fractions, columns);
    let states = enumerate(height, columns, &counts);
    assert_eq!(states.len(), classes, "{height} × {columns}: the class");
    let samples = 40 * states.len() as u64;
    let p = uniformity_p(&states, samples, |seed| {
        balanced_mixture(height, columns, fractions, seed).unwrap()
    });
    assert!(p > ALPHA, "{height} × {columns} {fractions:?}: p = {p}");
}

#[test]
fn ternary_starts_are_uniform_over_their_enumerated_classes() {
    // 3 × 3, one of each per row and column: the 12 Latin squares, which pair trades alone
    // cannot move (every two rows hold a 3-cycle of species)
    assert_uniform(3, 3, &[1.0 / 3.0; 3], 12);
    // 4 × 3, one of each per row: columns hold one species twice; 216 lattices
    assert_uniform(4, 3, &[1.0 / 3.0; 3], 216);
    // 3 × 6, two of each per row and one of each per column: 900 lattices
    assert_uniform(3, 6, &[1.0 / 3.0; 3], 900);
}

#[test]
fn four_species_starts_are_uniform_over_the_latin_squares_of_order_four() {
    assert_uniform(4, 4, &[0.25; 4], 576);
}

#[test]
fn the_uniformity_test_rejects_the_permuted_band_without_trades() {
    // the test has the power to see what the trades add
    let fractions = [1.0 / 3.0; 3];
    let states = enumerate(3, 6, &row_counts(&fractions, 6));
    let p = uniformity_p(&states, 40 * states.len() as u64, |seed| {
        balanced_mixture_with_progress(3, 6, &fractions, seed, 0, |_| ControlFlow::Continue(()))
            .unwrap()
    });
    assert!(p < 1e-12, "p = {p}");
}

#[test]
fn two_species_are_the_binary_starts_bit_for_bit() {
    for (height, columns, a) in [(20, 300, 0.3), (17, 50, 0.37), (9, 1000, 0.5), (5, 3, 0.9)] {
        for seed in [0, 7] {
            let mixture = initial_lattice(
                height,
                columns,
                Start::Mixture {
                    fractions: vec![a, 1.0 - a],
                },
                seed,
            )
            .unwrap();
            let binary =
                initial_lattice(height, columns, Start::Balanced { phi0: a }, seed).unwrap();
            assert_eq!(mixture, binary, "{height} × {columns} at {a}");
        }
        let layered = initial_lattice(
            height,
            columns,
            Start::MixtureLayered {
                fractions: vec![a, 1.0 - a],
            },
            0,
        )
        .unwrap();
        let binary = initial_lattice(height, columns, Start::Layered { phi0: a }, 0).unwrap();
        assert_eq!(layered, binary);
    }
}

#[test]
fn a_seed_fixes_the_start_on_any_number_of_threads() {
    // above the size from which rounds are traded in parallel
    let (height, columns, fractions) = (130, 1100, [0.2, 0.5, 0.3]);
    let on = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| balanced_mixture(height, columns, &fractions, seed).unwrap())
    };
    let one = on(1, 5);
    assert_eq!(one, on(2, 5));
    assert_eq!(one, on(1, 5));
    assert_ne!(one, on(1, 6));
}

#[test]
fn the_layered_mixture_is_sorted_with_the_smallest_on_top() {
    let lattice = layered_mixture(10, 7, &[0.2, 0.3, 0.5]).unwrap();
    let sites = lattice.try_to_species().unwrap();
    // from the top: 2 rows of species 0, 3 of species 1, 5 of species 2
    let expected: Vec<u8> = [2u8, 2, 2, 2, 2, 1, 1, 1, 0, 0]
        .iter()
        .flat_map(|&s| std::iter::repeat_n(s, 7))
        .collect();
    assert_eq!(sites, expected);
}

#[test]
fn long_starts_stop_when_asked() {
    let mut calls = 0;
    let result = balanced_mixture_with_progress(
        20,
        300,
        &[0.2, 0.3, 0.5],
        1,
        TRADES_PER_LINE,
        |p: InitProgress| {
            calls += 1;
            assert_eq!(p.rounds, 4 * TRADES_PER_LINE as u64);
            if p.rounds_done == 3 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    );
    assert!(matches!(result, Err(Error::Interrupted)));
    assert_eq!(calls, 4);
}

#[test]
fn bad_fractions_are_refused_by_name() {
    for fractions in [
        vec![0.5, 0.6],
        vec![1.2, -0.2],
        vec![1.0],
        vec![0.5, f64::NAN, 0.5],
        vec![0.1; 10],
        vec![1.0 / 9.0; 9],
    ] {
        let err = balanced_mixture(10, 10, &fractions, 0).unwrap_err();
        assert!(
            err.to_string().starts_with("fractions:"),
            "{fractions:?}: {err}"
        );
        assert!(layered_mixture(10, 10, &fractions).is_err());
    }
    // within 1e-12 of 1 is accepted
    assert!(balanced_mixture(10, 10, &[0.3, 0.3, 0.4 + 5e-13], 0).is_ok());
    let err = balanced_mixture(1, 10, &[0.3, 0.3, 0.4], 0).unwrap_err();
    assert!(err.to_string().contains("height"), "{err}");
}

/// A digest of a start's species indices, site by site.
fn fingerprint(lattice: &Lattice) -> u64 {
    lattice
        .try_to_species()
        .unwrap()
        .iter()
        .fold(0u64, |h, &s| kinsieve_core::rng::mix64(h ^ u64::from(s)))
}

/// A start: height, columns, fractions, seed, trades per line.
type Case = (usize, usize, &'static [f64], u64, usize);

#[test]
fn mixture_starts_stay_the_same_lattices() {
    // Pinned by the implementation that ran every round unwatched (on one thread and on
    // two): small starts and starts traded on the pool, long rows and short columns, three
    // to eight species, empty species, several numbers of trades and a start whose stages
    // run watched must keep giving these lattices.
    let pinned: [(Case, u64); 15] = [
        (
            (130, 1100, &[0.2, 0.5, 0.3], 5, 10),
            4_747_029_056_578_517_254,
        ),
        ((7, 300, &[0.3, 0.3, 0.4], 1, 10), 2_215_706_246_948_126_420),
        (
            (101, 33, &[0.5, 0.25, 0.25], 2, 10),
            11_337_940_565_230_965_824,
        ),
        ((9, 5, &[0.2; 5], 3, 10), 14_268_385_667_994_308_347),
        ((16, 64, &[0.125; 8], 4, 10), 11_891_220_608_220_025_513),
        (
            (64, 129, &[0.0, 0.6, 0.0, 0.4], 0, 10),
            9_651_569_828_019_064_875,
        ),
        ((3, 2, &[0.1, 0.1, 0.8], 1, 10), 3_395_174_496_088_036_919),
        ((2, 5000, &[0.3, 0.3, 0.4], 9, 10), 827_355_132_092_565_732),
        (
            (32, 20_000, &[0.3, 0.3, 0.4], 7, 10),
            4_617_736_415_774_296_790,
        ),
        (
            (1500, 120, &[0.1, 0.2, 0.3, 0.4], 8, 10),
            10_609_109_872_529_511_826,
        ),
        (
            (40, 200, &[0.1, 0.2, 0.3, 0.4], 3, 0),
            8_715_697_518_291_273_625,
        ),
        (
            (40, 200, &[0.1, 0.2, 0.3, 0.4], 3, 1),
            9_218_853_516_340_298_541,
        ),
        (
            (33, 3000, &[0.05, 0.9, 0.05], 6, 3),
            7_289_811_740_554_264_893,
        ),
        ((4, 4, &[0.25; 4], 11, 10), 3_165_917_197_696_490_993),
        // above the size from which stages run watched on the pool
        (
            (8, 140_000, &[0.3, 0.3, 0.4], 1, 10),
            7_519_404_102_501_502_921,
        ),
    ];
    for (case, expected) in pinned {
        let (height, columns, fractions, seed, trades) = case;
        let lattice =
            balanced_mixture_with_progress(height, columns, fractions, seed, trades, |_| {
                ControlFlow::Continue(())
            })
            .unwrap();
        assert_eq!(fingerprint(&lattice), expected, "{case:?}");
    }
}
