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
//! explicit code (fair bits from whole words, Lemire's multiply-and-reject, Fisher–Yates,
//! Floyd's subset sampling), not through `rand`'s distribution helpers, so a seed keeps giving
//! the same lattice across `rand` releases.
//!
//! The parts, each in its own file: the `margins` of the start, the `band` that
//! realises them, the `curveball` rounds and the `trade` of one pair (with the `lockstep`
//! draws of its fair bits and the `bits` instructions it is compiled for), the `random`
//! integers they draw, the `progress` they report, the `binary` start's entry points, the
//! `layered` starts, and the starts of several species ([`mixture`]).

mod band;
mod binary;
mod bits;
mod curveball;
mod layered;
mod lines;
mod lockstep;
mod margins;
pub mod mixture;
mod progress;
mod random;
mod trade;

pub use binary::{
    balanced, balanced_lattice_with_progress, balanced_on_kernel, balanced_with_progress,
    balanced_with_trades, peak_bytes, TRADES_PER_LINE,
};
pub use curveball::curveball;
pub use layered::{layered, layered_small_bottom};
pub use margins::{balanced_margins, balanced_total, count_for_fraction, Margins};
pub use progress::InitProgress;
