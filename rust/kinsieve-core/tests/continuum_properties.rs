//! Structural properties of every scheme: bounds, conservation, monotone segregation,
//! the species/column-flip symmetry and the exact stationarity of the segregated state.

mod continuum_common;

use continuum_common::*;
use kinsieve_core::continuum::{self, Closure, Config, Scheme};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// How far the flipped solution may drift from the mirrored one. The transformation is exact
/// in exact arithmetic, but φ near 0 carries finer round-off than 1-φ near 1, and the WENO
/// weights amplify that difference where φ decays to 0 over a few cells.
fn flip_tolerance(scheme: Scheme) -> f64 {
    match scheme {
        Scheme::Godunov | Scheme::Muscl => 1e-12,
        Scheme::Weno5 => 1e-9,
    }
}

fn mass(phi: &[f64]) -> f64 {
    continuum::compensated_sum(phi) / phi.len() as f64
}

/// Σ j φ_j / n²: the height of the small particles' centre times their mass.
fn potential(phi: &[f64]) -> f64 {
    let n = phi.len() as f64;
    phi.iter()
        .enumerate()
        .map(|(j, p)| j as f64 * p)
        .sum::<f64>()
        / (n * n)
}

fn scheme_strategy() -> impl Strategy<Value = Scheme> {
    prop_oneof![
        Just(Scheme::Godunov),
        Just(Scheme::Muscl),
        Just(Scheme::Weno5)
    ]
}

fn closure_strategy() -> impl Strategy<Value = Closure> {
    prop_oneof![Just(Closure::MeanField), Just(Closure::Automaton)]
}

/// A concentration that is often exactly 0 or 1.
fn concentration() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: RngSeed::Fixed(20240611),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn bounded_conservative_monotone_and_symmetric(
        scheme in scheme_strategy(),
        closure in closure_strategy(),
        k in 0.05..=1.0f64,
        (phi0, shape) in (2usize..48).prop_flat_map(|n| (
            prop::collection::vec(concentration(), n),
            prop::collection::vec(prop_oneof![Just(0.0), 0.0..=1.0f64], n - 1),
        )),
        tau_end in 0.05..4.0f64,
    ) {
        let n = phi0.len();
        let f: Vec<f64> = shape.iter().map(|g| k * g).collect();
        let tau: Vec<f64> = (1..=4).map(|i| tau_end * i as f64 / 4.0).collect();
        let cfg = Config { scheme, closure, k, ..Config::default() };
        let out = continuum::solve(&f, &phi0, &tau, &cfg).unwrap();

        let m0 = mass(&phi0);
        let mut last_potential = potential(&phi0);
        for row in out.rows() {
            let row = row.to_vec();
            prop_assert!(row.iter().all(|p| (0.0..=1.0).contains(p)), "out of bounds: {row:?}");
            prop_assert!((mass(&row) - m0).abs() <= 1e-13 * m0.max(1e-3), "mass {} vs {m0}", mass(&row));
            let pot = potential(&row);
            prop_assert!(pot <= last_potential + 1e-13, "small particles rose: {pot} > {last_potential}");
            last_potential = pot;
        }

        // φ → 1-φ, ζ → 1-ζ, f(ζ) → f(1-ζ) maps solutions onto solutions.
        let flipped0: Vec<f64> = phi0.iter().rev().map(|p| 1.0 - p).collect();
        let flipped_f: Vec<f64> = f.iter().rev().copied().collect();
        let flipped = continuum::solve(&flipped_f, &flipped0, &tau, &cfg).unwrap();
        for (a, b) in out.rows().into_iter().zip(flipped.rows()) {
            for j in 0..n {
                prop_assert!((a[j] - (1.0 - b[n - 1 - j])).abs() < flip_tolerance(scheme),
                    "cell {j}: {} vs {}", a[j], 1.0 - b[n - 1 - j]);
            }
        }
    }
}

#[test]
fn segregated_state_is_stationary_to_the_last_bit() {
    let n = 64;
    type G = fn(f64) -> f64;
    let profiles: [(&str, G); 4] = [
        ("simple", |_| 1.0),
        ("bagnold", |z| (1.0 - z).sqrt()),
        ("shear band", |z| z * (1.0 - z)),
        ("step", |z| if z < 0.37 { 1.0 } else { 0.2 }),
    ];
    for (name, g) in &profiles {
        for scheme in Scheme::ALL {
            for closure in Closure::ALL {
                for partial in [1.0, 0.0, 0.37] {
                    let mut start = vec![0.0; n];
                    start[..23].fill(1.0);
                    start[23] = partial;
                    let f = profile(n, 0.9, g);
                    let cfg = config(scheme, closure, 0.9);
                    let out = continuum::solve(&f, &start, &[0.0, 1.0, 10.0], &cfg).unwrap();
                    for row in out.rows() {
                        assert_eq!(row.to_vec(), start, "{name} {scheme:?} {closure:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn flipping_maps_linear_onto_its_mirror_profile() {
    // Large particles rising from a thin bottom layer under f = k(1-ζ) is the mirror image
    // of small particles sinking from a thin top layer under f = kζ.
    let n = 200;
    for scheme in Scheme::ALL {
        let cfg = config(scheme, Closure::Automaton, 0.5);
        let sinking = continuum::solve(
            &profile(n, 0.5, |z| z),
            &layered_start(n, 0.1),
            &[0.5, 2.0],
            &cfg,
        )
        .unwrap();
        let start: Vec<f64> = layered_start(n, 0.1)
            .iter()
            .rev()
            .map(|p| 1.0 - p)
            .collect();
        let rising =
            continuum::solve(&profile(n, 0.5, |z| 1.0 - z), &start, &[0.5, 2.0], &cfg).unwrap();
        for (a, b) in sinking.rows().into_iter().zip(rising.rows()) {
            let d = (0..n).map(|j| (a[j] - (1.0 - b[n - 1 - j])).abs());
            let worst = d.fold(0.0, f64::max);
            assert!(worst < flip_tolerance(scheme), "{scheme:?}: {worst}");
        }
    }
}

#[test]
fn outputs_land_exactly_on_the_requested_times() {
    // Stopping at τ = 0.3 on the way must not change the state reached at τ = 0.7 by more
    // than the scheme's own truncation error, and τ = 0 returns the start untouched.
    let n = 100;
    let f = profile(n, 0.5, |_| 1.0);
    let start = vec![0.4; n];
    let cfg = config(Scheme::Weno5, Closure::MeanField, 0.5);
    let both = continuum::solve(&f, &start, &[0.0, 0.3, 0.7], &cfg).unwrap();
    assert_eq!(both.row(0).to_vec(), start);
    let exact = homogeneous(0.4, 0.3, |p| p * (1.0 - p)).cell_averages(n);
    assert!(l1(both.row(1).as_slice().unwrap(), &exact, 1.0) < 3e-3);
    let direct = continuum::solve(&f, &start, &[0.7], &cfg).unwrap();
    let gap = l1(
        both.row(2).as_slice().unwrap(),
        direct.row(0).as_slice().unwrap(),
        1.0,
    );
    assert!(gap < 1e-3, "{gap}");

    let mut solver = continuum::Solver::new(&f, &start, &cfg).unwrap();
    solver.advance_to(0.123456789).unwrap();
    assert_eq!(solver.tau(), 0.123456789);
    assert!(solver.steps() >= (0.123456789 / solver.dt_max()).ceil() as u64);
}

#[test]
fn bad_input_is_refused_with_the_parameter_named() {
    let cfg = Config::default();
    let err = |r: Result<_, kinsieve_core::Error>| format!("{}", r.unwrap_err());
    let f = [0.5; 3];
    let start = [0.5; 4];
    assert!(err(continuum::solve(&f, &start, &[0.2, 0.1], &cfg)).starts_with("tau"));
    assert!(err(continuum::solve(&f, &start, &[0.1, 0.1], &cfg)).starts_with("tau"));
    assert!(err(continuum::solve(&f, &start, &[-0.1], &cfg)).starts_with("tau"));
    assert!(err(continuum::solve(&f, &start, &[f64::NAN], &cfg)).starts_with("tau"));
    assert!(err(continuum::solve(&f, &start, &[], &cfg)).starts_with("tau"));
    assert!(err(continuum::solve(
        &f,
        &[0.5, f64::NAN, 0.5, 0.5],
        &[1.0],
        &cfg
    ))
    .starts_with("phi0"));
    assert!(err(continuum::solve(&f, &[0.5, 1.5, 0.5, 0.5], &[1.0], &cfg)).starts_with("phi0"));
    assert!(err(continuum::solve(
        &[0.5, f64::NAN, 0.5],
        &start,
        &[1.0],
        &cfg
    ))
    .starts_with("profile"));
    assert!(err(continuum::solve(&[0.5; 2], &start, &[1.0], &cfg)).starts_with("profile"));
    assert!(err(continuum::solve(&[], &[], &[1.0], &cfg)).starts_with("cells"));
    let auto = Config {
        closure: Closure::Automaton,
        ..cfg
    };
    assert!(err(continuum::solve(&[1.2; 3], &start, &[1.0], &auto)).starts_with("profile"));
    let bad_k = Config { k: 0.0, ..cfg };
    assert!(err(continuum::solve(&f, &start, &[1.0], &bad_k)).starts_with("k"));
    let bad_cfl = Config {
        cfl: Some(1.5),
        ..cfg
    };
    assert!(err(continuum::solve(&f, &start, &[1.0], &bad_cfl)).starts_with("cfl"));
    let bad_length = Config {
        length: -1.0,
        ..cfg
    };
    assert!(err(continuum::solve(&f, &start, &[1.0], &bad_length)).starts_with("length"));
}

#[test]
fn progress_callback_can_stop_a_run() {
    let n = 2000;
    let f = profile(n, 0.5, |_| 1.0);
    let mut calls = 0;
    let r = continuum::solve_with(&f, &vec![0.5; n], &[5.0], &Config::default(), &mut |_| {
        calls += 1;
        calls < 3
    });
    assert_eq!(r.unwrap_err(), kinsieve_core::Error::Interrupted);
    assert_eq!(calls, 3);
}
