//! Every continuum request ends: a settled column jumps to late output times exactly, and a
//! request that would need more steps than the budget and does not settle is refused, with the
//! parameters to change named, after a bounded amount of work.

mod continuum_common;

use continuum_common::*;
use kinsieve_core::continuum::{self, Closure, Config, Scheme, Solver, STEADY_SEARCH_UPDATES};

/// Most time steps the solver may take on a request beyond the budget before refusing it.
fn search_steps(cfg: &Config, cells: usize) -> u64 {
    STEADY_SEARCH_UPDATES / (cfg.scheme.stages() * cells as u64)
}

/// L1 distance from the fully segregated column holding `phi0` of small at the bottom.
fn from_segregated(phi: &[f64], phi0: f64) -> f64 {
    let n = phi.len();
    let full = (phi0 * n as f64).round() as usize;
    let segregated: Vec<f64> = (0..n).map(|j| if j < full { 1.0 } else { 0.0 }).collect();
    l1(phi, &segregated, 1.0)
}

#[test]
fn late_output_times_return_the_settled_state_exactly() {
    // τ = 1e6 and 1e300 would take ~1e8 and ~1e302 steps; the column settles long before,
    // to the segregated state up to a few ulps per cell, and then stands still bit for bit.
    let n = 100;
    type G = fn(f64) -> f64;
    let profiles: [(&str, G); 2] = [("simple", |_| 1.0), ("bagnold", |z| (1.0 - z).sqrt())];
    for (name, g) in profiles {
        let f = profile(n, 0.5, g);
        for scheme in Scheme::ALL {
            for closure in Closure::ALL {
                let what = format!("{name} {scheme:?} {closure:?}");
                let cfg = config(scheme, closure, 0.5);
                let start = vec![0.3; n];
                let mut solver = Solver::new(&f, &start, &cfg).unwrap();
                solver.advance_to(1e6).unwrap();
                assert!(solver.is_steady(), "{what}");
                let settled = solver.phi().to_vec();
                assert!(from_segregated(&settled, 0.3) < 1e-12, "{what}");
                // The skipped steps are counted (1e6 / dt_max of them), without being taken.
                assert!(solver.steps() as f64 >= 0.99e6 / solver.dt_max(), "{what}");
                solver.advance_to(1e300).unwrap();
                assert_eq!(solver.tau(), 1e300);
                assert_eq!(solver.phi(), &settled[..], "{what}");
                // The one-call form gives the same numbers, at any later output time.
                let later = [1e6, 1e6 + 0.37 * solver.dt_max(), 2e6, 1e300];
                let out = continuum::solve(&f, &start, &later, &cfg).unwrap();
                for row in out.rows() {
                    assert_eq!(row.to_vec(), settled, "{what}");
                }
            }
        }
    }
}

#[test]
fn slowly_settling_columns_beyond_the_budget_are_refused() {
    // The shear band's f vanishes at the walls, where WENO5's last ulps keep moving on 400
    // cells: τ = 1e9 is refused after the bounded search, naming what to change. (Godunov and
    // MUSCL settle there within the search.)
    let n = 400;
    let f = profile(n, 0.5, |z| z * (1.0 - z));
    let cfg = config(Scheme::Weno5, Closure::MeanField, 0.5);
    let mut solver = Solver::new(&f, &[0.3; 400], &cfg).unwrap();
    let err = solver.advance_to(1e9).unwrap_err().to_string();
    assert!(
        err.starts_with("tau") && err.contains("earlier tau"),
        "{err}"
    );
    assert!(solver.steps() <= search_steps(&cfg, n));
}

#[test]
fn huge_frequencies_settle_in_a_few_thousand_steps() {
    // f = 1e300: the time step is ~1e-303 but segregation takes ~1e-300 of τ, so the column
    // settles after a few thousand steps and τ = 1 is reached by jumping.
    let n = 100;
    let f = vec![1e300; n - 1];
    for scheme in Scheme::ALL {
        let cfg = config(scheme, Closure::MeanField, 0.5);
        let mut solver = Solver::new(&f, &[0.5; 100], &cfg).unwrap();
        solver.advance_to(1.0).unwrap();
        assert!(from_segregated(solver.phi(), 0.5) < 1e-12, "{scheme:?}");
    }
}

#[test]
fn frequencies_whose_ratio_to_k_overflows_are_refused() {
    let cfg = config(Scheme::Godunov, Closure::MeanField, 0.5);
    let err = Solver::new(&[1e308; 3], &[0.5; 4], &cfg).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("profile") && text.contains("overflows"),
        "{text}"
    );
}

#[test]
fn a_tiny_cfl_is_refused_after_a_bounded_search() {
    // cfl = 1e-12 would need ~1e15 steps to τ = 3; it never settles within the search.
    let n = 400;
    let f = profile(n, 0.5, |_| 1.0);
    for scheme in Scheme::ALL {
        let cfg = Config {
            cfl: Some(1e-12),
            ..config(scheme, Closure::MeanField, 0.5)
        };
        let mut solver = Solver::new(&f, &[0.3; 400], &cfg).unwrap();
        let err = solver.advance_to(3.0).unwrap_err().to_string();
        assert!(err.starts_with("tau"), "{err}");
        for word in ["cfl", "cells", "budget", "earlier tau"] {
            assert!(err.contains(word), "{word}: {err}");
        }
        assert!(
            solver.steps() <= search_steps(&cfg, n),
            "{}",
            solver.steps()
        );
    }
    // The same through `solve`, also when the late output comes after an early one.
    let cfg = Config {
        cfl: Some(1e-12),
        ..config(Scheme::Godunov, Closure::MeanField, 0.5)
    };
    let many = continuum::solve(&f, &[0.3; 400], &[1e-20, 3.0], &cfg);
    assert!(many.unwrap_err().to_string().starts_with("tau"));
}

#[test]
fn a_dead_band_settles_with_each_side_apart() {
    // f = 0 on (0.4, 0.6): nothing crosses, each side segregates on its own and the column
    // then stands still, so τ = 1e6 is reached at once.
    let n = 200;
    let f = profile(n, 0.5, |z| if (0.4..0.6).contains(&z) { 0.0 } else { 1.0 });
    for scheme in Scheme::ALL {
        let cfg = config(scheme, Closure::Automaton, 0.5);
        let start = vec![0.5; n];
        let out = continuum::solve(&f, &start, &[50.0, 1e6], &cfg).unwrap();
        assert_eq!(out.row(0), out.row(1), "{scheme:?}");
        let below: f64 = out.row(1).iter().take(80).sum();
        assert!((below - 40.0).abs() < 1e-9, "{scheme:?}: {below}");
    }
}
