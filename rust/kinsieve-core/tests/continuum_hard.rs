//! Hard cases: each must stay bounded, finite and conservative, and where the physics says
//! something definite, say it.

mod continuum_common;

use continuum_common::*;
use kinsieve_core::continuum::{self, compensated_sum, Closure, Config, Scheme};
use ndarray::Array2;

/// Bounds, finiteness and mass (relative 1e-13, or absolute 1e-17 for a tiny mass) of every
/// output row against the start.
fn check(out: &Array2<f64>, start: &[f64], what: &str) {
    let m0 = compensated_sum(start) / start.len() as f64;
    for row in out.rows() {
        assert!(
            row.iter().all(|p| p.is_finite() && (0.0..=1.0).contains(p)),
            "{what}: out of bounds"
        );
        let m = compensated_sum(row.as_slice().unwrap()) / row.len() as f64;
        assert!(
            (m - m0).abs() <= (1e-13 * m0).max(1e-17),
            "{what}: mass {m} vs {m0}"
        );
    }
}

fn every_config(k: f64) -> impl Iterator<Item = Config> {
    Scheme::ALL.into_iter().flat_map(move |scheme| {
        Closure::ALL
            .into_iter()
            .map(move |closure| config(scheme, closure, k))
    })
}

#[test]
fn extreme_concentrations() {
    let n = 100;
    for phi0 in [0.0, 1e-6, 1.0 - 1e-6, 1.0] {
        for cfg in every_config(0.5) {
            for (name, g) in [
                ("simple", (|_| 1.0) as fn(f64) -> f64),
                ("bagnold", |z: f64| (1.0 - z).sqrt()),
            ] {
                let f = profile(n, 0.5, g);
                let start = vec![phi0; n];
                let out = continuum::solve(&f, &start, &[0.5, 1.2, 6.0], &cfg).unwrap();
                let what = format!("phi0 {phi0} {name} {cfg:?}");
                check(&out, &start, &what);
                let last = out.row(2);
                if phi0 == 0.0 || phi0 == 1.0 {
                    assert!(last.iter().all(|&p| p == phi0), "{what}");
                } else if phi0 < 0.5 {
                    // Every small particle has reached the bottom cell.
                    assert!(
                        last[0] * n as f64 > 0.999 * phi0 * n as f64,
                        "{what}: {}",
                        last[0]
                    );
                } else {
                    assert!(last[n - 1] < 1.0 - 0.999 * (1.0 - phi0), "{what}");
                }
            }
        }
    }
}

#[test]
fn k_one_saturates_the_automaton_current() {
    // p = 1 everywhere: J = 2 min(φ, 1-φ), a flux with a corner at ½; shocks move at twice the
    // mean-field speed from φ0 = 0.3 (bottom shock at J/(1-φ0) τ = (0.6/0.7) τ).
    let n = 400;
    let f = vec![1.0; n - 1];
    for scheme in Scheme::ALL {
        let cfg = config(scheme, Closure::Automaton, 1.0);
        let start = vec![0.3; n];
        let out = continuum::solve(&f, &start, &[0.2, 0.4, 2.0], &cfg).unwrap();
        check(&out, &start, "k = 1");
        let exact = homogeneous(0.3, 0.2, |p| 2.0 * p.min(1.0 - p)).cell_averages(n);
        let e = l1(out.row(0).as_slice().unwrap(), &exact, 1.0);
        assert!(e < 1.5 / n as f64, "{scheme:?}: L1 {e}");
    }
}

#[test]
fn bagnold_infinite_slope_at_the_top() {
    // g = √(1-ζ) has an infinite slope at the free surface; the top interface sees √(1/n).
    for &n in &[50, 400] {
        let f = profile(n, 1.0, |z: f64| (1.0 - z).sqrt());
        for cfg in every_config(1.0) {
            let start = vec![0.5; n];
            let out = continuum::solve(&f, &start, &[0.05, 1.0, 3.0], &cfg).unwrap();
            check(&out, &start, &format!("bagnold {n} {cfg:?}"));
            // No shock at the top: the top cell empties continuously (thesis Fig. 4.10).
            let top: Vec<f64> = out.column(n - 1).to_vec();
            assert!(top[0] > top[1] && top[1] > top[2] || top[2] == 0.0);
        }
    }
}

#[test]
fn shear_band_zero_flux_at_both_walls() {
    let n = 200;
    let f = profile(n, 0.5, |z| z * (1.0 - z));
    for cfg in every_config(0.5) {
        let start = vec![0.5; n];
        let out = continuum::solve(&f, &start, &[0.5, 2.5, 20.0], &cfg).unwrap();
        check(&out, &start, &format!("shear band {cfg:?}"));
        // Segregation proceeds from the middle; by τ = 20 the column is close to segregated.
        let last = out.row(2);
        assert!(last[n / 4] > 0.99 && last[3 * n / 4] < 0.01, "{cfg:?}");
    }
}

#[test]
fn discontinuous_profile_with_a_dead_band() {
    // Fast below 0.4, slow above 0.7, and f = 0 between: nothing crosses the dead band,
    // so the mass on each side of it is conserved separately.
    let n = 100;
    let g = |z: f64| {
        if z < 0.4 {
            1.0
        } else if z < 0.5 {
            0.0
        } else if z < 0.7 {
            0.3
        } else {
            0.05
        }
    };
    let f = profile(n, 0.8, g);
    for cfg in every_config(0.8) {
        let start: Vec<f64> = (0..n)
            .map(|j| 0.2 + 0.6 * ((j * 7) % 10) as f64 / 10.0)
            .collect();
        let out = continuum::solve(&f, &start, &[0.3, 5.0, 40.0], &cfg).unwrap();
        check(&out, &start, &format!("step {cfg:?}"));
        // Interfaces at ζ = 0.40..=0.49 (cells 40..50) carry nothing.
        let below0: f64 = start[..41].iter().sum();
        for row in out.rows() {
            let below: f64 = row.iter().take(41).sum();
            assert!(
                (below - below0).abs() < 1e-12,
                "{cfg:?}: {below} vs {below0}"
            );
        }
    }
}

#[test]
fn final_theory_with_zero_base_velocity() {
    // u = ζ in the stream-function coordinate: bounded, conservative in ∫uφ dζ = Σφ Δψ, and
    // segregated soon after τ = 1/2 (the triple point in ψ̂ = 2ψ sits at 2τ = 1).
    let n = 400;
    for cfg in every_config(0.5) {
        let cfg = Config { length: 0.5, ..cfg };
        let f = vec![0.5; n - 1];
        let start = vec![0.5; n];
        let out = continuum::solve(&f, &start, &[0.1, 0.45, 0.6, 2.0], &cfg).unwrap();
        check(&out, &start, &format!("u = zeta {cfg:?}"));
        let last = out.row(3);
        assert!(
            last.iter().take(n / 2 - 1).all(|&p| p > 1.0 - 1e-9),
            "{cfg:?}"
        );
        assert!(last.iter().skip(n / 2 + 1).all(|&p| p < 1e-9), "{cfg:?}");
    }
}

#[test]
fn a_hundred_thousand_cells() {
    let n = 100_000;
    let f = profile(n, 0.5, |z: f64| (1.0 - z).sqrt());
    let start = vec![0.3; n];
    for (scheme, tau) in [
        (Scheme::Godunov, 0.01),
        (Scheme::Muscl, 0.002),
        (Scheme::Weno5, 0.002),
    ] {
        let cfg = config(scheme, Closure::Automaton, 0.5);
        let out = continuum::solve(&f, &start, &[tau], &cfg).unwrap();
        check(&out, &start, &format!("1e5 cells {scheme:?}"));
        // The bottom layer of pure small grows at J/(k(1-φ0)) (g = 1 - O(ζ) there): its edge,
        // where φ crosses (1 + φ0)/2, must sit within three cells of the prediction.
        let zb = continuum::tasep_current(0.3, 0.5) / (0.5 * 0.7) * tau;
        let edge = out.row(0).iter().take_while(|&&p| p > 0.65).count() as f64 / n as f64;
        assert!((edge - zb).abs() < 3e-5, "{scheme:?}: layer {edge} vs {zb}");
    }
}

#[test]
fn long_times_reach_the_segregated_state() {
    let n = 100;
    for cfg in every_config(0.5) {
        for phi0 in [0.3, 0.5, 0.8] {
            let f = profile(n, 0.5, |_| 1.0);
            let start = vec![phi0; n];
            let out = continuum::solve(&f, &start, &[50.0], &cfg).unwrap();
            check(&out, &start, &format!("tau 50 {cfg:?}"));
            let exact = homogeneous(phi0, 50.0, |p| p * (1.0 - p)).cell_averages(n);
            let e = l1(out.row(0).as_slice().unwrap(), &exact, 1.0);
            assert!(e < 1e-12, "{cfg:?} phi0 {phi0}: {e}");
        }
    }
}

#[test]
fn no_subnormal_tails_in_the_pure_regions() {
    // The high-order schemes used to leave ever smaller values (down to subnormal numbers,
    // ~100× slower per operation) spreading through the pure regions: MUSCL on 3200 cells
    // had 759 of them at τ = 0.5 and cost 2.4× more per cell and step than on 400 cells.
    // Concentrations below 1e-150 are now zero, and the state keeps its mass.
    let n = 3200;
    let f = profile(n, 0.5, |_| 1.0);
    let start = vec![0.3; n];
    for scheme in [Scheme::Muscl, Scheme::Weno5] {
        let cfg = config(scheme, Closure::MeanField, 0.5);
        let out = continuum::solve(&f, &start, &[0.5], &cfg).unwrap();
        check(&out, &start, &format!("{scheme:?}"));
        let tiny = out.iter().filter(|&&p| p > 0.0 && p < 1e-150).count();
        assert_eq!(tiny, 0, "{scheme:?}");
    }
}
