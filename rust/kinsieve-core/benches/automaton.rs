//! Kernel speed: site updates per second of the half-step automaton.
//!
//! Each sample starts from the same balanced lattice (cloned outside the timing) and takes a
//! fixed number of steps, so the work is the same in every sample. Both a dyadic probability
//! (k = 0.5 constant: one random word per candidate word) and a non-dyadic profile (Bagnold:
//! the exact comparison needs several) are measured.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use kinsieve_core::bernoulli::Threshold;
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::rng::{stream, Purpose, StreamRng};
use kinsieve_core::{initial_lattice, Automaton, Start};

fn automaton(height: usize, columns: usize, shape: Shape) -> Automaton {
    let lattice = initial_lattice(height, columns, Start::Balanced { phi0: 0.5 }, 1).unwrap();
    let p = bond_probabilities(shape, 0.5, height, BondRule::Centred);
    Automaton::new(lattice, &p, &[], 0, 7).unwrap()
}

fn half_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("automaton");
    group.sample_size(10);
    for &(height, columns, steps) in &[(100, 1024, 400), (200, 8192, 600), (400, 32768, 200)] {
        for shape in [Shape::Simple, Shape::Bagnold] {
            let start = automaton(height, columns, shape);
            group.throughput(Throughput::Elements((height * columns) as u64 * steps));
            let id = BenchmarkId::new(shape.name(), format!("{height}x{columns}x{steps}"));
            group.bench_with_input(id, &start, |b, start| {
                b.iter_batched(
                    || start.clone(),
                    |mut a| black_box(a.advance(steps, &[])),
                    BatchSize::LargeInput,
                )
            });
        }
    }
    group.finish();
}

fn initialiser(c: &mut Criterion) {
    let mut group = c.benchmark_group("init");
    group.sample_size(10);
    // Two sizes 32× apart in columns: equal cells/s means the cost is linear in the cells.
    for &(height, columns) in &[(200, 8192), (200, 262_144)] {
        group.throughput(Throughput::Elements((height * columns) as u64));
        group.bench_function(format!("balanced/{height}x{columns}"), |b| {
            b.iter(|| initial_lattice(height, columns, Start::Balanced { phi0: 0.3 }, black_box(1)))
        });
    }
    group.finish();
}

/// Masks over all 64 lanes at a non-dyadic p (about 7 random words each).
fn masks(c: &mut Criterion) {
    let mut group = c.benchmark_group("bernoulli");
    let threshold = Threshold::new(0.3);
    group.throughput(Throughput::Elements(64 * 1024));
    fn draw(threshold: Threshold, rng: &mut StreamRng) -> u64 {
        (0..1024).fold(0, |acc, _| acc ^ threshold.mask(u64::MAX, rng))
    }
    let mut rng = stream(1, Purpose::Swaps, 0);
    group.bench_function("mask/p=0.3", |b| b.iter(|| draw(threshold, &mut rng)));
    group.finish();
}

criterion_group!(benches, half_steps, initialiser, masks);
criterion_main!(benches);
