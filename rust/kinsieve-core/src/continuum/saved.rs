//! Continuum checkpoints: a [`Solver`]'s inputs and state in the checkpoint container
//! ([`crate::checkpoint`]), every float bit for bit, so that a loaded solver continues exactly
//! as the saved one would have.
//!
//! The state encoding of kind [`KIND`] (in the order written, see [`StateWriter`]):
//! scheme name, closure name (length-prefixed UTF-8), k, length, the CFL number (a `u64` flag,
//! 1 when given, then the value or 0), the interface frequencies f, the cell averages φ, τ, the
//! steps taken and the steady flag (0 or 1), then, only for a solver with remixing, its
//! diffusion coefficient. (A steady-state search belongs to one request,
//! so there is none to save between requests.)
//! The inputs are checked again on reading, as [`Solver::new`] checks them, so a file that
//! passes the checksum but holds impossible values is refused too.

use super::{Closure, Config, Scheme, Solver};
use crate::checkpoint::{bad, Checkpoint, StateReader, StateWriter};
use crate::error::Result;

/// The checkpoint kind of a continuum solver.
pub const KIND: &str = "continuum";

impl Solver {
    /// The solver as a checkpoint, with the front end's description `spec`.
    pub fn to_checkpoint(&self, spec: &str) -> Checkpoint {
        let mut out = StateWriter::default();
        out.put_bytes(self.config.scheme.name().as_bytes());
        out.put_bytes(self.flux.closure().name().as_bytes());
        out.put_f64(self.config.k);
        out.put_f64(self.config.length);
        put_optional_f64(&mut out, self.config.cfl);
        out.put_f64s(self.flux.frequencies());
        out.put_f64s(&self.phi);
        out.put_f64(self.tau);
        out.put_u64(self.steps);
        out.put_u64(u64::from(self.steady));
        // Written only with remixing, so that files without it keep their layout.
        if self.diffusion > 0.0 {
            out.put_f64(self.diffusion);
        }
        Checkpoint {
            kind: KIND.into(),
            spec: spec.into(),
            state: out.into_bytes(),
        }
    }

    /// Rebuild a solver from the bytes of a continuum checkpoint; returns the front end's spec
    /// too. A foreign, truncated, corrupted or impossible file is an error naming `checkpoint`.
    pub fn from_checkpoint(bytes: &[u8]) -> Result<(String, Solver)> {
        let checkpoint = Checkpoint::from_bytes(bytes, KIND)?;
        let mut state = StateReader::new(&checkpoint.state);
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
        solver.tau = state.f64()?;
        solver.steps = state.u64()?;
        solver.steady = flag(&mut state)?;
        if !state.is_empty() {
            let diffusion = state.f64()?;
            if diffusion.is_nan() || diffusion <= 0.0 {
                return Err(bad(format!("the saved diffusion {diffusion} is not > 0")));
            }
            solver = solver.with_diffusion(diffusion).map_err(invalid)?;
        }
        state.finish()?;
        if !(solver.tau.is_finite() && solver.tau >= 0.0) {
            return Err(bad(format!(
                "the saved time τ = {} is impossible",
                solver.tau
            )));
        }
        Ok((checkpoint.spec, solver))
    }
}

fn invalid(err: crate::Error) -> crate::Error {
    bad(format!("the saved solver is impossible ({err})"))
}

fn name(state: &mut StateReader<'_>) -> Result<String> {
    String::from_utf8(state.bytes()?.to_vec()).map_err(|_| bad("a saved name is not UTF-8"))
}

fn flag(state: &mut StateReader<'_>) -> Result<bool> {
    match state.u64()? {
        0 => Ok(false),
        1 => Ok(true),
        other => Err(bad(format!("a saved flag is {other}, not 0 or 1"))),
    }
}

fn put_optional_f64(out: &mut StateWriter, value: Option<f64>) {
    out.put_u64(u64::from(value.is_some()));
    out.put_f64(value.unwrap_or(0.0));
}

fn optional_f64(state: &mut StateReader<'_>) -> Result<Option<f64>> {
    let given = flag(state)?;
    let value = state.f64()?;
    Ok(given.then_some(value))
}
