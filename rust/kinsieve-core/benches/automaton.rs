//! Kernel speed: site updates per second of the half-step automaton.
//!
//! Each sample starts from the same balanced lattice (cloned outside the timing) and takes a
//! fixed number of steps, so the work is the same in every sample. Both a dyadic probability
//! (k = 0.5 constant: one random word per candidate word) and a non-dyadic profile (Bagnold:
//! the exact comparison needs several) are measured, with every kernel this CPU supports in
//! the same run (the scalar one included), so their ratios are meaningful.
//!
//! Before timing, an instrumented scalar pass counts the random words each profile draws per
//! candidate word. That count is fixed by the exact, bit-identical algorithm (a lane is decided
//! by the first digit of its own uniform that differs from p's), so no kernel can change it.
//!
//! The `whole` group times runs from a seed at 200 × 262144 × 600, the balanced initialiser
//! included, since on a lattice that large the initialiser is a large share of the run.

use std::hint::black_box;

use std::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use kinsieve_core::bernoulli::Threshold;
use kinsieve_core::draw_count::count_draws;
use kinsieve_core::init::{balanced_on_kernel, TRADES_PER_LINE};
use kinsieve_core::profile::{bond_probabilities, BondRule, Shape};
use kinsieve_core::rng::{stream, Purpose, StreamRng};
use kinsieve_core::{
    initial_lattice, simulate, Automaton, Kernel, Lattice, RuleSpec, RunPlan, RunSpec, Simulation,
    Start,
};

fn start(height: usize, columns: usize) -> Lattice {
    initial_lattice(height, columns, Start::Balanced { phi0: 0.5 }, 1).unwrap()
}

fn probabilities(shape: Shape, height: usize) -> Vec<f64> {
    bond_probabilities(shape, 0.5, height, BondRule::Centred)
}

fn half_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("automaton");
    group.sample_size(10);
    for &(height, columns, steps) in &[(100, 1024, 400), (200, 8192, 600), (400, 32768, 200)] {
        let lattice = start(height, columns);
        for shape in [Shape::Simple, Shape::Bagnold] {
            let p = probabilities(shape, height);
            for kernel in Kernel::available() {
                let automaton = Automaton::from_spec(
                    &RunSpec::given(lattice.clone(), RuleSpec::THESIS, &p, 0, 7).unwrap(),
                )
                .unwrap()
                .with_kernel(kernel);
                group.throughput(Throughput::Elements((height * columns) as u64 * steps));
                let id = BenchmarkId::new(
                    format!("{}/{}", shape.name(), kernel.name()),
                    format!("{height}x{columns}x{steps}"),
                );
                group.bench_with_input(id, &automaton, |b, start| {
                    b.iter_batched(
                        || start.clone(),
                        |mut a| black_box(a.advance(steps, &[])),
                        BatchSize::LargeInput,
                    )
                });
            }
        }
    }
    group.finish();
}

fn random_words(_: &mut Criterion) {
    let (height, columns, steps) = (200, 8192, 600);
    let lattice = start(height, columns);
    for shape in [Shape::Simple, Shape::Bagnold] {
        let automaton = Automaton::from_spec(
            &RunSpec::given(
                lattice.clone(),
                RuleSpec::THESIS,
                &probabilities(shape, height),
                0,
                7,
            )
            .unwrap(),
        )
        .unwrap();
        let ratio = count_draws(&automaton, steps)
            .unwrap()
            .words_per_candidate();
        println!(
            "random words per candidate word, {} {height}x{columns}x{steps}: {ratio:.3}",
            shape.name()
        );
    }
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
        // The trades on every kernel this CPU runs (the same lattice on each), in the same run.
        for kernel in Kernel::available() {
            let name = format!("balanced/{}/{height}x{columns}", kernel.name());
            group.bench_function(name, |b| {
                b.iter(|| {
                    let mut go_on = |_| ControlFlow::Continue(());
                    balanced_on_kernel(
                        height,
                        columns,
                        0.3,
                        black_box(1),
                        TRADES_PER_LINE,
                        kernel,
                        &mut go_on,
                    )
                })
            });
        }
    }
    // The balanced start of three species beside the binary one of the same shape, in the
    // same run: long rows (32 lines of 262,144 sites) and short columns, and a squarer shape.
    for &(height, columns) in &[(200, 8192), (32, 262_144)] {
        group.throughput(Throughput::Elements((height * columns) as u64));
        group.bench_function(format!("mixture/{height}x{columns}"), |b| {
            let start = Start::Mixture {
                fractions: vec![0.3, 0.3, 0.4],
            };
            b.iter(|| initial_lattice(height, columns, start.clone(), black_box(1)))
        });
    }
    group.throughput(Throughput::Elements(32 * 262_144));
    group.bench_function("balanced/32x262144", |b| {
        b.iter(|| initial_lattice(32, 262_144, Start::Balanced { phi0: 0.3 }, black_box(1)))
    });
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

/// Whole runs from a seed, the balanced initialiser included: what a user waits for on a large
/// lattice (`ks.simulate(200, 262144, phi0=0.5, profile=..., steps=600)` from Python).
fn whole_runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("whole");
    group.sample_size(10);
    let (height, columns, steps) = (200, 262_144, 600);
    for shape in [Shape::Simple, Shape::Bagnold] {
        let spec = RunSpec::new(
            height,
            columns,
            Start::Balanced { phi0: 0.5 },
            RuleSpec::THESIS,
            probabilities(shape, height),
            Some(1),
            false,
        )
        .unwrap();
        let plan = RunPlan {
            steps,
            record_every: steps,
            gates: None,
            stop_when_frozen: true,
            threads: None,
        };
        group.throughput(Throughput::Elements((height * columns) as u64 * steps));
        let id = format!("{}/{height}x{columns}x{steps}", shape.name());
        group.bench_function(id, |b| {
            b.iter(|| {
                let simulation = Simulation {
                    spec: spec.clone(),
                    plan: plan.clone(),
                };
                simulate(simulation, |_| ControlFlow::Continue(())).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    random_words,
    half_steps,
    initialiser,
    masks,
    whole_runs
);
criterion_main!(benches);
