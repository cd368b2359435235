//! Properties every run must have, on random lattices, profiles and seeds.

use std::ops::ControlFlow;

use kinsieve_core::automaton::{active_bonds, bond_parity, half_step};
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::rng::mix64;
use kinsieve_core::{simulate, Automaton, Lattice, RunPlan, Simulation, Stop};
use kinsieve_core::{RuleSpec, RunSpec};
use proptest::prelude::*;

mod automaton_common;
use automaton_common::watching;

fn random_lattice(height: usize, columns: usize, fill: f64, seed: u64) -> Lattice {
    Lattice::from_fn(height, columns, |r, c| {
        (mix64(seed ^ mix64((r * 7919 + c) as u64)) >> 11) as f64 / (1u64 << 53) as f64 <= fill
    })
    .unwrap()
}

/// Sum over small particles of their row: every swap lowers it by exactly one.
fn small_height_sum(lattice: &Lattice) -> u64 {
    lattice
        .row_counts()
        .iter()
        .enumerate()
        .map(|(r, &n)| r as u64 * n)
        .sum()
}

fn profile_strategy(height: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        (0usize..5, 0.0f64..=1.0).prop_map(move |(s, k)| bond_probabilities(
            Shape::ALL[s],
            k,
            height,
            BondRule::Centred
        )),
        prop::collection::vec(prop_oneof![Just(0.0), Just(1.0), 0.0f64..=1.0], height - 1),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn columns_conserve_particles_and_small_only_sink(
        (height, p) in (2usize..24).prop_flat_map(|h| (Just(h), profile_strategy(h))),
        columns in 1usize..300,
        fill in 0.0f64..=1.0,
        seed in any::<u64>(),
        offset in 0usize..2,
    ) {
        let lattice = random_lattice(height, columns, fill, seed);
        let before = lattice.column_counts();
        let mut automaton = Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::THESIS, &p, offset, seed).unwrap()).unwrap();
        let mut depth = small_height_sum(automaton.lattice());
        for _ in 0..12 {
            automaton.advance(3, &[]);
            prop_assert_eq!(automaton.lattice().column_counts(), before.clone());
            let now = small_height_sum(automaton.lattice());
            prop_assert!(now <= depth);
            depth = now;
        }
    }

    #[test]
    fn early_stop_changes_no_record(
        height in 2usize..16,
        columns in 1usize..200,
        k in 0.3f64..=1.0,
        seed in any::<u64>(),
    ) {
        let record = |stop_when_frozen| {
            let simulation = Simulation {
                spec: RunSpec::given(
                    random_lattice(height, columns, 0.5, seed),
                    RuleSpec::THESIS,
                    &bond_probabilities(Shape::Simple, k, height, BondRule::Centred),
                    0,
                    seed,
                )
                .unwrap(),
                plan: RunPlan { steps: 2000, record_every: 37, gates: None, stop_when_frozen, threads: Some(1) },
            };
            simulate(simulation, |_| ControlFlow::Continue(())).unwrap()
        };
        let (early, early_lattice) = record(true);
        let (full, full_lattice) = record(false);
        prop_assert_eq!(early.record_steps, full.record_steps);
        prop_assert_eq!(early.row_counts, full.row_counts);
        prop_assert_eq!(early_lattice, full_lattice);
        prop_assert!(early.stop == Stop::Frozen || early.steps_taken == 2000);
    }

    /// Swapping species and turning the column upside down maps the rule for f(ζ) onto the rule
    /// for f(1 - ζ), decision for decision; for an odd number of rows the bond parity flips,
    /// which the parity offset absorbs.
    #[test]
    fn mirror_symmetry_holds_path_by_path(
        height in 2usize..20,
        columns in 1usize..130,
        seed in any::<u64>(),
        p in prop::collection::vec(0.0f64..=1.0, 19),
    ) {
        let p = &p[..height - 1];
        let mirrored_p: Vec<f64> = p.iter().rev().copied().collect();
        let mut lattice = random_lattice(height, columns, 0.4, seed);
        let mut mirror = Lattice::from_fn(height, columns, |r, c| !lattice.get(height - 1 - r, c)).unwrap();
        let mirror_offset = height % 2;
        let fires = |step: u64, word: usize, bond: usize| mix64(seed ^ mix64(step << 32 ^ (word as u64) << 8 ^ bond as u64));
        for step in 0..25u64 {
            for w in 0..lattice.column_words() {
                let class = lattice.class_of_word(w);
                let mut col = lattice.column_word(w).to_vec();
                let bonds = active_bonds(p, &[]);
                half_step(&mut col, &bonds[bond_parity(class, step, 0)], |b, _| fires(step, w, b.bond as usize), |_, _| {});
                let mut mcol = mirror.column_word(w).to_vec();
                let mbonds = active_bonds(&mirrored_p, &[]);
                half_step(&mut mcol, &mbonds[bond_parity(class, step, mirror_offset)], |b, _| fires(step, w, height - 2 - b.bond as usize), |_, _| {});
                write_word(&mut lattice, w, &col);
                write_word(&mut mirror, w, &mcol);
            }
            for r in 0..height {
                for c in 0..columns {
                    prop_assert_eq!(mirror.get(height - 1 - r, c), !lattice.get(r, c));
                }
            }
        }
    }
}

fn write_word(lattice: &mut Lattice, word: usize, rows: &[u64]) {
    for c in 0..lattice.columns() {
        let (w, lane) = lattice.locate(c);
        if w == word {
            for (r, bits) in rows.iter().enumerate() {
                lattice.set(r, c, bits >> lane & 1 == 1);
            }
        }
    }
}

#[test]
fn watched_bonds_beyond_the_lattice_are_refused() {
    let lattice = Lattice::new(4, 10).unwrap();
    let p = [0.5; 3];
    assert!(watching(
        RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 1),
        &[0, 2]
    )
    .is_ok());
    for bad in [3, usize::MAX] {
        let err = watching(
            RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 1),
            &[bad],
        )
        .unwrap_err();
        assert!(err.to_string().contains("watched"), "{err}");
    }
}
