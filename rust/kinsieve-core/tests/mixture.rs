//! The rule of several sizes with remixing (the basis of mixture runs) through the bit-plane
//! kernels: what it must conserve, where it must end, that every kernel agrees, and that two
//! species under it are the binary automaton bit for bit.

use kinsieve_core::lattice::LANES;
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::rng::mix64;
use kinsieve_core::rule::Mixture;
use kinsieve_core::simd::MAX_WIDTH;
use kinsieve_core::{initial_lattice, Automaton, Kernel, Lattice, Start};
use kinsieve_core::{RuleSpec, RunSpec, Sieve};

/// A lattice whose sites hold hashed species in 0..species.
fn scrambled(height: usize, columns: usize, species: usize, salt: u64) -> Lattice {
    let sites: Vec<u8> = (0..height * columns)
        .map(|i| (mix64(i as u64 ^ salt << 32) % species as u64) as u8)
        .collect();
    Lattice::from_species(height, columns, species, &sites).unwrap()
}

/// Sieve all ones but for the given entries.
fn sieve(species: usize, entries: &[(usize, usize, f64)]) -> Vec<f64> {
    let mut sieve = vec![1.0; species * species];
    for &(u, l, v) in entries {
        sieve[u * species + l] = v;
    }
    sieve
}

/// How many sites of each species every column holds.
fn column_histograms(lattice: &Lattice) -> Vec<Vec<u64>> {
    let sites = lattice.try_to_species().unwrap();
    let columns = lattice.columns();
    let mut counts = vec![vec![0u64; lattice.species()]; columns];
    for (i, &s) in sites.iter().enumerate() {
        counts[i % columns][s as usize] += 1;
    }
    counts
}

/// Lattice, records of the last step and streams after `steps` steps with `kernel`.
fn run(
    automaton: Automaton,
    kernel: Kernel,
    steps: u64,
) -> (Lattice, Vec<u64>, Vec<[u64; 4]>, bool) {
    let mut automaton = automaton.with_kernel(kernel);
    let tally = automaton.advance(steps, &[steps / 2, steps]);
    let frozen = automaton.is_frozen();
    let streams = automaton.stream_states();
    (automaton.into_lattice(), tally.row_counts, streams, frozen)
}

#[test]
fn two_species_under_the_mixture_rule_are_the_binary_automaton() {
    // sieve 1 and no remixing: f · 1 + 0 is f exactly, the only pair is small above large, so
    // every draw is the binary rule's
    let (height, columns) = (30, 2 * LANES * MAX_WIDTH + 300);
    let lattice = initial_lattice(height, columns, Start::Balanced { phi0: 0.4 }, 3).unwrap();
    let p = bond_probabilities(Shape::Bagnold, 0.8, height, BondRule::Centred);
    let rule = Mixture::new(Sieve::new(2, &sieve(2, &[])).unwrap(), 0.0).unwrap();
    for kernel in Kernel::available() {
        let binary = Automaton::from_spec(
            &RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 9).unwrap(),
        )
        .unwrap();
        let mixture = Automaton::from_spec(
            &RunSpec::given(lattice.clone(), RuleSpec::Mixture(rule.clone()), &p, 0, 9).unwrap(),
        )
        .unwrap();
        let (a, b) = (run(binary, kernel, 120), run(mixture, kernel, 120));
        assert!(
            a == b,
            "{}: the mixture rule departs from binary",
            kernel.name()
        );
    }
}

#[test]
fn every_kernel_agrees_and_every_column_keeps_its_species() {
    // four sizes, a weak sieve between the middle two, remixing: all 12 ordered pairs swap
    let (height, columns, species) = (21, 2 * LANES * MAX_WIDTH + 100, 4);
    let lattice = scrambled(height, columns, species, 1);
    let p = bond_probabilities(Shape::Bagnold, 0.7, height, BondRule::Centred);
    let rule = Mixture::new(
        Sieve::new(species, &sieve(species, &[(1, 2, 0.3)])).unwrap(),
        0.1,
    )
    .unwrap();
    let automaton = Automaton::from_spec(
        &RunSpec::given(lattice.clone(), RuleSpec::Mixture(rule), &p, 0, 5).unwrap(),
    )
    .unwrap();
    let scalar = run(automaton.clone(), Kernel::Scalar, 80);
    assert_ne!(scalar.0, lattice, "nothing moved");
    assert_eq!(column_histograms(&scalar.0), column_histograms(&lattice));
    for kernel in Kernel::available() {
        let other = run(automaton.clone(), kernel, 80);
        assert!(other == scalar, "{} differs from scalar", kernel.name());
    }
}

#[test]
fn records_at_every_step_are_the_scalar_kernels_recounts() {
    // The lockstep kernels follow the swaps to keep a chunk's row counts; the scalar kernel
    // recounts every row at every record. Four sizes with remixing move ones of every plane
    // up and down.
    let (height, columns, species) = (21, 2 * LANES * MAX_WIDTH + 100, 4);
    let lattice = scrambled(height, columns, species, 4);
    let p = bond_probabilities(Shape::Bagnold, 0.7, height, BondRule::Centred);
    let rule = Mixture::new(
        Sieve::new(species, &sieve(species, &[(1, 2, 0.3)])).unwrap(),
        0.1,
    )
    .unwrap();
    let automaton =
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::Mixture(rule), &p, 0, 6).unwrap())
            .unwrap();
    let every_step: Vec<u64> = (1..=40).collect();
    let records = |kernel| {
        let mut automaton = automaton.clone().with_kernel(kernel);
        automaton.advance(40, &every_step).row_counts
    };
    let scalar = records(Kernel::Scalar);
    assert_eq!(scalar.len(), 40 * (species - 1) * height);
    for kernel in Kernel::available() {
        assert!(
            records(kernel) == scalar,
            "{} differs from scalar",
            kernel.name()
        );
    }
}

#[test]
fn records_count_every_plane_of_every_row() {
    let (height, columns, species) = (9, 200, 3);
    let p = vec![0.6; height - 1];
    let rule = Mixture::new(Sieve::new(species, &sieve(species, &[])).unwrap(), 0.2).unwrap();
    let start = scrambled(height, columns, species, 2);
    let mut automaton =
        Automaton::from_spec(&RunSpec::given(start, RuleSpec::Mixture(rule), &p, 1, 3).unwrap())
            .unwrap();
    let tally = automaton.advance(25, &[25]);
    let lattice = automaton.lattice();
    assert_eq!(tally.row_counts, lattice.row_counts());
    // entry p · height + r: sites of row r whose species is at most p
    let sites = lattice.try_to_species().unwrap();
    for plane in 0..species - 1 {
        for row in 0..height {
            let at_most = sites[row * columns..(row + 1) * columns]
                .iter()
                .filter(|&&s| usize::from(s) <= plane)
                .count() as u64;
            assert_eq!(tally.row_counts[plane * height + row], at_most);
        }
    }
}

#[test]
fn without_remixing_a_long_run_ends_sorted_by_size() {
    let (height, columns, species) = (16, 300, 3);
    let lattice = scrambled(height, columns, species, 3);
    let before = column_histograms(&lattice);
    let rule = Mixture::new(
        Sieve::new(species, &sieve(species, &[(0, 2, 0.5)])).unwrap(),
        0.0,
    )
    .unwrap();
    let p = vec![0.5; height - 1];
    let mut automaton =
        Automaton::from_spec(&RunSpec::given(lattice, RuleSpec::Mixture(rule), &p, 0, 8).unwrap())
            .unwrap();
    while !automaton.is_frozen() && automaton.step() < 20_000 {
        automaton.advance(500, &[]);
    }
    assert!(automaton.is_frozen(), "not frozen after 20000 steps");
    let lattice = automaton.lattice();
    let sites = lattice.try_to_species().unwrap();
    for row in 0..height - 1 {
        for column in 0..columns {
            let (down, up) = (
                sites[row * columns + column],
                sites[(row + 1) * columns + column],
            );
            assert!(
                down <= up,
                "column {column}: species {up} above {down} at row {row}"
            );
        }
    }
    assert_eq!(column_histograms(lattice), before);
}

#[test]
fn a_rule_and_a_lattice_must_agree_on_the_species() {
    let p = vec![0.5; 7];
    let three = scrambled(8, 10, 3, 4);
    let rule = Mixture::new(Sieve::new(4, &sieve(4, &[])).unwrap(), 0.0).unwrap();
    // the spec refuses them where it is made
    let err = RunSpec::given(three.clone(), RuleSpec::Mixture(rule), &p, 0, 1).unwrap_err();
    assert!(err.to_string().contains("3 species"), "{err}");
    let err = RunSpec::given(three, RuleSpec::THESIS, &p, 0, 1).unwrap_err();
    assert!(err.to_string().contains("the rule has 2"), "{err}");
}

#[test]
fn binary_remixing_is_the_two_species_mixture_rule_and_zero_is_the_thesis_rule() {
    let (height, columns) = (30, LANES * MAX_WIDTH + 70);
    let lattice = initial_lattice(height, columns, Start::Balanced { phi0: 0.4 }, 3).unwrap();
    let p = bond_probabilities(Shape::Bagnold, 0.8, height, BondRule::Centred);
    let thesis =
        Automaton::from_spec(&RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 9).unwrap())
            .unwrap();
    let zero = Automaton::from_spec(
        &RunSpec::given(lattice.clone(), RuleSpec::binary(0.0).unwrap(), &p, 0, 9).unwrap(),
    )
    .unwrap();
    assert!(zero.mixture_rule().is_none());
    assert!(run(zero, Kernel::Scalar, 90) == run(thesis, Kernel::Scalar, 90));
    let rule = Mixture::new(Sieve::new(2, &sieve(2, &[])).unwrap(), 0.15).unwrap();
    let mixture = Automaton::from_spec(
        &RunSpec::given(lattice.clone(), RuleSpec::Mixture(rule.clone()), &p, 0, 9).unwrap(),
    )
    .unwrap();
    let remixing = Automaton::from_spec(
        &RunSpec::given(lattice.clone(), RuleSpec::binary(0.15).unwrap(), &p, 0, 9).unwrap(),
    )
    .unwrap();
    assert_eq!(remixing.mixture_rule(), Some(&rule));
    let (a, b) = (
        run(remixing, Kernel::Scalar, 90),
        run(mixture, Kernel::Scalar, 90),
    );
    assert!(a == b, "remixing departs from the two-species mixture rule");
    // remixing lets large particles above small ones swap back: the lattice never sorts
    assert_eq!(column_histograms(&a.0), column_histograms(&lattice));
    let err = RunSpec::given(lattice, RuleSpec::binary(0.3).unwrap(), &p, 0, 9).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("remix:") && text.contains("bond"),
        "{text}"
    );
}

#[test]
fn gates_are_refused_with_more_than_two_species_but_not_for_two_without_remixing() {
    let p = vec![0.5; 7];
    let rule = Mixture::new(Sieve::new(3, &sieve(3, &[])).unwrap(), 0.0).unwrap();
    let three = Automaton::from_spec(
        &RunSpec::given(scrambled(8, 10, 3, 4), RuleSpec::Mixture(rule), &p, 0, 1).unwrap(),
    )
    .unwrap();
    let err = three.check_gates_allowed().unwrap_err();
    assert!(err.to_string().contains("3 species"), "{err}");
    let rule = Mixture::new(Sieve::new(2, &sieve(2, &[])).unwrap(), 0.0).unwrap();
    let two = Automaton::from_spec(
        &RunSpec::given(scrambled(8, 10, 2, 4), RuleSpec::Mixture(rule), &p, 0, 1).unwrap(),
    )
    .unwrap();
    assert!(two.check_gates_allowed().is_ok());
}

#[test]
fn gates_are_refused_under_remixing() {
    // a gate counts every swap across its bond as one crossing; remixing swaps back
    use kinsieve_core::observe::{Gates, Species};
    use kinsieve_core::run::{run as run_plan, RunPlan};
    let lattice = initial_lattice(20, 64, Start::Balanced { phi0: 0.5 }, 1).unwrap();
    let gates = Gates::new(Species::Large, &[0.5], 0.9, &lattice).unwrap();
    let mut automaton = Automaton::from_spec(
        &RunSpec::given(lattice, RuleSpec::binary(0.1).unwrap(), &[0.5; 19], 0, 2).unwrap(),
    )
    .unwrap();
    assert!(automaton.check_gates_allowed().is_err());
    let plan = RunPlan {
        steps: 10,
        record_every: 1,
        gates: Some(gates),
        stop_when_frozen: false,
        threads: None,
    };
    let err = run_plan(
        &mut automaton,
        plan,
        |_| std::ops::ControlFlow::Continue(()),
    )
    .unwrap_err();
    assert!(err.to_string().starts_with("gates:"), "{err}");
}
