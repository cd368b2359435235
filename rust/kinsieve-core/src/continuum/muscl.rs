//! MUSCL reconstruction: piecewise-linear cell profiles with the monotonised-central limiter.
//!
//! The limited slope of cell j is `minmod(2Δ⁻, (Δ⁻ + Δ⁺)/2, 2Δ⁺)` with `Δ⁻ = φ_j - φ_{j-1}` and
//! `Δ⁺ = φ_{j+1} - φ_j`; it vanishes at extrema, and each face value lies between the cell's
//! average and its neighbour's, so reconstructed values stay in [0, 1]. The two wall cells have
//! a mirrored neighbour outside the wall, which makes their slope zero.

/// `minmod` of three numbers: the one of least magnitude when all share a sign, else 0.
#[inline]
fn minmod3(a: f64, b: f64, c: f64) -> f64 {
    if a > 0.0 && b > 0.0 && c > 0.0 {
        a.min(b).min(c)
    } else if a < 0.0 && b < 0.0 && c < 0.0 {
        a.max(b).max(c)
    } else {
        0.0
    }
}

/// Face values of every cell: `bottom[j]` at the lower face, `top[j]` at the upper face.
pub fn reconstruct(phi: &[f64], bottom: &mut [f64], top: &mut [f64]) {
    let n = phi.len();
    debug_assert!(bottom.len() == n && top.len() == n);
    for j in 0..n {
        let half_slope = if j == 0 || j + 1 == n {
            0.0
        } else {
            let dm = phi[j] - phi[j - 1];
            let dp = phi[j + 1] - phi[j];
            0.5 * minmod3(2.0 * dm, 0.5 * (dm + dp), 2.0 * dp)
        };
        bottom[j] = phi[j] - half_slope;
        top[j] = phi[j] + half_slope;
    }
}

#[cfg(test)]
mod tests {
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
}
