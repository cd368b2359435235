//! The bound-preserving flux limiter: blend high-order and first-order interface fluxes so
//! that every forward-Euler stage keeps 0 ≤ φ ≤ 1, without giving up conservation.
//!
//! The first-order Godunov update `φ^L = φ + λ (D^L_{j+½} - D^L_{j-½})` is in [0, 1] (monotone
//! under λ max|F'| ≤ 1). The limited flux is `D = D^L + θ (D^H - D^L)` with one θ ∈ [0, 1] per
//! interface (so the flux leaving one cell is the flux entering the next: conservative). For each
//! cell, the corrections that push it up are scaled together so their sum fits the room
//! `(1 - φ^L)/λ` left below 1, and likewise for the corrections that push it down and the room
//! `φ^L/λ` above 0 (Zalesak's flux-corrected transport, in the maximum-principle form of Xu and
//! of Hu, Adams & Shu). An interface takes the smaller of the two factors its neighbours allow.
//! Where the solution is smooth and away from 0 and 1, θ = 1 and the high order is untouched.

/// Limit `high` in place against `low` (both of length `cells + 1`, walls at both ends) for a
/// forward-Euler stage with `lambda = Δτ / h` from the cell averages `phi`.
///
/// `up` and `down` are scratch space of length `cells`.
#[inline(always)]
pub fn limit(
    phi: &[f64],
    lambda: f64,
    low: &[f64],
    high: &mut [f64],
    up: &mut [f64],
    down: &mut [f64],
) {
    let n = phi.len();
    debug_assert!(low.len() == n + 1 && high.len() == n + 1);
    debug_assert!(up.len() == n && down.len() == n);
    if lambda <= 0.0 {
        return;
    }
    room_factors(phi, lambda, low, high, up, down);
    let cells = up.windows(2).zip(down.windows(2));
    for ((h, &l), (u, d)) in high[1..n].iter_mut().zip(&low[1..n]).zip(cells) {
        *h = limited(*h, l, u, d);
    }
    high[0] = 0.0;
    high[n] = 0.0;
}

/// [`limit`] followed by `finish(flux, φ below, φ above)` on every interior interface, into
/// `out` (same layout, walls 0), in one pass over the interfaces: `out[i]` is `finish` of
/// [`limit`]'s `high[i]` bit for bit, and `high` itself is left as it was.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn limit_into(
    phi: &[f64],
    lambda: f64,
    low: &[f64],
    high: &[f64],
    up: &mut [f64],
    down: &mut [f64],
    out: &mut [f64],
    finish: impl Fn(f64, f64, f64) -> f64,
) {
    let n = phi.len();
    debug_assert!(low.len() == n + 1 && high.len() == n + 1 && out.len() == n + 1);
    debug_assert!(up.len() == n && down.len() == n);
    out[0] = 0.0;
    out[n] = 0.0;
    let interfaces = out[1..n].iter_mut().zip(&high[1..n]).zip(&low[1..n]);
    let pairs = phi.windows(2);
    if lambda <= 0.0 {
        for ((o, &h), w) in interfaces.map(|((o, h), _)| (o, h)).zip(pairs) {
            *o = finish(h, w[0], w[1]);
        }
        return;
    }
    room_factors(phi, lambda, low, high, up, down);
    let cells = up.windows(2).zip(down.windows(2));
    for ((((o, &h), &l), (u, d)), w) in interfaces.zip(cells).zip(pairs) {
        *o = finish(limited(h, l, u, d), w[0], w[1]);
    }
}

/// Every cell's admissible share (in [0, 1]) of the corrections that push it up (`up`) and
/// of those that push it down (`down`): `min(room / push, 1)`.
#[inline(always)]
fn room_factors(
    phi: &[f64],
    lambda: f64,
    low: &[f64],
    high: &[f64],
    up: &mut [f64],
    down: &mut [f64],
) {
    for j in 0..phi.len() {
        let (room_up, push_up, room_down, push_down) = rooms_and_pushes(phi, lambda, low, high, j);
        up[j] = (room_up / push_up).min(1.0);
        down[j] = (room_down / push_down).min(1.0);
    }
}

/// The room 1 - φ^L above cell `j`, the push of its corrections against it, the room φ^L
/// below and the push against that. min(room / push, 1) is then 1 where nothing pushes (0/0
/// is NaN, x/0 is ∞).
#[inline(always)]
fn rooms_and_pushes(
    phi: &[f64],
    lambda: f64,
    low: &[f64],
    high: &[f64],
    j: usize,
) -> (f64, f64, f64, f64) {
    let phi_low = (phi[j] + lambda * (low[j + 1] - low[j])).clamp(0.0, 1.0);
    // Cell j gains +ΔD at its top face (index j + 1) and -ΔD at its bottom face (index j).
    let d_top = high[j + 1] - low[j + 1];
    let d_bottom = high[j] - low[j];
    let push_up = lambda * (d_top.max(0.0) + (-d_bottom).max(0.0));
    let push_down = lambda * ((-d_top).max(0.0) + d_bottom.max(0.0));
    (1.0 - phi_low, push_up, phi_low, push_down)
}

/// The limited flux of the interface between the cells whose factors are `u[0]`, `d[0]`
/// (below) and `u[1]`, `d[1]` (above). More downward flux (d ≥ 0) lets the lower cell gain and
/// the upper one lose; less, the reverse.
#[inline(always)]
fn limited(high: f64, low: f64, u: &[f64], d: &[f64]) -> f64 {
    let diff = high - low;
    let more = u[0].min(d[1]);
    let less = d[0].min(u[1]);
    let theta = if diff >= 0.0 { more } else { less };
    low + theta * diff
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_an_overshooting_correction_and_keeps_a_harmless_one() {
        // Cell 0 is full: nothing more may enter it.
        let phi = [1.0, 0.5, 0.5];
        let low = [0.0, 0.0, 0.1, 0.0];
        let mut high = [0.0, 0.2, 0.12, 0.0];
        let (mut up, mut down) = ([0.0; 3], [0.0; 3]);
        limit(&phi, 0.5, &low, &mut high, &mut up, &mut down);
        assert_eq!(high[1], 0.0);
        assert_eq!(high[2], 0.12);
    }
}
