//! Shear profiles: the percolation frequency f(ζ) = k g(ζ) and its value on each bond.
//!
//! Bond `i` joins rows `i` and `i + 1` (row 0 at the bottom). By default f is taken at the
//! bond's own height ζ = (i + 1)/N, the interface between the two row cells. The seed script
//! instead evaluates its vector `V` on `linspace(0, 1, N)` at the upper row of the pair and
//! never tries the top bond; [`BondRule::SeedCompat`] reproduces that.

use crate::error::{Error, Result};
use crate::memory::empty_vec;

/// The named shape functions g(ζ) of the thesis's Table 4.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Rigid body motion, g = 0: nothing segregates.
    Plug,
    /// Constant frequency, g = 1 (the thesis's "simple shear").
    Simple,
    /// g = 1 - ζ.
    Linear,
    /// Bagnold shear, g = √(1 - ζ).
    Bagnold,
    /// Shear band, g = ζ(1 - ζ).
    ShearBand,
}

impl Shape {
    /// Every shape, in the seed's `flow` code order (plug last there, first here).
    pub const ALL: [Shape; 5] = [
        Shape::Plug,
        Shape::Simple,
        Shape::Linear,
        Shape::Bagnold,
        Shape::ShearBand,
    ];

    /// Parse a user-facing name (`"plug"`, `"simple"`, `"linear"`, `"bagnold"`, `"shear_band"`).
    pub fn from_name(name: &str) -> Result<Shape> {
        Shape::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Shape::ALL.iter().map(|s| s.name()).collect();
                Error::invalid(
                    "profile",
                    format!("unknown profile {name:?}; expected one of {names:?}"),
                )
            })
    }

    /// The user-facing name.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Plug => "plug",
            Shape::Simple => "simple",
            Shape::Linear => "linear",
            Shape::Bagnold => "bagnold",
            Shape::ShearBand => "shear_band",
        }
    }

    /// g(ζ) for ζ in [0, 1]; values just outside are clamped so that round-off at the
    /// walls cannot produce a NaN (√ of a tiny negative number).
    pub fn eval(self, zeta: f64) -> f64 {
        let z = zeta.clamp(0.0, 1.0);
        match self {
            Shape::Plug => 0.0,
            Shape::Simple => 1.0,
            Shape::Linear => 1.0 - z,
            Shape::Bagnold => (1.0 - z).sqrt(),
            Shape::ShearBand => z * (1.0 - z),
        }
    }

    /// g at every height of `zeta`, allocated fallibly: a request too large for memory is
    /// [`Error::TooLarge`] naming `zeta`, never an abort.
    pub fn values(self, zeta: &[f64]) -> Result<Vec<f64>> {
        let mut out = empty_vec("the profile's values", "the number of heights", zeta.len())?;
        out.extend(zeta.iter().map(|&z| self.eval(z)));
        Ok(out)
    }

    /// The seed script's run length in units of t_c = 2N/k (its `t_max / t_c`). The seed runs
    /// plug flow for a fixed 5 steps; here it runs one t_c, long enough to see that nothing moves.
    pub fn seed_run_length(self) -> f64 {
        match self {
            Shape::Plug => 1.0,
            Shape::Simple => 1.5,
            Shape::Linear => 2.5,
            Shape::Bagnold => 3.0,
            Shape::ShearBand => 2.5,
        }
    }
}

/// Where on a bond the frequency is evaluated, and which bonds exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BondRule {
    /// ζ = (i + 1)/N, every bond tried.
    #[default]
    Centred,
    /// The seed script: ζ = (i + 1)/(N - 1) (its `linspace` at the upper row), top bond never tried.
    SeedCompat,
}

/// The height ζ at which bond `i` of an `height`-row column is evaluated, for every bond.
pub fn bond_heights(height: usize, rule: BondRule) -> Vec<f64> {
    let denom = match rule {
        BondRule::Centred => height as f64,
        BondRule::SeedCompat => (height.max(2) - 1) as f64,
    };
    (1..height).map(|upper| upper as f64 / denom).collect()
}

/// Swap probability of every bond: `k g(ζ_i)`, with the top bond switched off under
/// [`BondRule::SeedCompat`].
pub fn bond_probabilities(shape: Shape, k: f64, height: usize, rule: BondRule) -> Vec<f64> {
    let mut p: Vec<f64> = bond_heights(height, rule)
        .into_iter()
        .map(|z| k * shape.eval(z))
        .collect();
    if rule == BondRule::SeedCompat {
        if let Some(top) = p.last_mut() {
            *top = 0.0;
        }
    }
    p
}

/// Check a user-supplied vector of bond probabilities: length `height - 1`, each in [0, 1].
pub fn validate_bond_probabilities(p: &[f64], height: usize) -> Result<()> {
    if p.len() + 1 != height {
        return Err(Error::invalid(
            "profile",
            format!(
                "a probability array needs one value per bond, height - 1 = {}, got {}",
                height.saturating_sub(1),
                p.len()
            ),
        ));
    }
    if let Some((i, v)) = p
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && (0.0..=1.0).contains(*v)))
    {
        return Err(Error::invalid(
            "profile",
            format!("bond {i} has probability {v}; every value must lie in [0, 1]"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in Shape::ALL {
            assert_eq!(Shape::from_name(s.name()).unwrap(), s);
        }
        assert!(Shape::from_name("bagnlod").is_err());
    }

    #[test]
    fn centred_heights_are_interfaces() {
        assert_eq!(bond_heights(4, BondRule::Centred), vec![0.25, 0.5, 0.75]);
    }

    #[test]
    fn seed_compat_uses_linspace_and_drops_top_bond() {
        let p = bond_probabilities(Shape::Linear, 1.0, 5, BondRule::SeedCompat);
        assert_eq!(p, vec![0.75, 0.5, 0.25, 0.0]);
        let p = bond_probabilities(Shape::Simple, 0.5, 5, BondRule::SeedCompat);
        assert_eq!(p, vec![0.5, 0.5, 0.5, 0.0]);
    }

    #[test]
    fn bagnold_is_finite_at_the_top() {
        assert_eq!(Shape::Bagnold.eval(1.0 + 1e-17), 0.0);
    }
}
