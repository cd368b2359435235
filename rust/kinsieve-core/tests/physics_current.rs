//! The automaton is a TASEP with sublattice-parallel update; its exact stationary current is
//! J(ρ, p) = [(2-p) - √((2-p)² - 4p²ρ(1-ρ))] / p per bond per full step, not the mean-field
//! pρ(1-ρ). Checked three ways: the pair-product measure behind the formula is exactly
//! stationary on small rings (transfer matrix), the formula follows from that measure, and the
//! bit-packed automaton's bulk swap rate and shock speed agree with it.

use kinsieve_core::continuum::tasep_current;
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::{initial_lattice, Automaton, Start};
use kinsieve_core::{RuleSpec, RunSpec};

mod automaton_common;
use automaton_common::watching;

/// The closure the continuum solver uses, checked against the textbook form of the formula.
fn exact_current(rho: f64, p: f64) -> f64 {
    let textbook = ((2.0 - p) - ((2.0 - p).powi(2) - 4.0 * p * p * rho * (1.0 - rho)).sqrt()) / p;
    let closure = tasep_current(rho, p);
    assert!((closure - textbook).abs() <= 1e-13, "ρ = {rho}, p = {p}");
    closure
}

fn mean_field_current(rho: f64, p: f64) -> f64 {
    p * rho * (1.0 - rho)
}

/// One half-step on a ring of `l` sites: every bond (j, j+1 mod l) of parity `parity` lets a
/// particle at j+1 drop to an empty j with probability p. `v` is a distribution over 2^l states.
fn ring_half_step(v: &mut [f64], l: usize, parity: usize, p: f64) {
    for lower in (parity..l).step_by(2) {
        let upper = (lower + 1) % l;
        for s in 0..v.len() {
            if s >> upper & 1 == 1 && s >> lower & 1 == 0 {
                let moved = p * v[s];
                v[s ^ (1 << upper) ^ (1 << lower)] += moved;
                v[s] -= moved;
            }
        }
    }
}

/// The pair-product measure just before the even half-step, restricted to `n` particles:
/// weight 1 for a pair about to hop (upper full, lower empty), 1 - p for a pair that just
/// hopped, and w00·w11 = 1 - p for the full and empty pairs. At fixed n only that product
/// matters (n11 - n00 is fixed); the factor goes on the kind of pair a state can do without,
/// so that p = 1 leaves states to weigh.
fn pair_product_measure(l: usize, n: u32, p: f64) -> Vec<f64> {
    let (w00, w11) = if 2 * n as usize >= l {
        (1.0 - p, 1.0)
    } else {
        (1.0, 1.0 - p)
    };
    let mut v: Vec<f64> = (0..1usize << l)
        .map(|s| {
            if s.count_ones() != n {
                return 0.0;
            }
            (0..l / 2)
                .map(|i| match (s >> (2 * i) & 1, s >> (2 * i + 1) & 1) {
                    (0, 1) => 1.0,
                    (1, 0) => 1.0 - p,
                    (0, 0) => w00,
                    _ => w11,
                })
                .product()
        })
        .collect();
    let total: f64 = v.iter().sum();
    v.iter_mut().for_each(|x| *x /= total);
    v
}

#[test]
fn pair_product_measure_is_stationary_on_rings() {
    for (l, n) in [(6, 3), (8, 3), (10, 5), (12, 4), (12, 7)] {
        for p in [0.1, 0.5, 0.9, 1.0] {
            let before = pair_product_measure(l, n, p);
            let mut v = before.clone();
            ring_half_step(&mut v, l, 0, p);
            ring_half_step(&mut v, l, 1, p);
            let residual = v
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>();
            assert!(
                residual < 1e-13,
                "L = {l}, n = {n}, p = {p}: residual {residual:e}"
            );
        }
    }
}

#[test]
fn ring_current_converges_to_the_formula() {
    // Exact current of finite rings at ρ = 1/2 under the stationary measure. The canonical
    // ensemble of a ring differs from the infinite system by a series in 1/L, so the ring
    // currents are extrapolated to L → ∞ by the polynomial in 1/L through four ring sizes.
    let p = 0.5;
    let current = |l: usize| {
        let v = pair_product_measure(l, (l / 2) as u32, p);
        let about_to_hop = v
            .iter()
            .enumerate()
            .filter(|(s, _)| s >> 1 & 1 == 1 && s & 1 == 0)
            .map(|(_, x)| x)
            .sum::<f64>();
        p * about_to_hop
    };
    let rings: Vec<(f64, f64)> = [14, 16, 18, 20]
        .iter()
        .map(|&l| (1.0 / l as f64, current(l)))
        .collect();
    let exact = exact_current(0.5, p);
    let extrapolated = value_at_zero(&rings);
    assert!(
        (extrapolated - exact).abs() < 2e-4 * exact,
        "{extrapolated} vs {exact}"
    );
    assert!(rings
        .windows(2)
        .all(|w| (w[1].1 - exact).abs() < (w[0].1 - exact).abs()));
    // and mean field is a quarter too low at p = 1/2
    assert!((exact - mean_field_current(0.5, p)) > 0.25 * exact);
}

/// Lagrange interpolation of `points` evaluated at x = 0.
fn value_at_zero(points: &[(f64, f64)]) -> f64 {
    points
        .iter()
        .enumerate()
        .map(|(i, &(xi, yi))| {
            let basis: f64 = points
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &(xj, _))| xj / (xj - xi))
                .product();
            yi * basis
        })
        .sum()
}

#[test]
fn formula_follows_from_the_grand_canonical_pair_measure() {
    for p in [0.05, 0.3, 0.5, 0.8, 1.0] {
        for z in [0.01, 0.2, 0.7, 1.0, 1.9, 6.0, 80.0] {
            // pair weights: 00 → 1 - p, 11 → z², about to hop → z, just hopped → z (1 - p)
            let weights = [1.0 - p, z * z, z, z * (1.0 - p)];
            let norm: f64 = weights.iter().sum();
            let rho = (2.0 * weights[1] + weights[2] + weights[3]) / (2.0 * norm);
            let current = p * weights[2] / norm;
            let formula = exact_current(rho, p);
            assert!(
                (current - formula).abs() < 1e-12,
                "p = {p}, z = {z}: {current} vs {formula}"
            );
        }
    }
}

/// Swaps per bond per full step across the middle bonds of a tall constant-f column, measured
/// before the shocks from the walls arrive, for `seeds` independent ensembles.
fn bulk_swap_rates(phi0: f64, p: f64, seeds: u64) -> Vec<f64> {
    let (height, columns) = (400, 2048);
    let watched: Vec<usize> = (150..250).collect();
    let probabilities = vec![p; height - 1];
    (0..seeds)
        .map(|seed| {
            let lattice =
                initial_lattice(height, columns, Start::Balanced { phi0 }, 100 + seed).unwrap();
            let mut automaton = watching(
                RunSpec::given(lattice, RuleSpec::THESIS, &probabilities, 0, seed),
                &watched,
            )
            .unwrap();
            automaton.advance(40, &[]); // relax to the pair-correlated stationary state
            let steps = 160;
            let tally = automaton.advance(steps, &[]);
            let swaps: u64 = tally.flux.iter().sum();
            swaps as f64 / (watched.len() * columns) as f64 / (steps as f64 / 2.0)
        })
        .collect()
}

fn mean_and_standard_error(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[test]
fn bulk_swap_rate_is_the_exact_current() {
    for (phi0, p) in [(0.5, 0.5), (0.3, 0.8), (0.5, 0.1)] {
        let (mean, se) = mean_and_standard_error(&bulk_swap_rates(phi0, p, 6));
        let exact = exact_current(phi0, p);
        let mf = mean_field_current(phi0, p);
        // within 4 standard errors of the exact current (plus 0.2% for the finite relaxation)
        assert!(
            (mean - exact).abs() < 4.0 * se + 2e-3 * exact,
            "φ0 = {phi0}, p = {p}: measured {mean:.5} ± {se:.1e}, exact {exact:.5}"
        );
        if p >= 0.5 {
            assert!(
                (mean - mf).abs() > 50.0 * se,
                "mean field {mf:.5} not excluded"
            );
        }
    }
}

#[test]
fn bottom_layer_grows_at_the_shock_speed() {
    // Constant f = k = 0.5, φ0 = 1/2. The pure-small bottom layer meets the mixture in a shock
    // moving up at J(φ0)/(1 - φ0) rows per full step (mean field: k φ0).
    let (height, columns, k, phi0) = (400, 4096, 0.5, 0.5);
    let lattice = initial_lattice(height, columns, Start::Balanced { phi0 }, 3).unwrap();
    let p = bond_probabilities(Shape::Simple, k, height, BondRule::Centred);
    let mut automaton =
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 0, 4).unwrap())
            .unwrap();
    let record_after: Vec<u64> = (1..=12).map(|i| 100 + 50 * i).collect();
    automaton.advance(100, &[]);
    let tally = automaton.advance(600, &record_after);
    let level = (1.0 + phi0) / 2.0;
    let fronts: Vec<(f64, f64)> = tally
        .row_counts
        .chunks_exact(height)
        .zip(&record_after)
        .map(|(counts, &step)| (step as f64 / 2.0, front_height(counts, columns, level)))
        .collect();
    let slope = least_squares_slope(&fronts);
    let exact = exact_current(phi0, k) / (1.0 - phi0);
    let mean_field = k * phi0;
    assert!(
        (slope - exact).abs() < 0.03 * exact,
        "slope {slope:.4}, exact {exact:.4}"
    );
    assert!((slope - mean_field).abs() > 0.2 * exact);
}

/// Height (in rows) where the pair-averaged profile first falls below `level`, interpolated.
fn front_height(counts: &[u64], columns: usize, level: f64) -> f64 {
    let phi: Vec<f64> = counts
        .chunks_exact(2)
        .map(|pair| (pair[0] + pair[1]) as f64 / (2 * columns) as f64)
        .collect();
    let i = phi.iter().position(|&x| x < level).expect("a front exists");
    let (a, b) = (phi[i - 1], phi[i]);
    let cell = (i - 1) as f64 + (a - level) / (a - b);
    2.0 * (cell + 0.5)
}

fn least_squares_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}
