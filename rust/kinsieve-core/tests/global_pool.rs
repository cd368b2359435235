//! No entry point of the core hands work to rayon's global pool (or starts it): a process
//! forked after a run inherits that pool without its threads, and the child's next run would
//! never return. rayon's global pool can be built only while nothing has started it, so a
//! successful `build_global` at the end proves that nothing did.

use std::ops::ControlFlow;

use kinsieve_core::draw_count::count_draws;
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::{initial_lattice, simulate, Automaton, Lattice, RunPlan, Simulation, Start};
use kinsieve_core::{RuleSpec, RunSpec};

/// Large enough for every parallel path: initialiser trades and transposes, lattice packing,
/// the automaton's word groups.
const HEIGHT: usize = 64;
const COLUMNS: usize = 1 << 14;

fn plan(threads: Option<usize>) -> RunPlan {
    RunPlan {
        steps: 8,
        record_every: 4,
        gates: None,
        stop_when_frozen: true,
        threads,
    }
}

#[test]
fn no_entry_point_starts_rayons_global_pool() {
    let balanced = initial_lattice(HEIGHT, COLUMNS, Start::Balanced { phi0: 0.4 }, 1).unwrap();
    let fractions = vec![0.3, 0.3, 0.4];
    initial_lattice(HEIGHT, COLUMNS, Start::Mixture { fractions }, 2).unwrap();
    let bytes = balanced.to_bytes();
    let lattice = Lattice::from_bytes(HEIGHT, COLUMNS, &bytes).unwrap();
    let probabilities = bond_probabilities(Shape::Bagnold, 0.5, HEIGHT, BondRule::Centred);
    for threads in [None, Some(1), Some(2)] {
        let simulation = Simulation {
            spec: RunSpec::given(
                lattice.clone(),
                RuleSpec::THESIS,
                &probabilities.clone(),
                0,
                3,
            )
            .unwrap(),
            plan: plan(threads),
        };
        simulate(simulation, |_| ControlFlow::Continue(())).unwrap();
    }
    let mut automaton = Automaton::from_spec(
        &RunSpec::given(lattice, RuleSpec::THESIS, &probabilities, 0, 4).unwrap(),
    )
    .unwrap();
    automaton.advance(4, &[]);
    count_draws(&automaton, 4).unwrap();
    assert!(
        rayon::ThreadPoolBuilder::new().build_global().is_ok(),
        "an entry point started rayon's global pool"
    );
}
