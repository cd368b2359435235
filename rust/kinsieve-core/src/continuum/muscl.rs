//! MUSCL–Hancock: piecewise-linear cell profiles with the monotonised-central (MC) limiter,
//! advanced half a step by their own fluxes before the interface fluxes are taken (van Leer's
//! MUSCL–Hancock scheme, second order in space and time in one stage).
//!
//! # Reconstruction
//!
//! The limited slope of cell j is `minmod(2Δ⁻, (Δ⁻ + Δ⁺)/2, 2Δ⁺)` with `Δ⁻ = φ_j - φ_{j-1}` and
//! `Δ⁺ = φ_{j+1} - φ_j`; it vanishes at extrema, and each face value lies between the cell's
//! average and its neighbour's, so reconstructed values stay in [0, 1]. The two wall cells have
//! a mirrored neighbour outside the wall, which makes their slope zero.
//!
//! # Half-step predictor
//!
//! Each cell's two face values move by the same amount, half a step of the cell's own update
//! `(Δτ/2h) (F_{j+½}(φ_j^top) - F_{j-½}(φ_j^bottom))`, with each face's flux law (the swap
//! frequency of that interface, 0 at a wall). The interface flux is then the Godunov flux of
//! the predicted face values: a midpoint rule in time, so one forward-Euler-shaped stage is
//! second order, and its time step is limited only by the CFL condition of the first-order
//! flux (`λ max|F'| ≤ 1`), twice the SSP-RK2 one. The bound-preserving limiter
//! ([`super::bounds`]) keeps the cell averages in [0, 1] whatever the predicted values.

use super::flux::Flux;

/// Face values of every cell: `bottom[j]` at the lower face, `top[j]` at the upper face.
///
/// The MC slope in branch-free form: `min(2|Δ⁻|, |Δ⁻ + Δ⁺|/2, 2|Δ⁺|)` with the sign of `Δ⁻`
/// where `Δ⁻` and `Δ⁺` have the same strict sign, else 0.
pub fn reconstruct(phi: &[f64], bottom: &mut [f64], top: &mut [f64]) {
    let n = phi.len();
    debug_assert!(bottom.len() == n && top.len() == n);
    if n < 3 {
        bottom.copy_from_slice(phi);
        top.copy_from_slice(phi);
        return;
    }
    bottom[0] = phi[0];
    top[0] = phi[0];
    bottom[n - 1] = phi[n - 1];
    top[n - 1] = phi[n - 1];
    let inner = phi
        .windows(3)
        .zip(bottom[1..n - 1].iter_mut().zip(&mut top[1..n - 1]));
    for (w, (b, t)) in inner {
        let dm = w[1] - w[0];
        let dp = w[2] - w[1];
        let same_sign = (dm > 0.0 && dp > 0.0) || (dm < 0.0 && dp < 0.0);
        let magnitude = (2.0 * dm.abs())
            .min(0.5 * (dm + dp).abs())
            .min(2.0 * dp.abs());
        let half_slope = if same_sign {
            0.5 * magnitude.copysign(dm)
        } else {
            0.0
        };
        *b = w[1] - half_slope;
        *t = w[1] + half_slope;
    }
}

/// The half-step increment of every cell from its face values, `half_lambda = Δτ / (2h)`:
/// `delta[j] = half_lambda (F_{j+½}(top[j]) - F_{j-½}(bottom[j]))`, the wall faces carrying no
/// flux. The face values must lie in [0, 1] (as [`reconstruct`] leaves them).
pub fn predict(flux: &Flux, half_lambda: f64, bottom: &[f64], top: &[f64], delta: &mut [f64]) {
    let n = top.len();
    debug_assert!(bottom.len() == n && delta.len() == n && flux.len() + 1 == n);
    if n == 1 {
        delta[0] = 0.0;
        return;
    }
    // Interface i is the top face of cell i and the bottom face of cell i + 1.
    delta[0] = half_lambda * flux.eval(0, top[0]);
    for i in 1..n - 1 {
        delta[i] = half_lambda * (flux.eval(i, top[i]) - flux.eval(i - 1, bottom[i]));
    }
    delta[n - 1] = -half_lambda * flux.eval(n - 2, bottom[n - 1]);
}

#[cfg(test)]
mod tests {
    use super::super::flux::Closure;
    use super::*;

    #[test]
    fn exact_for_linear_data_and_flat_at_extrema() {
        let phi = [0.1, 0.2, 0.3, 0.2];
        let mut b = [0.0; 4];
        let mut t = [0.0; 4];
        reconstruct(&phi, &mut b, &mut t);
        assert!((b[1] - 0.15).abs() < 1e-15 && (t[1] - 0.25).abs() < 1e-15);
        assert_eq!((b[2], t[2]), (0.3, 0.3));
        assert_eq!((b[0], t[0]), (0.1, 0.1));
    }

    #[test]
    fn mc_slope_takes_the_least_of_its_three_candidates() {
        // Δ⁻ = 0.3, Δ⁺ = 0.05: 2Δ⁺ = 0.1 is the least; Δ⁻ = 0.01, Δ⁺ = 0.3: 2Δ⁻ = 0.02;
        // Δ⁻ = -0.2, Δ⁺ = -0.3: the mean -0.25.
        for (phi, slope) in [
            ([0.1, 0.4, 0.45], 0.1),
            ([0.1, 0.11, 0.41], 0.02),
            ([0.9, 0.7, 0.4], -0.25),
        ] {
            let (mut b, mut t) = ([0.0; 3], [0.0; 3]);
            reconstruct(&phi, &mut b, &mut t);
            assert!((t[1] - b[1] - slope).abs() < 1e-15, "{phi:?}");
            assert!((0.5 * (t[1] + b[1]) - phi[1]).abs() < 1e-15);
        }
    }

    #[test]
    fn predictor_is_half_the_cell_update_and_conserves_without_slopes() {
        let flux = Flux::new(&[0.5, 0.25], 0.5, Closure::MeanField).unwrap();
        let phi = [0.2, 0.6, 0.3];
        let mut delta = [0.0; 3];
        predict(&flux, 0.25, &phi, &phi, &mut delta);
        let f = |i: usize, p: f64| flux.eval(i, p);
        assert_eq!(delta[0], 0.25 * f(0, 0.2));
        assert_eq!(delta[1], 0.25 * (f(1, 0.6) - f(0, 0.6)));
        assert_eq!(delta[2], -0.25 * f(1, 0.3));
        // Flat profiles and one shared flux law: what one cell gains its neighbour loses.
        let flux = Flux::new(&[0.5; 2], 0.5, Closure::MeanField).unwrap();
        let phi = [0.4; 3];
        predict(&flux, 0.25, &phi, &phi, &mut delta);
        assert!(delta.iter().sum::<f64>().abs() < 1e-17);
    }
}
