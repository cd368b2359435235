//! How a run starts: the starts a front end names and the lattices they build (a run from
//! its spec to its record is [`crate::run::simulate`]).

use std::ops::ControlFlow;

use crate::bitmatrix::BitMatrix;
use crate::error::{short, Error, Result};
use crate::init::{
    balanced_lattice_with_progress, count_for_fraction, layered, InitProgress, TRADES_PER_LINE,
};
use crate::init_mixture::{
    balanced_mixture_with_progress, layered_mixture, mixture_trades_per_line,
};
use crate::lattice::Lattice;
use crate::observe::Species;

/// How the lattice starts.
#[derive(Debug, Clone)]
pub enum Start {
    /// Exactly balanced margins: every row and every column holds the same share of small
    /// particles (see [`crate::init::balanced`]).
    Balanced {
        /// Fraction of small particles.
        phi0: f64,
    },
    /// Pure small in the top `round(phi0 · height)` rows, pure large below.
    Layered {
        /// Fraction of rows that are small.
        phi0: f64,
    },
    /// A mixture of `fractions.len()` species (smallest first) with exact counts of every
    /// species in every row, and in every column where the margins allow (see
    /// [`crate::init_mixture`]); two species are [`Start::Balanced`] at `phi0 = fractions[0]`.
    Mixture {
        /// Share of each species, smallest first, summing to 1.
        fractions: Vec<f64>,
    },
    /// A mixture sorted by size, the smallest on top (see
    /// [`crate::init_mixture::layered_mixture`]); two species are [`Start::Layered`] at
    /// `phi0 = fractions[0]`.
    MixtureLayered {
        /// Share of each species, smallest first, summing to 1.
        fractions: Vec<f64>,
    },
    /// A given lattice.
    Given(Lattice),
    /// The gate race's start: a pure layer of `species` where it starts (large at the bottom,
    /// small on top) filling a share `rows` of the rows, the other species elsewhere (see
    /// [`contaminant_layer`]).
    Contaminant {
        /// The contaminant species, whose crossing of gates is timed.
        species: Species,
        /// Share of the rows the layer fills, in [0, 1] (rounded as every fraction is).
        rows: f64,
    },
}

impl Start {
    /// The species whose gate crossings this start times: only a contaminant start has one.
    pub fn gate_species(&self) -> Result<Species> {
        match self {
            Start::Contaminant { species, .. } => Ok(*species),
            _ => Err(Error::invalid(
                "gates",
                "gates need a contaminant start (large_bottom or small_top)",
            )),
        }
    }
}

/// Build the starting lattice.
pub fn initial_lattice(height: usize, columns: usize, start: Start, seed: u64) -> Result<Lattice> {
    initial_lattice_with_progress(height, columns, start, seed, |_| ControlFlow::Continue(()))
}

/// [`initial_lattice`], calling `progress` between the balanced initialiser's Curveball rounds
/// (the other starts are quick and never call it); a `Break` stops the work with
/// [`Error::Interrupted`].
pub fn initial_lattice_with_progress(
    height: usize,
    columns: usize,
    start: Start,
    seed: u64,
    progress: impl FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<Lattice> {
    match start {
        Start::Balanced { phi0 } => {
            balanced_lattice_with_progress(height, columns, phi0, seed, TRADES_PER_LINE, progress)
        }
        Start::Layered { phi0 } => {
            check_fraction("phi0", phi0)?;
            Lattice::check_shape(height, columns)?;
            let matrix = layered(height, columns, count_for_fraction(phi0, height));
            lattice_from_matrix(&matrix)
        }
        Start::Mixture { fractions } => balanced_mixture_with_progress(
            height,
            columns,
            &fractions,
            seed,
            mixture_trades_per_line(fractions.len()),
            progress,
        ),
        Start::MixtureLayered { fractions } => layered_mixture(height, columns, &fractions),
        Start::Contaminant { species, rows } => contaminant_layer(height, columns, species, rows),
        Start::Given(lattice) => {
            check_given(&lattice, height, columns)?;
            Ok(lattice)
        }
    }
}

/// Refuse a given start lattice that is not `height × columns`.
pub(crate) fn check_given(lattice: &Lattice, height: usize, columns: usize) -> Result<()> {
    if (lattice.height(), lattice.columns()) != (height, columns) {
        return Err(Error::invalid(
            "init",
            format!(
                "the lattice is {} × {}, expected height × columns = {height} × {columns}",
                lattice.height(),
                lattice.columns()
            ),
        ));
    }
    Ok(())
}

fn lattice_from_matrix(matrix: &BitMatrix) -> Result<Lattice> {
    Lattice::from_bitmatrix(matrix)
}

/// Check that a fraction is a finite number in [0, 1].
pub fn check_fraction(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            format!("must be a number in [0, 1], got {}", short(value)),
        ))
    }
}

/// The gate race's start: the contaminant `species` as a pure layer of `contaminant · height`
/// rows where it starts (large at the bottom, small on top) and pure other species elsewhere.
pub fn contaminant_layer(
    height: usize,
    columns: usize,
    species: Species,
    contaminant: f64,
) -> Result<Lattice> {
    check_fraction("contaminant", contaminant)?;
    Lattice::check_shape(height, columns)?;
    let rows = count_for_fraction(contaminant, height);
    let small_rows_on_top = match species {
        Species::Small => rows,
        Species::Large => height - rows,
    };
    lattice_from_matrix(&layered(height, columns, small_rows_on_top))
}
