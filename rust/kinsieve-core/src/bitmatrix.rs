//! A row-major, bit-packed 0/1 matrix.
//!
//! Bit `j` of row `r` lives in word `r * words_per_row + j / 64` at bit `j % 64`. Bits past
//! `cols` in the last word of a row (the padding) are always 0, so popcounts over whole words
//! are exact and rows can be compared word by word.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::memory::{available_bytes, filled_vec};
use crate::pool;

/// Bits per storage word.
const WORD: usize = 64;

/// Below this many words a transpose runs on the calling thread: waking the pool would cost
/// more than the work.
const PARALLEL_WORDS: usize = 1 << 14;

/// Transpose a 64 × 64 bit block in place: bit `j` of word `i` becomes bit `i` of word `j`.
///
/// Six rounds swap the off-diagonal halves of ever smaller sub-blocks (32, 16, …, 1 bits),
/// the recursive block transpose done on whole words at once.
pub(crate) fn transpose_64(block: &mut [u64; WORD]) {
    let mut size = WORD / 2;
    let mut low = u64::MAX >> 32;
    while size != 0 {
        for k in (0..WORD).filter(|k| k & size == 0) {
            let t = ((block[k] >> size) ^ block[k + size]) & low;
            block[k] ^= t << size;
            block[k + size] ^= t;
        }
        size /= 2;
        low ^= low << size;
    }
}

/// A `rows × cols` matrix of bits stored row by row in `u64` words.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct BitMatrix {
    rows: usize,
    cols: usize,
    words: Vec<u64>,
}

/// Indices of the set bits of `word`, lowest first.
fn set_bits(mut word: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (word != 0).then(|| {
            let bit = word.trailing_zeros() as usize;
            word &= word - 1;
            bit
        })
    })
}

impl BitMatrix {
    /// An all-zero matrix.
    pub fn new(rows: usize, cols: usize) -> Self {
        let words_per_row = cols.div_ceil(WORD);
        BitMatrix {
            rows,
            cols,
            words: vec![0; rows * words_per_row],
        }
    }

    /// An all-zero matrix, or [`Error::TooLarge`] naming `what` (and `columns` as what to
    /// reduce) when the memory is not there.
    pub fn try_new(rows: usize, cols: usize, what: &'static str) -> Result<Self> {
        let words = rows
            .checked_mul(cols.div_ceil(WORD))
            .ok_or_else(|| Error::TooLarge {
                what,
                reduce: "columns",
                bytes: 8 * rows as u128 * cols.div_ceil(WORD) as u128,
                available: available_bytes(),
            })?;
        Ok(BitMatrix {
            rows,
            cols,
            words: filled_vec(what, "columns", words, 0)?,
        })
    }

    /// The matrix whose entry `(r, j)` is `f(r, j)`, evaluated row by row.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> bool) -> Self {
        let mut m = BitMatrix::new(rows, cols);
        for r in 0..rows {
            for j in 0..cols {
                if f(r, j) {
                    m.set(r, j, true);
                }
            }
        }
        m
    }

    /// Wrap existing words; `None` when the length is not `rows * words_per_row` or a
    /// padding bit is set.
    pub fn from_words(rows: usize, cols: usize, words: Vec<u64>) -> Option<Self> {
        let m = BitMatrix { rows, cols, words };
        let fits = m.words.len() == rows.checked_mul(m.words_per_row())?;
        (fits && (0..rows).all(|r| m.last_word_padding_clear(r))).then_some(m)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Words per row, `ceil(cols / 64)`.
    pub fn words_per_row(&self) -> usize {
        self.cols.div_ceil(WORD)
    }

    /// All words, row after row.
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    /// The words of row `r`.
    pub fn row_words(&self, r: usize) -> &[u64] {
        let w = self.words_per_row();
        &self.words[r * w..(r + 1) * w]
    }

    /// Entry `(r, j)`.
    ///
    /// # Panics
    /// When `r` or `j` is out of range.
    pub fn get(&self, r: usize, j: usize) -> bool {
        let (i, bit) = self.locate(r, j);
        self.words[i] >> bit & 1 == 1
    }

    /// Set entry `(r, j)` to `value`.
    ///
    /// # Panics
    /// When `r` or `j` is out of range (so the padding can never be written).
    pub fn set(&mut self, r: usize, j: usize, value: bool) {
        let (i, bit) = self.locate(r, j);
        if value {
            self.words[i] |= 1 << bit;
        } else {
            self.words[i] &= !(1 << bit);
        }
    }

    /// Set every entry of row `r` to 1 (the padding stays 0).
    pub fn fill_row(&mut self, r: usize) {
        let (w, used) = (self.words_per_row(), self.cols % WORD);
        let row = &mut self.words[r * w..(r + 1) * w];
        row.fill(u64::MAX);
        if let (Some(last), true) = (row.last_mut(), used != 0) {
            *last = (1 << used) - 1;
        }
    }

    /// Number of ones in row `r`.
    pub fn row_count(&self, r: usize) -> usize {
        self.row_words(r)
            .iter()
            .map(|w| w.count_ones() as usize)
            .sum()
    }

    /// Number of ones in every column.
    pub fn col_counts(&self) -> Vec<usize> {
        let mut counts = vec![0; self.cols];
        for r in 0..self.rows {
            self.for_each_one(r, |j| counts[j] += 1);
        }
        counts
    }

    /// Number of ones in the whole matrix.
    pub fn count_ones(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// The `cols × rows` transpose.
    ///
    /// # Panics
    /// When the memory for it cannot be allocated.
    pub fn transpose(&self) -> BitMatrix {
        self.transpose_rows_in_order(|r| r, "a transpose")
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// The transpose of the matrix whose row `r` is row `row_at(r)` of `self`: the result has
    /// `self.cols()` rows, and its entry `(j, r)` is `self.get(row_at(r), j)`.
    ///
    /// `row_at` must be a permutation of `0..self.rows()` for the result to be a transpose of a
    /// reordering; it lets a caller that keeps its rows shuffled undo the shuffle for free.
    ///
    /// # Errors
    /// [`Error::TooLarge`] naming `what` when the memory for the result is not there.
    pub fn transpose_rows_in_order(
        &self,
        row_at: impl Fn(usize) -> usize + Sync,
        what: &'static str,
    ) -> Result<BitMatrix> {
        let mut t = BitMatrix::try_new(self.cols, self.rows, what)?;
        let (in_words, out_words) = (self.words_per_row(), t.words_per_row());
        if t.words.is_empty() {
            return Ok(t);
        }
        // 64 output rows (one word column of the input) per task, 64 × 64 blocks inside it:
        // every block is read and written once, in registers.
        let transpose_band = |(band, out): (usize, &mut [u64])| {
            let mut block = [0u64; WORD];
            for word in 0..out_words {
                let first = word * WORD;
                let rows = (self.rows - first).min(WORD);
                for (i, slot) in block.iter_mut().enumerate() {
                    *slot = if i < rows {
                        self.words[row_at(first + i) * in_words + band]
                    } else {
                        0
                    };
                }
                transpose_64(&mut block);
                for (j, row) in out.chunks_exact_mut(out_words).enumerate() {
                    row[word] = block[j];
                }
            }
        };
        if self.words.len() < PARALLEL_WORDS {
            t.words
                .chunks_mut(WORD * out_words)
                .enumerate()
                .for_each(transpose_band);
        } else {
            pool::parallel(|| {
                t.words
                    .par_chunks_mut(WORD * out_words)
                    .enumerate()
                    .for_each(transpose_band)
            });
        }
        Ok(t)
    }

    /// Every row's words, mutable, for trading disjoint pairs of rows in parallel.
    ///
    /// Callers must keep the padding bits 0; moving bits between two rows only at positions
    /// where one of them already has a one does.
    pub(crate) fn rows_mut(&mut self) -> std::slice::ChunksExactMut<'_, u64> {
        let w = self.words_per_row().max(1);
        self.words.chunks_exact_mut(w)
    }

    /// All words, mutable, for moving whole rows; callers keep the padding bits 0.
    pub(crate) fn words_mut(&mut self) -> &mut [u64] {
        &mut self.words
    }

    /// Call `f(j)` for every column `j` where row `r` has a one, in increasing order.
    pub fn for_each_one(&self, r: usize, mut f: impl FnMut(usize)) {
        for (k, &word) in self.row_words(r).iter().enumerate() {
            set_bits(word).for_each(|bit| f(k * WORD + bit));
        }
    }

    fn locate(&self, r: usize, j: usize) -> (usize, usize) {
        assert!(
            r < self.rows && j < self.cols,
            "entry ({r}, {j}) outside a {}x{} matrix",
            self.rows,
            self.cols
        );
        (r * self.words_per_row() + j / WORD, j % WORD)
    }

    fn last_word_padding_clear(&self, r: usize) -> bool {
        let used = self.cols % WORD;
        used == 0 || self.row_words(r).last().is_none_or(|w| w >> used == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(rows: usize, cols: usize) -> BitMatrix {
        BitMatrix::from_fn(rows, cols, |r, j| (r * 7 + j * 3) % 5 == 0)
    }

    #[test]
    fn set_get_and_counts_agree_with_a_dense_reference() {
        let (rows, cols) = (5, 131);
        let m = sample(rows, cols);
        let dense: Vec<Vec<bool>> = (0..rows)
            .map(|r| (0..cols).map(|j| (r * 7 + j * 3) % 5 == 0).collect())
            .collect();
        for (r, row) in dense.iter().enumerate() {
            for (j, &bit) in row.iter().enumerate() {
                assert_eq!(m.get(r, j), bit);
            }
            assert_eq!(m.row_count(r), row.iter().filter(|&&b| b).count());
        }
        let cols_ref: Vec<usize> = (0..cols)
            .map(|j| (0..rows).filter(|&r| dense[r][j]).count())
            .collect();
        assert_eq!(m.col_counts(), cols_ref);
        assert_eq!(m.count_ones(), cols_ref.iter().sum::<usize>());
        assert_eq!(m.words_per_row(), 3);
        assert_eq!(m.row_words(1).len(), 3);
    }

    #[test]
    fn clearing_a_bit_only_touches_that_bit() {
        let mut m = BitMatrix::from_fn(2, 70, |_, _| true);
        m.set(1, 69, false);
        assert!(!m.get(1, 69));
        assert_eq!(m.count_ones(), 139);
        assert_eq!(m.row_words(1)[1], (1 << 5) - 1);
    }

    #[test]
    fn fill_row_leaves_padding_clear() {
        let mut m = BitMatrix::new(3, 70);
        m.fill_row(1);
        assert_eq!(m.row_count(1), 70);
        assert_eq!(m.count_ones(), 70);
        assert!(BitMatrix::from_words(3, 70, m.words().to_vec()).is_some());
        let mut full = BitMatrix::new(1, 128);
        full.fill_row(0);
        assert_eq!(full.count_ones(), 128);
    }

    #[test]
    fn transpose_is_an_involution_and_swaps_indices() {
        let m = sample(67, 130);
        let t = m.transpose();
        assert_eq!((t.rows(), t.cols()), (130, 67));
        for r in 0..67 {
            for j in 0..130 {
                assert_eq!(m.get(r, j), t.get(j, r));
            }
        }
        assert_eq!(t.transpose(), m);
    }

    #[test]
    fn from_words_rejects_bad_length_and_set_padding() {
        let m = sample(3, 70);
        let ok = BitMatrix::from_words(3, 70, m.words().to_vec());
        assert_eq!(ok.as_ref(), Some(&m));
        assert!(BitMatrix::from_words(3, 70, vec![0; 5]).is_none());
        let mut bad = m.words().to_vec();
        bad[1] |= 1 << 6;
        assert!(BitMatrix::from_words(3, 70, bad).is_none());
        assert!(BitMatrix::from_words(2, 64, vec![u64::MAX; 2]).is_some());
    }

    #[test]
    fn block_transpose_matches_bit_by_bit_on_ragged_shapes() {
        for (rows, cols) in [(1, 1), (63, 65), (64, 64), (129, 3), (3, 200), (200, 130)] {
            let m = sample(rows, cols);
            let t = m.transpose();
            let expected = BitMatrix::from_fn(cols, rows, |j, r| m.get(r, j));
            assert_eq!(t, expected, "{rows} x {cols}");
            assert!(BitMatrix::from_words(cols, rows, t.words().to_vec()).is_some());
        }
    }

    #[test]
    fn transpose_rows_in_order_reads_rows_through_the_map() {
        let m = sample(70, 90);
        let reversed = |r: usize| 69 - r;
        let t = m.transpose_rows_in_order(reversed, "test").unwrap();
        let expected = BitMatrix::from_fn(90, 70, |j, r| m.get(69 - r, j));
        assert_eq!(t, expected);
    }

    #[test]
    fn a_large_transpose_on_the_pool_matches_the_small_path() {
        let m = sample(300, 4000);
        let t = m.transpose();
        assert_eq!(t, BitMatrix::from_fn(4000, 300, |j, r| m.get(r, j)));
    }

    #[test]
    #[should_panic(expected = "outside")]
    fn out_of_range_column_panics_instead_of_writing_padding() {
        BitMatrix::new(1, 10).set(0, 10, true);
    }

    #[test]
    fn empty_shapes_are_fine() {
        assert_eq!(BitMatrix::new(0, 5).col_counts(), vec![0; 5]);
        assert_eq!(BitMatrix::new(3, 0).transpose().rows(), 0);
    }
}
