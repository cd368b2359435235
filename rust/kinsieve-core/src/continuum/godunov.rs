//! The Godunov flux in demand–supply form, and the first-order interface fluxes of a grid.
//!
//! Small particles move down, so across interface `i` the upper cell sends and the lower cell
//! receives. For a flux `F(φ)` that rises to its maximum at φ = ½ and falls again, the exact
//! Riemann flux is
//!
//! ```text
//! D = min( dem(φ_upper), sup(φ_lower) ),   dem(φ) = F(min(φ, ½)),   sup(φ) = F(max(φ, ½)).
//! ```
//!
//! The swap frequency is sampled at the interface itself (the staggered discretisation of
//! Towers for fluxes with a discontinuous coefficient), so a jump of f lies inside a cell and
//! each interface uses its own f on both sides: no Engquist–Osher-type leak appears where f
//! jumps, and a fully segregated column (1 below, 0 above) has D = 0 on every interface
//! (`sup(1) = F(1) = 0`, `dem(0) = F(0) = 0`), so it is stationary exactly.
//!
//! The scheme `φ_j += λ (D_{j+½} - D_{j-½})` is monotone for `λ max|F'| ≤ 1`: `sup` moves only
//! when φ_j > ½ and `dem` only when φ_j < ½, so at most one of the two fluxes of a cell depends
//! on it. With 0 and 1 both stationary this keeps 0 ≤ φ ≤ 1.

#[cfg(doc)]
use super::flux::Flux;
use super::flux::{mobility, Law};

/// Godunov flux across interior interface `i` between the `lower` and `upper` values.
///
/// F depends on φ only through `s = φ(1-φ)` and grows with it, so the smaller of demand and
/// supply is the flux at the smaller of their `s`: one evaluation of F (bit for bit the same,
/// see [`Flux::eval_mobility`]).
#[inline]
pub fn interface_flux<L: Law>(law: L, i: usize, lower: f64, upper: f64) -> f64 {
    law.at(i, godunov_mobility(lower, upper))
}

/// First-order fluxes of every interface of the grid: `out[0]` and `out[cells]` are the walls
/// (0), `out[i + 1]` is interior interface `i`. `out.len()` must be `phi.len() + 1`.
#[inline(always)]
pub fn fluxes<L: Law>(law: L, phi: &[f64], out: &mut [f64]) {
    debug_assert_eq!(out.len(), phi.len() + 1);
    let n = phi.len();
    out[0] = 0.0;
    out[n] = 0.0;
    // The mobility of every interface's Godunov state first, then the law on all of them:
    // two loops that vectorise, the same values as `interface_flux`.
    for (o, w) in out[1..n].iter_mut().zip(phi.windows(2)) {
        *o = godunov_mobility(w[0], w[1]);
    }
    law.apply(&mut out[1..n]);
}

/// High-order fluxes from reconstructed face values: `top[j]` is cell j's value at its upper
/// face, `bottom[j]` at its lower face, each clamped to [0, 1] first. Same layout as
/// [`fluxes`].
#[inline(always)]
pub fn fluxes_from_faces<L: Law>(law: L, bottom: &[f64], top: &[f64], out: &mut [f64]) {
    let n = top.len();
    debug_assert_eq!(bottom.len(), n);
    debug_assert_eq!(out.len(), n + 1);
    out[0] = 0.0;
    out[n] = 0.0;
    let faces = top.iter().zip(&bottom[1.min(n)..]);
    for (o, (&t, &b)) in out[1..n].iter_mut().zip(faces) {
        *o = godunov_mobility(t.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
    }
    law.apply(&mut out[1..n]);
}

/// The mobility at which [`interface_flux`] evaluates the law: the smaller of demand's and
/// supply's.
#[inline(always)]
pub(super) fn godunov_mobility(lower: f64, upper: f64) -> f64 {
    mobility(upper.min(0.5)).min(mobility(lower.max(0.5)))
}

#[cfg(test)]
mod tests {
    use super::super::flux::{Closure, Flux};
    use super::*;

    #[test]
    fn riemann_cases() {
        let flux = Flux::new(&[0.5], 0.5, Closure::MeanField).unwrap();
        // Segregated: no flux.
        assert_eq!(interface_flux(&flux, 0, 1.0, 0.0), 0.0);
        // Small above large: the fan carries the maximum flux F(½).
        assert_eq!(interface_flux(&flux, 0, 0.0, 1.0), 0.25);
        // Smooth states: upwind on the side the characteristic comes from.
        let close = |a: f64, b: f64| (a - b).abs() < 1e-15;
        assert!(close(interface_flux(&flux, 0, 0.2, 0.3), 0.3 * 0.7));
        assert!(close(interface_flux(&flux, 0, 0.8, 0.7), 0.8 * 0.2));
        // Transonic shock (lower > ½ > upper): min of the two sides.
        assert!(close(interface_flux(&flux, 0, 0.9, 0.2), 0.9 * 0.1));
    }
}
