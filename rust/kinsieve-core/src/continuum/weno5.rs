//! Fifth-order WENO reconstruction of face values from cell averages (WENO-Z weights).
//!
//! Each face value is a convex combination of the three third-order candidate values of the
//! stencils {j-2, j-1, j}, {j-1, j, j+1}, {j, j+1, j+2}, with the linear weights (1/10, 6/10,
//! 3/10) modulated by the smoothness indicators of Jiang & Shu and the global indicator
//! `τ5 = |β0 - β2|` of Borges, Carmona, Costa & Don (2008), exponent 2. Near a shock the weight
//! of every stencil that crosses it vanishes. The two cells next to each wall use only the
//! stencils that lie inside the domain (third order there): mirrored ghost cells would put a
//! kink at the wall wherever the solution has a slope, and cost two orders in L1.
//!
//! Reconstructed values can leave [0, 1] slightly near a jump; the face values are clamped
//! before the flux is evaluated and the bound-preserving flux limiter
//! ([`super::bounds`]) keeps the cell averages in range.

/// Regulariser of the WENO-Z weights; tiny because τ5 already makes them well defined.
const EPS: f64 = 1e-40;
/// Regulariser of the wall-cell weights (Jiang–Shu form, which has no τ5).
const EPS_WALL: f64 = 1e-12;
/// Linear weights of the three stencils.
const D: [f64; 3] = [0.1, 0.6, 0.3];

#[inline(always)]
fn sq(x: f64) -> f64 {
    x * x
}

/// Candidate values and smoothness indicators of the three stencils around `v2`, for the face
/// between `v2` and `v3`.
#[inline(always)]
fn candidates(v0: f64, v1: f64, v2: f64, v3: f64, v4: f64) -> ([f64; 3], [f64; 3]) {
    let q = [
        (2.0 * v0 - 7.0 * v1 + 11.0 * v2) / 6.0,
        (-v1 + 5.0 * v2 + 2.0 * v3) / 6.0,
        (2.0 * v2 + 5.0 * v3 - v4) / 6.0,
    ];
    let b = [
        13.0 / 12.0 * sq(v0 - 2.0 * v1 + v2) + 0.25 * sq(v0 - 4.0 * v1 + 3.0 * v2),
        13.0 / 12.0 * sq(v1 - 2.0 * v2 + v3) + 0.25 * sq(v1 - v3),
        13.0 / 12.0 * sq(v2 - 2.0 * v3 + v4) + 0.25 * sq(3.0 * v2 - 4.0 * v3 + v4),
    ];
    (q, b)
}

/// The face value on the `+` side of cell `v2` from the five cells `v0..v4` centred on it,
/// i.e. the value at the face between `v2` and `v3`.
#[inline(always)]
fn face(v0: f64, v1: f64, v2: f64, v3: f64, v4: f64) -> f64 {
    let (q, b) = candidates(v0, v1, v2, v3, v4);
    let t5 = (b[0] - b[2]).abs();
    let a0 = D[0] * (1.0 + sq(t5 / (b[0] + EPS)));
    let a1 = D[1] * (1.0 + sq(t5 / (b[1] + EPS)));
    let a2 = D[2] * (1.0 + sq(t5 / (b[2] + EPS)));
    (a0 * q[0] + a1 * q[1] + a2 * q[2]) / (a0 + a1 + a2)
}

/// The face value near a wall: only the stencils that lie inside the domain take part, with
/// their linear weights renormalised (Jiang–Shu nonlinear weights). `v[m]` is the cell at
/// offset `m - 2` from the reconstructed cell, towards the face; `None` is outside.
fn face_near_wall(v: [Option<f64>; 5]) -> f64 {
    let centre = v[2].unwrap_or(0.0);
    let get = |m: usize| v[m].unwrap_or(centre);
    let (q, b) = candidates(get(0), get(1), centre, get(3), get(4));
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..3 {
        if v[k].is_some() && v[k + 1].is_some() && v[k + 2].is_some() {
            let a = D[k] / sq(b[k] + EPS_WALL);
            num += a * q[k];
            den += a;
        }
    }
    if den > 0.0 {
        num / den
    } else {
        centre
    }
}

/// Face values of every cell: `bottom[j]` at the lower face, `top[j]` at the upper face.
#[inline(always)]
pub fn reconstruct(phi: &[f64], bottom: &mut [f64], top: &mut [f64]) {
    let n = phi.len();
    debug_assert!(bottom.len() == n && top.len() == n);
    for j in 2..n.saturating_sub(2) {
        let w = &phi[j - 2..j + 3];
        top[j] = face(w[0], w[1], w[2], w[3], w[4]);
        bottom[j] = face(w[4], w[3], w[2], w[1], w[0]);
    }
    let at = |i: isize| {
        if (0..n as isize).contains(&i) {
            Some(phi[i as usize])
        } else {
            None
        }
    };
    for j in (0..n.min(2)).chain(n.saturating_sub(2).max(2)..n) {
        let c = j as isize;
        top[j] = face_near_wall([at(c - 2), at(c - 1), at(c), at(c + 1), at(c + 2)]);
        bottom[j] = face_near_wall([at(c + 2), at(c + 1), at(c), at(c - 1), at(c - 2)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_smooth_data_to_fifth_order() {
        // Cell averages of sin on a fine grid; compare a face value with the point value.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let avg = |j: f64| ((j * h).cos() - ((j + 1.0) * h).cos()) / h;
            let v: Vec<f64> = (0..5).map(|j| avg(j as f64 + 10.0)).collect();
            (face(v[0], v[1], v[2], v[3], v[4]) - (13.0 * h).sin()).abs()
        };
        let order = (err(40) / err(80)).log2();
        assert!(order > 4.5, "order {order}");
    }

    #[test]
    fn constants_are_exact_and_jumps_are_not_smeared() {
        assert_eq!(face(1.0, 1.0, 1.0, 1.0, 1.0), 1.0);
        assert_eq!(face(0.0, 0.0, 0.0, 0.0, 0.0), 0.0);
        let v = face(1.0, 1.0, 1.0, 0.0, 0.0);
        assert!((v - 1.0).abs() < 1e-12, "{v}");
    }

    #[test]
    fn wall_cells_use_inner_stencils_only() {
        // Quadratic cell averages are reproduced exactly by every third-order stencil, so
        // the wall faces are exact too.
        let avg = |j: f64| ((j + 1.0).powi(3) - j.powi(3)) / 3.0 / 100.0;
        let phi: Vec<f64> = (0..6).map(|j| avg(j as f64)).collect();
        let (mut b, mut t) = (vec![0.0; 6], vec![0.0; 6]);
        reconstruct(&phi, &mut b, &mut t);
        for j in 0..6 {
            let (lo, hi) = (j as f64, j as f64 + 1.0);
            assert!((b[j] - lo * lo / 100.0).abs() < 1e-13, "bottom {j}");
            assert!((t[j] - hi * hi / 100.0).abs() < 1e-13, "top {j}");
        }
        // Two cells: no full stencil, first order.
        let (mut b, mut t) = (vec![0.0; 2], vec![0.0; 2]);
        reconstruct(&[0.2, 0.4], &mut b, &mut t);
        assert_eq!((b, t), (vec![0.2, 0.4], vec![0.2, 0.4]));
    }
}
