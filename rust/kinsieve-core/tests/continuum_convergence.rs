//! L1 convergence of every scheme against the closed forms under refinement.
//!
//! With shocks every scheme is first order (the error sits in the one or two cells that carry
//! each shock); the higher-order schemes win where the solution is smooth (the fan of the
//! layered start, and the smooth shear-band transient, where the formal orders show).

mod continuum_common;

use continuum_common::*;
use kinsieve_core::continuum::{self, tasep_current, Closure, Config, Scheme};

const CELLS: [usize; 4] = [100, 200, 400, 800];

/// L1 errors of a uniform start under a constant profile against the closed form.
fn homogeneous_errors(scheme: Scheme, closure: Closure, phi0: f64, k: f64, tau: f64) -> Vec<f64> {
    CELLS
        .iter()
        .map(|&n| {
            let f = profile(n, k, |_| 1.0);
            let num = continuum::solve(&f, &vec![phi0; n], &[tau], &config(scheme, closure, k))
                .unwrap()
                .row(0)
                .to_vec();
            let exact = match closure {
                Closure::MeanField => homogeneous(phi0, tau, |p| p * (1.0 - p)),
                Closure::Automaton => homogeneous(phi0, tau, |p| tasep_current(p, k) / k),
            };
            l1(&num, &exact.cell_averages(n), 1.0)
        })
        .collect()
}

#[test]
fn homogeneous_start_converges_at_first_order_for_every_scheme() {
    // τ = 0.5, φ0 = 0.3, constant f, k = 0.5: two shocks at ζ = 0.15 and 0.65.
    for scheme in Scheme::ALL {
        let errs = homogeneous_errors(scheme, Closure::MeanField, 0.3, 0.5, 0.5);
        let p = order(&CELLS, &errs);
        println!("{:>8} L1 {} order {p:.3}", scheme.name(), sci(&errs));
        assert!((0.85..1.2).contains(&p), "{scheme:?}: order {p}");
        for (&n, &e) in CELLS.iter().zip(&errs) {
            // About a third of a cell's worth of jump per shock, at most.
            assert!(e * (n as f64) < 0.35, "{scheme:?} at {n} cells: L1 {e}");
        }
    }
}

#[test]
fn automaton_closure_matches_its_own_shock_speeds() {
    // Same scene with the TASEP current: shocks at J/(k(1-φ0)) τ and 1 - J/(k φ0) τ.
    for scheme in Scheme::ALL {
        let errs = homogeneous_errors(scheme, Closure::Automaton, 0.3, 0.5, 0.5);
        let p = order(&CELLS, &errs);
        println!(
            "{:>8} automaton L1 {} order {p:.3}",
            scheme.name(),
            sci(&errs)
        );
        assert!((0.85..1.2).contains(&p), "{scheme:?}: order {p}");
        assert!(errs[3] < 5e-4, "{scheme:?}: L1 {} at 800 cells", errs[3]);
    }
}

#[test]
fn layered_start_higher_order_schemes_are_clearly_more_accurate() {
    // Small layer of thickness 0.3 on top, τ = 0.8: a fan, a top shock, a bottom shock.
    let (phi0, tau) = (0.3, 0.8);
    let errs = |scheme| -> Vec<f64> {
        CELLS
            .iter()
            .map(|&n| {
                let f = profile(n, 0.5, |_| 1.0);
                let start = layered_start(n, phi0);
                let cfg = config(scheme, Closure::MeanField, 0.5);
                let num = continuum::solve(&f, &start, &[tau], &cfg).unwrap();
                l1(
                    num.row(0).as_slice().unwrap(),
                    &layered(phi0, tau).cell_averages(n),
                    1.0,
                )
            })
            .collect()
    };
    let godunov = errs(Scheme::Godunov);
    println!(
        "godunov  L1 {} order {:.3}",
        sci(&godunov),
        order(&CELLS, &godunov)
    );
    assert!(order(&CELLS, &godunov) > 0.7);
    for scheme in [Scheme::Muscl, Scheme::Weno5] {
        let e = errs(scheme);
        let p = order(&CELLS, &e);
        println!("{:>8} L1 {} order {p:.3}", scheme.name(), sci(&e));
        assert!(p > 0.9, "{scheme:?}: order {p}");
        for i in 0..CELLS.len() {
            assert!(
                e[i] < 0.35 * godunov[i],
                "{scheme:?} at {} cells: {} vs godunov {}",
                CELLS[i],
                e[i],
                godunov[i]
            );
        }
    }
}

#[test]
fn smooth_solution_shows_the_formal_orders() {
    // Shear band f = k ζ(1-ζ) from φ0 = 0.5 stays smooth up to τ = 1 (φ in [0.27, 0.73]).
    // Reference: WENO5 on 5120 cells, averaged onto the coarse grids.
    let reference = 5120;
    let run = |scheme, n: usize| {
        let f = profile(n, 0.5, |z| z * (1.0 - z));
        let cfg = config(scheme, Closure::MeanField, 0.5);
        continuum::solve(&f, &vec![0.5; n], &[1.0], &cfg)
            .unwrap()
            .row(0)
            .to_vec()
    };
    let fine = run(Scheme::Weno5, reference);
    let cells = [40, 80, 160, 320];
    for (scheme, min_order) in [
        (Scheme::Godunov, 0.9),
        (Scheme::Muscl, 1.8),
        (Scheme::Weno5, 2.8),
    ] {
        let errs: Vec<f64> = cells
            .iter()
            .map(|&n| {
                let r = reference / n;
                let coarse: Vec<f64> = fine
                    .chunks(r)
                    .map(|c| c.iter().sum::<f64>() / r as f64)
                    .collect();
                l1(&run(scheme, n), &coarse, 1.0)
            })
            .collect();
        let p = order(&cells, &errs);
        println!("{:>8} smooth L1 {} order {p:.3}", scheme.name(), sci(&errs));
        assert!(p > min_order, "{scheme:?}: order {p}");
    }
}

#[test]
fn final_theory_with_simple_shear_matches_the_stream_function_solution() {
    // u = ζ: ψ = ζ²/2 ∈ [0, ½], u' = 1, so φ_τ = ∂_ψ(φ(1-φ)) on [0, ½]; in ψ̂ = 2ψ it is the
    // homogeneous problem at time 2τ. Cells are uniform in ψ (wide in ζ near the base).
    let (phi0, tau, k) = (0.5, 0.3, 0.5);
    let mut errs = vec![];
    for &n in &CELLS {
        let f = vec![k; n - 1];
        let cfg = Config {
            length: 0.5,
            ..config(Scheme::Weno5, Closure::MeanField, k)
        };
        let num = continuum::solve(&f, &vec![phi0; n], &[tau], &cfg).unwrap();
        let exact = homogeneous(phi0, 2.0 * tau, |p| p * (1.0 - p)).cell_averages(n);
        errs.push(l1(num.row(0).as_slice().unwrap(), &exact, 1.0));
    }
    let p = order(&CELLS, &errs);
    println!("u = ζ L1 {} order {p:.3}", sci(&errs));
    assert!((0.85..1.2).contains(&p) && errs[3] < 5e-4);
}
