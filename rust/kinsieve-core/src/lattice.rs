//! The bit-packed lattice.
//!
//! Columns are independent 1-D systems, and at any half-step the even columns update one set of
//! bonds while the odd columns update the other. So the lattice keeps the two parity classes in
//! separate words: a *column word* holds 64 columns of one class (lane = bit), one `u64` per row,
//! and every lane of a column word always does the same thing. Column `x` lives in class `x % 2`,
//! at lane `(x / 2) % 64` of that class's word `(x / 2) / 64`. Column words are stored one after
//! another (`height` words each, row 0 first), the even class's words before the odd class's,
//! so each class is one contiguous run that a kernel cuts into groups of 1, 4 or 8 column
//! words, each owned by one thread for a whole chunk of steps. Lanes past the last column hold
//! large particles (0 bits) and therefore never move.
//!
//! A lattice of S species keeps S − 1 bit planes per row (see [`crate::automaton::rule`] for
//! the cumulative encoding: plane `s` is 1 where the species index is at most `s`). The planes
//! of a row are stored next to each other: word `(w, row, plane)` is at index
//! `(w · height + row) · planes + plane`, so a bond's two rows are one contiguous run of words.
//! Two species need one plane (1 = small), which is the layout above word for word.

use crate::automaton::rule::MAX_SPECIES;
use crate::bitmatrix::{transpose_64, BitMatrix};
use crate::error::{Error, Result};
use crate::memory::{check_size, zeroed_vec};
use crate::pool;
use rayon::prelude::*;

/// Lanes per column word.
pub const LANES: usize = 64;

/// A `height × columns` lattice of small (1) and large (0) particles, row 0 at the bottom; or,
/// with more than two species, of species 0 (smallest) to S − 1 stored as S − 1 bit planes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lattice {
    height: usize,
    columns: usize,
    /// Bit planes per row: species − 1 (1 for small and large).
    planes: usize,
    /// Column words of class 0 (even columns) come first; this many of them.
    even_words: usize,
    data: Vec<u64>,
}

impl Lattice {
    /// An all-large lattice.
    pub fn new(height: usize, columns: usize) -> Result<Lattice> {
        Lattice::with_species(height, columns, 2)
    }

    /// A lattice of `species` species (2 to [`MAX_SPECIES`]), every site the largest.
    pub fn with_species(height: usize, columns: usize, species: usize) -> Result<Lattice> {
        if !(2..=MAX_SPECIES).contains(&species) {
            return Err(Error::invalid(
                "fractions",
                format!("a lattice holds 2 to {MAX_SPECIES} species, got {species}"),
            ));
        }
        let planes = species - 1;
        let words = Lattice::check_shape(height, columns)?;
        check_size(
            "the lattice",
            "columns or height",
            words as u128 * planes as u128 * 8,
        )?;
        let even_words = columns.div_ceil(2).div_ceil(LANES);
        Ok(Lattice {
            height,
            columns,
            planes,
            even_words,
            data: zeroed_vec("the lattice", "columns or height", words * planes)?,
        })
    }

    /// Check that a `height × columns` lattice is possible and affordable, without building it;
    /// returns the number of words it takes (per bit plane).
    pub fn check_shape(height: usize, columns: usize) -> Result<usize> {
        Lattice::check_dimensions(height, columns)?;
        let words = Lattice::column_words_for(columns) as u128 * height as u128;
        check_size("the lattice", "columns or height", words * 8)?;
        Ok(words as usize)
    }

    /// Check that a `height × columns` lattice is possible at all: the domain of its sizes,
    /// which holds on every machine. Whether this one has the memory is asked where a lattice
    /// is allocated ([`Lattice::check_shape`], [`crate::budget::check_run`]), so that a spec
    /// made on a small machine may describe a run for a bigger one.
    pub fn check_dimensions(height: usize, columns: usize) -> Result<()> {
        if height < 2 {
            return Err(Error::invalid(
                "height",
                format!("need at least 2 rows, got {height}"),
            ));
        }
        if columns < 1 {
            return Err(Error::invalid("columns", "need at least 1 column, got 0"));
        }
        Ok(())
    }

    /// Column words of a lattice with this many columns (each is `height` words long).
    pub fn column_words_for(columns: usize) -> usize {
        columns.div_ceil(2).div_ceil(LANES) + (columns / 2).div_ceil(LANES)
    }

    /// A lattice whose site (row, column) is small where `small(row, column)` is true.
    pub fn from_fn(
        height: usize,
        columns: usize,
        mut small: impl FnMut(usize, usize) -> bool,
    ) -> Result<Lattice> {
        let mut lattice = Lattice::new(height, columns)?;
        // Where each column lives, worked out once rather than once per site.
        // (one plane: the index of (word, row) is word · height + row)
        let places: Vec<(usize, u64)> = (0..columns)
            .map(|c| {
                let (word, lane) = lattice.locate(c);
                (word * height, 1u64 << lane)
            })
            .collect();
        for row in 0..height {
            for (column, &(base, bit)) in places.iter().enumerate() {
                if small(row, column) {
                    lattice.data[base + row] |= bit;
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

    /// Number of species.
    pub fn species(&self) -> usize {
        self.planes + 1
    }

    /// Bit planes per row.
    pub fn planes(&self) -> usize {
        self.planes
    }

    /// Number of column words (both classes).
    pub fn column_words(&self) -> usize {
        self.data.len() / self.span()
    }

    /// Words of one column word: `height` rows of `planes` words.
    fn span(&self) -> usize {
        self.height * self.planes
    }

    /// Index of plane `plane` of row `row` of column word `word`.
    #[inline]
    fn index(&self, word: usize, row: usize, plane: usize) -> usize {
        (word * self.height + row) * self.planes + plane
    }

    /// The parity class (0 = even columns, 1 = odd columns) of column word `word`.
    pub fn class_of_word(&self, word: usize) -> usize {
        usize::from(word >= self.even_words)
    }

    /// Column word and lane of a column.
    pub fn locate(&self, column: usize) -> (usize, usize) {
        let class_offset = if column.is_multiple_of(2) {
            0
        } else {
            self.even_words
        };
        let j = column / 2;
        (class_offset + j / LANES, j % LANES)
    }

    /// Whether the site holds a small particle (the smallest species).
    pub fn get(&self, row: usize, column: usize) -> bool {
        let (word, lane) = self.locate(column);
        self.data[self.index(word, row, 0)] >> lane & 1 == 1
    }

    /// Put a small (`true`) or large particle (the smallest or the largest species) at the site.
    pub fn set(&mut self, row: usize, column: usize, small: bool) {
        let species = if small { 0 } else { self.planes };
        self.set_species(row, column, species);
    }

    /// The species index at the site (0 = smallest): the number of its planes that are 0.
    pub fn species_at(&self, row: usize, column: usize) -> usize {
        let (word, lane) = self.locate(column);
        let set = (0..self.planes)
            .filter(|&p| self.data[self.index(word, row, p)] >> lane & 1 == 1)
            .count();
        self.planes - set
    }

    /// Put species `species` (below [`Lattice::species`]) at the site.
    pub fn set_species(&mut self, row: usize, column: usize, species: usize) {
        let (word, lane) = self.locate(column);
        for plane in 0..self.planes {
            let i = self.index(word, row, plane);
            if species <= plane {
                self.data[i] |= 1 << lane;
            } else {
                self.data[i] &= !(1 << lane);
            }
        }
    }

    /// The rows of column word `word`, bottom first, each its `planes` words.
    pub fn column_word(&self, word: usize) -> &[u64] {
        &self.data[word * self.span()..(word + 1) * self.span()]
    }

    /// All column words, each `height × planes` long, for updating in parallel.
    pub fn column_words_mut(&mut self) -> std::slice::ChunksExactMut<'_, u64> {
        let span = self.span();
        self.data.chunks_exact_mut(span)
    }

    /// The column words of each parity class (even columns, odd columns), each a run of
    /// `height × planes`-long words, so that words of one class can be advanced together.
    pub fn class_words_mut(&mut self) -> [&mut [u64]; 2] {
        let even_len = self.even_words * self.span();
        let (even, odd) = self.data.split_at_mut(even_len);
        [even, odd]
    }

    /// Particles in each row, bottom first, plane by plane (`planes × height`): entry
    /// `p · height + r` counts the sites of row `r` whose species is at most `p`. With two
    /// species, the small particles in each row.
    pub fn row_counts(&self) -> Vec<u64> {
        let mut counts = vec![0u64; self.span()];
        for word in self.data.chunks_exact(self.span()) {
            add_row_counts(word, 1, self.planes, &mut counts);
        }
        counts
    }

    /// Small particles (the smallest species) in each column.
    pub fn column_counts(&self) -> Vec<u64> {
        (0..self.columns)
            .map(|c| (0..self.height).filter(|&r| self.get(r, c)).count() as u64)
            .collect()
    }

    /// Small particles (the smallest species) in all.
    pub fn count_small(&self) -> u64 {
        self.data
            .iter()
            .step_by(self.planes)
            .map(|w| u64::from(w.count_ones()))
            .sum()
    }

    /// Row-major `height × columns` bytes, 1 = small (with more species: 1 = the smallest).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.height * self.columns];
        self.write_bytes(&mut out);
        out
    }

    /// [`Lattice::to_bytes`], refused with [`Error::TooLarge`] when the bytes do not fit in
    /// memory (`height × columns` bytes; the lattice itself takes 64 times less).
    pub fn try_to_bytes(&self) -> Result<Vec<u8>> {
        let mut out = zeroed_vec("the final lattice", "columns", self.height * self.columns)?;
        self.write_bytes(&mut out);
        Ok(out)
    }

    fn write_bytes(&self, out: &mut [u8]) {
        let write_row = |(row, sites): (usize, &mut [u8])| {
            for (k, block) in sites.chunks_mut(LANES).enumerate() {
                let bits = shuffle(self.split_block(row, 0, k));
                for (j, eight) in block.chunks_mut(8).enumerate() {
                    let bytes = spread_bits((bits >> (8 * j)) as u8).to_le_bytes();
                    eight.copy_from_slice(&bytes[..eight.len()]);
                }
            }
        };
        if out.len() < PARALLEL_SITES {
            out.chunks_exact_mut(self.columns)
                .enumerate()
                .for_each(write_row);
        } else {
            pool::parallel(|| {
                out.par_chunks_exact_mut(self.columns)
                    .enumerate()
                    .for_each(write_row)
            });
        }
    }

    /// Row-major `height × columns` species indices (0 = smallest), refused with
    /// [`Error::TooLarge`] when they do not fit in memory.
    pub fn try_to_species(&self) -> Result<Vec<u8>> {
        let mut out = zeroed_vec("the final lattice", "columns", self.height * self.columns)?;
        for (row, sites) in out.chunks_exact_mut(self.columns).enumerate() {
            for (k, block) in sites.chunks_mut(LANES).enumerate() {
                // every site starts as the largest species and loses one per plane it is in
                block.fill(self.planes as u8);
                for plane in 0..self.planes {
                    let bits = shuffle(self.split_block(row, plane, k));
                    for (j, site) in block.iter_mut().enumerate() {
                        *site -= (bits >> j & 1) as u8;
                    }
                }
            }
        }
        Ok(out)
    }

    /// Columns 64k..64k+64 of plane `plane` of `row` as [`unshuffle`] leaves them: the even
    /// columns in the low half, the odd ones in the high half (0 past the last column).
    fn split_block(&self, row: usize, plane: usize, k: usize) -> u64 {
        let (word, shift) = (k / 2, 32 * (k % 2));
        let half = |first: usize| {
            let w = first + word;
            let words = if first == 0 {
                self.even_words
            } else {
                self.column_words()
            };
            if w < words {
                (self.data[self.index(w, row, plane)] >> shift) & 0xffff_ffff
            } else {
                0
            }
        };
        half(0) | half(self.even_words) << 32
    }

    /// The lattice holding the same particles as a row-major bit matrix (bit j of row r =
    /// column j), moving 64 columns per step instead of one.
    pub fn from_bitmatrix(matrix: &BitMatrix) -> Result<Lattice> {
        let mut lattice = Lattice::new(matrix.rows(), matrix.cols())?;
        for row in 0..matrix.rows() {
            lattice.place_row(row, 0, matrix.row_words(row).iter().copied());
        }
        Ok(lattice)
    }

    /// The two-species lattice whose column `x` is row `line_at(x)` of `lines`, a
    /// `columns × height` bit matrix (bit `r` of a line = row `r` of its column): the lattice a
    /// column-by-column builder ends with, transposed straight into column words, one 64 × 64
    /// block at a time, rather than into a row-major matrix first.
    ///
    /// `line_at` must map every column to a row of `lines`.
    ///
    /// # Errors
    /// Those of [`Lattice::new`].
    pub fn from_column_lines(
        lines: &BitMatrix,
        line_at: impl Fn(usize) -> usize + Sync,
    ) -> Result<Lattice> {
        let (columns, height) = (lines.rows(), lines.cols());
        let mut lattice = Lattice::new(height, columns)?;
        let even_words = lattice.even_words;
        // Column word `word`: `height` words, row 0 first (one plane).
        let fill_word = |(word, rows): (usize, &mut [u64])| {
            let (class, first) = if word < even_words {
                (0, word)
            } else {
                (1, word - even_words)
            };
            let mut block = [0u64; LANES];
            for band in 0..lines.words_per_row() {
                // lane i of the word is column 2 · (64 · first + i) + class
                for (lane, slot) in block.iter_mut().enumerate() {
                    let column = 2 * (first * LANES + lane) + class;
                    *slot = if column < columns {
                        lines.row_words(line_at(column))[band]
                    } else {
                        0
                    };
                }
                transpose_64(&mut block);
                for (row, &bits) in rows[band * LANES..].iter_mut().zip(&block) {
                    *row = bits;
                }
            }
        };
        if height * columns < PARALLEL_SITES {
            lattice
                .data
                .chunks_mut(height)
                .enumerate()
                .for_each(fill_word);
        } else {
            pool::parallel(|| {
                lattice
                    .data
                    .par_chunks_mut(height)
                    .enumerate()
                    .for_each(fill_word)
            });
        }
        Ok(lattice)
    }

    /// Put plane `plane` of row `row` of an all-large lattice in place from its row-major
    /// words (bit j of word k = column 64k + j; bits past the last column 0).
    fn place_row(&mut self, row: usize, plane: usize, words: impl Iterator<Item = u64>) {
        let odd_first = self.even_words;
        for (k, bits) in words.enumerate() {
            // columns 64k + 2i go to lane 32k + i of class 0, 64k + 2i + 1 of class 1
            let split = unshuffle(bits);
            let (word, shift) = (k / 2, 32 * (k % 2));
            // padding bits are 0, so a half is non-zero only where its columns exist
            for (first, half) in [(0, split & 0xffff_ffff), (odd_first, split >> 32)] {
                if half != 0 {
                    let i = self.index(first + word, row, plane);
                    self.data[i] |= half << shift;
                }
            }
        }
    }

    /// Words per row of the row-major layout of [`Lattice::row_words`]: `ceil(columns / 64)`.
    pub fn row_words_per_row(&self) -> usize {
        self.columns.div_ceil(LANES)
    }

    /// Plane `plane` of row `row` as row-major words (bit j of word k = column 64k + j, bits
    /// past the last column 0), read straight from the column words: the layout of a
    /// checkpoint, without a byte per site in between.
    pub fn row_words(&self, row: usize, plane: usize) -> impl Iterator<Item = u64> + '_ {
        (0..self.row_words_per_row()).map(move |k| shuffle(self.split_block(row, plane, k)))
    }

    /// A lattice of `species` species whose planes have the row-major words of
    /// [`Lattice::row_words`], little-endian: `row_bytes(plane, row)` is the
    /// `8 · row_words_per_row()` bytes of plane `plane` of row `row`. Words with bits past the
    /// last column are refused, and so are planes that are not nested (the error says where).
    pub fn from_row_words<'w>(
        height: usize,
        columns: usize,
        species: usize,
        mut row_bytes: impl FnMut(usize, usize) -> &'w [u8],
    ) -> Result<std::result::Result<Lattice, RowWordsError>> {
        let mut lattice = Lattice::with_species(height, columns, species)?;
        let per_row = lattice.row_words_per_row();
        let spare = (LANES - columns % LANES) % LANES;
        let padding = if spare == 0 {
            0
        } else {
            !0u64 << (LANES - spare)
        };
        for plane in 0..lattice.planes {
            for row in 0..height {
                let bytes = row_bytes(plane, row);
                assert_eq!(bytes.len(), 8 * per_row, "one row of words");
                let word = |k: usize| {
                    u64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().expect("8 bytes"))
                };
                // checked first: a padding bit would address a lane past the last column
                if word(per_row - 1) & padding != 0 {
                    return Ok(Err(RowWordsError::Padding { row }));
                }
                lattice.place_row(row, plane, (0..per_row).map(word));
            }
        }
        if let Some(plane) = lattice.first_unnested_plane() {
            return Ok(Err(RowWordsError::NotNested { plane }));
        }
        Ok(Ok(lattice))
    }

    /// The first plane p with a site that plane p + 1 lacks (the planes of a lattice are
    /// cumulative, so each holds the one below it), or None.
    fn first_unnested_plane(&self) -> Option<usize> {
        (0..self.planes.saturating_sub(1)).find(|&p| {
            self.data
                .chunks_exact(self.planes)
                .any(|site_words| site_words[p] & !site_words[p + 1] != 0)
        })
    }

    /// Build from row-major `height × columns` bytes; anything but 0 or 1 is an error.
    pub fn from_bytes(height: usize, columns: usize, bytes: &[u8]) -> Result<Lattice> {
        check_sites(height, columns, 2, bytes)?;
        Lattice::check_shape(height, columns)?;
        // Packing is the cost of a given start: rows are packed in parallel into a row-major
        // matrix, which is then moved into place 64 columns at a time.
        let mut matrix = BitMatrix::try_new(height, columns, "the starting lattice")?;
        let width = matrix.words_per_row();
        let pack_rows = |(words, sites): (&mut [u64], &[u8])| {
            for (row_words, row_sites) in words.chunks_mut(width).zip(sites.chunks(columns)) {
                for (word, block) in row_words.iter_mut().zip(row_sites.chunks(LANES)) {
                    *word = pack_block(block);
                }
            }
        };
        let (task_words, task_sites) = (width * ROWS_PER_TASK, columns * ROWS_PER_TASK);
        if bytes.len() < PARALLEL_SITES {
            let words = matrix.words_mut().chunks_mut(task_words);
            words.zip(bytes.chunks(task_sites)).for_each(pack_rows);
        } else {
            let words = matrix.words_mut().par_chunks_mut(task_words);
            pool::parallel(|| words.zip(bytes.par_chunks(task_sites)).for_each(pack_rows));
        }
        Lattice::from_bitmatrix(&matrix)
    }

    /// Build from `height × columns` sites packed eight to a byte, row-major and the first site
    /// in the high bit of its byte (numpy's `packbits` of the byte lattice); bits past the last
    /// site must be 0.
    pub fn from_packed(height: usize, columns: usize, packed: &[u8]) -> Result<Lattice> {
        Lattice::check_shape(height, columns)?;
        check_packed(height, columns, packed)?;
        let sites = height * columns;
        let mut matrix = BitMatrix::try_new(height, columns, "the starting lattice")?;
        let width = matrix.words_per_row();
        let unpack_rows = |(task, words): (usize, &mut [u64])| {
            for (r, row_words) in words.chunks_mut(width).enumerate() {
                let first = (task * ROWS_PER_TASK + r) * columns;
                for (k, word) in row_words.iter_mut().enumerate() {
                    let bits = (columns - 64 * k).min(64);
                    *word = packed_bits(packed, first + 64 * k, bits);
                }
            }
        };
        let task_words = width * ROWS_PER_TASK;
        if sites < PARALLEL_SITES {
            let words = matrix.words_mut().chunks_mut(task_words);
            words.enumerate().for_each(unpack_rows);
        } else {
            let words = matrix.words_mut().par_chunks_mut(task_words);
            pool::parallel(|| words.enumerate().for_each(unpack_rows));
        }
        Lattice::from_bitmatrix(&matrix)
    }

    /// Build a lattice of `species` species from row-major `height × columns` species indices
    /// (0 = smallest); an index of `species` or more is an error.
    pub fn from_species(
        height: usize,
        columns: usize,
        species: usize,
        sites: &[u8],
    ) -> Result<Lattice> {
        let mut lattice = Lattice::with_species(height, columns, species)?;
        check_sites(height, columns, species, sites)?;
        for (row, row_sites) in sites.chunks_exact(columns).enumerate() {
            for plane in 0..lattice.planes {
                // plane p holds the species up to p
                let in_plane = |block: &[u8]| {
                    let below = |(j, &s): (usize, &u8)| u64::from(usize::from(s) <= plane) << j;
                    block.iter().enumerate().map(below).fold(0, |a, b| a | b)
                };
                lattice.place_row(row, plane, row_sites.chunks(LANES).map(in_plane));
            }
        }
        Ok(lattice)
    }
}

/// Why row-major words make no lattice (see [`Lattice::from_row_words`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowWordsError {
    /// A word of row `row` has bits past the last column.
    Padding {
        /// The row.
        row: usize,
    },
    /// Plane `plane` holds a site that plane `plane + 1` does not.
    NotNested {
        /// The plane.
        plane: usize,
    },
}

/// Refuse packed sites (see [`Lattice::from_packed`]) that are not `height × columns` many or
/// have bits set past the last site.
fn check_packed(height: usize, columns: usize, packed: &[u8]) -> Result<()> {
    let sites = height * columns;
    if packed.len() != sites.div_ceil(8) {
        return Err(Error::invalid(
            "init",
            format!(
                "{} packed bytes do not hold {height} × {columns} sites",
                packed.len()
            ),
        ));
    }
    if !sites.is_multiple_of(8) && packed[packed.len() - 1] << (sites % 8) != 0 {
        return Err(Error::invalid("init", "bits past the last site are set"));
    }
    Ok(())
}

/// The small sites among `height × columns` packed sites (see [`Lattice::from_packed`]),
/// counted without building the lattice.
pub fn packed_small_count(height: usize, columns: usize, packed: &[u8]) -> Result<u64> {
    check_packed(height, columns, packed)?;
    Ok(packed.iter().map(|b| u64::from(b.count_ones())).sum())
}

/// Refuse row-major sites that are not `height × columns` many.
fn check_site_count(height: usize, columns: usize, sites: usize) -> Result<()> {
    if sites != height * columns {
        return Err(Error::invalid(
            "init",
            format!(
                "expected {height} × {columns} = {} sites, got {sites}",
                height * columns
            ),
        ));
    }
    Ok(())
}

/// Sites of a given start below which it is converted on the calling thread (spreading less
/// work over threads costs more than it saves).
const PARALLEL_SITES: usize = 1 << 18;

/// Rows converted per parallel task.
const ROWS_PER_TASK: usize = 8;

/// Refuse row-major `height × columns` sites that a lattice of `species` species cannot hold
/// (0 to `species - 1`; for two, 0 = large and 1 = small), naming the first bad site.
pub fn check_sites(height: usize, columns: usize, species: usize, sites: &[u8]) -> Result<()> {
    check_site_count(height, columns, sites.len())?;
    // A branch-free maximum per block vectorises (an early-exit search does not): the scan
    // costs a small fraction of converting the sites; only a bad lattice is searched for
    // the culprit.
    let bad = |s: &u8| usize::from(*s) >= species;
    let block_max = |block: &[u8]| block.iter().fold(0u8, |m, &s| m.max(s));
    let any_bad = sites.chunks(1 << 14).any(|block| bad(&block_max(block)));
    let Some(i) = any_bad.then(|| sites.iter().position(bad)).flatten() else {
        return Ok(());
    };
    let allowed = if species == 2 {
        "0 (large) or 1 (small)".to_string()
    } else {
        format!(
            "0 (smallest) to {} in a lattice of {species} species",
            species - 1
        )
    };
    Err(Error::invalid(
        "init",
        format!(
            "site (row {}, column {}) holds {}; sites must be {allowed}",
            i / columns,
            i % columns,
            sites[i]
        ),
    ))
}

/// `count` ≤ 64 sites from site `first` of a packbits stream (site i in bit 7 − i mod 8 of
/// byte i / 8) as the low bits of a word, site `first` in bit 0.
fn packed_bits(packed: &[u8], first: usize, count: usize) -> u64 {
    let (byte, shift) = (first / 8, first % 8);
    // Read big-endian, the stream's first site is the top bit; reversed, it is bit 0. 64
    // sites starting mid-byte span up to 9 bytes.
    let bits = match packed.get(byte..byte + 16) {
        Some(window) => {
            let window: [u8; 16] = window.try_into().expect("16 bytes");
            (u128::from_be_bytes(window).reverse_bits() >> shift) as u64
        }
        None => {
            let mut window = [0u8; 16];
            let tail = &packed[byte..];
            window[..tail.len()].copy_from_slice(tail);
            (u128::from_be_bytes(window).reverse_bits() >> shift) as u64
        }
    };
    if count == 64 {
        bits
    } else {
        bits & ((1u64 << count) - 1)
    }
}

/// Up to 64 sites of 0 or 1 as the bits of a word (site j = bit j).
fn pack_block(sites: &[u8]) -> u64 {
    let gather = |(j, eight): (usize, &[u8])| {
        let eight = u64::from_le_bytes(eight.try_into().expect("8 bytes"));
        // bytes that are 0 or 1: the product gathers byte i's low bit into bit 56 + i
        (eight.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * j)
    };
    if sites.len() == LANES {
        sites
            .chunks_exact(8)
            .enumerate()
            .map(gather)
            .fold(0, |a, b| a | b)
    } else {
        let mut block = [0u8; LANES];
        block[..sites.len()].copy_from_slice(sites);
        block
            .chunks_exact(8)
            .enumerate()
            .map(gather)
            .fold(0, |a, b| a | b)
    }
}

/// The 8 bits of `bits` as 8 bytes of 0 or 1, bit i in byte i.
fn spread_bits(bits: u8) -> u64 {
    // byte i keeps bit i of `bits`; adding 0x7f carries a non-zero byte into its top bit
    let isolated = (u64::from(bits) * 0x0101_0101_0101_0101) & 0x8040_2010_0804_0201;
    ((isolated + 0x7f7f_7f7f_7f7f_7f7f) >> 7) & 0x0101_0101_0101_0101
}

/// The inverse of [`unshuffle`]: its exchanges, which are their own inverses, in reverse.
fn shuffle(mut x: u64) -> u64 {
    for &(mask, shift) in UNSHUFFLE_STAGES.iter().rev() {
        let t = (x ^ (x >> shift)) & mask;
        x ^= t ^ (t << shift);
    }
    x
}

/// The bit exchanges of [`unshuffle`], in order: (mask, shift).
const UNSHUFFLE_STAGES: [(u64, u32); 5] = [
    (0x2222_2222_2222_2222, 1),
    (0x0c0c_0c0c_0c0c_0c0c, 2),
    (0x00f0_00f0_00f0_00f0, 4),
    (0x0000_ff00_0000_ff00, 8),
    (0x0000_0000_ffff_0000, 16),
];

/// Bits 0, 2, 4, … of `x` gathered into the low half and bits 1, 3, 5, … into the high half
/// (the "unshuffle" of Hacker's Delight, §7-2).
fn unshuffle(mut x: u64) -> u64 {
    for (mask, shift) in UNSHUFFLE_STAGES {
        let t = (x ^ (x >> shift)) & mask;
        x ^= t ^ (t << shift);
    }
    x
}

/// Add the popcounts of every row of `width` column words stored side by side (word j of item
/// `k` at `k · width + j`, item `row · planes + plane`) to `counts`, which is `planes × height`
/// (see [`Lattice::row_counts`]).
#[inline]
pub fn add_row_counts(words: &[u64], width: usize, planes: usize, counts: &mut [u64]) {
    let height = counts.len() / planes;
    for (k, item) in words.chunks_exact(width).enumerate() {
        let ones: u64 = item.iter().map(|w| u64::from(w.count_ones())).sum();
        counts[(k % planes) * height + k / planes] += ones;
    }
}

/// Species counts per row from plane counts: `plane_counts` is `records × planes × height` (as
/// [`Lattice::row_counts`] and the automaton's records give them, `columns` sites per row);
/// the result is `records × species × height`, species 0 (smallest) first. Species `s` is the
/// difference of planes `s` and `s − 1`, the largest what plane `planes − 1` leaves.
pub fn species_row_counts(
    plane_counts: &[u64],
    planes: usize,
    height: usize,
    columns: u64,
) -> Vec<u64> {
    let mut out = Vec::with_capacity(plane_counts.len() / planes * (planes + 1));
    for record in plane_counts.chunks_exact(planes * height) {
        let plane = |p: usize| &record[p * height..(p + 1) * height];
        out.extend_from_slice(plane(0));
        for p in 1..planes {
            out.extend(plane(p).iter().zip(plane(p - 1)).map(|(a, b)| a - b));
        }
        out.extend(plane(planes - 1).iter().map(|a| columns - a));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimensions_are_checked_apart_from_the_memory_a_lattice_needs() {
        // far more than any machine holds: a shape, not an allocation
        let huge = (1usize << 40, 1usize << 40);
        assert!(Lattice::check_dimensions(huge.0, huge.1).is_ok());
        assert!(matches!(
            Lattice::check_shape(huge.0, huge.1),
            Err(Error::TooLarge { .. })
        ));
        for (height, columns, name) in [(1, 5, "height"), (5, 0, "columns")] {
            for err in [
                Lattice::check_dimensions(height, columns).unwrap_err(),
                Lattice::check_shape(height, columns).unwrap_err(),
            ] {
                assert!(
                    matches!(err, Error::InvalidParameter { name: n, .. } if n == name),
                    "{err}"
                );
            }
        }
    }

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
    fn large_starts_convert_in_parallel_site_for_site() {
        // above PARALLEL_SITES, with a ragged last word and rows not a multiple of a task
        let (height, columns) = (203, 1301);
        assert!(height * columns >= PARALLEL_SITES);
        let bytes: Vec<u8> = (0..height * columns)
            .map(|i| ((i * 2_654_435_761usize) >> 7 & 1) as u8)
            .collect();
        let lattice = Lattice::from_bytes(height, columns, &bytes).unwrap();
        assert_eq!(lattice.to_bytes(), bytes);
        for row in [0, 7, 8, 202] {
            for column in [0, 63, 64, 1300] {
                assert_eq!(lattice.get(row, column), bytes[row * columns + column] == 1);
            }
        }
        let mut bad = bytes;
        bad[150 * columns + 1299] = 2;
        let err = Lattice::from_bytes(height, columns, &bad).unwrap_err();
        assert!(err.to_string().contains("row 150, column 1299"), "{err}");
    }

    #[test]
    fn packed_sites_convert_as_numpy_packs_them() {
        for (height, columns) in [(3, 5), (5, 64), (7, 129), (203, 1301)] {
            let bytes: Vec<u8> = (0..height * columns)
                .map(|i| ((i * 2_654_435_761usize) >> 9 & 1) as u8)
                .collect();
            // numpy.packbits(axis=None): site i in bit 7 - i % 8 of byte i / 8
            let mut packed = vec![0u8; bytes.len().div_ceil(8)];
            for (i, &b) in bytes.iter().enumerate() {
                packed[i / 8] |= b << (7 - i % 8);
            }
            let lattice = Lattice::from_packed(height, columns, &packed).unwrap();
            assert_eq!(
                lattice,
                Lattice::from_bytes(height, columns, &bytes).unwrap()
            );
        }
        assert!(Lattice::from_packed(3, 5, &[0, 0]).is_ok());
        let err = Lattice::from_packed(3, 5, &[0, 1]).unwrap_err();
        assert!(err.to_string().contains("past the last site"), "{err}");
        let err = Lattice::from_packed(3, 5, &[0]).unwrap_err();
        assert!(err.to_string().contains("packed bytes"), "{err}");
    }

    #[test]
    fn bytes_convert_site_for_site() {
        for columns in [1, 2, 7, 63, 64, 65, 127, 128, 129, 300] {
            let site = |r: usize, c: usize| (r * 13 + c * 5 + c / 7).is_multiple_of(3);
            let bytes: Vec<u8> = (0..6 * columns)
                .map(|i| u8::from(site(i / columns, i % columns)))
                .collect();
            let direct = Lattice::from_bytes(6, columns, &bytes).unwrap();
            assert_eq!(direct, Lattice::from_fn(6, columns, site).unwrap());
            let read_back: Vec<u8> = (0..6 * columns)
                .map(|i| u8::from(direct.get(i / columns, i % columns)))
                .collect();
            assert_eq!(direct.to_bytes(), read_back, "columns = {columns}");
        }
    }

    #[test]
    fn bit_matrices_convert_column_for_column() {
        for columns in [1, 2, 63, 64, 65, 127, 128, 129, 300] {
            let matrix = BitMatrix::from_fn(7, columns, |r, c| (r * 31 + c * 7 + c / 5) % 3 == 0);
            let direct = Lattice::from_bitmatrix(&matrix).unwrap();
            let site_by_site = Lattice::from_fn(7, columns, |r, c| matrix.get(r, c)).unwrap();
            assert_eq!(direct, site_by_site, "columns = {columns}");
        }
    }

    #[test]
    fn column_lines_convert_column_for_column_through_their_map() {
        // heights across a 64-row block boundary; both paths, serial and on the pool
        for (height, columns) in [(2usize, 1usize), (7, 65), (64, 129), (65, 300), (130, 2101)] {
            let site = |r: usize, c: usize| (r * 31 + c * 7 + c / 5).is_multiple_of(3);
            // column c is line 7c mod columns: a permutation, as no column count is a
            // multiple of 7
            let line_of = |c: usize| (c * 7) % columns;
            let mut column_at_line = vec![0; columns];
            for c in 0..columns {
                column_at_line[line_of(c)] = c;
            }
            let lines = BitMatrix::from_fn(columns, height, |p, r| site(r, column_at_line[p]));
            let direct = Lattice::from_column_lines(&lines, line_of).unwrap();
            let site_by_site = Lattice::from_fn(height, columns, site).unwrap();
            assert_eq!(direct, site_by_site, "{height} × {columns}");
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
    fn species_convert_site_for_site_in_every_plane() {
        for columns in [1, 2, 63, 64, 65, 129, 300] {
            for species in [2, 3, 5, MAX_SPECIES] {
                let sites: Vec<u8> = (0..6 * columns)
                    .map(|i| ((i * 7 + i / 5) % species) as u8)
                    .collect();
                let lattice = Lattice::from_species(6, columns, species, &sites).unwrap();
                assert_eq!(
                    lattice.try_to_species().unwrap(),
                    sites,
                    "{columns}, {species}"
                );
                let mut by_site = Lattice::with_species(6, columns, species).unwrap();
                for (i, &s) in sites.iter().enumerate() {
                    let (row, column) = (i / columns, i % columns);
                    by_site.set_species(row, column, usize::from(s));
                    assert_eq!(lattice.species_at(row, column), usize::from(s));
                }
                assert_eq!(by_site, lattice, "{columns}, {species}");
            }
        }
        // two species: species 0 is small, and the lattice is the binary one word for word
        let sites: Vec<u8> = (0..5 * 130).map(|i| (i % 3 % 2) as u8).collect();
        let small: Vec<u8> = sites.iter().map(|&s| 1 - s).collect();
        let two = Lattice::from_species(5, 130, 2, &sites).unwrap();
        assert_eq!(two, Lattice::from_bytes(5, 130, &small).unwrap());
    }

    #[test]
    fn row_counts_count_each_plane() {
        // three species; row r of column c holds (r + c) % 3
        let lattice = Lattice::from_species(
            4,
            9,
            3,
            &(0..36)
                .map(|i| ((i / 9 + i % 9) % 3) as u8)
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let counts = lattice.row_counts();
        // every row holds each species three times: 3 at most species 0, 6 at most species 1
        assert_eq!(counts, [vec![3; 4], vec![6; 4]].concat());
        assert_eq!(lattice.count_small(), 12);
        let twice = [counts.clone(), counts].concat();
        assert_eq!(species_row_counts(&twice, 2, 4, 9), vec![3; 24]);
        // two species: small, then large
        let binary = Lattice::from_fn(3, 5, |r, c| c < r).unwrap();
        let small = binary.row_counts();
        assert_eq!(small, [0, 1, 2]);
        assert_eq!(species_row_counts(&small, 1, 3, 5), [0, 1, 2, 5, 4, 3]);
    }

    #[test]
    fn rejects_bad_shapes_and_values() {
        assert!(Lattice::with_species(3, 3, 1).is_err());
        assert!(Lattice::with_species(3, 3, MAX_SPECIES + 1).is_err());
        assert!(Lattice::from_species(2, 2, 3, &[0, 1, 2, 3]).is_err());
        assert!(Lattice::from_species(2, 2, 3, &[0, 1, 2]).is_err());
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
