//! The Curveball randomisation: global rounds that pair every line at random and trade each
//! pair, along the rows and then along the columns.

use std::ops::ControlFlow;

use rand::Rng;
use rayon::prelude::*;

use super::bits::{prefetch, with_bits, BitInstructions, BitJob};
use super::lines::{fits_u32, identity, inverse, LineIndex, WHAT};
use super::progress::{InitProgress, Rounds};
use super::random::{fisher_yates, shuffle};
use super::trade::{trade, trade_group, Scratch};
use crate::bitmatrix::BitMatrix;
use crate::error::Result;
use crate::kernel::Kernel;
use crate::lattice::Lattice;
use crate::pool;
use crate::rng::{stream, Purpose, StreamRng};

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
///
/// [`Error::TooLarge`]: crate::Error::TooLarge
pub fn curveball(m: &mut BitMatrix, trades_per_line: usize, rng: &mut StreamRng) -> Result<()> {
    let mut go_on = |_| ControlFlow::Continue(());
    let kernel = Kernel::from_env()?;
    if fits_u32(m.rows(), m.cols()) {
        curveball_with_progress::<u32>(m, trades_per_line, rng, kernel, None, &mut go_on)
    } else {
        curveball_with_progress::<usize>(m, trades_per_line, rng, kernel, None, &mut go_on)
    }
}

/// [`curveball`] with progress reports between rounds, and with the columns relabelled on the
/// way: column `p` of `m` ends as column `columns_at[p]` (`None`: stays column `p`), moved
/// with the column phase's line order at no extra cost.
pub(super) fn curveball_with_progress<I: LineIndex>(
    m: &mut BitMatrix,
    trades_per_line: usize,
    rng: &mut StreamRng,
    kernel: Kernel,
    columns_at: Option<Vec<I>>,
    progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<()> {
    let traded = curveball_to_columns(m, trades_per_line, rng, kernel, columns_at, progress)?;
    *m = traded.into_matrix()?;
    Ok(())
}

/// The traded matrix as its column lines: row `p` of `lines` holds column `order[p]`
/// (`None`: column `p`), the form the column trades leave it in.
pub(super) struct ColumnLines<I> {
    lines: BitMatrix,
    order: Option<Vec<I>>,
}

impl<I: LineIndex> ColumnLines<I> {
    /// The row-major matrix, its columns in order.
    ///
    /// # Errors
    /// [`Error::TooLarge`](crate::Error::TooLarge) when the matrix cannot be allocated.
    pub(super) fn into_matrix(mut self) -> Result<BitMatrix> {
        transpose_in_line_order(&mut self.lines, self.order)
    }

    /// The automaton's lattice, built from the lines without a row-major matrix in between.
    ///
    /// # Errors
    /// Those of [`Lattice::from_column_lines`].
    pub(super) fn into_lattice(self) -> Result<Lattice> {
        match self.order {
            Some(order) => {
                let position_of = inverse(&order)?;
                drop(order);
                Lattice::from_column_lines(&self.lines, |x| position_of[x].get())
            }
            None => Lattice::from_column_lines(&self.lines, |x| x),
        }
    }
}

/// The trades of [`curveball_with_progress`], stopping before the columns go back into a
/// row-major matrix; `m`'s storage is freed.
pub(super) fn curveball_to_columns<I: LineIndex>(
    m: &mut BitMatrix,
    trades_per_line: usize,
    rng: &mut StreamRng,
    kernel: Kernel,
    columns_at: Option<Vec<I>>,
    progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<ColumnLines<I>> {
    let rounds_per_direction = 2 * trades_per_line as u64;
    let directions = u64::from(m.rows() >= 2) + u64::from(m.cols() >= 2);
    let mut rounds = Rounds::new(rounds_per_direction * directions, progress);
    rounds.report()?;
    if trades_per_line == 0 {
        let lines = transpose_in_line_order::<I>(m, None)?;
        return Ok(ColumnLines {
            lines,
            order: columns_at,
        });
    }
    let row_order = trade_lines::<I>(m, None, trades_per_line, rng, kernel, &mut rounds)?;
    // With fewer than two columns the transpose has nothing to trade, but it still puts the
    // rows back in their order on the way back.
    let mut lines = transpose_in_line_order(m, row_order)?;
    let order = trade_lines(
        &mut lines,
        columns_at,
        trades_per_line,
        rng,
        kernel,
        &mut rounds,
    )?;
    Ok(ColumnLines { lines, order })
}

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

/// Rows of at most this many words are moved along with their line order, so that the pairs
/// of a round lie next to each other; longer rows are traded where they lie (few of them).
pub(super) const PHYSICAL_MAX_WORDS: usize = 32;

/// Pairs of rows traded per parallel task when the rows lie in pair order.
const PAIRS_PER_TASK: usize = 1024;

/// `2 × trades_per_line` global rounds of Curveball trades between the rows of `m`, row `p`
/// holding line `placed[p]` (`None`: line `p`).
///
/// Round by round the lines are put in a random order and the lines at positions `2i` and
/// `2i + 1` trade with stream `i` of the round's key. Short rows are moved with the order, so
/// that every pair is adjacent in memory; the returned placement says which line each row
/// holds at the end (`None`: the rows hold their lines in order).
fn trade_lines<I: LineIndex>(
    m: &mut BitMatrix,
    placed: Option<Vec<I>>,
    trades_per_line: usize,
    rng: &mut StreamRng,
    kernel: Kernel,
    rounds: &mut Rounds<'_>,
) -> Result<Option<Vec<I>>> {
    let (lines, line_words) = (m.rows(), m.words_per_row());
    if lines < 2 {
        return Ok(placed);
    }
    if line_words > PHYSICAL_MAX_WORDS {
        // Long rows trade where they lie: a fresh random order each round pairs them.
        let mut order = identity::<I>(lines)?;
        for _ in 0..2 * trades_per_line {
            shuffle(&mut order, rng);
            trade_pairs_in_place(m, &order, rng.next_u64(), kernel);
            rounds.finish_one()?;
        }
        return Ok(placed);
    }
    let mut order = match placed {
        Some(order) => order,
        None => identity::<I>(lines)?,
    };
    if line_words == 1 {
        // One word per line: swapping the words in place is as cheap as any gather, and it
        // needs no second copy of the lattice.
        for _ in 0..2 * trades_per_line {
            shuffle_rows(m, &mut order, rng);
            trade_adjacent_pairs(m, rng.next_u64(), kernel);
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
    let task = |scratch: &mut Scratch, (t, rows): (usize, &mut [u64])| {
        let lines = &pi[t * 2 * PAIRS_PER_TASK..];
        let count = rows.len() / w;
        for (p, row) in rows.chunks_exact_mut(w).enumerate() {
            // The source rows lie anywhere in a lattice far larger than the cache: ask for a
            // row well before it is copied, so that many of the reads are in flight at once.
            if p + GATHER_AHEAD < count {
                prefetch(src.row_words(lines[p + GATHER_AHEAD].get()));
            }
            copy_row(row, src.row_words(lines[p].get()));
        }
        trade_rows_in_groups(rows, w, t * PAIRS_PER_TASK, round_key, kernel, scratch);
    };
    for_each_chunk(dst.words_mut(), 2 * w * PAIRS_PER_TASK, parallel, task);
}

/// How many rows ahead of its copy a gathered row is prefetched.
const GATHER_AHEAD: usize = 16;

/// `task(scratch, (i, chunk))` for every chunk `i` of `items` of `size` items, on the rayon
/// pool with one [`Scratch`] per worker when `parallel`, else in order with one.
fn for_each_chunk<T: Send>(
    items: &mut [T],
    size: usize,
    parallel: bool,
    task: impl Fn(&mut Scratch, (usize, &mut [T])) + Send + Sync,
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
fn trade_rows_in_groups(
    rows: &mut [u64],
    w: usize,
    first_pair: usize,
    round_key: u64,
    kernel: Kernel,
    scratch: &mut Scratch,
) {
    let job = GroupsJob {
        rows,
        w,
        first_pair,
        round_key,
        kernel,
        scratch,
    };
    with_bits(BitInstructions::for_kernel(kernel), job);
}

/// The work of [`trade_rows_in_groups`], to be compiled with the bit instructions.
struct GroupsJob<'a> {
    rows: &'a mut [u64],
    w: usize,
    first_pair: usize,
    round_key: u64,
    kernel: Kernel,
    scratch: &'a mut Scratch,
}

impl BitJob for GroupsJob<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let width = self.kernel.width();
        for (g, group) in self.rows.chunks_mut(2 * self.w * width).enumerate() {
            let first = self.first_pair + g * width;
            trade_group(
                group,
                self.w,
                first,
                self.round_key,
                self.kernel,
                self.scratch,
            );
        }
    }
}

/// Long rows that trade where they lie, pair `k` with stream `first + k` of `round_key`, to be
/// compiled with the bit instructions.
struct InPlaceJob<'a, 'r> {
    pairs: &'a mut [RowPair<'r>],
    first: usize,
    round_key: u64,
    scratch: &'a mut Scratch,
}

impl BitJob for InPlaceJob<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        for (k, (a, b)) in self.pairs.iter_mut().enumerate() {
            let index = (self.first + k) as u64;
            trade(
                a,
                b,
                &mut stream(self.round_key, Purpose::Init, index),
                self.scratch,
            );
        }
    }
}

/// Below this many words a round is traded on the calling thread: waking the pool would cost
/// more than the trades. Either way every pair uses the same stream, so the result is the same.
pub(super) const PARALLEL_WORDS: usize = 1 << 14;

/// Trade rows `2i` and `2i + 1` of `m` for every `i`, pair `i` with stream `i` of `round_key`.
fn trade_adjacent_pairs(m: &mut BitMatrix, round_key: u64, kernel: Kernel) {
    let w = m.words_per_row();
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let trade_task = |scratch: &mut Scratch, (task, rows): (usize, &mut [u64])| {
        trade_rows_in_groups(rows, w, task * PAIRS_PER_TASK, round_key, kernel, scratch);
    };
    for_each_chunk(m.words_mut(), 2 * w * PAIRS_PER_TASK, parallel, trade_task);
}

/// Trade rows `order[2i]` and `order[2i + 1]` of `m` where they lie, pair `i` with stream `i`
/// of `round_key`: long rows, each trade thousands of words of work, so the fair words are
/// drawn by the scalar [`trade`] (the same words as a lockstep group would draw).
fn trade_pairs_in_place<I: LineIndex>(
    m: &mut BitMatrix,
    order: &[I],
    round_key: u64,
    kernel: Kernel,
) {
    let parallel = m.words().len() >= PARALLEL_WORDS;
    let bits = BitInstructions::for_kernel(kernel);
    let mut lines: Vec<Option<&mut [u64]>> = m.rows_mut().map(Some).collect();
    let mut pairs: Vec<(&mut [u64], &mut [u64])> = order
        .chunks_exact(2)
        .map(|ab| {
            let a = lines[ab[0].get()].take().expect("each row is paired once");
            let b = lines[ab[1].get()].take().expect("each row is paired once");
            (a, b)
        })
        .collect();
    let trade_group = |scratch: &mut Scratch, (g, group): (usize, &mut [RowPair<'_>])| {
        let job = InPlaceJob {
            pairs: group,
            first: g * PAIRS_IN_PLACE_PER_TASK,
            round_key,
            scratch,
        };
        with_bits(bits, job);
    };
    for_each_chunk(&mut pairs, PAIRS_IN_PLACE_PER_TASK, parallel, trade_group);
}

/// Pairs of long rows traded per parallel task: each pair is thousands of words of work.
const PAIRS_IN_PLACE_PER_TASK: usize = 1;

/// Two rows that trade.
type RowPair<'a> = (&'a mut [u64], &'a mut [u64]);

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
