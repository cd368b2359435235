//! The margins of the balanced start: the count nearest a fraction, and the row and column
//! sums that count gives a lattice.

/// Relative distance from a half-integer below which `fraction · n` counts as the exact half.
const HALF_TOLERANCE: f64 = 1e-9;

/// Cap on that distance in absolute terms, so huge `n` never blurs genuinely distinct values.
const HALF_TOLERANCE_MAX: f64 = 1e-3;

/// The integer nearest to `fraction · n`, clamped to `0..=n`.
///
/// Float artefacts are absorbed: a product within `1e-9` relative (at most `1e-3` absolute)
/// of a half-integer `k + 1/2` is treated as that exact half and rounded up to `k + 1`, and
/// values a few ulp off an integer round to it (`0.1 * 3 * 2000 = 600.0000000000001` gives
/// 600). A NaN fraction gives 0.
pub fn count_for_fraction(fraction: f64, n: usize) -> usize {
    let x = fraction * n as f64;
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    let tolerance = (HALF_TOLERANCE * x.max(1.0)).min(HALF_TOLERANCE_MAX);
    let shifted = x + 0.5;
    let nearest = shifted.round();
    // `shifted` next to an integer means `x` sits on a half: take the upper neighbour.
    let rounded = if (shifted - nearest).abs() <= tolerance {
        nearest
    } else {
        shifted.floor()
    };
    (rounded.min(n as f64)) as usize
}

/// Exact row and column sums of a 0/1 matrix with equal totals.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Margins {
    /// Ones in each row, bottom row first.
    pub row_sums: Vec<usize>,
    /// Ones in each column.
    pub col_sums: Vec<usize>,
}

impl Margins {
    /// Total number of ones (the same over rows and over columns).
    pub fn total(&self) -> usize {
        self.row_sums.iter().sum()
    }

    /// Fraction of ones in the matrix, the realised `phi0`; 0 for an empty shape.
    pub fn fraction(&self) -> f64 {
        let cells = self.row_sums.len() * self.col_sums.len();
        if cells == 0 {
            0.0
        } else {
            self.total() as f64 / cells as f64
        }
    }
}

/// Line `i`'s share when `total` is split over `lines` as evenly as possible: the first
/// `total mod lines` lines get the ceiling of `total / lines`, the rest the floor.
pub(super) fn even_share(total: usize, lines: usize, i: usize) -> usize {
    total / lines + usize::from(i < total % lines)
}

/// `total` split over `lines` by [`even_share`].
fn even_split(total: usize, lines: usize) -> Vec<usize> {
    (0..lines).map(|i| even_share(total, lines, i)).collect()
}

/// Total number of ones of the balanced start; see [`balanced_margins`].
pub fn balanced_total(height: usize, columns: usize, phi0: f64) -> usize {
    let r = count_for_fraction(phi0, columns);
    let c = count_for_fraction(phi0, height);
    // Wide products: this function takes any shape, not only validated ones.
    if height as u128 * r as u128 == columns as u128 * c as u128 {
        height.saturating_mul(r)
    } else {
        count_for_fraction(phi0, height.saturating_mul(columns))
    }
}

/// The margins of the balanced start of a `height × columns` lattice at small fraction `phi0`.
///
/// With `r = count_for_fraction(phi0, columns)` and `c = count_for_fraction(phi0, height)`:
///
/// * if `height · r == columns · c`, every row sums to `r` and every column to `c`;
/// * otherwise the totals are made equal at `T = count_for_fraction(phi0, height · columns)`
///   ones (the count nearest to `phi0` of all cells), spread as evenly as possible: rows sum to
///   `floor(T / height)` or `ceil(T / height)`, columns to `floor(T / columns)` or
///   `ceil(T / columns)`. The ceilings are listed first here; [`balanced`] places them on
///   uniformly random lines.
///
/// `phi0` outside `[0, 1]` is clamped by [`count_for_fraction`]; [`balanced`] rejects it.
///
/// [`balanced`]: super::balanced
pub fn balanced_margins(height: usize, columns: usize, phi0: f64) -> Margins {
    let total = balanced_total(height, columns, phi0);
    Margins {
        row_sums: even_split(total, height),
        col_sums: even_split(total, columns),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_for_fraction_absorbs_float_artefacts() {
        assert_eq!(0.1 * 3.0 * 2000.0, 600.0000000000001);
        assert_eq!(count_for_fraction(0.1 * 3.0, 2000), 600);
        assert_eq!(count_for_fraction(0.1 * 3.0, 10), 3);
        assert_eq!(count_for_fraction(0.1 * 3.0, 5), 2, "1.5 rounds half up");
        // 0.29 * 50 = 14.499999999999998 in doubles: still the half, so up.
        assert_eq!(0.29 * 50.0, 14.499999999999998);
        assert_eq!(count_for_fraction(0.29, 50), 15);
        assert_eq!(count_for_fraction(0.58, 25), 15);
        assert_eq!(count_for_fraction(0.5, 3), 2);
        assert_eq!(count_for_fraction(0.5, 1), 1);
        assert_eq!(count_for_fraction(0.4999, 1), 0);
        assert_eq!(count_for_fraction(0.34, 10), 3);
        assert_eq!(count_for_fraction(0.36, 10), 4);
    }

    #[test]
    fn count_for_fraction_stays_in_range_and_exact_for_huge_n() {
        assert_eq!(count_for_fraction(0.0, 100), 0);
        assert_eq!(count_for_fraction(1.0, 100), 100);
        assert_eq!(count_for_fraction(-0.5, 100), 0);
        assert_eq!(count_for_fraction(1.5, 100), 100);
        assert_eq!(count_for_fraction(f64::NAN, 100), 0);
        assert_eq!(count_for_fraction(0.5, 0), 0);
        // The absolute cap keeps x.3 from being mistaken for a half on huge counts.
        let n = 1usize << 40;
        assert_eq!(count_for_fraction(0.3 / n as f64 + 0.25, n), n / 4);
        assert_eq!(count_for_fraction(1.0, n), n);
    }

    #[test]
    fn even_split_puts_ceilings_first() {
        assert_eq!(even_split(7, 3), vec![3, 2, 2]);
        assert_eq!(even_split(6, 3), vec![2, 2, 2]);
        assert_eq!(even_split(0, 2), vec![0, 0]);
        assert!(even_split(5, 0).is_empty());
    }
}
