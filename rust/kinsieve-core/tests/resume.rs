//! A saved automaton resumes bit for bit: save, restore and advance equals one straight run
//! (lattice, records, gate times, stream states) under every kernel, parity offset and thread
//! count; an interrupted run continues exactly; a frozen run lands on its end step exactly.

use std::ops::ControlFlow;

use kinsieve_core::observe::{Gates, Species};
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::resume::{load, save};
use kinsieve_core::run::{run, RunPlan};
use kinsieve_core::simulate::contaminant_layer;
use kinsieve_core::{initial_lattice, Automaton, Kernel, Lattice, RunRecord, Start, Stop};
use kinsieve_core::{RuleSpec, RunSpec};

const SEED: u64 = 23;
const RECORD_EVERY: u64 = 5;

fn plan(steps: u64, gates: Option<Gates>, threads: usize) -> RunPlan {
    RunPlan {
        steps,
        record_every: RECORD_EVERY,
        gates,
        stop_when_frozen: true,
        threads: Some(threads),
    }
}

fn go(automaton: &mut Automaton, plan: RunPlan) -> RunRecord {
    run(automaton, plan, |_| ControlFlow::Continue(())).unwrap()
}

/// Two runs' records end to end.
fn joined(head: &[u64], tail: &[u64]) -> Vec<u64> {
    head.iter().chain(tail).copied().collect()
}

fn fresh(lattice: &Lattice, p: &[f64], parity: usize, kernel: Kernel) -> Automaton {
    Automaton::from_spec(
        &RunSpec::given(lattice.clone(), RuleSpec::THESIS, p, parity, SEED).unwrap(),
    )
    .unwrap()
    .with_kernel(kernel)
}

/// The saved automaton and its gates, restored and set to `kernel`.
fn round_trip_gates(
    automaton: &Automaton,
    gates: Option<&Gates>,
    kernel: Kernel,
) -> (Automaton, Option<Gates>) {
    let bytes = save(automaton, gates, r#"{"test": true}"#).unwrap();
    let saved = load(&bytes).unwrap();
    assert_eq!(saved.spec, r#"{"test": true}"#);
    assert_eq!(saved.gates.as_ref(), gates);
    (saved.automaton.with_kernel(kernel), saved.gates)
}

/// The saved automaton, restored and set to `kernel`.
fn round_trip(automaton: &Automaton, kernel: Kernel) -> Automaton {
    round_trip_gates(automaton, None, kernel).0
}

/// A balanced 1100-column Bagnold lattice: more than eight column words per class, so every
/// lockstep kernel runs full groups.
fn bagnold(parity: usize) -> (Lattice, Vec<f64>) {
    let lattice = initial_lattice(24, 1100, Start::Balanced { phi0: 0.4 }, 3).unwrap();
    let rule = if parity == 1 {
        BondRule::SeedCompat
    } else {
        BondRule::Centred
    };
    (lattice, bond_probabilities(Shape::Bagnold, 0.6, 24, rule))
}

#[test]
fn save_restore_advance_equals_a_straight_run() {
    for kernel in Kernel::available() {
        for parity in [0, 1] {
            for threads in [1, 2] {
                let (lattice, p) = bagnold(parity);
                let mut straight = fresh(&lattice, &p, parity, kernel);
                let whole = go(&mut straight, plan(120, None, threads));
                let mut first = fresh(&lattice, &p, parity, kernel);
                let head = go(&mut first, plan(45, None, threads));
                // resumed under the other thread count
                let mut second = round_trip(&first, kernel);
                let tail = go(&mut second, plan(75, None, 3 - threads));
                let what = format!("{} parity {parity} threads {threads}", kernel.name());
                assert_eq!(second.lattice(), straight.lattice(), "{what}");
                assert_eq!(second.parts(), straight.parts(), "{what}");
                assert_eq!(second.stream_states(), straight.stream_states(), "{what}");
                let steps = joined(&head.record_steps, &tail.record_steps);
                assert_eq!(steps, whole.record_steps, "{what}");
                let counts = joined(&head.row_counts, &tail.row_counts);
                assert_eq!(counts, whole.row_counts, "{what}");
            }
        }
    }
}

#[test]
fn gate_times_continue_across_a_restore() {
    let (height, columns) = (20, 1100);
    let lattice = contaminant_layer(height, columns, Species::Large, 0.1).unwrap();
    let p = bond_probabilities(Shape::Simple, 0.5, height, BondRule::Centred);
    let gates = Gates::new(Species::Large, &[0.2, 0.5, 0.8], 0.9, &lattice).unwrap();
    for kernel in Kernel::available() {
        let mut straight = fresh(&lattice, &p, 0, kernel);
        let whole = go(&mut straight, plan(3000, Some(gates.clone()), 2));
        let mut first = fresh(&lattice, &p, 0, kernel);
        // a gated chunk is 256 steps: stop on a chunk boundary of the straight run, so that
        // both runs notice the settled gates at the same step
        let head = go(&mut first, plan(256, Some(gates.clone()), 1));
        let (mut second, gates) = round_trip_gates(&first, head.gates.as_ref(), kernel);
        let tail = go(&mut second, plan(3000 - 256, gates, 2));
        let (whole_gates, tail_gates) = (whole.gates.unwrap(), tail.gates.unwrap());
        assert!(whole_gates.all_settled());
        assert_eq!(
            tail_gates.reached_at(),
            whole_gates.reached_at(),
            "{}",
            kernel.name()
        );
        assert_eq!(tail.stop, Stop::GatesSettled);
        assert_eq!(second.step(), straight.step());
        assert_eq!(second.lattice(), straight.lattice());
    }
}

#[test]
fn an_interrupted_run_continues_exactly() {
    // 200 rows of a shear band do not freeze within 6000 steps; a chunk is 4096 steps
    let lattice = initial_lattice(200, 128, Start::Balanced { phi0: 0.5 }, 2).unwrap();
    let p = bond_probabilities(Shape::ShearBand, 0.5, 200, BondRule::Centred);
    let mut straight = fresh(&lattice, &p, 0, Kernel::Scalar);
    let whole = go(&mut straight, plan(6000, None, 2));
    let mut interrupted = fresh(&lattice, &p, 0, Kernel::Scalar);
    let mut calls = 0;
    let head = run(&mut interrupted, plan(6000, None, 2), |_| {
        calls += 1;
        ControlFlow::Break(())
    })
    .unwrap();
    assert_eq!(head.stop, Stop::Interrupted);
    assert_eq!(calls, 1);
    let at = interrupted.step();
    assert!(at > 0 && at < 6000 && !interrupted.is_frozen(), "{at}");
    assert_eq!(
        *head.record_steps.last().unwrap(),
        at / RECORD_EVERY * RECORD_EVERY
    );
    let mut resumed = round_trip(&interrupted, Kernel::Scalar);
    let tail = go(&mut resumed, plan(6000 - at, None, 1));
    assert_eq!(resumed.lattice(), straight.lattice());
    assert_eq!(resumed.parts(), straight.parts());
    assert_eq!(
        joined(&head.record_steps, &tail.record_steps),
        whole.record_steps
    );
    assert_eq!(joined(&head.row_counts, &tail.row_counts), whole.row_counts);
}

#[test]
fn a_frozen_run_lands_exactly_on_its_end() {
    // 12 rows at p = 0.9 segregate fully long before 2000 steps
    let lattice = initial_lattice(12, 700, Start::Balanced { phi0: 0.5 }, 1).unwrap();
    let p = vec![0.9; 11];
    let mut straight = fresh(&lattice, &p, 0, Kernel::best());
    let whole = go(&mut straight, plan(4003, None, 2));
    assert_eq!(whole.stop, Stop::Frozen);
    assert_eq!(straight.step(), 4003);
    let mut parts = fresh(&lattice, &p, 0, Kernel::best());
    go(&mut parts, plan(2000, None, 2));
    let mut resumed = round_trip(&parts, Kernel::best());
    let tail = go(&mut resumed, plan(2003, None, 2));
    assert_eq!(tail.stop, Stop::Frozen);
    assert_eq!(resumed.step(), 4003);
    assert_eq!(resumed.parts(), straight.parts());
    assert_eq!(*tail.record_steps.last().unwrap(), 4003);
    assert_eq!(
        tail.row_counts[tail.row_counts.len() - 12..],
        whole.row_counts[whole.row_counts.len() - 12..]
    );
}

#[test]
fn corrupted_states_are_refused() {
    let (lattice, p) = bagnold(0);
    let mut automaton = fresh(&lattice, &p, 0, Kernel::Scalar);
    go(&mut automaton, plan(10, None, 1));
    let bytes = save(&automaton, None, "{}").unwrap();
    for cut in [0, 7, 12, bytes.len() / 2, bytes.len() - 1] {
        let err = load(&bytes[..cut]).expect_err("a truncated file loads");
        assert!(err.to_string().starts_with("checkpoint:"), "{cut}: {err}");
    }
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 1;
    let err = load(&flipped).expect_err("a corrupted file loads");
    assert!(err.to_string().contains("checksum"), "{err}");
}

#[test]
fn a_remixing_automaton_resumes_bit_for_bit() {
    let (lattice, p) = bagnold(0);
    for kernel in Kernel::available() {
        let remixing = || {
            Automaton::from_spec(
                &RunSpec::given(lattice.clone(), RuleSpec::binary(0.2).unwrap(), &p, 0, SEED)
                    .unwrap(),
            )
            .unwrap()
            .with_kernel(kernel)
        };
        let mut straight = remixing();
        let whole = go(&mut straight, plan(120, None, 2));
        let mut first = remixing();
        let head = go(&mut first, plan(45, None, 1));
        let mut second = round_trip(&first, kernel);
        assert_eq!(second.mixture_rule(), first.mixture_rule());
        let tail = go(&mut second, plan(75, None, 2));
        assert_eq!(second.lattice(), straight.lattice(), "{}", kernel.name());
        assert_eq!(second.parts(), straight.parts(), "{}", kernel.name());
        assert_eq!(joined(&head.row_counts, &tail.row_counts), whole.row_counts);
    }
}

/// `bytes` with the `edit` made to its body and the checksum recomputed: a file changed by
/// someone who knows the format.
fn rechecksummed(bytes: &[u8], edit: impl FnOnce(&mut [u8])) -> Vec<u8> {
    let mut body = bytes[..bytes.len() - 4].to_vec();
    edit(&mut body);
    let crc = crc32fast::hash(&body);
    body.extend_from_slice(&crc.to_le_bytes());
    body
}

/// A gated automaton 40 steps on (the lowest gate passed, the highest not) and its
/// checkpoint; the state ends with the gates: species, share, heights, then per gate its count
/// past and its passing step.
fn gated_checkpoint() -> (Vec<u8>, Gates) {
    let (height, columns) = (20, 1100);
    let lattice = contaminant_layer(height, columns, Species::Large, 0.1).unwrap();
    let p = bond_probabilities(Shape::Simple, 0.5, height, BondRule::Centred);
    let gates = Gates::new(Species::Large, &[0.2, 0.5, 0.8], 0.9, &lattice).unwrap();
    let mut automaton =
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 0, SEED).unwrap())
            .unwrap();
    let record = go(&mut automaton, plan(40, Some(gates), 1));
    let gates = record.gates.unwrap();
    (save(&automaton, Some(&gates), "{}").unwrap(), gates)
}

/// Offset of gate `i`'s count past it (its passing step follows) in a checkpoint of three gates.
fn gate_at(bytes: &[u8], i: usize) -> usize {
    bytes.len() - 4 - 16 * (3 - i)
}

#[test]
fn tampered_gates_are_refused() {
    let (bytes, gates) = gated_checkpoint();
    assert!(gates.reached_at()[0].is_some());
    assert_eq!(gates.reached_at()[2], None);
    assert_eq!(load(&bytes).unwrap().gates.unwrap(), gates);
    let refusal = |edit: &dyn Fn(&mut [u8])| {
        let edited = rechecksummed(&bytes, edit);
        load(&edited).map(|_| ()).unwrap_err().to_string()
    };
    let species_at = bytes.len() - 4 - 16 * 3 - (8 + 8 * 3) - 16;
    let err = refusal(&|b| b[species_at] = 1); // small instead of large
    assert!(err.contains("particles past it"), "{err}");
    let height_at = species_at + 16 + 8 + 8; // the second gate's height: 0.5 → 0.9
    let err = refusal(&|b| b[height_at..height_at + 8].copy_from_slice(&0.9f64.to_le_bytes()));
    assert!(err.contains("gate 1"), "{err}");
    let passed_at = species_at + 8; // the share: 0.9 → 0.05, passed by every gate now
    let err = refusal(&|b| b[passed_at..passed_at + 8].copy_from_slice(&0.05f64.to_le_bytes()));
    assert!(err.contains("not marked passed"), "{err}");
    let first = gate_at(&bytes, 0);
    let err = refusal(&|b| b[first + 8..first + 16].copy_from_slice(&u64::MAX.to_le_bytes()));
    assert!(err.contains("gate 0 is not marked passed"), "{err}");
    let last = gate_at(&bytes, 2);
    let err = refusal(&|b| b[last + 8..last + 16].copy_from_slice(&9999u64.to_le_bytes()));
    assert!(err.contains("after the state's step"), "{err}");
    let err = refusal(&|b| b[last + 8..last + 16].copy_from_slice(&7u64.to_le_bytes()));
    assert!(err.contains("only"), "{err}");
    let err = refusal(&|b| b[last..last + 8].copy_from_slice(&1u64.to_le_bytes()));
    assert!(err.contains("gate 2 counts 1"), "{err}");
}
