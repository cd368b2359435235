//! Closed-form oracles and helpers shared by the continuum tests.
//!
//! The closed forms are piecewise linear in ζ, so their cell averages are computed exactly.

#![allow(dead_code)]

use kinsieve_core::continuum::{self, Closure, Config, Scheme};

/// A profile made of linear pieces `(a, b, φ(a), φ(b))` covering [0, 1].
pub struct Pieces(pub Vec<(f64, f64, f64, f64)>);

impl Pieces {
    /// Exact averages over `cells` equal cells of [0, 1].
    pub fn cell_averages(&self, cells: usize) -> Vec<f64> {
        let h = 1.0 / cells as f64;
        (0..cells)
            .map(|j| {
                let (lo, hi) = (j as f64 * h, (j + 1) as f64 * h);
                let mut integral = 0.0;
                for &(a, b, va, vb) in &self.0 {
                    let (x0, x1) = (lo.max(a), hi.min(b));
                    if x1 > x0 {
                        let at = |x: f64| va + (vb - va) * (x - a) / (b - a);
                        integral += 0.5 * (at(x0) + at(x1)) * (x1 - x0);
                    }
                }
                (integral / h).clamp(0.0, 1.0)
            })
            .collect()
    }
}

/// The homogeneous start φ0 under a constant profile with flux law `flux(φ)` (in τ units):
/// pure small below the bottom shock, φ0 between, pure large above the top shock.
pub fn homogeneous(phi0: f64, tau: f64, flux: impl Fn(f64) -> f64) -> Pieces {
    if phi0 <= 0.0 || phi0 >= 1.0 {
        return Pieces(vec![(0.0, 1.0, phi0, phi0)]);
    }
    let q = flux(phi0);
    let (rise, fall) = (q / (1.0 - phi0), q / phi0);
    let triple = phi0 * (1.0 - phi0) / q;
    if tau >= triple {
        return Pieces(vec![(0.0, phi0, 1.0, 1.0), (phi0, 1.0, 0.0, 0.0)]);
    }
    let (zb, zt) = (rise * tau, 1.0 - fall * tau);
    Pieces(vec![
        (0.0, zb, 1.0, 1.0),
        (zb, zt, phi0, phi0),
        (zt, 1.0, 0.0, 0.0),
    ])
}

/// A layer of pure small of thickness `phi0` on pure large, constant profile, mean field.
pub fn layered(phi0: f64, t: f64) -> Pieces {
    let z0 = 1.0 - phi0;
    let complete = (phi0.sqrt() + (1.0 - phi0).sqrt()).powi(2);
    if t >= complete {
        return Pieces(vec![(0.0, phi0, 1.0, 1.0), (phi0, 1.0, 0.0, 0.0)]);
    }
    let fan = |z: f64| 0.5 + (z - z0) / (2.0 * t);
    let mut p = Vec::new();
    let lo = if t <= z0 {
        p.push((0.0, z0 - t, 0.0, 0.0));
        z0 - t
    } else {
        let zb = (t.sqrt() - z0.sqrt()).powi(2);
        p.push((0.0, zb, 1.0, 1.0));
        zb
    };
    let hi = if t <= phi0 {
        z0 + t
    } else {
        1.0 - (t.sqrt() - phi0.sqrt()).powi(2)
    };
    p.push((lo, hi, fan(lo), fan(hi)));
    if t <= phi0 {
        p.push((hi, 1.0, 1.0, 1.0));
    } else {
        p.push((hi, 1.0, 0.0, 0.0));
    }
    Pieces(p)
}

/// The layered start: cell averages of pure small above 1 - thickness.
pub fn layered_start(cells: usize, thickness: f64) -> Vec<f64> {
    Pieces(vec![
        (0.0, 1.0 - thickness, 0.0, 0.0),
        (1.0 - thickness, 1.0, 1.0, 1.0),
    ])
    .cell_averages(cells)
}

/// Interface heights j/cells, j = 1..cells-1.
pub fn interfaces(cells: usize) -> Vec<f64> {
    (1..cells).map(|j| j as f64 / cells as f64).collect()
}

/// `k g(ζ)` on every interior interface.
pub fn profile(cells: usize, k: f64, g: impl Fn(f64) -> f64) -> Vec<f64> {
    interfaces(cells).into_iter().map(|z| k * g(z)).collect()
}

/// L1 distance of two cell-average vectors on [0, length].
pub fn l1(a: &[f64], b: &[f64], length: f64) -> f64 {
    let h = length / a.len() as f64;
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() * h
}

/// A config with the given scheme and closure, k and unit length.
pub fn config(scheme: Scheme, closure: Closure, k: f64) -> Config {
    Config {
        scheme,
        closure,
        k,
        ..Config::default()
    }
}

/// Final state of a constant-profile run from a uniform start.
pub fn run_uniform(scheme: Scheme, cells: usize, phi0: f64, k: f64, tau: f64) -> Vec<f64> {
    let f = profile(cells, k, |_| 1.0);
    let out = continuum::solve(
        &f,
        &vec![phi0; cells],
        &[tau],
        &config(scheme, Closure::MeanField, k),
    )
    .unwrap();
    out.row(0).to_vec()
}

/// Least-squares slope of log(err) against log(cells): minus the observed order.
pub fn order(cells: &[usize], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = cells.iter().map(|&c| (c as f64).ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    -sxy / sxx
}

/// Largest |x| of a slice.
pub fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// A vector in compact scientific notation, for test output.
pub fn sci(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", items.join(", "))
}
