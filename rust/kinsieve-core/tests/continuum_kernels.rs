//! Every vector width this CPU supports against the scalar one, for the continuum solvers: the
//! stages compiled for AVX2 or AVX-512 must give the scalar stages' values bit for bit (cell
//! averages, steps taken, steadiness) for every scheme and closure, with and without
//! diffusion, on grids whose sizes leave every remainder of a vector loop.

#[path = "continuum_common/mod.rs"]
mod continuum_common;

use continuum_common::{config, layered_start, profile};
use kinsieve_core::continuum::{Closure, Scheme, Solver};
use kinsieve_core::rng::mix64;
use kinsieve_core::Kernel;

/// Everything a run leaves behind, as bits.
#[derive(Debug, PartialEq)]
struct Outcome {
    rows: Vec<Vec<u64>>,
    steps: u64,
    steady: bool,
}

/// A start in [0, 1] from a fixed seed: `kind` 0 uniform noise, 1 a layer of small on large,
/// 2 a homogeneous φ = 0.3, 3 noise with pure and exact-½ cells mixed in.
fn start(cells: usize, kind: u64) -> Vec<f64> {
    let unit =
        |j: usize| (mix64(0x5eed_0000 + kind * 7919 + j as u64) >> 11) as f64 / 2f64.powi(53);
    match kind {
        0 => (0..cells).map(unit).collect(),
        1 => layered_start(cells, 0.37),
        2 => vec![0.3; cells],
        _ => (0..cells)
            .map(|j| match j % 5 {
                0 => 0.0,
                1 => 1.0,
                2 => 0.5,
                _ => unit(j),
            })
            .collect(),
    }
}

fn outcome(
    kernel: Kernel,
    scheme: Scheme,
    closure: Closure,
    diffusion: f64,
    cells: usize,
    kind: u64,
) -> Outcome {
    let k = 0.5;
    // A profile with a band of f = 0 and a jump, so that walls inside the column occur too.
    let f = profile(cells, k, |z| {
        if (0.6..0.7).contains(&z) {
            0.0
        } else {
            0.4 + z
        }
    });
    let cfg = config(scheme, closure, k);
    // Mean field: `diffusion` is D; the automaton's closure: the remixing q of its rule.
    let solver = Solver::new(&f, &start(cells, kind), &cfg).unwrap();
    let solver = match closure {
        Closure::MeanField => solver.with_diffusion(diffusion),
        Closure::Automaton => solver.with_remixing(diffusion, Some(40)),
    };
    let mut solver = solver.unwrap().with_kernel(kernel);
    let tau = [0.013, 0.2, 0.9];
    let out = solver.record_with(&tau, &mut |_| true).unwrap();
    Outcome {
        rows: out
            .rows()
            .into_iter()
            .map(|r| r.iter().map(|v| v.to_bits()).collect())
            .collect(),
        steps: solver.steps(),
        steady: solver.is_steady(),
    }
}

#[test]
fn every_width_gives_the_scalar_values_bit_for_bit() {
    let kernels = Kernel::available();
    assert_eq!(kernels.last(), Some(&Kernel::Scalar));
    let mut compared = 0;
    for scheme in Scheme::ALL {
        for closure in Closure::ALL {
            let diffusions: &[f64] = match closure {
                Closure::MeanField => &[0.0, 0.003],
                Closure::Automaton => &[0.0, 0.2],
            };
            for &diffusion in diffusions {
                for cells in [1, 2, 3, 4, 5, 6, 7, 9, 16, 17, 31, 64, 101, 203] {
                    for kind in 0..4 {
                        let scalar =
                            outcome(Kernel::Scalar, scheme, closure, diffusion, cells, kind);
                        assert!(scalar.steps > 0 || cells == 1);
                        for &kernel in &kernels[..kernels.len() - 1] {
                            let wide = outcome(kernel, scheme, closure, diffusion, cells, kind);
                            assert!(
                                wide == scalar,
                                "{} differs from scalar: {} {} D = {diffusion} cells = {cells} \
                                 start {kind}",
                                kernel.name(),
                                scheme.name(),
                                closure.name(),
                            );
                            compared += 1;
                        }
                    }
                }
            }
        }
    }
    // On a CPU without AVX2 only the scalar path runs; it is still exercised above.
    // schemes × (closure, diffusion or remixing) pairs × cell counts × starts
    assert_eq!(compared, (kernels.len() - 1) * 3 * 4 * 14 * 4);
}

#[test]
fn the_solver_takes_the_kernel_it_is_given() {
    for kernel in Kernel::available() {
        let f = profile(8, 0.5, |_| 1.0);
        let solver = Solver::new(
            &f,
            &[0.3; 8],
            &config(Scheme::Muscl, Closure::MeanField, 0.5),
        )
        .unwrap()
        .with_kernel(kernel);
        assert_eq!(solver.kernel(), kernel);
    }
}
