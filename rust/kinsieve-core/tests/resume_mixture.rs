//! A saved mixture automaton resumes bit for bit, and states whose lattice planes are not
//! those of a lattice are refused, naming `checkpoint`.

use std::ops::ControlFlow;

use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::resume::{decode, encode, load, save};
use kinsieve_core::rule::Mixture;
use kinsieve_core::run::{run, RunPlan};
use kinsieve_core::{initial_lattice, Automaton, Kernel, Start};
use kinsieve_core::{RuleSpec, RunSpec, Sieve};

const HEIGHT: usize = 13;
const COLUMNS: usize = 700;

/// A ternary automaton with a weak sieve between the two larger species and remixing.
fn ternary() -> Automaton {
    let lattice = initial_lattice(
        HEIGHT,
        COLUMNS,
        Start::Mixture {
            fractions: vec![0.3, 0.3, 0.4],
        },
        4,
    )
    .unwrap();
    let p = bond_probabilities(Shape::Bagnold, 0.6, HEIGHT, BondRule::Centred);
    let mut sieve = vec![1.0; 9];
    sieve[5] = 0.5; // [1, 2]
    let rule = Mixture::new(Sieve::new(3, &sieve).unwrap(), 0.05).unwrap();
    Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::Mixture(rule), &p, 0, 11).unwrap())
        .unwrap()
}

fn plan(steps: u64, threads: usize) -> RunPlan {
    RunPlan {
        steps,
        record_every: 7,
        gates: None,
        stop_when_frozen: true,
        threads: Some(threads),
    }
}

#[test]
fn a_saved_ternary_automaton_resumes_bit_for_bit() {
    let mut straight = ternary();
    let whole = run(&mut straight, plan(90, 1), |_| ControlFlow::Continue(())).unwrap();
    for kernel in Kernel::available() {
        let mut first = ternary().with_kernel(kernel);
        let head = run(&mut first, plan(35, 2), |_| ControlFlow::Continue(())).unwrap();
        let bytes = save(&first, None, "{}").unwrap();
        let mut restored = load(&bytes).unwrap().automaton.with_kernel(kernel);
        assert_eq!(restored.lattice(), first.lattice());
        assert_eq!(restored.lattice().species(), 3);
        assert_eq!(restored.mixture_rule(), first.mixture_rule());
        let tail = run(&mut restored, plan(55, 1), |_| ControlFlow::Continue(())).unwrap();
        assert_eq!(restored.lattice(), straight.lattice(), "{}", kernel.name());
        assert_eq!(restored.parts(), straight.parts());
        // the joined records: the head's, then the tail's (its first is step 42)
        let joined: Vec<u64> = head
            .row_counts
            .iter()
            .chain(&tail.row_counts)
            .copied()
            .collect();
        assert_eq!(joined, whole.row_counts, "{}", kernel.name());
    }
}

/// Byte offset of the first further plane's length in the state of [`ternary`]: height,
/// columns, the lattice field (length + words), the probabilities (length + values), the
/// rule (species, sieve length + 9 values, remix).
fn further_plane_at() -> usize {
    let words = HEIGHT * COLUMNS.div_ceil(64);
    8 + 8 + (8 + 8 * words) + (8 + 8 * (HEIGHT - 1)) + 8 + (8 + 8 * 9) + 8
}

#[test]
fn planes_that_are_not_nested_are_refused() {
    let automaton = ternary();
    let mut state = encode(&automaton, None).unwrap();
    let at = further_plane_at();
    let words = HEIGHT * COLUMNS.div_ceil(64);
    assert_eq!(
        u64::from_le_bytes(state[at..at + 8].try_into().unwrap()),
        words as u64,
        "the layout of the state"
    );
    assert!(decode(&state).is_ok());
    // plane 1 (species at most 1) cleared in the first word: the species-0 sites there are
    // in plane 0 but not in plane 1
    state[at + 8..at + 16].fill(0);
    let err = decode(&state).unwrap_err().to_string();
    assert!(
        err.starts_with("checkpoint:") && err.contains("not nested"),
        "{err}"
    );
}

#[test]
fn truncated_or_mislabelled_ternary_states_are_refused() {
    let automaton = ternary();
    let state = encode(&automaton, None).unwrap();
    let at = further_plane_at();
    // the state cut inside the further plane
    let err = decode(&state[..at + 100]).unwrap_err().to_string();
    assert!(err.starts_with("checkpoint:"), "{err}");
    // a further plane of the wrong length
    let mut state = state;
    state[at..at + 8].copy_from_slice(&3u64.to_le_bytes());
    let err = decode(&state).unwrap_err().to_string();
    assert!(err.starts_with("checkpoint:"), "{err}");
}

#[test]
fn two_species_states_keep_their_encoding() {
    // a binary automaton and the two-species mixture run that is the same automaton encode
    // to the same bytes, with no further plane
    let lattice = initial_lattice(HEIGHT, COLUMNS, Start::Balanced { phi0: 0.3 }, 4).unwrap();
    let mixture = initial_lattice(
        HEIGHT,
        COLUMNS,
        Start::Mixture {
            fractions: vec![0.3, 0.7],
        },
        4,
    )
    .unwrap();
    let p = vec![0.5; HEIGHT - 1];
    let binary =
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, 0, 2).unwrap())
            .unwrap();
    let rule = Mixture::new(Sieve::new(2, &[1.0; 4]).unwrap(), 0.0).unwrap();
    let two =
        Automaton::from_spec(&RunSpec::given(mixture, RuleSpec::Mixture(rule), &p, 0, 2).unwrap())
            .unwrap();
    assert_eq!(encode(&binary, None).unwrap(), encode(&two, None).unwrap());
}
