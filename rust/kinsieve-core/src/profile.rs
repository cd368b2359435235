//! Shear profiles: the percolation frequency f(ζ) = k g(ζ) and its value on each bond.
//!
//! Bond `i` joins rows `i` and `i + 1` (row 0 at the bottom). By default f is taken at the
//! bond's own height ζ = (i + 1)/N, the interface between the two row cells. The seed script
//! instead evaluates its vector `V` on `linspace(0, 1, N)` at the upper row of the pair and
//! never tries the top bond; [`BondRule::SeedCompat`] reproduces that.

use crate::error::{short, Error, Result};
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
    /// walls cannot produce a NaN (√ of a tiny negative number). Heights from a caller are
    /// checked first with [`check_heights`], which refuses real excursions.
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

    /// g at every height of `zeta`, checked by [`check_heights`] and allocated fallibly: a
    /// request too large for memory is [`Error::TooLarge`], never an abort.
    pub fn values(self, zeta: &[f64]) -> Result<Vec<f64>> {
        check_heights(zeta.iter().copied())?;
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

/// How far outside [0, 1] a height ζ may lie and still be the wall it rounds to: a few ulps
/// of 1, what computing ζ as a difference or ratio of heights leaves.
pub const HEIGHT_ROUND_OFF: f64 = 4.0 * f64::EPSILON;

/// Refuse heights ζ outside [0, 1] (NaN included) beyond [`HEIGHT_ROUND_OFF`], naming the
/// first: a shape is defined on the column only, and clamping them would return the wall's
/// value for any height at all.
pub fn check_heights(zeta: impl IntoIterator<Item = f64>) -> Result<()> {
    let allowed = -HEIGHT_ROUND_OFF..=1.0 + HEIGHT_ROUND_OFF;
    match zeta
        .into_iter()
        .enumerate()
        .find(|(_, z)| !allowed.contains(z))
    {
        Some((i, z)) => Err(Error::invalid(
            "zeta",
            format!(
                "zeta[{i}] = {}; heights must lie in [0, 1] (0 the bottom, 1 the surface)",
                short(z)
            ),
        )),
        None => Ok(()),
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

/// Refuse (naming `height`) a column of `height` rows whose bond values would not fit in the
/// memory available, before they are made: a run's spec checks its lattice's size, but its
/// bond probabilities are made first.
pub fn check_bond_count(height: usize) -> Result<()> {
    let bytes = height.saturating_sub(1) as u128 * std::mem::size_of::<f64>() as u128;
    crate::memory::check_size("the bond probabilities", "height", bytes)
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
            format!(
                "bond {i} has probability {}; every value must lie in [0, 1]",
                short(*v)
            ),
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

    #[test]
    fn heights_outside_the_column_are_refused_beyond_round_off() {
        let round_off = [-f64::EPSILON, 1.0 + 2.0 * f64::EPSILON, -1e-300, -0.0];
        assert!(check_heights([0.0, 1.0].into_iter().chain(round_off)).is_ok());
        assert_eq!(Shape::Bagnold.eval(1.0 + 2.0 * f64::EPSILON), 0.0);
        for (bad, shown) in [
            (1.5, "1.5"),
            (-1.0, "-1"),
            (f64::NAN, "NaN"),
            (-1e-12, "-1e-12"),
        ] {
            let message = check_heights([0.5, bad]).unwrap_err().to_string();
            assert!(
                message.contains(&format!("zeta[1] = {shown};")),
                "{message}"
            );
        }
        assert!(check_heights([1.0 + 1e-12]).is_err());
    }
}
