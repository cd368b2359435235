//! One seed, one result: independent of the thread count, of chunking, and of the release.

use std::ops::ControlFlow;

use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::rng::mix64;
use kinsieve_core::run::run as run_plan;
use kinsieve_core::{
    initial_lattice, simulate, Automaton, Kernel, Lattice, RunPlan, Simulation, Start,
};
use kinsieve_core::{RuleSpec, RunSpec};

fn fingerprint(lattice: &Lattice) -> u64 {
    lattice
        .to_bytes()
        .iter()
        .enumerate()
        .fold(0u64, |h, (i, &b)| mix64(h ^ (i as u64) << 1 ^ u64::from(b)))
}

fn golden_simulation(threads: usize) -> Simulation {
    let (height, columns) = (40, 700);
    Simulation {
        spec: RunSpec::given(
            initial_lattice(height, columns, Start::Balanced { phi0: 0.37 }, 5).unwrap(),
            RuleSpec::THESIS,
            &bond_probabilities(Shape::Bagnold, 0.8, height, BondRule::Centred),
            0,
            11,
        )
        .unwrap(),
        plan: RunPlan {
            steps: 150,
            record_every: 10,
            gates: None,
            stop_when_frozen: true,
            threads: Some(threads),
        },
    }
}

fn run(threads: usize) -> (Vec<u64>, Lattice) {
    let simulation = golden_simulation(threads);
    let (record, lattice) = simulate(simulation, |_| ControlFlow::Continue(())).unwrap();
    (record.row_counts, lattice)
}

/// The golden run with `kernel` forced.
fn run_with(kernel: Kernel) -> (Vec<u64>, Lattice) {
    let s = golden_simulation(2);
    let automaton = Automaton::from_spec(&s.spec).unwrap();
    let mut automaton = automaton.with_kernel(kernel);
    let record = run_plan(&mut automaton, s.plan, |_| ControlFlow::Continue(())).unwrap();
    (record.row_counts, automaton.into_lattice())
}

#[test]
fn thread_count_does_not_change_the_result() {
    let (counts, lattice) = run(1);
    for threads in [2, 3, 16] {
        let (c, l) = run(threads);
        assert_eq!(c, counts, "{threads} threads");
        assert_eq!(l, lattice, "{threads} threads");
    }
}

#[test]
fn golden_values_pin_the_random_streams() {
    // Any change to the generator, the stream keys, the mask algorithm, the initialiser or the
    // update order changes these numbers; such a change must be deliberate.
    let (counts, lattice) = run(2);
    assert_eq!(fingerprint(&lattice), GOLDEN_FINGERPRINT);
    assert_eq!(
        &counts[counts.len() - 26..counts.len() - 20],
        &GOLDEN_MIDDLE_ROWS
    );
}

/// At 700 columns each class has 6 column words: the AVX2 kernel advances one full group of 4
/// in lockstep, but every AVX-512 group is short and runs word by word, so this pins the
/// AVX-512 kernel's dispatch only. Its full groups are held to the scalar kernel bit for bit
/// in `tests/kernels.rs` (every case there has at least 8 words per class).
#[test]
fn golden_values_hold_for_every_kernel() {
    for kernel in Kernel::available() {
        let (counts, lattice) = run_with(kernel);
        assert_eq!(
            fingerprint(&lattice),
            GOLDEN_FINGERPRINT,
            "{}",
            kernel.name()
        );
        assert_eq!(
            &counts[counts.len() - 26..counts.len() - 20],
            &GOLDEN_MIDDLE_ROWS,
            "{}",
            kernel.name()
        );
    }
}

const GOLDEN_FINGERPRINT: u64 = 3303435644847479613;
const GOLDEN_MIDDLE_ROWS: [u64; 6] = [497, 18, 8, 16, 11, 3];

#[test]
fn chunking_does_not_change_the_result() {
    let lattice = initial_lattice(30, 200, Start::Balanced { phi0: 0.5 }, 1).unwrap();
    let p = bond_probabilities(Shape::Linear, 0.6, 30, BondRule::Centred);
    let mut whole =
        Automaton::from_spec(&RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 9).unwrap())
            .unwrap();
    let mut pieces =
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 0, 9).unwrap())
            .unwrap();
    whole.advance(90, &[]);
    for n in [1, 7, 30, 52] {
        pieces.advance(n, &[]);
    }
    assert_eq!(whole.lattice(), pieces.lattice());
}

#[test]
fn initialiser_does_not_depend_on_threads() {
    // Large enough that the Curveball rounds run on the pool.
    let build = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| initial_lattice(200, 8192, Start::Balanced { phi0: 0.3 }, 9).unwrap())
    };
    let one = build(1);
    assert_eq!(one, build(2));
    assert_eq!(one, build(5));
}
