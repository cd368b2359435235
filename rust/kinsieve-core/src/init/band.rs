//! The band construction: one matrix with the balanced margins, built without search.

use rayon::prelude::*;

use super::curveball::PARALLEL_WORDS;
use super::lines::{LineIndex, WHAT};
use crate::bitmatrix::BitMatrix;
use crate::error::Result;
use crate::memory::filled_vec;
use crate::pool;

/// The band construction: row `i` holds `row_sums[i]` ones at consecutive cyclic columns
/// starting where row `i - 1` ended.
///
/// The band wraps around the columns `total / columns` times and covers the first
/// `total mod columns` once more, so column sums are the even split of the total, the larger
/// ones first (the caller relabels the columns at random). Requires every
/// `row_sums[i] <= columns` (a row never meets a column twice).
pub(super) fn band<I: LineIndex>(row_sums: &[I], columns: usize) -> Result<BitMatrix> {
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
            let end = position + count.get();
            if end <= columns {
                set_run(row, position, end);
            } else {
                set_run(row, position, columns);
                set_run(row, 0, end - columns);
            }
            position = end % columns;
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

/// Set bits `from..to` of `row`, a word at a time.
fn set_run(row: &mut [u64], from: usize, to: usize) {
    if from >= to {
        return;
    }
    let (first, last) = (from / 64, (to - 1) / 64);
    // Ones from bit `from % 64` up in the first word, up to bit `(to - 1) % 64` in the last.
    let head = u64::MAX << (from % 64);
    let tail = u64::MAX >> (63 - (to - 1) % 64);
    if first == last {
        row[first] |= head & tail;
        return;
    }
    row[first] |= head;
    row[first + 1..last].fill(u64::MAX);
    row[last] |= tail;
}

/// Rows of the band built per parallel task; each task needs its start position stored.
pub(super) const BAND_ROWS_PER_TASK: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_realises_even_column_sums() {
        let row_sums = [5, 4, 5, 4, 5];
        let m = band::<usize>(&row_sums, 7).unwrap();
        for (r, &s) in row_sums.iter().enumerate() {
            assert_eq!(m.row_count(r), s);
        }
        // 23 ones over 7 columns: the first two get 4, the rest 3.
        assert_eq!(m.col_counts(), vec![4, 4, 3, 3, 3, 3, 3]);
        // Row 1 starts where row 0 ended (column 5) and wraps.
        let row1: Vec<bool> = (0..7).map(|j| m.get(1, j)).collect();
        assert_eq!(row1, [true, true, false, false, false, true, true]);
    }

    #[test]
    fn runs_are_set_a_word_at_a_time_bit_for_bit() {
        for (from, to) in [
            (0, 0),
            (0, 1),
            (3, 64),
            (0, 64),
            (63, 65),
            (5, 200),
            (64, 128),
            (70, 71),
        ] {
            let mut row = [0u64; 4];
            set_run(&mut row, from, to);
            for bit in 0..256 {
                let want = (from..to).contains(&bit);
                assert_eq!(
                    row[bit / 64] >> (bit % 64) & 1 == 1,
                    want,
                    "{from}..{to} bit {bit}"
                );
            }
        }
    }
}
