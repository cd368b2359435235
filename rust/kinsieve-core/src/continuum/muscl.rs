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

use super::flux::{mobility, Law, Mobilities};
#[cfg(doc)]
use super::godunov::fluxes_from_faces;
use super::godunov::godunov_mobility;

/// Face values of every cell: `bottom[j]` at the lower face, `top[j]` at the upper face.
///
/// The MC slope in branch-free form: `min(2|Δ⁻|, |Δ⁻ + Δ⁺|/2, 2|Δ⁺|)` with the sign of `Δ⁻`
/// where `Δ⁻` and `Δ⁺` have the same strict sign, else 0.
#[inline(always)]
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
        let magnitude = least(least(2.0 * dm.abs(), 0.5 * (dm + dp).abs()), 2.0 * dp.abs());
        let half_slope = if same_sign {
            0.5 * magnitude.copysign(dm)
        } else {
            0.0
        };
        *b = w[1] - half_slope;
        *t = w[1] + half_slope;
    }
}

/// `a.min(b)` for values that are neither NaN nor -0 (magnitudes of finite numbers), bit for
/// bit, as one comparison: `f64::min` also has to handle NaN, which costs three vector
/// instructions instead of one.
#[inline(always)]
fn least(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// The Godunov fluxes of the half-step predicted faces, without diffusion: what [`predict`]
/// (with `diffusion_over_h` 0) then [`fluxes_from_faces`] give, bit for bit, in fewer passes
/// over the grid. `bottom` and `top` are [`reconstruct`]'s face values and stay as they are
/// (neither the predicted faces nor the increments are stored); `upper` and `lower` are space
/// for `top.len() - 1` values; `out` has the layout of [`fluxes_from_faces`].
#[inline(always)]
pub fn predicted_fluxes<L: Law>(
    law: L,
    half_lambda: f64,
    bottom: &[f64],
    top: &[f64],
    upper: &mut [f64],
    lower: &mut [f64],
    out: &mut [f64],
) {
    let n = top.len();
    debug_assert!(bottom.len() == n && out.len() == n + 1);
    out[0] = 0.0;
    out[n] = 0.0;
    if n == 1 {
        return;
    }
    let m = n - 1;
    // Interface i: its law at cell i's top face and at cell i + 1's bottom face.
    let (upper, lower) = (&mut upper[..m], &mut lower[..m]);
    law.apply_faces(&top[..m], &bottom[1..], upper, lower);
    let (upper, lower) = (&*upper, &*lower);
    // Cell j's half-step increment, as `predict` makes it (the walls carry no flux).
    let delta = |j: usize| {
        if j == 0 {
            half_lambda * upper[0]
        } else if j == m {
            lower[m - 1] * -half_lambda
        } else {
            half_lambda * (upper[j] - lower[j - 1])
        }
    };
    for i in [0, m - 1] {
        let s = predicted_mobility(top[i], delta(i), bottom[i + 1], delta(i + 1));
        out[i + 1] = law.at(i, s);
    }
    if m > 2 {
        // Interfaces 1..m-1 join two inner cells: both increments come from the arrays.
        let k = m - 2;
        let (u_below, l_below) = (&upper[1..=k], &lower[..k]);
        let (u_above, l_above) = (&upper[2..=k + 1], &lower[1..=k]);
        let (below, above) = (&top[1..=k], &bottom[2..=k + 1]);
        let faces = PredictedFaces {
            half_lambda,
            below,
            u_below,
            l_below,
            above,
            u_above,
            l_above,
        };
        law.apply_with(1, &mut out[2..=k + 1], faces);
    }
}

/// The Godunov mobility of the predicted faces of the interfaces that join two inner cells,
/// for [`predicted_fluxes`]: index k is the interface between the cell below, with top face
/// `below[k]` and face fluxes `u_below[k]` (its top), `l_below[k]` (its bottom), and the cell
/// above, with bottom face `above[k]` and face fluxes `u_above[k]`, `l_above[k]`.
struct PredictedFaces<'a> {
    half_lambda: f64,
    below: &'a [f64],
    u_below: &'a [f64],
    l_below: &'a [f64],
    above: &'a [f64],
    u_above: &'a [f64],
    l_above: &'a [f64],
}

impl Mobilities for PredictedFaces<'_> {
    #[inline(always)]
    fn at(&self, k: usize) -> f64 {
        let d_below = self.half_lambda * (self.u_below[k] - self.l_below[k]);
        let d_above = self.half_lambda * (self.u_above[k] - self.l_above[k]);
        predicted_mobility(self.below[k], d_below, self.above[k], d_above)
    }
}

/// The Godunov mobility of the faces `below + d_below` (top face of the cell below) and
/// `above + d_above` (bottom face of the cell above), each clamped to [0, 1].
#[inline(always)]
fn predicted_mobility(below: f64, d_below: f64, above: f64, d_above: f64) -> f64 {
    let lower_face = (below + d_below).clamp(0.0, 1.0);
    let upper_face = (above + d_above).clamp(0.0, 1.0);
    godunov_mobility(lower_face, upper_face)
}

/// The half step of every cell: `delta[j]` gets its increment over Δτ/2 and both of its face
/// values move by it.
///
/// `half_lambda = Δτ / (2h)`. The increment is `half_lambda (F_{j+½}(top[j]) -
/// F_{j-½}(bottom[j]))`, the wall faces carrying no flux, plus (where `diffusion_over_h`,
/// D/h, is positive) the diffusive fluxes `D/h (φ_{j+1} - φ_j)` of the averages `phi`. The
/// face values must lie in [0, 1] (as [`reconstruct`] leaves them). `scratch` is space for
/// `phi.len() - 1` values.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn predict<L: Law>(
    law: L,
    half_lambda: f64,
    diffusion_over_h: f64,
    phi: &[f64],
    bottom: &mut [f64],
    top: &mut [f64],
    delta: &mut [f64],
    scratch: &mut [f64],
) {
    let n = top.len();
    debug_assert!(bottom.len() == n && delta.len() == n && phi.len() == n);
    if n == 1 {
        delta[0] = 0.0;
        return;
    }
    // Interface i is the top face of cell i and the bottom face of cell i + 1: its law at
    // top[i] goes to `upper[i]`, at bottom[i + 1] to `delta[i + 1]` (arrays, so that the law
    // is applied in loops that vectorise).
    let upper = &mut scratch[..n - 1];
    let faces = top.iter().zip(&bottom[1..]);
    for ((u, d), (&t, &b)) in upper.iter_mut().zip(&mut delta[1..]).zip(faces) {
        *u = mobility(t);
        *d = mobility(b);
    }
    law.apply(upper);
    law.apply(&mut delta[1..]);
    delta[0] = half_lambda * upper[0];
    delta[n - 1] *= -half_lambda;
    let shift = |d: f64, b: &mut f64, t: &mut f64| {
        *b += d;
        *t += d;
    };
    if diffusion_over_h > 0.0 {
        for (d, &u) in delta[1..n - 1].iter_mut().zip(&upper[1..]) {
            *d = half_lambda * (u - *d);
        }
        let rate = half_lambda * diffusion_over_h;
        for j in 0..n {
            let above = if j + 1 < n { phi[j + 1] - phi[j] } else { 0.0 };
            let below = if j > 0 { phi[j] - phi[j - 1] } else { 0.0 };
            delta[j] += rate * (above - below);
        }
        for ((b, t), &d) in bottom.iter_mut().zip(top.iter_mut()).zip(delta.iter()) {
            shift(d, b, t);
        }
    } else {
        // The increments and the shift of the faces in one pass.
        let inner = bottom[1..n - 1].iter_mut().zip(&mut top[1..n - 1]);
        for ((d, &u), (b, t)) in delta[1..n - 1].iter_mut().zip(&upper[1..]).zip(inner) {
            *d = half_lambda * (u - *d);
            shift(*d, b, t);
        }
        for j in [0, n - 1] {
            shift(delta[j], &mut bottom[j], &mut top[j]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::flux::{Closure, Flux};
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
    fn predictor_is_half_the_cell_update_and_moves_both_faces() {
        let flux = Flux::new(&[0.5, 0.25], 0.5, Closure::MeanField).unwrap();
        let phi = [0.2, 0.6, 0.3];
        let f = |i: usize, p: f64| flux.eval(i, p);
        let (mut b, mut t, mut delta) = (phi, phi, [0.0; 3]);
        predict(
            &flux,
            0.25,
            0.0,
            &phi,
            &mut b,
            &mut t,
            &mut delta,
            &mut [0.0; 2],
        );
        assert_eq!(delta[0], 0.25 * f(0, 0.2));
        assert_eq!(delta[1], 0.25 * (f(1, 0.6) - f(0, 0.6)));
        assert_eq!(delta[2], -0.25 * f(1, 0.3));
        for j in 0..3 {
            assert_eq!((b[j], t[j]), (phi[j] + delta[j], phi[j] + delta[j]));
        }
        // Diffusion adds half a step of D/h (φ_{j+1} - 2φ_j + φ_{j-1}), none through a wall.
        let (mut b, mut t, mut with) = (phi, phi, [0.0; 3]);
        predict(
            &flux,
            0.25,
            2.0,
            &phi,
            &mut b,
            &mut t,
            &mut with,
            &mut [0.0; 2],
        );
        let expected = [0.4, -0.7, 0.3].map(|second| 0.25 * 2.0 * second);
        for j in 0..3 {
            assert!((with[j] - delta[j] - expected[j]).abs() < 1e-15, "{j}");
        }
    }

    #[test]
    fn predictor_conserves_with_one_flux_law() {
        // Flat profiles and one shared flux law: what one cell gains its neighbour loses.
        let flux = Flux::new(&[0.5; 2], 0.5, Closure::MeanField).unwrap();
        let phi = [0.4; 3];
        let (mut b, mut t, mut delta) = (phi, phi, [0.0; 3]);
        predict(
            &flux,
            0.25,
            0.0,
            &phi,
            &mut b,
            &mut t,
            &mut delta,
            &mut [0.0; 2],
        );
        assert!(delta.iter().sum::<f64>().abs() < 1e-17);
    }
}
