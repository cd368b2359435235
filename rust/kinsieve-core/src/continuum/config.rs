//! The inputs of a continuum problem besides the profile, the start and the output times (the
//! scheme and the configuration), and the checks of the grid's size and of the output times.

use super::flux::Closure;
use crate::error::{short, Error, Result};
use crate::memory::check_size;

/// Spatial reconstruction and time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// First-order Godunov, forward Euler.
    Godunov,
    /// MUSCL–Hancock (monotonised-central limiter, half-step predictor): second order in
    /// one stage per step ([`muscl`](super::muscl)).
    Muscl,
    /// WENO5 (WENO-Z weights), SSP-RK3.
    #[default]
    Weno5,
}

impl Scheme {
    /// Every scheme.
    pub const ALL: [Scheme; 3] = [Scheme::Godunov, Scheme::Muscl, Scheme::Weno5];

    /// The user-facing name (`"godunov"`, `"muscl"`, `"weno5"`).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Godunov => "godunov",
            Scheme::Muscl => "muscl",
            Scheme::Weno5 => "weno5",
        }
    }

    /// Parse a user-facing name.
    pub fn from_name(name: &str) -> Result<Scheme> {
        Scheme::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                Error::invalid(
                    "scheme",
                    format!(
                        "unknown scheme {name:?}; expected \"godunov\", \"muscl\" or \"weno5\""
                    ),
                )
            })
    }

    /// Runge–Kutta stages per time step: the cell updates of one step are cells × stages.
    pub fn stages(self) -> u64 {
        match self {
            Scheme::Godunov | Scheme::Muscl => 1,
            Scheme::Weno5 => 3,
        }
    }

    /// The CFL number used when none is given: `Δτ max|F'| / h`.
    pub fn default_cfl(self) -> f64 {
        match self {
            Scheme::Godunov => 0.9,
            Scheme::Muscl => 1.0,
            Scheme::Weno5 => 0.5,
        }
    }
}

/// Everything about a continuum problem except the profile, the start and the output times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Spatial scheme and integrator.
    pub scheme: Scheme,
    /// Flux closure.
    pub closure: Closure,
    /// Frequency scale k of τ = k t/(2N); the profile is `f = k g`.
    pub k: f64,
    /// Length of the domain in the conserved coordinate (1 for ψ = ζ, ψ(1) for a velocity).
    pub length: f64,
    /// CFL number in (0, 1]; `None` takes [`Scheme::default_cfl`].
    pub cfl: Option<f64>,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            scheme: Scheme::default(),
            closure: Closure::default(),
            k: 0.5,
            length: 1.0,
            cfl: None,
        }
    }
}

/// Bytes a solve holds per cell: the state, the stage and flux buffers of the schemes, and the
/// grid a front end keeps beside it (edges, centres, weights, frequencies, the start, a row of
/// output).
pub const BYTES_PER_CELL: u128 = 8 * 32;

/// Refuse a grid of `cells` cells that does not fit in the memory available, before anything
/// is allocated for it.
pub fn check_cells(cells: usize) -> Result<()> {
    check_size(
        "the continuum grid",
        "cells",
        cells as u128 * BYTES_PER_CELL,
    )
}

/// Check output times: finite, ≥ 0, strictly increasing, at least one.
pub fn validate_tau(tau: &[f64]) -> Result<()> {
    if tau.is_empty() {
        return Err(Error::invalid("tau", "give at least one output time"));
    }
    if let Some((i, t)) = tau
        .iter()
        .enumerate()
        .find(|(_, t)| !(t.is_finite() && **t >= 0.0))
    {
        return Err(Error::invalid(
            "tau",
            format!(
                "tau[{i}] = {}; output times must be finite and >= 0",
                short(*t)
            ),
        ));
    }
    if let Some(i) = (1..tau.len()).find(|&i| tau[i] <= tau[i - 1]) {
        return Err(Error::invalid(
            "tau",
            format!(
                "tau[{}] = {} does not exceed tau[{}] = {}; output times must be strictly increasing",
                i,
                short(tau[i]),
                i - 1,
                short(tau[i - 1])
            ),
        ));
    }
    Ok(())
}
