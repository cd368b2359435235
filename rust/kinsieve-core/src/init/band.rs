//! The band construction: one matrix with the balanced margins, built without search.

use rayon::prelude::*;

use super::curveball::PARALLEL_WORDS;
use super::lines::{LineIndex, WHAT};
use crate::bitmatrix::BitMatrix;
use crate::error::Result;
use crate::memory::filled_vec;
use crate::pool;

/// The band construction: row `i` holds `row_sums[i]` ones at consecutive cyclic positions
/// starting where row `i - 1` ended, and position `p` is column `column_of[p]`.
///
/// The band wraps around the positions `total / columns` times and covers the first
/// `total mod columns` once more, so position sums are the even split of the total.
/// Requires every `row_sums[i] <= column_of.len()` (a row never meets a position twice).
pub(super) fn band<I: LineIndex>(row_sums: &[I], column_of: &[I]) -> Result<BitMatrix> {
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
pub(super) const BAND_ROWS_PER_TASK: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;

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
}
