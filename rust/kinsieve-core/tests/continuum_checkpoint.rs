//! The stateful continuum solver: advancing in pieces, through a snapshot or through a
//! checkpoint file's bytes, gives the one-shot solve's φ bit for bit; bad files are refused.

use kinsieve_core::continuum::{self, Closure, Config, Scheme, Solver};

/// A Bagnold-like profile (f varies, so every interface differs) on `cells` cells.
fn frequencies(cells: usize, k: f64) -> Vec<f64> {
    (1..cells)
        .map(|j| k * (1.0 - j as f64 / cells as f64).sqrt())
        .collect()
}

fn config(scheme: Scheme, closure: Closure) -> Config {
    Config {
        scheme,
        closure,
        k: 0.5,
        length: 1.0,
        cfl: None,
    }
}

const CELLS: usize = 64;
const TAU: [f64; 5] = [0.0, 0.13, 0.5, 1.7, 60.0];

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn advancing_in_pieces_through_checkpoints_equals_one_solve() {
    let f = frequencies(CELLS, 0.5);
    let start = vec![0.3; CELLS];
    for scheme in Scheme::ALL {
        for closure in Closure::ALL {
            let config = config(scheme, closure);
            let straight = continuum::solve(&f, &start, &TAU, &config).unwrap();
            let mut solver = Solver::new(&f, &start, &config).unwrap();
            for (row, &t) in TAU.iter().enumerate() {
                // Save and reload before every output: the reloaded solver carries on.
                let bytes = solver.to_checkpoint("{}").to_bytes();
                let (spec, loaded) = Solver::from_checkpoint(&bytes).unwrap();
                assert_eq!(spec, "{}");
                solver = loaded;
                solver.advance_to(t).unwrap();
                let expected = straight.row(row).to_vec();
                assert_eq!(
                    bits(solver.phi()),
                    bits(&expected),
                    "{scheme:?} {closure:?} τ = {t}"
                );
            }
            // The last output lies far past the steady state: the jump survived the reloads.
            assert!(solver.is_steady(), "{scheme:?} {closure:?}");
        }
    }
}

#[test]
fn a_restored_snapshot_repeats_what_followed_it() {
    let f = frequencies(CELLS, 0.5);
    let start = vec![0.6; CELLS];
    for scheme in Scheme::ALL {
        let mut solver = Solver::new(&f, &start, &config(scheme, Closure::Automaton)).unwrap();
        solver.advance_to(0.2).unwrap();
        let mark = solver.snapshot();
        solver.advance_to(0.9).unwrap();
        let first = (bits(solver.phi()), solver.steps());
        // A detour through finer outputs, then back to the mark.
        solver.restore(&mark).unwrap();
        for t in [0.3, 0.4, 0.55] {
            solver.advance_to(t).unwrap();
        }
        solver.restore(&mark).unwrap();
        assert_eq!(solver.tau(), 0.2);
        solver.advance_to(0.9).unwrap();
        assert_eq!((bits(solver.phi()), solver.steps()), first, "{scheme:?}");
        let other = Solver::new(&f[..10], &start[..11], &config(scheme, Closure::Automaton));
        assert!(other.unwrap().restore(&mark).is_err());
    }
}

#[test]
fn record_equals_advancing_to_each_output() {
    let f = frequencies(CELLS, 0.5);
    let mut recorder = Solver::new(&f, &vec![0.4; CELLS], &Config::default()).unwrap();
    recorder.advance_to(0.1).unwrap();
    let mut stepper = recorder.clone();
    let out = recorder
        .record_with(&[0.1, 0.4, 0.8], &mut |_| true)
        .unwrap();
    for (row, t) in [0.1, 0.4, 0.8].into_iter().enumerate() {
        stepper.advance_to(t).unwrap();
        assert_eq!(bits(stepper.phi()), bits(&out.row(row).to_vec()));
    }
    let err = recorder.record_with(&[0.5], &mut |_| true).unwrap_err();
    assert!(
        err.to_string().contains("before the solver's current"),
        "{err}"
    );
}

#[test]
fn damaged_and_foreign_checkpoints_are_refused() {
    let f = frequencies(16, 0.5);
    let mut solver = Solver::new(&f, &[0.5; 16], &Config::default()).unwrap();
    solver.advance_to(0.25).unwrap();
    let bytes = solver.to_checkpoint(r#"{"cells": 16}"#).to_bytes();
    for n in 0..bytes.len() {
        let err = Solver::from_checkpoint(&bytes[..n]).unwrap_err();
        assert!(err.to_string().starts_with("checkpoint:"), "{n}: {err}");
    }
    for i in (0..bytes.len()).step_by(7) {
        let mut corrupted = bytes.clone();
        corrupted[i] ^= 0x01;
        assert!(Solver::from_checkpoint(&corrupted).is_err(), "byte {i}");
    }
    let foreign = kinsieve_core::checkpoint::Checkpoint {
        kind: "automaton".into(),
        spec: "{}".into(),
        state: vec![],
    };
    let err = Solver::from_checkpoint(&foreign.to_bytes()).unwrap_err();
    assert!(err.to_string().contains("automaton state"), "{err}");
}

#[test]
fn impossible_values_behind_a_good_checksum_are_refused() {
    let f = frequencies(8, 0.5);
    let solver = Solver::new(&f, &[0.5; 8], &Config::default()).unwrap();
    let mut checkpoint = solver.to_checkpoint("{}");
    // The first cell's value lies after the names ("weno5", "mean_field"), k, length, the
    // CFL flag and value, f (7 values) and φ's length; set it to 2.
    let phi_at = (8 + 5) + (8 + 10) + 8 + 8 + 16 + (8 + 8 * 7) + 8;
    checkpoint.state[phi_at..phi_at + 8].copy_from_slice(&2.0f64.to_bits().to_le_bytes());
    let err = Solver::from_checkpoint(&checkpoint.to_bytes()).unwrap_err();
    assert!(err.to_string().contains("impossible"), "{err}");
    assert!(err.to_string().contains("[0, 1]"), "{err}");
}

#[test]
fn a_refused_request_leaves_the_solver_usable_where_it_was() {
    let f = frequencies(CELLS, 0.5);
    let stiff = Config {
        cfl: Some(1e-9),
        ..Config::default()
    };
    let mut solver = Solver::new(&f, &vec![0.5; CELLS], &stiff).unwrap();
    solver.advance_to(1e-6).unwrap();
    let before = (bits(solver.phi()), solver.tau(), solver.steps());
    let err = solver.advance_to(1e9).unwrap_err();
    assert!(err.to_string().contains("budget"), "{err}");
    assert_eq!((bits(solver.phi()), solver.tau(), solver.steps()), before);
    // The next request within the budget is served as if the refused one had not been made.
    let mut fresh = Solver::new(&f, &vec![0.5; CELLS], &stiff).unwrap();
    fresh.advance_to(1e-6).unwrap();
    fresh.advance_to(2e-6).unwrap();
    solver.advance_to(2e-6).unwrap();
    assert_eq!(bits(solver.phi()), bits(fresh.phi()));
}
