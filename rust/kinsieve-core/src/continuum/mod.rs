//! Continuum solvers for `∂φ/∂τ = ∂/∂ψ F(φ; f(ψ))` on ψ ∈ [0, length] with no-flux walls.
//!
//! This one conservation law covers every continuum model of kinsieve:
//!
//! * the thesis's equation `∂φ/∂τ = ∂/∂ζ (g φ(1-φ))` (length 1, ψ = ζ, mean-field closure);
//! * the exact hydrodynamic limit of the automaton, the same with the TASEP current (see
//!   [`flux`] for the closures and the derivation of the scaling τ = k t/(2N));
//! * the thesis's "final theory" `u ∂φ/∂τ = ∂/∂ζ (u' φ(1-φ))` with a downslope velocity u(ζ):
//!   in the stream-function coordinate `ψ = ∫₀^ζ u dζ'` it reads `∂φ/∂τ = ∂/∂ψ (u'(ζ(ψ)) φ(1-φ))`
//!   on ψ ∈ [0, ψ(1)]. Cells of equal width in ψ are narrow in ζ where u is large and wide where
//!   u → 0, so a base velocity of zero (u = ζ) costs nothing in the time step, and the conserved
//!   quantity `Σ φ_j Δψ` is `∫ u φ dζ`. The caller maps its velocity to ψ, samples `f = k u'` at
//!   the interfaces and passes `length = ψ(1)`.
//!
//! The grid has `cells` equal cells; the profile enters only as the swap frequency `f` on each
//! of the `cells - 1` interior interfaces (so named shapes, callables and arrays all reduce to
//! the same input) together with the scale `k`. Schemes ([`Scheme`]): first-order Godunov,
//! MUSCL–Hancock (one stage, second order), WENO5 with SSP-RK3, all with the demand–supply
//! Godunov flux
//! ([`godunov`]) at the interfaces and the bound-preserving flux limiter ([`bounds`]), so that
//! 0 ≤ φ ≤ 1 always and mass is conserved to round-off. The time step is the largest the CFL
//! number allows, shortened to land exactly on every requested output time.
//!
//! # Steady states and the work budget
//!
//! Every column settles: segregated, or held apart by a band with f = 0. When a full time step
//! leaves every cell unchanged to the last bit, the state is a fixed point of the step, so every
//! further full step would leave it unchanged too: the dynamics has stopped, and every later
//! output time returns that state, bit for bit, without stepping. (A step shortened to land on
//! an output time could still move an ulp or two, through the limiter's rounding; it is not
//! taken.) The test is exact, not a tolerance: a state that still changes by one ulp anywhere
//! is stepped as usual, so runs that have not settled are unchanged.
//!
//! Before stepping towards an output the solver counts the cell updates it needs (cells ×
//! Runge–Kutta stages × time steps, the steps being the distance to the output over the largest
//! stable step). Up to [`MAX_CELL_UPDATES`] it simply steps. Beyond that it steps for at most
//! [`STEADY_SEARCH_UPDATES`] cell updates looking for a steady state, and refuses the request
//! with [`Error::InvalidParameter`] (naming `tau`, and the `cfl` and `cells` that set the step)
//! when the state is still changing. So a late output time costs nothing once the column has
//! settled, and an impossible one (a CFL number of 1e-12, say) fails within a second or so.
//!
//! The parts, each in its own file: the problem's `config` and its checks, the `solver` and
//! its states, the loop that `advance`s it, the `stage`s of one step with their `rounding`,
//! the `sums` of the conserved quantity, the closures' [`flux`], the schemes' reconstructions
//! ([`godunov`], [`muscl`], [`weno5`]) and limiter ([`bounds`]), the [`mixture`] solvers, and
//! the `saved` checkpoints.
//!
//! [`Error::InvalidParameter`]: crate::Error::InvalidParameter

mod advance;
pub mod bounds;
mod config;
pub mod flux;
pub mod godunov;
pub mod measured;
pub mod mixture;
pub mod muscl;
mod rounding;
mod saved;
mod solver;
mod stage;
mod sums;
pub mod weno5;

pub use advance::{MAX_CELL_UPDATES, STEADY_SEARCH_UPDATES};
pub use config::{check_cells, validate_tau, Config, Scheme, BYTES_PER_CELL};
pub use flux::{
    tasep_current, tasep_current_curvature, tasep_current_slope, Closure, Flux, FluxLaw, Law,
};
pub use measured::MeasuredCurrent;
pub use mixture::{
    mixture_flux, mixture_scheme, remix_diffusivity, solve_mixture, solve_mixture_measured, Sieve,
};
pub use saved::{Grid, GridView, Saved, KIND as CHECKPOINT_KIND};
pub use solver::{solve, solve_with, Solver, State};
pub use sums::compensated_sum;
