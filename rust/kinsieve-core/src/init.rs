//! Initial lattices: the exact balanced start and the layered starts.
//!
//! Row 0 is the bottom of the column and a one marks a small particle.
//!
//! The balanced start has exact margins: every row holds the same number of
//! small particles and so does every column, whenever the lattice shape allows it. It is drawn
//! uniformly among all 0/1 matrices with those margins: a band construction gives one valid
//! matrix without search, random row and column permutations decide which lines carry the
//! larger count when the margins cannot all be equal, and Curveball trades (Strona et al. 2014,
//! uniform stationary distribution by Carstens 2015) randomise it along rows and columns.
//!
//! All random integers are drawn here from the raw 64-bit output of the init stream with
//! explicit code (Lemire's multiply-and-reject, Fisher–Yates), not through `rand`'s
//! distribution helpers, so a seed keeps giving the same lattice across `rand` releases.

use crate::bitmatrix::BitMatrix;
use crate::error::{Error, Result};
use crate::memory::check_size;
use crate::rng::{stream, Purpose, StreamRng};
use rand::Rng;
use rayon::prelude::*;

/// Default number of Curveball trades per line, applied along rows (`trades_per_line × height`
/// trades) and then along columns (`trades_per_line × columns` trades).
///
/// Every trade involves two lines, so each line takes part in `2 × trades_per_line` trades per
/// direction. On the exactly enumerated small cases (6 × 6 with all sums 2 has
/// 67,950 matrices) the chi-square test already rejects one trade per line but accepts two;
/// ten leaves a wide margin for larger lattices at a cost of tens of milliseconds for
/// 200 × 8192.
pub const TRADES_PER_LINE: usize = 10;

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

/// `total` split over `lines` as evenly as possible: the first `total mod lines` lines get
/// the ceiling of `total / lines`, the rest the floor.
fn even_split(total: usize, lines: usize) -> Vec<usize> {
    if lines == 0 {
        return Vec::new();
    }
    let (base, extra) = (total / lines, total % lines);
    (0..lines).map(|i| base + usize::from(i < extra)).collect()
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
pub fn balanced_margins(height: usize, columns: usize, phi0: f64) -> Margins {
    let r = count_for_fraction(phi0, columns);
    let c = count_for_fraction(phi0, height);
    // Wide products: this function takes any shape, not only validated ones.
    if height as u128 * r as u128 == columns as u128 * c as u128 {
        return Margins {
            row_sums: vec![r; height],
            col_sums: vec![c; columns],
        };
    }
    let total = count_for_fraction(phi0, height.saturating_mul(columns));
    Margins {
        row_sums: even_split(total, height),
        col_sums: even_split(total, columns),
    }
}

/// A balanced start with the default [`TRADES_PER_LINE`]; see [`balanced_with_trades`].
pub fn balanced(height: usize, columns: usize, phi0: f64, seed: u64) -> Result<BitMatrix> {
    balanced_with_trades(height, columns, phi0, seed, TRADES_PER_LINE)
}

/// A `height × columns` lattice drawn uniformly among the 0/1 matrices whose row sums and
/// column sums are [`balanced_margins`] up to which rows and columns take the larger sums.
///
/// Deterministic in `seed` (the [`Purpose::Init`] stream). `trades_per_line` sets the length
/// of the Curveball randomisation (see [`TRADES_PER_LINE`]); 0 leaves the permuted band start.
///
/// # Errors
/// `phi0` not finite or outside `[0, 1]`, `height` or `columns` 0, or a lattice too large to
/// allocate.
pub fn balanced_with_trades(
    height: usize,
    columns: usize,
    phi0: f64,
    seed: u64,
    trades_per_line: usize,
) -> Result<BitMatrix> {
    validate(height, columns, phi0)?;
    let margins = balanced_margins(height, columns, phi0);
    let mut rng = stream(seed, Purpose::Init, 0);
    let mut row_sums = margins.row_sums;
    shuffle(&mut row_sums, &mut rng);
    let mut column_of = (0..columns).collect::<Vec<_>>();
    shuffle(&mut column_of, &mut rng);
    let mut m = band(&row_sums, &column_of);
    curveball(&mut m, trades_per_line, &mut rng);
    Ok(m)
}

fn validate(height: usize, columns: usize, phi0: f64) -> Result<()> {
    if !phi0.is_finite() || !(0.0..=1.0).contains(&phi0) {
        return Err(Error::invalid(
            "phi0",
            format!("must be a finite number in [0, 1], got {phi0}"),
        ));
    }
    if height == 0 {
        return Err(Error::invalid("height", "must be at least 1, got 0"));
    }
    if columns == 0 {
        return Err(Error::invalid("columns", "must be at least 1, got 0"));
    }
    // The lattice and its transpose (used for the column trades) are alive together.
    let words = |rows: usize, cols: usize| rows as u128 * cols.div_ceil(64) as u128;
    let bytes = 8 * (words(height, columns) + words(columns, height));
    check_size("initial lattice", "columns", bytes)
}

/// The band construction: row `i` holds `row_sums[i]` ones at consecutive cyclic positions
/// starting where row `i - 1` ended, and position `p` is column `column_of[p]`.
///
/// The band wraps around the positions `total / columns` times and covers the first
/// `total mod columns` once more, so position sums are the even split of the total.
/// Requires every `row_sums[i] <= column_of.len()` (a row never meets a position twice).
fn band(row_sums: &[usize], column_of: &[usize]) -> BitMatrix {
    let columns = column_of.len();
    let mut m = BitMatrix::new(row_sums.len(), columns);
    let mut position = 0;
    for (row, &count) in row_sums.iter().enumerate() {
        for _ in 0..count {
            m.set(row, column_of[position], true);
            position = if position + 1 == columns {
                0
            } else {
                position + 1
            };
        }
    }
    m
}

/// Randomise `m` in place keeping every row and column sum: `trades_per_line × rows`
/// Curveball trades between rows, then `trades_per_line × cols` between columns.
///
/// The trades come in global rounds (Carstens, Berger & Strona 2018): each round pairs all
/// lines at random and trades every pair, in parallel. A round is a product of commuting
/// symmetric moves, so the chain is symmetric and uniform in the limit, and the row trades
/// alone already connect the set of matrices with these margins (Carstens 2015); the column
/// trades (the same move on the transpose) add in one step rearrangements that row trades
/// reach only through several. `2 × trades_per_line` rounds give every line the same number of
/// trades, on average, as `trades_per_line × lines` trades between random pairs. Each pair
/// trades with its own stream keyed by a word of `rng`, so the result does not depend on the
/// number of threads.
pub fn curveball(m: &mut BitMatrix, trades_per_line: usize, rng: &mut StreamRng) {
    trade_rows(m, trades_per_line, rng);
    let mut t = m.transpose();
    trade_rows(&mut t, trades_per_line, rng);
    *m = t.transpose();
}

/// `2 × trades_per_line` global rounds of Curveball trades between the rows of `m`.
fn trade_rows(m: &mut BitMatrix, trades_per_line: usize, rng: &mut StreamRng) {
    let rows = m.rows();
    if rows < 2 {
        return;
    }
    let words = m.words().len();
    let mut order: Vec<usize> = (0..rows).collect();
    for _ in 0..2 * trades_per_line {
        shuffle(&mut order, rng);
        let round_key = rng.next_u64();
        let mut lines: Vec<Option<&mut [u64]>> = m.rows_mut().map(Some).collect();
        let pairs: Vec<(&mut [u64], &mut [u64])> = order
            .chunks_exact(2)
            .map(|ab| {
                let a = lines[ab[0]].take().expect("each row is paired once");
                let b = lines[ab[1]].take().expect("each row is paired once");
                (a, b)
            })
            .collect();
        let trade_pair = |scratch: &mut Vec<usize>, (i, (a, b)): (usize, (&mut [u64], _))| {
            trade(
                a,
                b,
                scratch,
                &mut stream(round_key, Purpose::Init, i as u64),
            );
        };
        if words < PARALLEL_WORDS {
            let mut scratch = Vec::new();
            pairs
                .into_iter()
                .enumerate()
                .for_each(|pair| trade_pair(&mut scratch, pair));
        } else {
            pairs
                .into_par_iter()
                .enumerate()
                .for_each_init(Vec::new, trade_pair);
        }
    }
}

/// Below this many words a round is traded on the calling thread: waking the pool would cost
/// more than the trades. Either way every pair uses the same stream, so the result is the same.
const PARALLEL_WORDS: usize = 1 << 14;

/// One Curveball trade between rows `a` and `b`: the common ones stay, and the columns where
/// exactly one row has a one are dealt back uniformly at random in the old counts.
///
/// Only the smaller share is drawn (a uniform subset of the disputed columns by a partial
/// Fisher–Yates shuffle); the other row receives the complement.
fn trade(a: &mut [u64], b: &mut [u64], positions: &mut Vec<usize>, rng: &mut StreamRng) {
    let only_a: usize = a
        .iter()
        .zip(&*b)
        .map(|(x, y)| (x & !y).count_ones() as usize)
        .sum();
    let disputed = disputed_positions(a, b, positions);
    if only_a == 0 || only_a == disputed {
        // One row owns every disputed column: each deal reproduces the current rows.
        return;
    }
    let drawn = only_a.min(disputed - only_a);
    for i in 0..drawn {
        let j = i + below(rng, disputed - i);
        positions.swap(i, j);
    }
    // The receiver of the drawn columns starts with the common ones, the giver with all.
    let (receiver, giver) = if drawn == only_a { (a, b) } else { (b, a) };
    for (r, g) in receiver.iter_mut().zip(giver.iter_mut()) {
        let both = *r & *g;
        *g |= *r;
        *r = both;
    }
    for &p in &positions[..drawn] {
        let (word, bit) = (p / 64, p % 64);
        receiver[word] |= 1 << bit;
        giver[word] &= !(1 << bit);
    }
}

/// Fill `positions` with the columns where exactly one of `a`, `b` has a one; return how many.
fn disputed_positions(a: &[u64], b: &[u64], positions: &mut Vec<usize>) -> usize {
    positions.clear();
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let mut d = x ^ y;
        while d != 0 {
            positions.push(k * 64 + d.trailing_zeros() as usize);
            d &= d - 1;
        }
    }
    positions.len()
}

/// A uniform integer in `0..n` (`n >= 1`), exact: Lemire's multiply-and-reject method, which
/// needs a division only in the rare draws that land near a rejection.
fn below(rng: &mut StreamRng, n: usize) -> usize {
    let n = n as u64;
    let mut wide = u128::from(rng.next_u64()) * u128::from(n);
    if (wide as u64) < n {
        // Low halves below `2^64 mod n` (< n) are the few that would bias the result.
        let threshold = n.wrapping_neg() % n;
        while (wide as u64) < threshold {
            wide = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (wide >> 64) as usize
}

/// Fisher–Yates shuffle with [`below`].
fn shuffle<T>(items: &mut [T], rng: &mut StreamRng) {
    for i in (1..items.len()).rev() {
        items.swap(i, below(rng, i + 1));
    }
}

/// Pure small particles in the top `small_rows_on_top` rows, pure large below.
///
/// # Panics
/// When `small_rows_on_top > height`.
pub fn layered(height: usize, columns: usize, small_rows_on_top: usize) -> BitMatrix {
    assert!(
        small_rows_on_top <= height,
        "{small_rows_on_top} small rows do not fit in a height of {height}"
    );
    let mut m = BitMatrix::new(height, columns);
    (height - small_rows_on_top..height).for_each(|row| m.fill_row(row));
    m
}

/// The mirror of [`layered`]: pure small in the bottom `small_rows_at_bottom` rows, pure large
/// on top (the fully segregated end state).
///
/// # Panics
/// When `small_rows_at_bottom > height`.
pub fn layered_small_bottom(
    height: usize,
    columns: usize,
    small_rows_at_bottom: usize,
) -> BitMatrix {
    assert!(
        small_rows_at_bottom <= height,
        "{small_rows_at_bottom} small rows do not fit in a height of {height}"
    );
    let mut m = BitMatrix::new(height, columns);
    (0..small_rows_at_bottom).for_each(|row| m.fill_row(row));
    m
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

    #[test]
    fn band_realises_even_column_sums_under_any_column_order() {
        let row_sums = [5, 4, 5, 4, 5];
        let column_of = [3, 0, 6, 1, 5, 2, 4];
        let m = band(&row_sums, &column_of);
        for (r, &s) in row_sums.iter().enumerate() {
            assert_eq!(m.row_count(r), s);
        }
        // 23 ones over 7 positions: the first two positions get 4, the rest 3.
        let counts = m.col_counts();
        for (p, &col) in column_of.iter().enumerate() {
            assert_eq!(counts[col], if p < 2 { 4 } else { 3 });
        }
    }

    #[test]
    fn trade_keeps_counts_and_common_ones() {
        let mut rng = stream(3, Purpose::Init, 0);
        let mut scratch = Vec::new();
        let (a0, b0) = ([0b1011_0110u64, 0xF0F0], [0b0110_1101u64, 0x0FF0]);
        let (mut a, mut b) = (a0, b0);
        let mut outcomes = std::collections::HashSet::new();
        for _ in 0..200 {
            trade(&mut a, &mut b, &mut scratch, &mut rng);
            for k in 0..2 {
                assert_eq!(a[k] & b[k], a0[k] & b0[k], "common ones stay");
                assert_eq!(a[k] | b[k], a0[k] | b0[k], "no column gains or loses");
            }
            let ones = |w: &[u64; 2]| w[0].count_ones() + w[1].count_ones();
            assert_eq!((ones(&a), ones(&b)), (ones(&a0), ones(&b0)));
            outcomes.insert(a);
        }
        assert!(outcomes.len() > 50, "trades explore the deals");
    }

    #[test]
    fn below_is_in_range_and_hits_every_value() {
        let mut rng = stream(1, Purpose::Init, 9);
        let mut seen = [0usize; 7];
        for _ in 0..7000 {
            seen[below(&mut rng, 7)] += 1;
        }
        assert!(seen.iter().all(|&s| (850..1150).contains(&s)), "{seen:?}");
        assert_eq!(below(&mut rng, 1), 0);
    }

    #[test]
    fn layered_starts_put_small_where_asked() {
        let top = layered(5, 70, 2);
        let bottom = layered_small_bottom(5, 70, 2);
        let rows = |m: &BitMatrix| (0..5).map(|r| m.row_count(r)).collect::<Vec<_>>();
        assert_eq!(rows(&top), vec![0, 0, 0, 70, 70]);
        assert_eq!(rows(&bottom), vec![70, 70, 0, 0, 0]);
        assert_eq!(layered(3, 4, 0).count_ones(), 0);
        assert_eq!(layered(3, 4, 3).count_ones(), 12);
    }

    #[test]
    #[should_panic(expected = "do not fit")]
    fn layered_refuses_more_small_rows_than_the_height() {
        layered(3, 4, 4);
    }
}
