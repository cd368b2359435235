//! Continuum solver speed: the table of docs/explanation/performance.md (homogeneous start
//! φ0 = 0.3, constant f, k = 0.5, to τ = 0.5) for every scheme and several grids, plus the
//! automaton closure and a velocity.
//!
//! Each configuration also prints its L1 error against the closed form and its time steps
//! once, so one run gives the columns of the table and the cost per cell and step (the
//! criterion time over cells × steps): `cargo bench -p kinsieve-core --bench continuum`.
//! On a shared machine take the ratios between schemes from `-- in_turns`, which solves
//! them in turns and prints each one's cost per cell and step against Godunov's.

#[path = "../tests/continuum_common/mod.rs"]
mod continuum_common;

use continuum_common::{config, homogeneous, l1, profile};
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use kinsieve_core::continuum::{self, tasep_current, Closure, Config, Scheme, Solver};
use std::hint::black_box;
use std::time::{Duration, Instant};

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

/// Every scheme solved in turns, round after round, so that a slow spell of a shared machine
/// falls on all of them alike: criterion times a whole round (one solve of each scheme), and
/// the fastest solve of each scheme over the rounds gives its cost per cell and time step and
/// its ratio to Godunov's, printed once the rounds are done. These ratios are the ones to
/// quote from a busy machine; the `table` times are measured at different moments.
fn in_turns(c: &mut Criterion) {
    let mut group = c.benchmark_group("continuum/in_turns");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1));
    for closure in Closure::ALL {
        for cells in [400, 1600, 3200] {
            let configs = Scheme::ALL.map(|scheme| config(scheme, closure, K));
            let mut fastest = [Duration::MAX; Scheme::ALL.len()];
            let id = BenchmarkId::new(closure.name(), cells);
            group.bench_function(id, |b| {
                b.iter_custom(|rounds| {
                    let mut round_total = Duration::ZERO;
                    for _ in 0..rounds {
                        for (cfg, best) in configs.iter().zip(&mut fastest) {
                            let began = Instant::now();
                            black_box(solve_once(cells, cfg));
                            let took = began.elapsed();
                            *best = (*best).min(took);
                            round_total += took;
                        }
                    }
                    round_total
                })
            });
            if fastest[0] == Duration::MAX {
                continue; // not selected by the filter
            }
            let per_cell_step = |i: usize| {
                fastest[i].as_secs_f64() * 1e9 / (cells as f64 * steps(cells, &configs[i]) as f64)
            };
            let godunov = per_cell_step(0);
            for (i, scheme) in Scheme::ALL.iter().enumerate() {
                eprintln!(
                    "continuum/in_turns/{}/{cells}: {:>7} {:.3e} s, {:.2} ns per cell and step, \
                     {:.2}x Godunov's",
                    closure.name(),
                    scheme.name(),
                    fastest[i].as_secs_f64(),
                    per_cell_step(i),
                    per_cell_step(i) / godunov
                );
            }
        }
    }
    group.finish();
}

criterion_group!(benches, table, velocity, in_turns);
criterion_main!(benches);
