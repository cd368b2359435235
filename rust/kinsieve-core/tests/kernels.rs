//! Every kernel this CPU supports against the scalar kernel, which defines the results.
//!
//! For each profile and lattice the runs must agree on everything a run produces: the final
//! lattice, the records, the gate fluxes and gate steps, how the run stopped, and where every
//! column word's random stream stands afterwards (so later runs would agree too).

use std::ops::ControlFlow;

use kinsieve_core::lattice::LANES;
use kinsieve_core::observe::{Gates, Species};
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::rng::mix64;
use kinsieve_core::run::{run, RunPlan};
use kinsieve_core::simd::MAX_WIDTH;
use kinsieve_core::simulate::contaminant_layer;
use kinsieve_core::{initial_lattice, Kernel, Lattice, RunRecord, Start};
use kinsieve_core::{RuleSpec, RunSpec};

mod automaton_common;
use automaton_common::watching;

/// Everything one run leaves behind.
#[derive(Debug, PartialEq)]
struct Outcome {
    lattice: Lattice,
    record_steps: Vec<u64>,
    row_counts: Vec<u64>,
    gate_steps: Option<Vec<Option<u64>>>,
    steps_taken: u64,
    stop: kinsieve_core::Stop,
    streams: Vec<[u64; 4]>,
}

struct Case {
    name: &'static str,
    lattice: Lattice,
    probabilities: Vec<f64>,
    parity_offset: usize,
    steps: u64,
    gates: Option<Gates>,
}

fn outcome(case: &Case, kernel: Kernel) -> Outcome {
    let watched = case
        .gates
        .as_ref()
        .map(Gates::watched_bonds)
        .unwrap_or_default();
    let automaton = watching(
        RunSpec::given(
            case.lattice.clone(),
            RuleSpec::THESIS,
            &case.probabilities,
            case.parity_offset,
            17,
        ),
        &watched,
    )
    .unwrap();
    let mut automaton = automaton.with_kernel(kernel);
    let plan = RunPlan {
        steps: case.steps,
        record_every: 7,
        gates: case.gates.clone(),
        stop_when_frozen: true,
        threads: Some(2),
    };
    let record: RunRecord = run(&mut automaton, plan, |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(record.kernel, kernel.name());
    Outcome {
        lattice: automaton.lattice().clone(),
        record_steps: record.record_steps,
        row_counts: record.row_counts,
        gate_steps: record.gates.as_ref().map(Gates::reached_at),
        steps_taken: record.steps_taken,
        stop: record.stop,
        streams: automaton.stream_states(),
    }
}

fn check_every_kernel(case: Case) {
    // at least one full group of the widest kernel per class, or it would only run word by word
    let columns_per_group = 2 * LANES * MAX_WIDTH;
    assert!(case.lattice.columns() >= columns_per_group, "{}", case.name);
    let scalar = outcome(&case, Kernel::Scalar);
    for kernel in Kernel::available() {
        let other = outcome(&case, kernel);
        assert!(
            other == scalar,
            "{}: {} differs from scalar",
            case.name,
            kernel.name()
        );
    }
}

fn balanced(height: usize, columns: usize, phi0: f64) -> Lattice {
    initial_lattice(height, columns, Start::Balanced { phi0 }, 3).unwrap()
}

fn shaped(name: &'static str, shape: Shape, k: f64, height: usize, columns: usize) -> Case {
    Case {
        name,
        lattice: balanced(height, columns, 0.45),
        probabilities: bond_probabilities(shape, k, height, BondRule::Centred),
        parity_offset: 0,
        steps: 90,
        gates: None,
    }
}

// 1100 columns: 550 per class, 9 words each (not a multiple of 8 or 4, nor of 64 · 8 columns).
#[test]
fn simple_shear_at_one_half() {
    check_every_kernel(shaped("simple", Shape::Simple, 0.5, 40, 1100));
}

#[test]
fn bagnold() {
    check_every_kernel(shaped("bagnold", Shape::Bagnold, 0.8, 37, 2200));
}

#[test]
fn linear_and_shear_band() {
    check_every_kernel(shaped("linear", Shape::Linear, 0.6, 30, 1030));
    check_every_kernel(shaped("shear band", Shape::ShearBand, 1.0, 31, 1500));
}

#[test]
fn seed_compat_parity() {
    check_every_kernel(Case {
        name: "seed_compat",
        lattice: balanced(24, 1090, 0.5),
        probabilities: bond_probabilities(Shape::Bagnold, 1.0, 24, BondRule::SeedCompat),
        parity_offset: 1,
        steps: 70,
        gates: None,
    });
}

#[test]
fn certain_swaps_and_zero_bonds() {
    check_every_kernel(shaped("p = 1", Shape::Simple, 1.0, 20, 1024));
    // every third bond never swaps; the others with long (non-dyadic) and short expansions
    let p: Vec<f64> = (0..29)
        .map(|i| match i % 3 {
            0 => 0.0,
            1 => 0.3 + 0.01 * i as f64,
            _ => 0.75,
        })
        .collect();
    check_every_kernel(Case {
        name: "zero bonds",
        lattice: balanced(30, 2100, 0.5),
        probabilities: p,
        parity_offset: 0,
        steps: 60,
        gates: None,
    });
}

#[test]
fn frozen_words_and_early_stop() {
    // Columns 512..1024 start segregated (small at the bottom): their words are frozen from the
    // start while the others keep moving; a small p means some words freeze during the run.
    let lattice = Lattice::from_fn(16, 1800, |r, c| {
        if (512..1024).contains(&c) {
            r < 8
        } else {
            mix64((r * 4096 + c) as u64).is_multiple_of(3)
        }
    })
    .unwrap();
    check_every_kernel(Case {
        name: "frozen words",
        lattice,
        probabilities: vec![0.9; 15],
        parity_offset: 0,
        steps: 400,
        gates: None,
    });
}

#[test]
fn gate_fluxes_and_gate_steps() {
    for species in [Species::Large, Species::Small] {
        let lattice = contaminant_layer(50, 1300, species, 0.1).unwrap();
        let gates = Gates::new(species, &[0.2, 0.5, 0.8], 0.9, &lattice).unwrap();
        check_every_kernel(Case {
            name: "gates",
            lattice,
            probabilities: bond_probabilities(Shape::Bagnold, 0.5, 50, BondRule::Centred),
            parity_offset: 0,
            steps: 3000,
            gates: Some(gates),
        });
    }
}

#[test]
fn flux_tallies_and_chunking() {
    let lattice = balanced(26, 1536, 0.4);
    let p = bond_probabilities(Shape::Linear, 0.7, 26, BondRule::Centred);
    let watched = [0, 5, 12, 24];
    let tallies = |kernel: Kernel, pieces: &[u64]| {
        let automaton = watching(
            RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 4),
            &watched,
        )
        .unwrap();
        let mut automaton = automaton.with_kernel(kernel);
        let mut flux = Vec::new();
        let mut counts = Vec::new();
        for &n in pieces {
            let end = automaton.step() + n;
            let tally = automaton.advance(n, &[end]);
            flux.extend(tally.flux);
            counts.extend(tally.row_counts);
        }
        (
            flux,
            counts,
            automaton.lattice().clone(),
            automaton.stream_states(),
        )
    };
    let scalar = tallies(Kernel::Scalar, &[90]);
    for kernel in Kernel::available() {
        let (flux, _, lattice, streams) = tallies(kernel, &[1, 7, 30, 52]);
        assert_eq!(flux, scalar.0, "{}", kernel.name());
        assert_eq!(lattice, scalar.2, "{}", kernel.name());
        assert_eq!(streams, scalar.3, "{}", kernel.name());
        assert_eq!(tallies(kernel, &[90]), scalar, "{}", kernel.name());
    }
}
