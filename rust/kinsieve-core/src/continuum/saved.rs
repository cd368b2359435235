//! Continuum checkpoints: a [`Solver`]'s inputs and state, and the grid the front end draws it
//! on, in the checkpoint container ([`crate::checkpoint`]), every float bit for bit, so that a
//! loaded solver continues exactly as the saved one would have.
//!
//! The state encoding of kind [`KIND`] (in the order written, see [`StateWriter`]):
//! scheme name, closure name (length-prefixed UTF-8), k, length, the CFL number (a `u64` flag,
//! 1 when given, then the value or 0), the interface frequencies f, the cell averages φ, τ, the
//! steps taken, the steady flag (0 or 1), the diffusion coefficient (0 without remixing), then
//! the [`Grid`]: cell centres, cell edges and cell weights, each an `f64` slice. (A
//! steady-state search belongs to one request, so there is none to save between requests.)
//!
//! Everything is checked again on reading: the inputs as [`Solver::new`] checks them, the grid
//! as [`Grid::check`] does, the step count and time against each other, and a steady flag by
//! taking the full step it claims changes nothing; so a file that passes the checksum but
//! holds impossible values is refused too.

use super::config::{Config, Scheme};
use super::flux::Closure;
use super::solver::Solver;
use crate::checkpoint::{self, bad, Checkpoint, State, StateReader, StateWriter};
use crate::error::{short, Error, Result};
use crate::observe::MAX_STEPS;

/// The checkpoint kind of a continuum solver.
pub const KIND: &str = "continuum";

/// The grid a front end draws a solver's cells on, in height ζ: what a checkpoint keeps
/// besides the solver so that the front end rebuilds nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Cell centres, one per cell.
    pub zeta: Vec<f64>,
    /// Cell edges, one more than the cells, from 0 to 1.
    pub edges: Vec<f64>,
    /// Each cell's share of the conserved coordinate (∫ u dζ over it; its width without a
    /// velocity), summing to the solver's length.
    pub weights: Vec<f64>,
}

impl Grid {
    /// The grid of `cells` equal cells on [0, 1] of a solver of length `length`.
    pub fn uniform(cells: usize, length: f64) -> Grid {
        let edges: Vec<f64> = (0..=cells).map(|j| j as f64 / cells as f64).collect();
        Grid {
            zeta: edges.windows(2).map(|e| 0.5 * (e[0] + e[1])).collect(),
            weights: vec![length / cells as f64; cells],
            edges,
        }
    }

    /// Refuse a grid that cannot be the grid of `cells` cells of a solver of length `length`:
    /// lengths other than `cells`, `cells + 1`, `cells`; edges that are not finite, do not run
    /// from 0 to 1 or go down; a centre outside its cell; weights that are not finite and
    /// > 0 or do not sum to `length`. The error names `grid` and the first fault.
    pub fn check(&self, cells: usize, length: f64) -> Result<()> {
        let fault = |why: String| Err(Error::invalid("grid", why));
        let lengths = [self.zeta.len(), self.edges.len(), self.weights.len()];
        if lengths != [cells, cells + 1, cells] {
            return fault(format!(
                "{lengths:?} centres, edges and weights for {cells} cells"
            ));
        }
        if let Some(j) = (0..=cells).find(|&j| !self.edges[j].is_finite()) {
            return fault(format!("edge {j} is {}", short(self.edges[j])));
        }
        if self.edges[0] != 0.0 || self.edges[cells] != 1.0 {
            return fault(format!(
                "the edges run from {} to {}, not from 0 to 1",
                self.edges[0], self.edges[cells]
            ));
        }
        if let Some(j) = (0..cells).find(|&j| self.edges[j + 1] < self.edges[j]) {
            return fault(format!("edge {} lies below edge {j}", j + 1));
        }
        let outside = |j: usize| !(self.edges[j]..=self.edges[j + 1]).contains(&self.zeta[j]);
        if let Some(j) = (0..cells).find(|&j| outside(j)) {
            return fault(format!(
                "centre {j} = {} lies outside its cell",
                self.zeta[j]
            ));
        }
        let bad_weight = |w: f64| !(w.is_finite() && w > 0.0);
        if let Some(j) = (0..cells).find(|&j| bad_weight(self.weights[j])) {
            return fault(format!("weight {j} is {}", short(self.weights[j])));
        }
        let total = super::sums::compensated_sum(&self.weights);
        if (total - length).abs() > 1e-9 * length {
            return fault(format!(
                "the weights sum to {total}, not to the length {length}"
            ));
        }
        Ok(())
    }
}

/// A [`Grid`] borrowed from wherever its arrays live (a front end's arrays need no copy).
#[derive(Debug, Clone, Copy)]
pub struct GridView<'a> {
    /// Cell centres.
    pub zeta: &'a [f64],
    /// Cell edges.
    pub edges: &'a [f64],
    /// Cell weights.
    pub weights: &'a [f64],
}

impl Grid {
    /// The grid as borrowed arrays.
    pub fn view(&self) -> GridView<'_> {
        GridView {
            zeta: &self.zeta,
            edges: &self.edges,
            weights: &self.weights,
        }
    }
}

/// A solver and its grid, as the state of a checkpoint.
#[derive(Debug, Clone, Copy)]
struct Encoded<'a> {
    solver: &'a Solver,
    grid: GridView<'a>,
}

impl State for Encoded<'_> {
    fn write(&self, out: &mut StateWriter<'_>) {
        let solver = self.solver;
        out.put_bytes(solver.config.scheme.name().as_bytes());
        out.put_bytes(solver.flux.closure().name().as_bytes());
        out.put_f64(solver.config.k);
        out.put_f64(solver.config.length);
        put_optional_f64(out, solver.config.cfl);
        out.put_f64s(solver.flux.frequencies());
        out.put_f64s(&solver.phi);
        out.put_f64(solver.tau);
        out.put_u64(solver.steps);
        out.put_u64(u64::from(solver.steady));
        out.put_f64(solver.diffusion);
        out.put_f64s(self.grid.zeta);
        out.put_f64s(self.grid.edges);
        out.put_f64s(self.grid.weights);
    }
}

/// What a continuum checkpoint holds.
#[derive(Debug, Clone)]
pub struct Saved {
    /// The front end's description (UTF-8 JSON for Python).
    pub spec: String,
    /// The solver, where it was.
    pub solver: Solver,
    /// The grid it is drawn on.
    pub grid: Grid,
}

impl Solver {
    /// The size in bytes of [`Solver::write_checkpoint`]'s checkpoint.
    pub fn checkpoint_len(&self, spec: &str, grid: GridView<'_>) -> usize {
        checkpoint::encoded_len(KIND, spec, &Encoded { solver: self, grid })
    }

    /// Write the solver drawn on `grid` as a checkpoint with the front end's description
    /// `spec` into `buf`, which is [`Solver::checkpoint_len`] bytes long.
    pub fn write_checkpoint(&self, buf: &mut [u8], spec: &str, grid: GridView<'_>) {
        checkpoint::write_into(buf, KIND, spec, &Encoded { solver: self, grid });
    }

    /// Refuse to checkpoint a solver this format cannot rebuild: the automaton closure with
    /// remixing (its q and N are not in the encoding, which holds one constant diffusion).
    pub fn check_checkpointable(&self) -> Result<()> {
        if self.remix_height().is_some() {
            return Err(Error::invalid(
                "remix",
                "a checkpoint of the automaton closure with remixing cannot be written yet \
                 (the format holds a constant diffusion only); solve it again from its spec",
            ));
        }
        Ok(())
    }

    /// The checkpoint of [`Solver::write_checkpoint`] as a new vector, allocated fallibly.
    pub fn to_checkpoint(&self, spec: &str, grid: &Grid) -> Result<Vec<u8>> {
        self.check_checkpointable()?;
        let grid = grid.view();
        checkpoint::to_vec(KIND, spec, &Encoded { solver: self, grid }, "cells")
    }

    /// Rebuild a solver and its grid from the bytes of a continuum checkpoint, with the front
    /// end's spec. A foreign, truncated, corrupted or impossible file is an
    /// [`Error::Checkpoint`]; one too large for the memory available is [`Error::TooLarge`].
    pub fn from_checkpoint(bytes: &[u8]) -> Result<Saved> {
        Solver::read_checkpoint(bytes).map_err(checkpoint::loading)
    }

    fn read_checkpoint(bytes: &[u8]) -> Result<Saved> {
        let checkpoint = Checkpoint::from_bytes(bytes, KIND)?;
        let mut state = StateReader::new(checkpoint.state);
        let scheme = Scheme::from_name(&name(&mut state)?).map_err(invalid)?;
        let closure = Closure::from_name(&name(&mut state)?).map_err(invalid)?;
        let config = Config {
            scheme,
            closure,
            k: state.f64()?,
            length: state.f64()?,
            cfl: optional_f64(&mut state)?,
        };
        let f = state.f64s()?;
        let phi = state.f64s()?;
        let mut solver = Solver::new(&f, &phi, &config).map_err(invalid)?;
        drop((f, phi));
        solver.tau = state.f64()?;
        solver.steps = state.u64()?;
        solver.steady = flag(&mut state)?;
        let diffusion = state.f64()?;
        solver = solver.with_diffusion(diffusion).map_err(invalid)?;
        let grid = Grid {
            zeta: state.f64s()?,
            edges: state.f64s()?,
            weights: state.f64s()?,
        };
        state.finish()?;
        check_progress(&mut solver)?;
        grid.check(solver.phi.len(), solver.config.length)
            .map_err(invalid)?;
        Ok(Saved {
            spec: checkpoint.spec,
            solver,
            grid,
        })
    }
}

/// Refuse a time, step count or steady flag that no run of the solver reaches: τ not finite
/// or negative, more steps than a run may take, time gone by without a step while something
/// moves, or a steady flag on a state that a full step changes.
fn check_progress(solver: &mut Solver) -> Result<()> {
    if !(solver.tau.is_finite() && solver.tau >= 0.0) {
        return Err(bad(format!(
            "the saved time τ = {} is impossible",
            solver.tau
        )));
    }
    if solver.steps > MAX_STEPS {
        return Err(bad(format!(
            "the saved step count {} is beyond 2**63 - 1",
            solver.steps
        )));
    }
    let moves = solver.dt_max.is_finite();
    if moves && solver.steps == 0 && solver.tau > 0.0 {
        return Err(bad(format!(
            "the saved time τ = {} was reached without a step",
            solver.tau
        )));
    }
    // a steady state is a fixed point of the full step: take it (a fixed point is left as it
    // was, so a true claim costs one step and changes nothing)
    if solver.steady && moves && solver.step(solver.dt_max) {
        return Err(bad(
            "the saved state is marked steady, yet a full step changes it",
        ));
    }
    Ok(())
}

fn invalid(err: Error) -> Error {
    match err {
        Error::TooLarge { .. } => err,
        _ => bad(format!("the saved solver is impossible ({err})")),
    }
}

/// Longest scheme or closure name a checkpoint may hold (the real ones are a few bytes).
const MAX_NAME_BYTES: usize = 64;

fn name(state: &mut StateReader<'_>) -> Result<String> {
    let bytes = state.bytes()?;
    if bytes.len() > MAX_NAME_BYTES {
        return Err(bad(format!("a saved name is {} bytes long", bytes.len())));
    }
    String::from_utf8(bytes.to_vec()).map_err(|_| bad("a saved name is not UTF-8"))
}

fn flag(state: &mut StateReader<'_>) -> Result<bool> {
    match state.u64()? {
        0 => Ok(false),
        1 => Ok(true),
        other => Err(bad(format!("a saved flag is {other}, not 0 or 1"))),
    }
}

fn put_optional_f64(out: &mut StateWriter<'_>, value: Option<f64>) {
    out.put_u64(u64::from(value.is_some()));
    out.put_f64(value.unwrap_or(0.0));
}

fn optional_f64(state: &mut StateReader<'_>) -> Result<Option<f64>> {
    let given = flag(state)?;
    let value = state.f64()?;
    Ok(given.then_some(value))
}
