//! The stateful continuum solver: advancing in pieces, through a snapshot or through a
//! checkpoint file's bytes, gives the one-shot solve's φ bit for bit; bad files are refused.

use kinsieve_core::checkpoint::{self, StateWriter};
use kinsieve_core::continuum::{self, Closure, Config, Grid, Scheme, Solver, CHECKPOINT_KIND};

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
                let grid = Grid::uniform(CELLS, 1.0);
                let bytes = solver.to_checkpoint("{}", &grid).unwrap();
                let saved = Solver::from_checkpoint(&bytes).unwrap();
                assert_eq!((saved.spec.as_str(), &saved.grid), ("{}", &grid));
                solver = saved.solver;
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
        // the state of a copy is this solver's; that of another start or closure is not
        let mut copy = solver.clone();
        copy.restore(&mark).unwrap();
        let elsewhere = Solver::new(&f, &vec![0.2; CELLS], &config(scheme, Closure::Automaton));
        let err = elsewhere.unwrap().restore(&mark).unwrap_err().to_string();
        assert!(err.contains("another start"), "{err}");
        let other_closure = Solver::new(&f, &start, &config(scheme, Closure::MeanField));
        let err = other_closure
            .unwrap()
            .restore(&mark)
            .unwrap_err()
            .to_string();
        assert!(err.contains("other inputs"), "{err}");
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
    let bytes = solver
        .to_checkpoint(r#"{"cells": 16}"#, &Grid::uniform(16, 1.0))
        .unwrap();
    for n in 0..bytes.len() {
        let err = Solver::from_checkpoint(&bytes[..n]).unwrap_err();
        assert!(err.to_string().starts_with("checkpoint:"), "{n}: {err}");
    }
    for i in (0..bytes.len()).step_by(7) {
        let mut corrupted = bytes.clone();
        corrupted[i] ^= 0x01;
        assert!(Solver::from_checkpoint(&corrupted).is_err(), "byte {i}");
    }
    let foreign = checkpoint::to_vec("automaton", "{}", &[].as_slice(), "cells").unwrap();
    let err = Solver::from_checkpoint(&foreign).unwrap_err();
    assert!(err.to_string().contains("automaton state"), "{err}");
}

/// Every field of a continuum checkpoint's state, to write one with a field changed behind a
/// good checksum (the layout of the module notes of `continuum::saved`).
#[derive(Clone)]
struct Fields {
    names: [&'static str; 2],
    k: f64,
    length: f64,
    cfl: Option<f64>,
    f: Vec<f64>,
    phi: Vec<f64>,
    tau: f64,
    steps: u64,
    steady: u64,
    diffusion: f64,
    grid: Grid,
}

impl Fields {
    fn of(solver: &Solver, grid: &Grid) -> Fields {
        let config = solver.config();
        Fields {
            names: [config.scheme.name(), config.closure.name()],
            k: config.k,
            length: config.length,
            cfl: config.cfl,
            f: solver.frequencies().to_vec(),
            phi: solver.phi().to_vec(),
            tau: solver.tau(),
            steps: solver.steps(),
            steady: u64::from(solver.is_steady()),
            diffusion: solver.diffusion(),
            grid: grid.clone(),
        }
    }

    fn checkpoint(&self) -> Vec<u8> {
        let mut state = vec![0u8; 1 << 16];
        let mut out = StateWriter::into_slice(&mut state);
        self.names.iter().for_each(|n| out.put_bytes(n.as_bytes()));
        out.put_f64(self.k);
        out.put_f64(self.length);
        out.put_u64(u64::from(self.cfl.is_some()));
        out.put_f64(self.cfl.unwrap_or(0.0));
        out.put_f64s(&self.f);
        out.put_f64s(&self.phi);
        out.put_f64(self.tau);
        out.put_u64(self.steps);
        out.put_u64(self.steady);
        out.put_f64(self.diffusion);
        out.put_f64s(&self.grid.zeta);
        out.put_f64s(&self.grid.edges);
        out.put_f64s(&self.grid.weights);
        let written = out.written();
        checkpoint::to_vec(CHECKPOINT_KIND, "{}", &&state[..written], "cells").unwrap()
    }

    /// The error loading this checkpoint gives (it must give one).
    fn refusal(&self) -> String {
        Solver::from_checkpoint(&self.checkpoint())
            .map(|_| ())
            .unwrap_err()
            .to_string()
    }
}

fn saved_fields() -> Fields {
    let f = frequencies(8, 0.5);
    let mut solver = Solver::new(&f, &[0.5; 8], &Config::default()).unwrap();
    solver.advance_to(0.25).unwrap();
    let grid = Grid::uniform(8, 1.0);
    let fields = Fields::of(&solver, &grid);
    // the mirror writes what the solver writes, so its edits are edits of a real file
    assert_eq!(
        fields.checkpoint(),
        solver.to_checkpoint("{}", &grid).unwrap()
    );
    fields
}

#[test]
fn impossible_values_behind_a_good_checksum_are_refused() {
    let mut fields = saved_fields();
    fields.phi[0] = 2.0;
    let err = fields.refusal();
    assert!(
        err.contains("impossible") && err.contains("[0, 1]"),
        "{err}"
    );
}

#[test]
fn a_tampered_grid_is_refused_naming_the_fault() {
    let fields = saved_fields();
    let mut nan_edge = fields.clone();
    nan_edge.grid.edges[3] = f64::NAN;
    assert!(
        nan_edge.refusal().contains("edge 3 is NaN"),
        "{}",
        nan_edge.refusal()
    );
    let mut falling = fields.clone();
    falling.grid.edges.swap(2, 3);
    assert!(
        falling.refusal().contains("lies below"),
        "{}",
        falling.refusal()
    );
    let mut stray_centre = fields.clone();
    stray_centre.grid.zeta[0] = 0.9;
    assert!(
        stray_centre.refusal().contains("centre 0"),
        "{}",
        stray_centre.refusal()
    );
    let mut short = fields.clone();
    short.grid.zeta.pop();
    assert!(
        short.refusal().contains("for 8 cells"),
        "{}",
        short.refusal()
    );
    let mut heavy = fields.clone();
    heavy.grid.weights[1] *= 2.0;
    assert!(heavy.refusal().contains("sum to"), "{}", heavy.refusal());
    let mut negative = fields;
    negative.grid.weights[1] = -0.125;
    assert!(
        negative.refusal().contains("weight 1"),
        "{}",
        negative.refusal()
    );
}

#[test]
fn a_steady_flag_on_a_moving_state_is_refused() {
    let mut fields = saved_fields();
    fields.steady = 1;
    let err = fields.refusal();
    assert!(err.contains("marked steady"), "{err}");
    // a true claim loads: the state far past its steady time
    let f = frequencies(8, 0.5);
    let mut solver = Solver::new(&f, &[0.5; 8], &Config::default()).unwrap();
    solver.advance_to(200.0).unwrap();
    assert!(solver.is_steady());
    let grid = Grid::uniform(8, 1.0);
    let loaded = Solver::from_checkpoint(&solver.to_checkpoint("{}", &grid).unwrap()).unwrap();
    assert!(loaded.solver.is_steady());
}

#[test]
fn impossible_step_counts_and_times_are_refused() {
    let fields = saved_fields();
    let mut beyond = fields.clone();
    beyond.steps = 1 << 63;
    assert!(
        beyond.refusal().contains("2**63 - 1"),
        "{}",
        beyond.refusal()
    );
    let mut stepless = fields.clone();
    stepless.steps = 0;
    assert!(
        stepless.refusal().contains("without a step"),
        "{}",
        stepless.refusal()
    );
    let mut backwards = fields;
    backwards.tau = -1.0;
    assert!(
        backwards.refusal().contains("impossible"),
        "{}",
        backwards.refusal()
    );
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
