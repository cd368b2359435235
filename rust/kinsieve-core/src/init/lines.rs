//! Line indices of the binary start, stored as `u32` wherever they fit, and the line orders
//! made of them.

use crate::error::Result;
use crate::memory::filled_vec;

/// What the initialiser's allocations are called in a [`Error::TooLarge`].
///
/// [`Error::TooLarge`]: crate::Error::TooLarge
pub(super) const WHAT: &str = "the balanced initial lattice";

/// Whether every line index and count of a `height × columns` start fits in a `u32`.
pub(super) fn fits_u32(height: usize, columns: usize) -> bool {
    height.max(columns) <= u32::MAX as usize
}

/// A line index stored as compactly as the lattice allows.
pub(super) trait LineIndex: Copy + Send + Sync {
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
pub(super) fn identity<I: LineIndex>(n: usize) -> Result<Vec<I>> {
    let mut v = filled_vec(WHAT, "columns", n, I::new(0))?;
    v.iter_mut().enumerate().for_each(|(i, x)| *x = I::new(i));
    Ok(v)
}

/// The inverse permutation: `position_of[order[p]] = p`.
pub(super) fn inverse<I: LineIndex>(order: &[I]) -> Result<Vec<I>> {
    let mut position_of = filled_vec(WHAT, "columns", order.len(), I::new(0))?;
    for (p, line) in order.iter().enumerate() {
        position_of[line.get()] = I::new(p);
    }
    Ok(position_of)
}
