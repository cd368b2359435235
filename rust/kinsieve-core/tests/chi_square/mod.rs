//! The chi-square upper tail, for the uniformity tests of the initialisers.

/// P(χ²_dof ≥ statistic).
pub fn chi_square_p(statistic: f64, dof: usize) -> f64 {
    gamma_q(dof as f64 / 2.0, statistic / 2.0)
}

/// ln Γ(a) for `a` a positive multiple of 1/2 (all chi-square tails need), exact recurrence
/// down to Γ(1) = 1 or Γ(1/2) = √π.
fn ln_gamma_half_integer(a: f64) -> f64 {
    let mut a = a;
    let mut sum = 0.0;
    while a > 1.0 {
        a -= 1.0;
        sum += a.ln();
    }
    if a == 0.5 {
        sum + std::f64::consts::PI.sqrt().ln()
    } else {
        sum
    }
}

/// Regularised upper incomplete gamma Q(a, x): series below a + 1, Lentz continued fraction
/// above (Numerical Recipes §6.2).
fn gamma_q(a: f64, x: f64) -> f64 {
    let prefactor = (a * x.ln() - x - ln_gamma_half_integer(a)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * prefactor
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let (mut c, mut d) = (1.0 / tiny, 1.0 / b);
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            d = if d.abs() < tiny { tiny } else { d };
            c = b + an / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        prefactor * h
    }
}
