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
use crate::error::{short, Error, Result};
use crate::kernel::Kernel;
use crate::memory::{check_size, filled_vec};
use crate::pool;
use crate::rng::{stream, LaneStreams, Purpose, StreamRng};
use crate::simd::{deposit_bits, DrawLanes, DrawingJob, MAX_WIDTH};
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
/// The trades' random draws are made by the kernel `KINSIEVE_KERNEL` asks for (see
/// [`Kernel::from_env`]), else the fastest; every kernel gives the same lattice.
///
/// # Errors
/// `phi0` not finite or outside `[0, 1]`, `height` or `columns` 0, a lattice too large to
/// allocate, or a `KINSIEVE_KERNEL` that names no kernel this CPU runs.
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
    let kernel = Kernel::from_env()?;
    balanced_on_kernel(
        height,
        columns,
        phi0,
        seed,
        trades_per_line,
        kernel,
        &mut progress,
    )
}

/// [`balanced_with_trades`] with the trades' draws made by `kernel` (the lattice is the same
/// for every kernel; only the speed differs), reporting to `progress` as
/// [`balanced_with_progress`] does.
///
/// # Errors
/// Those of [`balanced_with_progress`] except the kernel's.
pub fn balanced_on_kernel(
    height: usize,
    columns: usize,
    phi0: f64,
    seed: u64,
    trades_per_line: usize,
    kernel: Kernel,
    progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<BitMatrix> {
    validate(height, columns, phi0)?;
    if fits_u32(height, columns) {
        build::<u32>(
            height,
            columns,
            phi0,
            seed,
            trades_per_line,
            kernel,
            progress,
        )
    } else {
        build::<usize>(
            height,
            columns,
            phi0,
            seed,
            trades_per_line,
            kernel,
            progress,
        )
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
    kernel: Kernel,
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
    curveball_with_progress::<I>(&mut m, trades_per_line, &mut rng, kernel, progress)?;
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
            format!("must be a finite number in [0, 1], got {}", short(phi0)),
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
        peak_bytes(height, columns, pool::current_threads()),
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
    // Trading `lines` lines of `line_words` words: their order (and its inverse afterwards);
    // the pairing of rows that are traded where they lie, or, for lines of several words
    // moved with the order, a second copy of the lines and two round permutations; and per
    // thread one line's disputed positions or ranks (with the drawn ranks as bits) and the
    // draws of one group of pairs.
    let trading = |lines: u128, line_words: usize, line_bits: u128| {
        let pairing = if line_words > PHYSICAL_MAX_WORDS {
            lines * 16 + lines / 2 * 32
        } else if line_words >= 2 {
            lines * 8 * line_words as u128 + 2 * lines * index
        } else {
            0
        };
        let group = (MAX_WIDTH as u128).min(lines / 2);
        let per_thread = (line_bits + 8) * index.max(4)
            + line_bits / 8
            + 8
            + group * (line_bits / 2) * 4
            + SCRATCH_BYTES
            + pool::WORKER_BYTES;
        2 * lines * index + pairing + threads as u128 * per_thread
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
        pool::parallel(|| {
            m.words_mut()
                .par_chunks_mut(task_words)
                .zip(row_sums.par_chunks(BAND_ROWS_PER_TASK))
                .zip(&starts)
                .for_each(fill)
        });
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
/// number of threads, nor on the kernel (`KINSIEVE_KERNEL`) that makes the draws.
///
/// # Errors
/// [`Error::TooLarge`] when the transpose or the line orders cannot be allocated; a
/// `KINSIEVE_KERNEL` that names no kernel this CPU runs.
pub fn curveball(m: &mut BitMatrix, trades_per_line: usize, rng: &mut StreamRng) -> Result<()> {
    let mut go_on = |_| ControlFlow::Continue(());
    let kernel = Kernel::from_env()?;
    if fits_u32(m.rows(), m.cols()) {
        curveball_with_progress::<u32>(m, trades_per_line, rng, kernel, &mut go_on)
    } else {
        curveball_with_progress::<usize>(m, trades_per_line, rng, kernel, &mut go_on)
    }
}

/// [`curveball`] with progress reports between rounds.
fn curveball_with_progress<I: LineIndex>(
    m: &mut BitMatrix,
    trades_per_line: usize,
    rng: &mut StreamRng,
    kernel: Kernel,
    progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<()> {
    let rounds_per_direction = 2 * trades_per_line as u64;
    let directions = u64::from(m.rows() >= 2) + u64::from(m.cols() >= 2);
    let mut rounds = Rounds::new(rounds_per_direction * directions, progress);
    rounds.report()?;
    if trades_per_line == 0 {
        return Ok(());
    }
    let row_order = trade_lines::<I>(m, trades_per_line, rng, kernel, &mut rounds)?;
    // With fewer than two columns the transpose has nothing to trade, but it still puts the
    // rows back in their order on the way back.
    let mut t = transpose_in_line_order(m, row_order)?;
    let column_order = trade_lines::<I>(&mut t, trades_per_line, rng, kernel, &mut rounds)?;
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
    kernel: Kernel,
    rounds: &mut Rounds<'_>,
) -> Result<Option<Vec<I>>> {
    let (lines, line_words) = (m.rows(), m.words_per_row());
    if lines < 2 {
        return Ok(None);
    }
    let mut order = identity::<I>(lines)?;
    if line_words > PHYSICAL_MAX_WORDS {
        for _ in 0..2 * trades_per_line {
            shuffle(&mut order, rng);
            trade_pairs_in_place(m, &order, rng.next_u64(), kernel);
            rounds.finish_one()?;
        }
        return Ok(None);
    }
    if line_words == 1 {
        // One word per line: swapping the words in place is as cheap as any gather, and it
        // needs no second copy of the lattice.
        for _ in 0..2 * trades_per_line {
            shuffle_rows(m, &mut order, rng);
            trade_adjacent_pairs::<I>(m, rng.next_u64(), kernel);
            rounds.finish_one()?;
        }
        return Ok(Some(order));
    }
    trade_gathered_rounds(m, &mut order, trades_per_line, rng, kernel, rounds)?;
    Ok(Some(order))
}

/// The rounds of [`trade_lines`] for short lines of several words, the same draws and the
/// same lattice as shuffling the rows in place: each round's Fisher–Yates swaps are made on
/// the identity (giving the round's permutation `pi`) and on `order`, and the pairs are
/// gathered from the old copy of the lattice (row `p` of the new copy is old row `pi[p]`)
/// and traded in the new one.
///
/// The shuffle of the next round needs only the init stream, not the lattice, so it runs
/// beside the trades of the current round.
fn trade_gathered_rounds<I: LineIndex>(
    m: &mut BitMatrix,
    order: &mut [I],
    trades_per_line: usize,
    rng: &mut StreamRng,
    kernel: Kernel,
    rounds: &mut Rounds<'_>,
) -> Result<()> {
    let lines = m.rows();
    let mut other = BitMatrix::try_new(lines, m.cols(), WHAT)?;
    let (mut pi, mut next_pi) = (identity::<I>(lines)?, identity::<I>(lines)?);
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let mut key = round_permutation(&mut pi, order, rng);
    let total = 2 * trades_per_line;
    for round in 0..total {
        let last = round + 1 == total;
        let mut next_key = 0;
        let mut shuffle_next = || {
            if !last {
                next_key = round_permutation(&mut next_pi, order, rng);
            }
        };
        let (src, dst) = (&*m, &mut other);
        if parallel {
            pool::parallel(|| {
                rayon::join(shuffle_next, || {
                    trade_gathered_pairs(src, dst, &pi, key, kernel, true);
                })
            });
        } else {
            trade_gathered_pairs(src, dst, &pi, key, kernel, false);
            shuffle_next();
        }
        std::mem::swap(m, &mut other);
        std::mem::swap(&mut pi, &mut next_pi);
        key = next_key;
        rounds.finish_one()?;
    }
    Ok(())
}

/// One round's shuffle for [`trade_gathered_rounds`]: `pi` becomes the permutation the
/// Fisher–Yates swaps make of the identity, the same swaps are applied to `order`, and the
/// round's key follows from `rng` (the draws of [`shuffle_rows`] and then the key).
fn round_permutation<I: LineIndex>(pi: &mut [I], order: &mut [I], rng: &mut StreamRng) -> u64 {
    pi.iter_mut().enumerate().for_each(|(i, x)| *x = I::new(i));
    fisher_yates(pi.len(), rng, |i, j| {
        pi.swap(i, j);
        order.swap(i, j);
    });
    rng.next_u64()
}

/// Rows `2i` and `2i + 1` of `dst` become rows `pi[2i]` and `pi[2i + 1]` of `src` traded with
/// stream `i` of `round_key` (an unpaired last row is copied).
fn trade_gathered_pairs<I: LineIndex>(
    src: &BitMatrix,
    dst: &mut BitMatrix,
    pi: &[I],
    round_key: u64,
    kernel: Kernel,
    parallel: bool,
) {
    let w = dst.words_per_row();
    let task = |scratch: &mut Scratch<I>, (t, rows): (usize, &mut [u64])| {
        let first_line = t * 2 * PAIRS_PER_TASK;
        for (p, row) in rows.chunks_exact_mut(w).enumerate() {
            copy_row(row, src.row_words(pi[first_line + p].get()));
        }
        trade_rows_in_groups(rows, w, t * PAIRS_PER_TASK, round_key, kernel, scratch);
    };
    for_each_chunk(dst.words_mut(), 2 * w * PAIRS_PER_TASK, parallel, task);
}

/// `task(scratch, (i, chunk))` for every chunk `i` of `items` of `size` items, on the rayon
/// pool with one [`Scratch`] per worker when `parallel`, else in order with one.
fn for_each_chunk<I: LineIndex, T: Send>(
    items: &mut [T],
    size: usize,
    parallel: bool,
    task: impl Fn(&mut Scratch<I>, (usize, &mut [T])) + Send + Sync,
) {
    if parallel {
        pool::parallel(|| {
            items
                .par_chunks_mut(size)
                .enumerate()
                .for_each_init(Scratch::default, task)
        });
    } else {
        let mut scratch = Scratch::default();
        items
            .chunks_mut(size)
            .enumerate()
            .for_each(|chunk| task(&mut scratch, chunk));
    }
}

/// `dst = src` for short rows: a few words are moved by plain loads and stores, not by a
/// call to `memcpy` per row.
#[inline(always)]
fn copy_row(dst: &mut [u64], src: &[u64]) {
    match (dst, src) {
        ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
        ([d0, d1, d2], [s0, s1, s2]) => (*d0, *d1, *d2) = (*s0, *s1, *s2),
        ([d0, d1, d2, d3], [s0, s1, s2, s3]) => (*d0, *d1, *d2, *d3) = (*s0, *s1, *s2, *s3),
        (dst, src) => dst.copy_from_slice(src),
    }
}

/// Trade the adjacent rows of `rows` (rows of `w` words; a last unpaired row stays), pair `k`
/// with stream `first_pair + k` of `round_key`, a group of one vector's width at a time.
fn trade_rows_in_groups<I: LineIndex>(
    rows: &mut [u64],
    w: usize,
    first_pair: usize,
    round_key: u64,
    kernel: Kernel,
    scratch: &mut Scratch<I>,
) {
    let width = kernel.width();
    for (g, group) in rows.chunks_mut(2 * w * width).enumerate() {
        let first = first_pair + g * width;
        let pairs = group.chunks_exact(2 * w).map(|pair| pair.split_at(w));
        if !scratch.plan(pairs, first, round_key, kernel) {
            for (k, pair) in group.chunks_exact_mut(2 * w).enumerate() {
                let (a, b) = pair.split_at_mut(w);
                trade(a, b, &mut scratch.positions, &mut scratch.streams[k]);
            }
            continue;
        }
        for (k, pair) in group.chunks_exact_mut(2 * w).enumerate() {
            let (a, b) = pair.split_at_mut(w);
            scratch.finish(k, a, b);
        }
    }
}

/// Below this many words a round is traded on the calling thread: waking the pool would cost
/// more than the trades. Either way every pair uses the same stream, so the result is the same.
const PARALLEL_WORDS: usize = 1 << 14;

/// Trade rows `2i` and `2i + 1` of `m` for every `i`, pair `i` with stream `i` of `round_key`.
fn trade_adjacent_pairs<I: LineIndex>(m: &mut BitMatrix, round_key: u64, kernel: Kernel) {
    let w = m.words_per_row();
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let trade_task = |scratch: &mut Scratch<I>, (task, rows): (usize, &mut [u64])| {
        trade_rows_in_groups(rows, w, task * PAIRS_PER_TASK, round_key, kernel, scratch);
    };
    for_each_chunk(m.words_mut(), 2 * w * PAIRS_PER_TASK, parallel, trade_task);
}

/// Trade rows `order[2i]` and `order[2i + 1]` of `m` where they lie, pair `i` with stream `i`
/// of `round_key`, a group of one vector's width at a time.
fn trade_pairs_in_place<I: LineIndex>(
    m: &mut BitMatrix,
    order: &[I],
    round_key: u64,
    kernel: Kernel,
) {
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let width = kernel.width();
    let mut lines: Vec<Option<&mut [u64]>> = m.rows_mut().map(Some).collect();
    let mut pairs: Vec<(&mut [u64], &mut [u64])> = order
        .chunks_exact(2)
        .map(|ab| {
            let a = lines[ab[0].get()].take().expect("each row is paired once");
            let b = lines[ab[1].get()].take().expect("each row is paired once");
            (a, b)
        })
        .collect();
    let trade_group = |scratch: &mut Scratch<I>, (g, group): (usize, &mut [RowPair<'_>])| {
        let pairs = group.iter().map(|(a, b)| (&**a, &**b));
        if !scratch.plan(pairs, g * width, round_key, kernel) {
            for (k, (a, b)) in group.iter_mut().enumerate() {
                trade(a, b, &mut scratch.positions, &mut scratch.streams[k]);
            }
            return;
        }
        for (k, (a, b)) in group.iter_mut().enumerate() {
            scratch.finish(k, a, b);
        }
    };
    for_each_chunk(&mut pairs, width, parallel, trade_group);
}

/// Two rows that trade.
type RowPair<'a> = (&'a mut [u64], &'a mut [u64]);

/// The working memory of the trades of one group of pairs (one per thread, reused).
struct Scratch<I> {
    /// The disputed positions of a pair traded without the lockstep draws.
    positions: Vec<I>,
    /// The ranks of the disputed positions of the pair being finished, shuffled.
    ranks: Vec<u32>,
    /// Its drawn ranks as bits.
    drawn: Vec<u64>,
    /// The group's draws, pair after pair.
    draws: Vec<u32>,
    /// Each pair's stream.
    streams: Vec<StreamRng>,
    /// Each pair's ones that only its first row has, its disputed positions, and its draws.
    only_a: Vec<usize>,
    disputed: Vec<usize>,
    counts: Vec<usize>,
}

impl<I> Default for Scratch<I> {
    fn default() -> Self {
        Scratch {
            positions: Vec::new(),
            ranks: Vec::new(),
            drawn: Vec::new(),
            draws: Vec::new(),
            streams: Vec::with_capacity(MAX_WIDTH),
            only_a: Vec::with_capacity(MAX_WIDTH),
            disputed: Vec::with_capacity(MAX_WIDTH),
            counts: Vec::with_capacity(MAX_WIDTH),
        }
    }
}

impl<I: LineIndex> Scratch<I> {
    /// Count the disputes of a group of at most `kernel.width()` pairs (pair `k` trading with
    /// stream `first + k` of `round_key`) and, unless a line is too long for the lockstep
    /// draws (more than `u32::MAX` disputed positions: then `false`, with the streams made),
    /// make every pair's draws with `kernel`.
    fn plan<'p>(
        &mut self,
        pairs: impl Iterator<Item = (&'p [u64], &'p [u64])>,
        first: usize,
        round_key: u64,
        kernel: Kernel,
    ) -> bool {
        self.only_a.clear();
        self.disputed.clear();
        self.counts.clear();
        for (a, b) in pairs {
            let (only_a, disputed) = dispute(a, b);
            self.only_a.push(only_a);
            self.disputed.push(disputed);
            self.counts.push(draws_of(only_a, disputed));
        }
        if self.disputed.iter().any(|&d| d > u32::MAX as usize) {
            self.streams.clear();
            self.streams.extend(
                (0..self.counts.len())
                    .map(|k| stream(round_key, Purpose::Init, (first + k) as u64)),
            );
            return false;
        }
        let total: usize = self.counts.iter().sum();
        self.draws.clear();
        // Exactly: the memory estimate counts one group's draws per thread.
        self.draws.reserve_exact(total);
        self.draws.resize(total, 0);
        if total > 0 {
            let job = LockstepDraws {
                source: LaneSource::Round {
                    key: round_key,
                    first: first as u64,
                },
                disputed: &self.disputed,
                counts: &self.counts,
                out: &mut self.draws,
            };
            match kernel {
                Kernel::Scalar => job.run::<u64>(),
                Kernel::Avx2(avx2) => avx2.run_drawing(job),
                Kernel::Avx512(avx512) => avx512.run_drawing(job),
            }
        }
        true
    }

    /// Finish the trade of pair `k` of the planned group, rows `a` and `b`, with its draws.
    ///
    /// The partial Fisher–Yates shuffle runs on the ranks `0..disputed` of the disputed
    /// positions rather than on the positions themselves (the same swaps, so the drawn ranks
    /// name the drawn positions), and the drawn ranks, as bits, are deposited at the disputed
    /// positions word by word ([`deposit_bits`]): no list of positions is decoded.
    fn finish(&mut self, k: usize, a: &mut [u64], b: &mut [u64]) {
        let count = self.counts[k];
        if count == 0 {
            return;
        }
        let start: usize = self.counts[..k].iter().sum();
        let disputed = self.disputed[k];
        let draws = &self.draws[start..start + count];
        let drawn = &mut self.drawn;
        drawn.clear();
        drawn.resize(disputed.div_ceil(64), 0);
        // Step `i` of the shuffle swaps slots `i` and `i + j`; slot `i` is never touched again,
        // so its new value (the rank drawn at step `i`) is marked at once instead of stored,
        // and only slot `i + j` is written back.
        if disputed <= SMALL_DISPUTE {
            // A few words: ranks in bytes, and one flag byte per rank, packed afterwards,
            // rather than a chain of read-modify-writes of the same words.
            let mut ranks = BYTE_RANKS;
            let mut flags = [0u8; SMALL_DISPUTE];
            for (i, &j) in draws.iter().enumerate() {
                let slot = i + j as usize;
                let chosen = ranks[slot];
                ranks[slot] = ranks[i];
                flags[usize::from(chosen)] = 1;
            }
            for (word, bytes) in drawn.iter_mut().zip(flags.chunks_exact(64)) {
                *word = pack_flags(bytes);
            }
        } else {
            let ranks = &mut self.ranks;
            ranks.clear();
            // Exactly: the memory estimate counts one line's worth of ranks per thread.
            ranks.reserve_exact(disputed);
            ranks.extend(0..disputed as u32);
            for (i, &j) in draws.iter().enumerate() {
                let slot = i + j as usize;
                let chosen = ranks[slot];
                ranks[slot] = ranks[i];
                drawn[chosen as usize / 64] |= 1 << (chosen % 64);
            }
        }
        let a_receives = count == self.only_a[k];
        let mut offset = 0;
        for (x, y) in a.iter_mut().zip(b.iter_mut()) {
            let d = *x ^ *y;
            if d == 0 {
                continue;
            }
            let common = *x & *y;
            let s = deposit_bits(bits_at(drawn, offset), d);
            offset += d.count_ones() as usize;
            let (receiver, giver) = (common | s, common | (d & !s));
            (*x, *y) = if a_receives {
                (receiver, giver)
            } else {
                (giver, receiver)
            };
        }
    }
}

/// A bound on the small fixed part of a thread's [`Scratch`] (its streams and counts).
const SCRATCH_BYTES: u128 = (MAX_WIDTH * (32 + 3 * 8)) as u128;

/// Trades with at most this many disputed positions shuffle their ranks as bytes and mark the
/// drawn ones with flag bytes.
const SMALL_DISPUTE: usize = 256;

/// The ranks `0..SMALL_DISPUTE` as bytes, the start of a small trade's shuffle.
const BYTE_RANKS: [u8; SMALL_DISPUTE] = {
    let mut ranks = [0u8; SMALL_DISPUTE];
    let mut r = 0;
    while r < SMALL_DISPUTE {
        ranks[r] = r as u8;
        r += 1;
    }
    ranks
};

/// The 64 flags (bytes 0 or 1) of `bytes` as the bits of a word, flag `i` at bit `i`.
fn pack_flags(bytes: &[u8]) -> u64 {
    bytes
        .chunks_exact(8)
        .enumerate()
        .fold(0, |word, (k, chunk)| {
            let eight = u64::from_le_bytes(chunk.try_into().expect("8 bytes"));
            // Byte i (0 or 1) of `eight` lands on bit 56 + i of the product and nothing carries:
            // the product's terms are distinct powers of two.
            word | (eight.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * k)
        })
}

/// The 64 bits of `words` (a bit string, word 0 first) from bit `offset` on, zeros past the
/// end.
fn bits_at(words: &[u64], offset: usize) -> u64 {
    let (word, shift) = (offset / 64, offset % 64);
    let low = words.get(word).map_or(0, |w| w >> shift);
    if shift == 0 {
        low
    } else {
        low | words.get(word + 1).map_or(0, |w| w << (64 - shift))
    }
}

/// Ones only `a` has, and the positions where exactly one of `a`, `b` has a one.
fn dispute(a: &[u64], b: &[u64]) -> (usize, usize) {
    a.iter().zip(b).fold((0, 0), |(only_a, disputed), (x, y)| {
        (
            only_a + (x & !y).count_ones() as usize,
            disputed + (x ^ y).count_ones() as usize,
        )
    })
}

/// Draws of a trade: the smaller share, or none when one row owns every disputed column (each
/// deal then reproduces the current rows).
fn draws_of(only_a: usize, disputed: usize) -> usize {
    if only_a == 0 || only_a == disputed {
        0
    } else {
        only_a.min(disputed - only_a)
    }
}

/// The partial Fisher–Yates draws of up to one vector's width of trades, made in lockstep:
/// trade `k` (stream `streams[k]`, `disputed[k]` positions) gets its `counts[k]` draws
/// `below(stream, disputed - i)` for `i = 0, 1, …` in `out`, after the draws of trades
/// `0..k`. Every lane runs the scalar [`below`] step for step: the multiply on 32-bit halves
/// (the bounds are below `2^32`), and the rare low half below the bound, where [`below`] may
/// reject, is redone on the lane's stream by the scalar code.
struct LockstepDraws<'a> {
    source: LaneSource<'a>,
    disputed: &'a [usize],
    counts: &'a [usize],
    out: &'a mut [u32],
}

/// Where the lanes of [`LockstepDraws`] take their streams from.
enum LaneSource<'a> {
    /// These streams, one per trade (made only by the tests, which draw from crafted
    /// streams).
    #[cfg_attr(not(test), allow(dead_code))]
    Streams(&'a [StreamRng]),
    /// Streams `first, first + 1, …` of the init purpose under a round's key, one per trade,
    /// made in the lanes ([`LaneStreams::seeded`]).
    Round { key: u64, first: u64 },
}

/// Steps drawn into a tile before they are handed out to the trades.
const DRAW_TILE: usize = 16;

impl DrawingJob for LockstepDraws<'_> {
    /// Inlined into the entry point that switches the CPU features on, so the lane
    /// operations inline here.
    #[inline(always)]
    fn run<V: DrawLanes>(self) {
        let (width, group) = (V::WIDTH, self.counts.len());
        assert!(
            (1..=width).contains(&group),
            "a group fills at most one vector"
        );
        // Lanes past the group get streams too; their draws are never used.
        let mut lanes = match self.source {
            LaneSource::Streams(streams) => {
                assert_eq!(streams.len(), group, "one stream per trade");
                LaneStreams::<V>::load((0..width).map(|k| &streams[k.min(group - 1)]))
            }
            LaneSource::Round { key, first } => LaneStreams::seeded(key, Purpose::Init, first),
        };
        let mut bounds = [0u64; MAX_WIDTH];
        for (bound, &d) in bounds.iter_mut().zip(self.disputed) {
            *bound = d as u64;
        }
        let bound = V::load(&bounds);
        let low32 = V::splat(u64::from(u32::MAX));
        let mut starts = [0usize; MAX_WIDTH];
        let mut at = 0;
        for (start, &count) in starts.iter_mut().zip(self.counts) {
            *start = at;
            at += count;
        }
        let steps = self.counts.iter().copied().max().unwrap_or(0);
        let mut tile = [0u32; DRAW_TILE * MAX_WIDTH];
        let mut done = 0;
        while done < steps {
            let tile_steps = DRAW_TILE.min(steps - done);
            for t in 0..tile_steps {
                let i = done + t;
                let r = lanes.next();
                // Lane bound `disputed - i`; finished lanes wrap, kept below 2^32 so that they
                // only rarely look like a rejection (and are then skipped).
                let n = bound.add(V::splat((i as u64).wrapping_neg())).and(low32);
                let low_product = r.mul_low32(n);
                let high_product = r.shr(32).mul_low32(n);
                let low = high_product.shl(32).add(low_product);
                let high = high_product.add(low_product.shr(32)).shr(32);
                high.store_low32(&mut tile[t * width..]);
                let suspects = low.below_bits(n);
                if suspects != 0 {
                    // By value: the streams never leave registers in the common case.
                    lanes = redraw_rejected(lanes, suspects, low, i, &mut tile[t * width..], &self);
                }
            }
            for k in 0..group {
                let count = self.counts[k];
                if done < count {
                    let take = tile_steps.min(count - done);
                    let out = &mut self.out[starts[k] + done..starts[k] + done + take];
                    for (t, slot) in out.iter_mut().enumerate() {
                        *slot = tile[t * width + k];
                    }
                }
            }
            done += tile_steps;
        }
    }
}

/// The rare lanes of step `i` whose low half fell below the bound: where [`below`] would reject
/// (low half below `2^64 mod n`), redraw on that lane's stream as it does and put the result
/// in `row[lane]`.
#[cold]
#[inline(never)]
fn redraw_rejected<V: DrawLanes>(
    mut lanes: LaneStreams<V>,
    suspects: u32,
    low: V,
    i: usize,
    row: &mut [u32],
    job: &LockstepDraws<'_>,
) -> LaneStreams<V> {
    let lows = low.to_array();
    for lane in 0..job.counts.len() {
        if suspects >> lane & 1 == 0 || i >= job.counts[lane] {
            continue;
        }
        let n = (job.disputed[lane] - i) as u64;
        let threshold = n.wrapping_neg() % n;
        if lows[lane] >= threshold {
            continue;
        }
        let mut rng = lanes.lane(lane);
        let mut wide = u128::from(rng.next_u64()) * u128::from(n);
        while (wide as u64) < threshold {
            wide = u128::from(rng.next_u64()) * u128::from(n);
        }
        row[lane] = (wide >> 64) as u32;
        lanes.set_lane(lane, &rng);
    }
    lanes
}

/// One Curveball trade between rows `a` and `b`: the common ones stay, and the columns where
/// exactly one row has a one are dealt back uniformly at random in the old counts.
///
/// Only the smaller share is drawn (a uniform subset of the disputed columns by a partial
/// Fisher–Yates shuffle); the other row receives the complement.
fn trade<I: LineIndex>(a: &mut [u64], b: &mut [u64], positions: &mut Vec<I>, rng: &mut StreamRng) {
    let (only_a, disputed) = dispute(a, b);
    let drawn = draws_of(only_a, disputed);
    if drawn == 0 {
        return;
    }
    disputed_positions(a, b, disputed, positions);
    // The generator and the slice in locals: the hot loop keeps them in registers.
    let mut local = rng.clone();
    let shuffled = &mut positions[..disputed];
    for i in 0..drawn {
        let j = i + below(&mut local, disputed - i);
        shuffled.swap(i, j);
    }
    *rng = local;
    deal(a, b, &positions[..drawn], drawn == only_a);
}

/// The end of a trade: the disputed positions `drawn` go to `a` when `a_receives`, else to
/// `b`, and the other disputed positions to the other row; the common ones stay.
fn deal<I: LineIndex>(a: &mut [u64], b: &mut [u64], drawn: &[I], a_receives: bool) {
    // The receiver of the drawn columns ends with the common ones C plus the drawn S, the
    // giver with C plus the other disputed D \ S. With a := D and b := C, setting the drawn
    // bits in b makes b = C | S, and then a ^ b = C | (D \ S).
    for (x, y) in a.iter_mut().zip(b.iter_mut()) {
        let common = *x & *y;
        *x ^= *y;
        *y = common;
    }
    if b.len() <= SHORT_WORDS {
        // A few words: collect the drawn bits in registers, not through a chain of
        // read-modify-writes of the same words in memory.
        let mut s = [0u64; SHORT_WORDS];
        for p in drawn {
            let p = p.get();
            let (word, bit) = (p / 64, 1u64 << (p % 64));
            for (k, s) in s.iter_mut().enumerate() {
                *s |= if k == word { bit } else { 0 };
            }
        }
        for (y, s) in b.iter_mut().zip(s) {
            *y |= s;
        }
    } else {
        for p in drawn {
            let p = p.get();
            b[p / 64] |= 1 << (p % 64);
        }
    }
    if a_receives {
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

/// Lines of at most this many words collect a trade's drawn bits in registers.
const SHORT_WORDS: usize = 4;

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
    use crate::rng::{from_state_words, mix64};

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

    /// Each trade's draws as the scalar [`below`] makes them from its stream.
    fn scalar_draws(streams: &[StreamRng], disputed: &[usize], counts: &[usize]) -> Vec<u32> {
        let mut out = Vec::new();
        for ((rng, &d), &count) in streams.iter().zip(disputed).zip(counts) {
            let mut rng = rng.clone();
            out.extend((0..count).map(|i| below(&mut rng, d - i) as u32));
        }
        out
    }

    /// The lockstep draws of a group on `kernel`.
    fn lockstep_draws(
        kernel: Kernel,
        streams: &[StreamRng],
        disputed: &[usize],
        counts: &[usize],
    ) -> Vec<u32> {
        let mut out = vec![u32::MAX; counts.iter().sum()];
        let job = LockstepDraws {
            source: LaneSource::Streams(streams),
            disputed,
            counts,
            out: &mut out,
        };
        match kernel {
            Kernel::Scalar => job.run::<u64>(),
            Kernel::Avx2(avx2) => avx2.run_drawing(job),
            Kernel::Avx512(avx512) => avx512.run_drawing(job),
        }
        out
    }

    #[test]
    fn lockstep_draws_are_the_scalar_draws_on_every_kernel() {
        for kernel in Kernel::available() {
            let width = kernel.width();
            for group in 1..=width {
                let streams: Vec<StreamRng> = (0..group as u64)
                    .map(|k| stream(4, Purpose::Init, k))
                    .collect();
                // Bounds from 1 to near 2^32, and groups whose trades end at different steps
                // (some draw nothing, some run past the others' bounds).
                let disputed: Vec<usize> = (0..group)
                    .map(|k| [7, 1, 300, 5000, u32::MAX as usize, 64, 3, 1 << 31][k % 8])
                    .collect();
                let counts: Vec<usize> = disputed
                    .iter()
                    .enumerate()
                    .map(|(k, &d)| [d / 2, 0, d / 3, 40, 100, 32, 1, 17][k % 8].min(d))
                    .collect();
                assert_eq!(
                    lockstep_draws(kernel, &streams, &disputed, &counts),
                    scalar_draws(&streams, &disputed, &counts),
                    "{} kernel, {group} lanes",
                    kernel.name()
                );
            }
        }
    }

    #[test]
    fn streams_seeded_in_the_lanes_are_the_scalar_streams() {
        for kernel in Kernel::available() {
            let width = kernel.width();
            for (key, first) in [
                (0u64, 0u64),
                (17, 5),
                (u64::MAX, u64::MAX - 3),
                (1 << 40, 999),
            ] {
                let disputed = vec![5000; width];
                let counts = vec![64; width];
                let mut got = vec![0; width * 64];
                let job = LockstepDraws {
                    source: LaneSource::Round { key, first },
                    disputed: &disputed,
                    counts: &counts,
                    out: &mut got,
                };
                match kernel {
                    Kernel::Scalar => job.run::<u64>(),
                    Kernel::Avx2(avx2) => avx2.run_drawing(job),
                    Kernel::Avx512(avx512) => avx512.run_drawing(job),
                }
                let streams: Vec<StreamRng> = (0..width as u64)
                    .map(|k| stream(key, Purpose::Init, first.wrapping_add(k)))
                    .collect();
                assert_eq!(
                    got,
                    scalar_draws(&streams, &disputed, &counts),
                    "{}",
                    kernel.name()
                );
            }
        }
    }

    #[test]
    fn lockstep_draws_redraw_where_below_rejects() {
        // State words whose first output is 0: the low half 0 is below `2^64 mod n` for every
        // n that is not a power of two, so `below` rejects it and draws again.
        let zero_first = from_state_words([0, 1, 0, 0]);
        assert_eq!(zero_first.clone().next_u64(), 0);
        for kernel in Kernel::available() {
            let width = kernel.width();
            for lane in 0..width {
                let streams: Vec<StreamRng> = (0..width as u64)
                    .map(|k| {
                        if k as usize == lane {
                            zero_first.clone()
                        } else {
                            stream(6, Purpose::Init, k)
                        }
                    })
                    .collect();
                let disputed = vec![1000; width];
                let counts = vec![20; width];
                let got = lockstep_draws(kernel, &streams, &disputed, &counts);
                assert_eq!(got, scalar_draws(&streams, &disputed, &counts));
            }
        }
    }

    #[test]
    fn drawn_ranks_are_packed_and_read_back_bit_for_bit() {
        let flags: Vec<u8> = (0..64u64).map(|i| (mix64(i) & 1) as u8).collect();
        let expected = flags
            .iter()
            .enumerate()
            .fold(0u64, |w, (i, &f)| w | u64::from(f) << i);
        assert_eq!(pack_flags(&flags), expected);
        let words = [mix64(1), mix64(2), mix64(3)];
        for offset in [0, 1, 63, 64, 65, 100, 128, 150, 191] {
            let want = (0..64).fold(0u64, |w, k| {
                let p = offset + k;
                let bit = p < 192 && words[p / 64] >> (p % 64) & 1 == 1;
                w | u64::from(bit) << k
            });
            assert_eq!(bits_at(&words, offset), want, "offset {offset}");
        }
        for k in 0..1000u64 {
            let (value, mask) = (mix64(k), mix64(k + 5000) & mix64(k + 9000));
            // The t-th set bit of the mask (lowest first) takes bit t of the value.
            let reference = (0..64)
                .filter(|&p| mask >> p & 1 == 1)
                .enumerate()
                .fold(0u64, |w, (t, p)| w | (value >> t & 1) << p);
            assert_eq!(crate::simd::deposit_bits_portable(value, mask), reference);
            assert_eq!(deposit_bits(value, mask), reference);
        }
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
