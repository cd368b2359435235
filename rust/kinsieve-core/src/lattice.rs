//! The bit-packed lattice.
//!
//! Columns are independent 1-D systems, and at any half-step the even columns update one set of
//! bonds while the odd columns update the other. So the lattice keeps the two parity classes in
//! separate words: a *column word* holds 64 columns of one class (lane = bit), one `u64` per row,
//! and every lane of a column word always does the same thing. Column `x` lives in class `x % 2`,
//! at lane `(x / 2) % 64` of that class's word `(x / 2) / 64`. Column words are stored one after
//! another (`height` words each, row 0 first), so a column word is one contiguous slice that a
//! thread owns for a whole chunk of steps. Lanes past the last column hold large particles
//! (0 bits) and therefore never move.

use crate::error::{check_size, Error, Result};

/// Lanes per column word.
pub const LANES: usize = 64;

/// A `height × columns` lattice of small (1) and large (0) particles, row 0 at the bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lattice {
    height: usize,
    columns: usize,
    /// Column words of class 0 (even columns) come first; this many of them.
    even_words: usize,
    data: Vec<u64>,
}

impl Lattice {
    /// An all-large lattice.
    pub fn new(height: usize, columns: usize) -> Result<Lattice> {
        let words = Lattice::check_shape(height, columns)?;
        let even_words = columns.div_ceil(2).div_ceil(LANES);
        Ok(Lattice {
            height,
            columns,
            even_words,
            data: vec![0; words],
        })
    }

    /// Check that a `height × columns` lattice is possible and affordable, without building it;
    /// returns the number of words it takes.
    pub fn check_shape(height: usize, columns: usize) -> Result<usize> {
        if height < 2 {
            return Err(Error::invalid(
                "height",
                format!("need at least 2 rows, got {height}"),
            ));
        }
        if columns < 1 {
            return Err(Error::invalid("columns", "need at least 1 column, got 0"));
        }
        let even_words = columns.div_ceil(2).div_ceil(LANES);
        let odd_words = (columns / 2).div_ceil(LANES);
        let words = (even_words + odd_words) as u128 * height as u128;
        check_size("the lattice", words * 8)?;
        Ok(words as usize)
    }

    /// A lattice whose site (row, column) is small where `small(row, column)` is true.
    pub fn from_fn(
        height: usize,
        columns: usize,
        mut small: impl FnMut(usize, usize) -> bool,
    ) -> Result<Lattice> {
        let mut lattice = Lattice::new(height, columns)?;
        for row in 0..height {
            for column in 0..columns {
                if small(row, column) {
                    lattice.set(row, column, true);
                }
            }
        }
        Ok(lattice)
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Columns.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Number of column words (both classes).
    pub fn column_words(&self) -> usize {
        self.data.len() / self.height
    }

    /// The parity class (0 = even columns, 1 = odd columns) of column word `word`.
    pub fn class_of_word(&self, word: usize) -> usize {
        usize::from(word >= self.even_words)
    }

    /// Column word and lane of a column.
    pub fn locate(&self, column: usize) -> (usize, usize) {
        let class_offset = if column % 2 == 0 { 0 } else { self.even_words };
        let j = column / 2;
        (class_offset + j / LANES, j % LANES)
    }

    /// Whether the site holds a small particle.
    pub fn get(&self, row: usize, column: usize) -> bool {
        let (word, lane) = self.locate(column);
        self.data[word * self.height + row] >> lane & 1 == 1
    }

    /// Put a small (`true`) or large particle at the site.
    pub fn set(&mut self, row: usize, column: usize, small: bool) {
        let (word, lane) = self.locate(column);
        let cell = &mut self.data[word * self.height + row];
        if small {
            *cell |= 1 << lane;
        } else {
            *cell &= !(1 << lane);
        }
    }

    /// The rows of column word `word`, bottom first.
    pub fn column_word(&self, word: usize) -> &[u64] {
        &self.data[word * self.height..(word + 1) * self.height]
    }

    /// All column words, each `height` long, for updating in parallel.
    pub fn column_words_mut(&mut self) -> std::slice::ChunksExactMut<'_, u64> {
        self.data.chunks_exact_mut(self.height)
    }

    /// All column words, each `height` long, as a parallel iterator.
    pub fn column_words_par_mut(&mut self) -> rayon::slice::ChunksExactMut<'_, u64> {
        use rayon::slice::ParallelSliceMut;
        self.data.par_chunks_exact_mut(self.height)
    }

    /// Small particles in each row, bottom first.
    pub fn row_counts(&self) -> Vec<u64> {
        let mut counts = vec![0u64; self.height];
        for word in self.data.chunks_exact(self.height) {
            add_row_counts(word, &mut counts);
        }
        counts
    }

    /// Small particles in each column.
    pub fn column_counts(&self) -> Vec<u64> {
        (0..self.columns)
            .map(|c| (0..self.height).filter(|&r| self.get(r, c)).count() as u64)
            .collect()
    }

    /// Small particles in all.
    pub fn count_small(&self) -> u64 {
        self.data.iter().map(|w| u64::from(w.count_ones())).sum()
    }

    /// Row-major `height × columns` bytes, 1 = small.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.height * self.columns];
        for column in 0..self.columns {
            let (word, lane) = self.locate(column);
            let rows = self.column_word(word);
            for (row, bits) in rows.iter().enumerate() {
                out[row * self.columns + column] = (bits >> lane & 1) as u8;
            }
        }
        out
    }

    /// Build from row-major `height × columns` bytes; anything but 0 or 1 is an error.
    pub fn from_bytes(height: usize, columns: usize, bytes: &[u8]) -> Result<Lattice> {
        if bytes.len() != height * columns {
            return Err(Error::invalid(
                "init",
                format!(
                    "expected {height} × {columns} = {} sites, got {}",
                    height * columns,
                    bytes.len()
                ),
            ));
        }
        if let Some(i) = bytes.iter().position(|&b| b > 1) {
            return Err(Error::invalid(
                "init",
                format!(
                    "site (row {}, column {}) holds {}; sites must be 0 (large) or 1 (small)",
                    i / columns,
                    i % columns,
                    bytes[i]
                ),
            ));
        }
        Lattice::from_fn(height, columns, |r, c| bytes[r * columns + c] == 1)
    }
}

/// Add the popcount of every row of one column word to `counts`.
pub fn add_row_counts(word: &[u64], counts: &mut [u64]) {
    for (count, bits) in counts.iter_mut().zip(word) {
        *count += u64::from(bits.count_ones());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_round_trips() {
        for columns in [1, 2, 3, 64, 127, 128, 129, 300] {
            let bytes: Vec<u8> = (0..5 * columns)
                .map(|i| ((i * 7 + i / 3) % 2) as u8)
                .collect();
            let lattice = Lattice::from_bytes(5, columns, &bytes).unwrap();
            assert_eq!(lattice.to_bytes(), bytes, "columns = {columns}");
            let ones = bytes.iter().filter(|&&b| b == 1).count() as u64;
            assert_eq!(lattice.count_small(), ones);
            assert_eq!(lattice.row_counts().iter().sum::<u64>(), ones);
        }
    }

    #[test]
    fn classes_hold_columns_of_one_parity() {
        let lattice = Lattice::new(2, 200).unwrap();
        for column in 0..200 {
            let (word, _) = lattice.locate(column);
            assert_eq!(lattice.class_of_word(word), column % 2);
        }
    }

    #[test]
    fn rejects_bad_shapes_and_values() {
        assert!(Lattice::new(1, 5).is_err());
        assert!(Lattice::new(5, 0).is_err());
        assert!(Lattice::from_bytes(2, 2, &[0, 1, 2, 0]).is_err());
        assert!(Lattice::from_bytes(2, 2, &[0, 1, 0]).is_err());
        assert!(matches!(
            Lattice::new(1 << 20, 1 << 30),
            Err(Error::TooLarge { .. })
        ));
    }
}
