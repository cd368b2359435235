//! The balanced start of two species: its entry points, the checks of their inputs, and the
//! most memory it holds at once.

use std::ops::ControlFlow;

use super::band::{band, BAND_ROWS_PER_TASK};
use super::curveball::{curveball_to_columns, ColumnLines, PHYSICAL_MAX_WORDS};
use super::lines::{fits_u32, identity, LineIndex, WHAT};
use super::margins::{balanced_total, even_share};
use super::progress::InitProgress;
use super::random::shuffle;
use super::trade::Scratch;
use crate::bitmatrix::BitMatrix;
use crate::error::{short, Error, Result};
use crate::kernel::Kernel;
use crate::lattice::Lattice;
use crate::memory::{check_size, filled_vec};
use crate::pool;
use crate::rng::{stream, Purpose};

/// Default number of Curveball trades per line, applied along rows (`trades_per_line × height`
/// trades) and then along columns (`trades_per_line × columns` trades).
///
/// Every trade involves two lines, so each line takes part in `2 × trades_per_line` trades per
/// direction. The count is set by measured mixing: on the exactly enumerated small cases (6 × 6
/// with all sums 2 has 67,950 matrices) the chi-square test rejects one trade per line but
/// accepts two; on large lattices the sum over row pairs of their squared overlap (which equals
/// the same sum over column pairs, so it watches both directions) and the number of vertically
/// adjacent small pairs, averaged over seeds, differ from a 20-trade reference by 13 and 8
/// standard errors at two trades per line (200 × 8192 and 200 × 262144) and by less than 2.5 at
/// three and four (200 × 8192, 200 × 65536, 200 × 262144; `tests/init_mixing.rs` keeps the
/// 200 × 8192 case). Four is the first passing count plus one, for lattices larger than those
/// measured. How a trade draws its bits does not enter (every trade deals its disputed
/// positions exactly uniformly); measured again with the fair-bit deals at 200 × 262144 over
/// 16 seeds, the two statistics are 28 and 17 standard errors off at one trade per line, 19
/// and 0.7 at two, 0.2 and 0.1 at three, 2.0 and 1.3 at four.
pub const TRADES_PER_LINE: usize = 4;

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
///
/// [`balanced_margins`]: super::balanced_margins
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
    let start = BalancedStart::on_env_kernel(height, columns, phi0, seed, trades_per_line)?;
    start.finish(
        &mut progress,
        ColumnLines::into_matrix,
        ColumnLines::into_matrix,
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
    let start = BalancedStart {
        height,
        columns,
        phi0,
        seed,
        trades_per_line,
        kernel,
    };
    start.finish(progress, ColumnLines::into_matrix, ColumnLines::into_matrix)
}

/// [`balanced_with_progress`] as the automaton's [`Lattice`]: the same sites as
/// `Lattice::from_bitmatrix` of that matrix, put in column words straight from the column
/// trades' lines, without the row-major matrix in between.
///
/// # Errors
/// Those of [`balanced_with_progress`], and those of [`Lattice::new`].
pub fn balanced_lattice_with_progress(
    height: usize,
    columns: usize,
    phi0: f64,
    seed: u64,
    trades_per_line: usize,
    mut progress: impl FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<Lattice> {
    let start = BalancedStart::on_env_kernel(height, columns, phi0, seed, trades_per_line)?;
    start.finish(
        &mut progress,
        ColumnLines::into_lattice,
        ColumnLines::into_lattice,
    )
}

/// The inputs of one balanced start.
struct BalancedStart {
    height: usize,
    columns: usize,
    phi0: f64,
    seed: u64,
    trades_per_line: usize,
    kernel: Kernel,
}

impl BalancedStart {
    /// The start with its trades' draws made by the kernel `KINSIEVE_KERNEL` asks for, its
    /// inputs checked first (so that a bad `phi0` is reported before a bad kernel name).
    fn on_env_kernel(
        height: usize,
        columns: usize,
        phi0: f64,
        seed: u64,
        trades_per_line: usize,
    ) -> Result<BalancedStart> {
        validate(height, columns, phi0)?;
        Ok(BalancedStart {
            height,
            columns,
            phi0,
            seed,
            trades_per_line,
            kernel: Kernel::from_env()?,
        })
    }

    /// Check the inputs, trade, and hand the column lines to `narrow` when line indices fit
    /// in `u32` (see [`fits_u32`]), else to `wide`.
    fn finish<T>(
        &self,
        progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
        narrow: impl FnOnce(ColumnLines<u32>) -> Result<T>,
        wide: impl FnOnce(ColumnLines<usize>) -> Result<T>,
    ) -> Result<T> {
        validate(self.height, self.columns, self.phi0)?;
        if fits_u32(self.height, self.columns) {
            narrow(self.build::<u32>(progress)?)
        } else {
            wide(self.build::<usize>(progress)?)
        }
    }

    /// The balanced start with line indices stored as `I` (`u32` whenever they fit: half the
    /// memory and cache traffic of `usize`, the same numbers), as its traded column lines.
    fn build<I: LineIndex>(
        &self,
        progress: &mut dyn FnMut(InitProgress) -> ControlFlow<()>,
    ) -> Result<ColumnLines<I>> {
        let (height, columns) = (self.height, self.columns);
        let total = balanced_total(height, columns, self.phi0);
        let mut rng = stream(self.seed, Purpose::Init, 0);
        let mut row_sums = filled_vec(WHAT, "columns", height, I::new(0))?;
        for (i, sum) in row_sums.iter_mut().enumerate() {
            *sum = I::new(even_share(total, height, i));
        }
        shuffle(&mut row_sums, &mut rng);
        let mut column_of = identity::<I>(columns)?;
        shuffle(&mut column_of, &mut rng);
        let mut m = band(&row_sums, columns)?;
        drop(row_sums);
        // Band column `p` becomes column `column_of[p]`: the relabelling rides on the column
        // phase's line order (it commutes in law with the trades, which treat every column
        // alike).
        curveball_to_columns(
            &mut m,
            self.trades_per_line,
            &mut rng,
            self.kernel,
            Some(column_of),
            progress,
        )
    }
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
    // thread the ranks a trade moves, as bits of one line.
    let trading = |lines: u128, line_words: usize, line_bits: u128| {
        let pairing = if line_words > PHYSICAL_MAX_WORDS {
            lines * 16 + lines / 2 * 32
        } else if line_words >= 2 {
            lines * 8 * line_words as u128 + 2 * lines * index
        } else {
            0
        };
        let per_thread = Scratch::bytes_for(line_bits) + pool::WORKER_BYTES;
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
