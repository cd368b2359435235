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

use std::ops::ControlFlow;

use crate::bitmatrix::BitMatrix;
use crate::error::{Error, Result};
use crate::memory::{check_size, filled_vec};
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

/// Line `i`'s share when `total` is split over `lines` as evenly as possible: the first
/// `total mod lines` lines get the ceiling of `total / lines`, the rest the floor.
fn even_share(total: usize, lines: usize, i: usize) -> usize {
    total / lines + usize::from(i < total % lines)
}

/// `total` split over `lines` by [`even_share`].
fn even_split(total: usize, lines: usize) -> Vec<usize> {
    (0..lines).map(|i| even_share(total, lines, i)).collect()
}

/// Total number of ones of the balanced start; see [`balanced_margins`].
fn balanced_total(height: usize, columns: usize, phi0: f64) -> usize {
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
pub fn balanced_margins(height: usize, columns: usize, phi0: f64) -> Margins {
    let total = balanced_total(height, columns, phi0);
    Margins {
        row_sums: even_split(total, height),
        col_sums: even_split(total, columns),
    }
}

/// Where the balanced initialiser is, handed to its progress callback between Curveball
/// rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InitProgress {
    /// Rounds of trades done.
    pub rounds_done: u64,
    /// Rounds of trades in all (row rounds and column rounds).
    pub rounds: u64,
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
    balanced_with_progress(height, columns, phi0, seed, trades_per_line, |_| {
        ControlFlow::Continue(())
    })
}

/// [`balanced_with_trades`], calling `progress` before the first Curveball round and after
/// every round; a `Break` stops the work with [`Error::Interrupted`].
///
/// # Errors
/// Those of [`balanced_with_trades`], and [`Error::Interrupted`].
pub fn balanced_with_progress(
    height: usize,
    columns: usize,
    phi0: f64,
    seed: u64,
    trades_per_line: usize,
    mut progress: impl FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<BitMatrix> {
    validate(height, columns, phi0)?;
    if fits_u32(height, columns) {
        build::<u32>(height, columns, phi0, seed, trades_per_line, &mut progress)
    } else {
        build::<usize>(height, columns, phi0, seed, trades_per_line, &mut progress)
    }
}

/// The balanced start with line indices stored as `I` (`u32` whenever they fit: half the
/// memory and cache traffic of `usize`, the same numbers).
fn build<I: LineIndex>(
    height: usize,
    columns: usize,
    phi0: f64,
    seed: u64,
    trades_per_line: usize,
    progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<BitMatrix> {
    let total = balanced_total(height, columns, phi0);
    let mut rng = stream(seed, Purpose::Init, 0);
    let mut row_sums = filled_vec(WHAT, "columns", height, I::new(0))?;
    for (i, sum) in row_sums.iter_mut().enumerate() {
        *sum = I::new(even_share(total, height, i));
    }
    shuffle(&mut row_sums, &mut rng);
    let mut column_of = identity::<I>(columns)?;
    shuffle(&mut column_of, &mut rng);
    let mut m = band(&row_sums, &column_of)?;
    drop((row_sums, column_of));
    curveball_with_progress::<I>(&mut m, trades_per_line, &mut rng, progress)?;
    Ok(m)
}

/// Whether every line index and count of a `height × columns` start fits in a `u32`.
fn fits_u32(height: usize, columns: usize) -> bool {
    height.max(columns) <= u32::MAX as usize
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
    check_size(
        WHAT,
        "columns",
        peak_bytes(height, columns, rayon::current_num_threads()),
    )
}

/// The most memory the balanced initialiser holds at once for a `height × columns` start
/// traded on `threads` threads: the largest sum over the allocations alive together in any
/// of its phases.
pub fn peak_bytes(height: usize, columns: usize, threads: usize) -> u128 {
    let index = if fits_u32(height, columns) { 4 } else { 8 };
    let (h, c) = (height as u128, columns as u128);
    // The row-major lattice and its transpose, in bytes.
    let matrix = 8 * h * columns.div_ceil(64) as u128;
    let transpose = 8 * c * height.div_ceil(64) as u128;
    // Trading `lines` lines of `line_words` words: their order (and its inverse afterwards),
    // the pairing of rows that are traded where they lie, and one list of disputed positions
    // per thread.
    let trading = |lines: u128, line_words: usize, line_bits: u128| {
        let pairing = if line_words > PHYSICAL_MAX_WORDS {
            lines * 16 + lines / 2 * 32
        } else {
            0
        };
        2 * lines * index + pairing + threads as u128 * (line_bits + 8) * index
    };
    // The band: row sums, column order, and one start position per task of rows.
    let band = matrix + (h + c) * index + h / BAND_ROWS_PER_TASK as u128 * 8 + 8;
    let rows = matrix + trading(h, columns.div_ceil(64), c);
    let columns_phase = transpose + trading(c, height.div_ceil(64), h);
    // Each transpose holds the source (and its line order) and the result.
    let to_columns = matrix + 2 * h * index + transpose;
    let back = transpose + 2 * c * index + matrix;
    [band, rows, columns_phase, to_columns, back]
        .into_iter()
        .max()
        .unwrap_or(0)
}

/// The band construction: row `i` holds `row_sums[i]` ones at consecutive cyclic positions
/// starting where row `i - 1` ended, and position `p` is column `column_of[p]`.
///
/// The band wraps around the positions `total / columns` times and covers the first
/// `total mod columns` once more, so position sums are the even split of the total.
/// Requires every `row_sums[i] <= column_of.len()` (a row never meets a position twice).
fn band<I: LineIndex>(row_sums: &[I], column_of: &[I]) -> Result<BitMatrix> {
    let columns = column_of.len();
    let mut m = BitMatrix::try_new(row_sums.len(), columns, WHAT)?;
    let w = m.words_per_row();
    // Where each task's first row starts: the ones before it, counted cyclically.
    let mut starts = filled_vec(
        WHAT,
        "columns",
        row_sums.len().div_ceil(BAND_ROWS_PER_TASK),
        0,
    )?;
    let mut position = 0;
    for (start, sums) in starts.iter_mut().zip(row_sums.chunks(BAND_ROWS_PER_TASK)) {
        *start = position;
        for &count in sums {
            position = (position + count.get()) % columns;
        }
    }
    let fill = |((rows, sums), &start): ((&mut [u64], &[I]), &usize)| {
        let mut position = start;
        for (row, &count) in rows.chunks_exact_mut(w).zip(sums) {
            for _ in 0..count.get() {
                let column = column_of[position].get();
                row[column / 64] |= 1 << (column % 64);
                position = if position + 1 == columns {
                    0
                } else {
                    position + 1
                };
            }
        }
    };
    let task_words = w * BAND_ROWS_PER_TASK;
    if m.words().len() < PARALLEL_WORDS {
        m.words_mut()
            .chunks_mut(task_words)
            .zip(row_sums.chunks(BAND_ROWS_PER_TASK))
            .zip(&starts)
            .for_each(fill);
    } else {
        m.words_mut()
            .par_chunks_mut(task_words)
            .zip(row_sums.par_chunks(BAND_ROWS_PER_TASK))
            .zip(&starts)
            .for_each(fill);
    }
    Ok(m)
}

/// Rows of the band built per parallel task; each task needs its start position stored.
const BAND_ROWS_PER_TASK: usize = 64;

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
///
/// # Errors
/// [`Error::TooLarge`] when the transpose or the line orders cannot be allocated.
pub fn curveball(m: &mut BitMatrix, trades_per_line: usize, rng: &mut StreamRng) -> Result<()> {
    let mut go_on = |_| ControlFlow::Continue(());
    if fits_u32(m.rows(), m.cols()) {
        curveball_with_progress::<u32>(m, trades_per_line, rng, &mut go_on)
    } else {
        curveball_with_progress::<usize>(m, trades_per_line, rng, &mut go_on)
    }
}

/// [`curveball`] with progress reports between rounds.
fn curveball_with_progress<I: LineIndex>(
    m: &mut BitMatrix,
    trades_per_line: usize,
    rng: &mut StreamRng,
    progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<()> {
    let rounds_per_direction = 2 * trades_per_line as u64;
    let directions = u64::from(m.rows() >= 2) + u64::from(m.cols() >= 2);
    let mut rounds = Rounds::new(rounds_per_direction * directions, progress);
    rounds.report()?;
    if trades_per_line == 0 {
        return Ok(());
    }
    let row_order = trade_lines::<I>(m, trades_per_line, rng, &mut rounds)?;
    // With fewer than two columns the transpose has nothing to trade, but it still puts the
    // rows back in their order on the way back.
    let mut t = transpose_in_line_order(m, row_order)?;
    let column_order = trade_lines::<I>(&mut t, trades_per_line, rng, &mut rounds)?;
    *m = transpose_in_line_order(&mut t, column_order)?;
    Ok(())
}

/// What the initialiser's allocations are called in a [`Error::TooLarge`].
const WHAT: &str = "the balanced initial lattice";

/// The transpose of `m` with its rows put back in line order (`order[p]` is the line held in
/// row `p`; `None` when they are in order). Frees `m`'s storage before returning.
fn transpose_in_line_order<I: LineIndex>(
    m: &mut BitMatrix,
    order: Option<Vec<I>>,
) -> Result<BitMatrix> {
    let t = match order {
        Some(order) => {
            let position_of = inverse(&order)?;
            drop(order);
            m.transpose_rows_in_order(|r| position_of[r].get(), WHAT)?
        }
        None => m.transpose_rows_in_order(|r| r, WHAT)?,
    };
    *m = BitMatrix::new(0, 0);
    Ok(t)
}

/// Counts rounds of trades and hands them to the progress callback (both initialisers).
pub(crate) struct Rounds<'a> {
    pub(crate) done: u64,
    total: u64,
    progress: &'a mut dyn FnMut(InitProgress) -> ControlFlow<()>,
}

impl<'a> Rounds<'a> {
    /// `total` rounds to come, none done.
    pub(crate) fn new(
        total: u64,
        progress: &'a mut dyn FnMut(InitProgress) -> ControlFlow<()>,
    ) -> Rounds<'a> {
        Rounds {
            done: 0,
            total,
            progress,
        }
    }

    /// Tell the callback where the trades are; its `Break` is [`Error::Interrupted`].
    pub(crate) fn report(&mut self) -> Result<()> {
        let at = InitProgress {
            rounds_done: self.done,
            rounds: self.total,
        };
        match (self.progress)(at) {
            ControlFlow::Continue(()) => Ok(()),
            ControlFlow::Break(()) => Err(Error::Interrupted),
        }
    }

    fn finish_one(&mut self) -> Result<()> {
        self.done += 1;
        self.report()
    }
}

/// Rows of at most this many words are moved along with their line order, so that the pairs
/// of a round lie next to each other; longer rows are traded where they lie (few of them).
const PHYSICAL_MAX_WORDS: usize = 32;

/// Pairs of rows traded per parallel task when the rows lie in pair order.
const PAIRS_PER_TASK: usize = 1024;

/// `2 × trades_per_line` global rounds of Curveball trades between the rows of `m`.
///
/// Round by round the line order is shuffled and the lines at positions `2i` and `2i + 1`
/// trade with stream `i` of the round's key. Short rows are moved with the order, so that row
/// `p` holds line `order[p]` and every pair is adjacent in memory; the returned order says
/// where each line ended up (`None`: rows were traded in place and are still in order).
fn trade_lines<I: LineIndex>(
    m: &mut BitMatrix,
    trades_per_line: usize,
    rng: &mut StreamRng,
    rounds: &mut Rounds<'_>,
) -> Result<Option<Vec<I>>> {
    let (lines, line_words) = (m.rows(), m.words_per_row());
    if lines < 2 {
        return Ok(None);
    }
    let mut order = identity::<I>(lines)?;
    let physical = line_words <= PHYSICAL_MAX_WORDS;
    for _ in 0..2 * trades_per_line {
        if physical {
            shuffle_rows(m, &mut order, rng);
            trade_adjacent_pairs::<I>(m, rng.next_u64());
        } else {
            shuffle(&mut order, rng);
            trade_pairs_in_place(m, &order, rng.next_u64());
        }
        rounds.finish_one()?;
    }
    Ok(physical.then_some(order))
}

/// Below this many words a round is traded on the calling thread: waking the pool would cost
/// more than the trades. Either way every pair uses the same stream, so the result is the same.
const PARALLEL_WORDS: usize = 1 << 14;

/// Trade rows `2i` and `2i + 1` of `m` for every `i`, pair `i` with stream `i` of `round_key`.
fn trade_adjacent_pairs<I: LineIndex>(m: &mut BitMatrix, round_key: u64) {
    let w = m.words_per_row();
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let trade_task = |scratch: &mut Vec<I>, (task, rows): (usize, &mut [u64])| {
        for (k, pair) in rows.chunks_exact_mut(2 * w).enumerate() {
            let (a, b) = pair.split_at_mut(w);
            let i = task * PAIRS_PER_TASK + k;
            trade(
                a,
                b,
                scratch,
                &mut stream(round_key, Purpose::Init, i as u64),
            );
        }
    };
    let task_words = 2 * w * PAIRS_PER_TASK;
    if parallel {
        m.words_mut()
            .par_chunks_mut(task_words)
            .enumerate()
            .for_each_init(Vec::new, trade_task);
    } else {
        let mut scratch = Vec::new();
        m.words_mut()
            .chunks_mut(task_words)
            .enumerate()
            .for_each(|task| trade_task(&mut scratch, task));
    }
}

/// Trade rows `order[2i]` and `order[2i + 1]` of `m` where they lie, pair `i` with stream `i`
/// of `round_key`.
fn trade_pairs_in_place<I: LineIndex>(m: &mut BitMatrix, order: &[I], round_key: u64) {
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let mut lines: Vec<Option<&mut [u64]>> = m.rows_mut().map(Some).collect();
    let pairs: Vec<(&mut [u64], &mut [u64])> = order
        .chunks_exact(2)
        .map(|ab| {
            let a = lines[ab[0].get()].take().expect("each row is paired once");
            let b = lines[ab[1].get()].take().expect("each row is paired once");
            (a, b)
        })
        .collect();
    let trade_pair = |scratch: &mut Vec<I>, (i, (a, b)): (usize, (&mut [u64], _))| {
        trade(
            a,
            b,
            scratch,
            &mut stream(round_key, Purpose::Init, i as u64),
        );
    };
    if parallel {
        pairs
            .into_par_iter()
            .enumerate()
            .for_each_init(Vec::new, trade_pair);
    } else {
        let mut scratch = Vec::new();
        pairs
            .into_iter()
            .enumerate()
            .for_each(|pair| trade_pair(&mut scratch, pair));
    }
}

/// One Curveball trade between rows `a` and `b`: the common ones stay, and the columns where
/// exactly one row has a one are dealt back uniformly at random in the old counts.
///
/// Only the smaller share is drawn (a uniform subset of the disputed columns by a partial
/// Fisher–Yates shuffle); the other row receives the complement.
fn trade<I: LineIndex>(a: &mut [u64], b: &mut [u64], positions: &mut Vec<I>, rng: &mut StreamRng) {
    let (only_a, disputed) = a
        .iter()
        .zip(&*b)
        .fold((0, 0), |(only_a, disputed), (x, y)| {
            (
                only_a + (x & !y).count_ones() as usize,
                disputed + (x ^ y).count_ones() as usize,
            )
        });
    if only_a == 0 || only_a == disputed {
        // One row owns every disputed column: each deal reproduces the current rows.
        return;
    }
    disputed_positions(a, b, disputed, positions);
    let drawn = only_a.min(disputed - only_a);
    // The generator and the slice in locals: the hot loop keeps them in registers.
    let mut local = rng.clone();
    let shuffled = &mut positions[..disputed];
    for i in 0..drawn {
        let j = i + below(&mut local, disputed - i);
        shuffled.swap(i, j);
    }
    *rng = local;
    // The receiver of the drawn columns ends with the common ones C plus the drawn S, the
    // giver with C plus the other disputed D \ S. With a := D and b := C, setting the drawn
    // bits in b (one write each) makes b = C | S, and then a ^ b = C | (D \ S).
    for (x, y) in a.iter_mut().zip(b.iter_mut()) {
        let common = *x & *y;
        *x ^= *y;
        *y = common;
    }
    for p in &positions[..drawn] {
        let p = p.get();
        b[p / 64] |= 1 << (p % 64);
    }
    if drawn == only_a {
        // a receives.
        for (x, y) in a.iter_mut().zip(b.iter_mut()) {
            let giver = *x ^ *y;
            *x = *y;
            *y = giver;
        }
    } else {
        for (x, y) in a.iter_mut().zip(b.iter()) {
            *x ^= *y;
        }
    }
}

/// Fill `positions` with the `disputed` columns where exactly one of `a`, `b` has a one, in
/// increasing order.
///
/// A byte at a time: a table gives the offsets of the byte's ones, all eight slots are
/// written (the unused ones are overwritten next), and the count advances. That is a few
/// instructions per byte instead of a dependent chain per one.
fn disputed_positions<I: LineIndex>(a: &[u64], b: &[u64], disputed: usize, positions: &mut Vec<I>) {
    positions.clear();
    // Exactly: the memory estimate counts one line's worth of positions per thread.
    positions.reserve_exact(disputed + 8);
    positions.resize(disputed + 8, I::new(0));
    let mut n = 0;
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let d = x ^ y;
        if d == 0 {
            continue;
        }
        for (byte, value) in d.to_le_bytes().into_iter().enumerate() {
            let base = k * 64 + byte * 8;
            let slots = &mut positions[n..n + 8];
            for (slot, &offset) in slots.iter_mut().zip(&ONES_OF_BYTE[value as usize]) {
                *slot = I::new(base + offset as usize);
            }
            n += value.count_ones() as usize;
        }
    }
    positions.truncate(disputed);
}

/// For every byte value, the positions of its ones, lowest first (the rest of the entry is
/// unused padding).
const ONES_OF_BYTE: [[u8; 8]; 256] = {
    let mut table = [[0u8; 8]; 256];
    let mut value = 0;
    while value < 256 {
        let (mut bit, mut n) = (0, 0);
        while bit < 8 {
            if value >> bit & 1 == 1 {
                table[value][n] = bit as u8;
                n += 1;
            }
            bit += 1;
        }
        value += 1;
    }
    table
};

/// A uniform integer in `0..n` (`n >= 1`), exact: Lemire's multiply-and-reject method, which
/// needs a division only in the rare draws that land near a rejection.
pub(crate) fn below(rng: &mut StreamRng, n: usize) -> usize {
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
pub(crate) fn shuffle<T>(items: &mut [T], rng: &mut StreamRng) {
    fisher_yates(items.len(), rng, |i, j| items.swap(i, j));
}

/// The swaps of a Fisher–Yates shuffle of `n` items: `swap(i, below(rng, i + 1))` for `i`
/// from `n - 1` down to 1, in that order.
///
/// The draws are made a batch at a time before the batch's swaps: the same numbers in the
/// same order, but the swaps' scattered memory accesses no longer wait behind the generator,
/// so many of them are in flight at once.
fn fisher_yates(n: usize, rng: &mut StreamRng, mut swap: impl FnMut(usize, usize)) {
    const BATCH: usize = 64;
    let mut partners = [0usize; BATCH];
    // Items above `top` are settled.
    let mut top = n;
    while top > 1 {
        let count = (top - 1).min(BATCH);
        for (k, partner) in partners[..count].iter_mut().enumerate() {
            *partner = below(rng, top - k);
        }
        for (k, &partner) in partners[..count].iter().enumerate() {
            swap(top - 1 - k, partner);
        }
        top -= count;
    }
}

/// [`shuffle`] of `order`, moving the rows of `m` along: the same draws, and afterwards row
/// `p` holds the line `order[p]` names.
fn shuffle_rows<I: LineIndex>(m: &mut BitMatrix, order: &mut [I], rng: &mut StreamRng) {
    let w = m.words_per_row();
    let words = m.words_mut();
    fisher_yates(order.len(), rng, |i, j| {
        order.swap(i, j);
        if w == 1 {
            words.swap(i, j);
        } else if j != i {
            let (low, high) = words.split_at_mut(i * w);
            low[j * w..(j + 1) * w].swap_with_slice(&mut high[..w]);
        }
    });
}

/// A line index stored as compactly as the lattice allows.
trait LineIndex: Copy + Send + Sync {
    /// `i` as an index; `i` fits (checked by [`fits_u32`] for `u32`).
    fn new(i: usize) -> Self;
    /// The index as a `usize`.
    fn get(self) -> usize;
}

impl LineIndex for u32 {
    fn new(i: usize) -> Self {
        debug_assert!(i <= u32::MAX as usize);
        i as u32
    }
    fn get(self) -> usize {
        self as usize
    }
}

impl LineIndex for usize {
    fn new(i: usize) -> Self {
        i
    }
    fn get(self) -> usize {
        self
    }
}

/// `0, 1, …, n - 1`.
fn identity<I: LineIndex>(n: usize) -> Result<Vec<I>> {
    let mut v = filled_vec(WHAT, "columns", n, I::new(0))?;
    v.iter_mut().enumerate().for_each(|(i, x)| *x = I::new(i));
    Ok(v)
}

/// The inverse permutation: `position_of[order[p]] = p`.
fn inverse<I: LineIndex>(order: &[I]) -> Result<Vec<I>> {
    let mut position_of = filled_vec(WHAT, "columns", order.len(), I::new(0))?;
    for (p, line) in order.iter().enumerate() {
        position_of[line.get()] = I::new(p);
    }
    Ok(position_of)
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
    use crate::rng::mix64;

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
        let m = band::<usize>(&row_sums, &column_of).unwrap();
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
        let mut scratch: Vec<u32> = Vec::new();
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
    fn batched_fisher_yates_is_the_plain_shuffle() {
        // The plain loop the batches must reproduce, draw for draw.
        fn plain(items: &mut [u32], rng: &mut StreamRng) {
            for i in (1..items.len()).rev() {
                items.swap(i, below(rng, i + 1));
            }
        }
        for n in [0, 1, 2, 63, 64, 65, 66, 129, 1000] {
            let (mut a, mut b): (Vec<u32>, Vec<u32>) = ((0..n).collect(), (0..n).collect());
            let (mut ra, mut rb) = (
                stream(5, Purpose::Init, n.into()),
                stream(5, Purpose::Init, n.into()),
            );
            shuffle(&mut a, &mut ra);
            plain(&mut b, &mut rb);
            assert_eq!(a, b, "n = {n}");
            assert_eq!(ra.next_u64(), rb.next_u64(), "n = {n}: same draws consumed");
        }
    }

    #[test]
    fn shuffled_rows_follow_their_order() {
        let mut m = BitMatrix::from_fn(70, 130, |r, j| (r * 13 + j * 7) % 5 == 0);
        let original = m.clone();
        let mut order: Vec<u32> = (0..70).collect();
        shuffle_rows(&mut m, &mut order, &mut stream(2, Purpose::Init, 0));
        for (p, &line) in order.iter().enumerate() {
            assert_eq!(m.row_words(p), original.row_words(line as usize));
        }
    }

    #[test]
    fn disputed_positions_decode_every_byte_pattern() {
        let a: Vec<u64> = (0..40u64).map(|k| mix64(k).wrapping_mul(k)).collect();
        let b: Vec<u64> = (0..40u64).map(|k| mix64(k + 99) & mix64(k + 7)).collect();
        let expected: Vec<u32> = (0..40 * 64)
            .filter(|&p| (a[p / 64] ^ b[p / 64]) >> (p % 64) & 1 == 1)
            .map(|p| p as u32)
            .collect();
        let mut got: Vec<u32> = Vec::new();
        disputed_positions(&a, &b, expected.len(), &mut got);
        assert_eq!(got, expected);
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
