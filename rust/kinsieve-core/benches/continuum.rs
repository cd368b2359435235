//! Continuum solver speed: the README's table (homogeneous start φ0 = 0.3, constant f, k = 0.5,
//! to τ = 0.5) for every scheme and several grids, plus the automaton closure and a velocity.
//!
//! Each configuration also prints its L1 error against the closed form and its time steps
//! once, so one run gives the columns of the table and the cost per cell and step (the
//! criterion time over cells × steps): `cargo bench -p kinsieve-core --bench continuum`.

#[path = "../tests/continuum_common/mod.rs"]
mod continuum_common;

use continuum_common::{config, homogeneous, l1, profile};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use kinsieve_core::continuum::{self, tasep_current, Closure, Config, Scheme, Solver};
use std::hint::black_box;

const PHI0: f64 = 0.3;
const TAU: f64 = 0.5;
const K: f64 = 0.5;

/// Time steps of one solve to τ = [`TAU`]: the steps of the largest stable size, the last
/// one shortened.
fn steps(cells: usize, cfg: &Config) -> u64 {
    let f = profile(cells, K, |_| 1.0);
    let mut solver = Solver::new(&f, &vec![PHI0; cells], cfg).unwrap();
    solver.advance_to(TAU).unwrap();
    solver.steps()
}

fn solve_once(cells: usize, cfg: &Config) -> Vec<f64> {
    let f = profile(cells, K, |_| 1.0);
    continuum::solve(&f, &vec![PHI0; cells], &[TAU], cfg)
        .unwrap()
        .row(0)
        .to_vec()
}

fn table(c: &mut Criterion) {
    for closure in Closure::ALL {
        let mut group = c.benchmark_group(format!("continuum/{}", closure.name()));
        group.sample_size(10);
        for scheme in Scheme::ALL {
            for cells in [100, 200, 400, 800, 1600, 3200] {
                let cfg = config(scheme, closure, K);
                let exact = match closure {
                    Closure::MeanField => homogeneous(PHI0, TAU, |p| p * (1.0 - p)),
                    Closure::Automaton => homogeneous(PHI0, TAU, |p| tasep_current(p, K) / K),
                };
                // Printed once, and only for the configurations the filter selects.
                let mut printed = false;
                group.throughput(Throughput::Elements(cells as u64));
                group.bench_with_input(BenchmarkId::new(scheme.name(), cells), &cells, |b, &n| {
                    if !printed {
                        printed = true;
                        let err = l1(&solve_once(n, &cfg), &exact.cell_averages(n), 1.0);
                        eprintln!(
                            "continuum/{}/{}/{n}: L1 error {err:.3e}, {} steps",
                            closure.name(),
                            scheme.name(),
                            steps(n, &cfg)
                        );
                    }
                    b.iter(|| black_box(solve_once(n, &cfg)))
                });
            }
        }
        group.finish();
    }
}

fn velocity(c: &mut Criterion) {
    // Final theory with u = ζ (ψ-length ½), 400 cells, to τ = 0.5.
    let mut group = c.benchmark_group("continuum/velocity_simple");
    group.sample_size(10);
    let cells = 400;
    for scheme in Scheme::ALL {
        let cfg = Config {
            length: 0.5,
            ..config(scheme, Closure::MeanField, K)
        };
        group.throughput(Throughput::Elements(cells as u64));
        group.bench_with_input(BenchmarkId::new(scheme.name(), cells), &cells, |b, &n| {
            b.iter(|| black_box(solve_once(n, &cfg)))
        });
    }
    group.finish();
}

criterion_group!(benches, table, velocity);
criterion_main!(benches);
