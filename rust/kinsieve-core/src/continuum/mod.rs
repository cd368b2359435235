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

pub mod bounds;
pub mod flux;
pub mod godunov;
pub mod mixture;
pub mod muscl;
mod saved;
pub mod weno5;

pub use flux::{
    tasep_current, tasep_current_curvature, tasep_current_slope, Closure, Flux, FluxLaw, Law,
};
pub use mixture::{mixture_flux, mixture_scheme, remix_diffusivity, solve_mixture, Sieve};
pub use saved::{Grid, GridView, Saved, KIND as CHECKPOINT_KIND};

use crate::error::{short, Error, Result};
use crate::kernel::Kernel;
use crate::memory::{check_size, zeroed_vec};
use crate::simd::WidenedJob;
use ndarray::Array2;

/// Spatial reconstruction and time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// First-order Godunov, forward Euler.
    Godunov,
    /// MUSCL–Hancock (monotonised-central limiter, half-step predictor): second order in
    /// one stage per step ([`muscl`]).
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

/// Scratch arrays of one forward-Euler stage.
#[derive(Debug, Clone)]
struct Work {
    low: Vec<f64>,
    high: Vec<f64>,
    bottom: Vec<f64>,
    top: Vec<f64>,
    up: Vec<f64>,
    down: Vec<f64>,
    transfer: Vec<f64>,
    /// MUSCL–Hancock's half-step increment of every cell.
    half: Vec<f64>,
    stage1: Vec<f64>,
    stage2: Vec<f64>,
}

impl Work {
    fn new(n: usize) -> Work {
        Work {
            low: vec![0.0; n + 1],
            high: vec![0.0; n + 1],
            bottom: vec![0.0; n],
            top: vec![0.0; n],
            up: vec![0.0; n],
            down: vec![0.0; n],
            transfer: vec![0.0; n + 1],
            half: vec![0.0; n],
            stage1: vec![0.0; n],
            stage2: vec![0.0; n],
        }
    }
}

/// Cell updates between two calls of the progress callback (about a few milliseconds of work).
const CELL_UPDATES_PER_CHECK: u64 = 1 << 22;

/// Most cell updates (cells × Runge–Kutta stages × time steps) the solver takes on its way to
/// an output time without further ado: 2^34 ≈ 1.7e10, a few minutes of work.
pub const MAX_CELL_UPDATES: u64 = 1 << 34;

/// Cell updates that a request beyond [`MAX_CELL_UPDATES`] may spend looking for a steady
/// state before it is refused: 2^26 ≈ 6.7e7, about a second of work. Enough for constant f and
/// Bagnold on the default 400 cells to settle; columns whose f vanishes at a wall (the shear
/// band) approach their final state geometrically slowly there and need explicit times.
pub const STEADY_SEARCH_UPDATES: u64 = 1 << 26;

/// What advancing a [`Solver`] changes: the cell averages, τ, the steps taken and whether the
/// state is known to be steady.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    phi: Vec<f64>,
    tau: f64,
    steps: u64,
    steady: bool,
    /// [`Solver::inputs_fingerprint`] of the solver it was taken from.
    inputs: u64,
}

impl State {
    /// The time of the state.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The cell averages of the state.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }
}

/// A time-stepping continuum solver holding the current state.
#[derive(Debug, Clone)]
pub struct Solver {
    flux: Flux,
    /// The inputs besides the profile and the start, kept so that a checkpoint can rebuild
    /// the solver.
    config: Config,
    /// Cell width in the conserved coordinate.
    h: f64,
    /// Largest stable time step.
    dt_max: f64,
    /// Diffusion coefficient D of `D ∂ψψ φ` (remixing), 0 without.
    diffusion: f64,
    phi: Vec<f64>,
    tau: f64,
    steps: u64,
    /// The current state is a fixed point of a full step of `dt_max`, bit for bit.
    steady: bool,
    /// Steps left to find a steady state once a request exceeded the budget (None: no limit).
    /// It belongs to one request: every request starts without it.
    search_steps_left: Option<u64>,
    work: Work,
    /// The vector width the stages are compiled for (every width gives the same values, bit
    /// for bit).
    kernel: Kernel,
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

impl Solver {
    /// A solver for the interface frequencies `f` (length `cells - 1`) starting from the cell
    /// averages `phi0` (length `cells`, each in [0, 1]) at τ = 0.
    pub fn new(f: &[f64], phi0: &[f64], config: &Config) -> Result<Solver> {
        let n = phi0.len();
        if n == 0 {
            return Err(Error::invalid("cells", "the grid needs at least one cell"));
        }
        if f.len() + 1 != n {
            return Err(Error::invalid(
                "profile",
                format!(
                    "the profile needs one frequency per interior interface, cells - 1 = {}, got {}",
                    n - 1,
                    f.len()
                ),
            ));
        }
        check_cells(n)?;
        if let Some((j, v)) = phi0
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && (0.0..=1.0).contains(*v)))
        {
            return Err(Error::invalid(
                "phi0",
                format!(
                    "cell {j} starts at {}; every concentration must lie in [0, 1]",
                    short(*v)
                ),
            ));
        }
        if !(config.length.is_finite() && config.length > 0.0) {
            return Err(Error::invalid(
                "length",
                format!(
                    "length = {}; it must be finite and > 0",
                    short(config.length)
                ),
            ));
        }
        let cfl = config.cfl.unwrap_or(config.scheme.default_cfl());
        if !(cfl > 0.0 && cfl <= 1.0) {
            return Err(Error::invalid(
                "cfl",
                format!("cfl = {}; it must lie in (0, 1]", short(cfl)),
            ));
        }
        let flux = Flux::new(f, config.k, config.closure)?;
        let h = config.length / n as f64;
        let speed = flux.max_speed();
        let dt_max = if speed > 0.0 {
            cfl * h / speed
        } else {
            f64::INFINITY
        };
        Ok(Solver {
            flux,
            config: *config,
            h,
            dt_max,
            diffusion: 0.0,
            phi: phi0.to_vec(),
            tau: 0.0,
            steps: 0,
            steady: false,
            search_steps_left: None,
            work: Work::new(n),
            kernel: Kernel::from_env()?,
        })
    }

    /// The same solver with a diffusion `D ∂ψψ φ` added (remixing: D from
    /// [`remix_diffusivity`]), `diffusion` finite and ≥ 0; 0 leaves it unchanged, bit for bit.
    /// The automaton closure is refused with diffusion: it is the current of the rule
    /// without remixing.
    ///
    /// The diffusive flux `D (φ_{j+1} - φ_j)/h` is added to the first-order and the high-order
    /// interface fluxes alike, so the limiter still blends two conservative fluxes, and the
    /// time step shrinks to `cfl h / (max|F'| + 2D/h)`: the first-order update with diffusion
    /// is then monotone (every cell's own coefficient `1 - λ max|F'| - 2λD/h` stays ≥ 0), which
    /// is what the bound-preserving limiter needs.
    pub fn with_diffusion(mut self, diffusion: f64) -> Result<Solver> {
        if !(diffusion.is_finite() && diffusion >= 0.0) {
            return Err(Error::invalid(
                "remix",
                format!(
                    "the diffusion coefficient is {}; it must be finite and >= 0",
                    short(diffusion)
                ),
            ));
        }
        if diffusion > 0.0 && self.flux.closure() == Closure::Automaton {
            return Err(Error::invalid(
                "closure",
                "closure='automaton' is the exact current of the rule without remixing; with \
                 remix > 0 use closure='mean_field'",
            ));
        }
        if diffusion > 0.0 {
            self.diffusion = diffusion;
            self.dt_max = self.cfl() * self.h / (self.flux.max_speed() + 2.0 * diffusion / self.h);
        }
        Ok(self)
    }

    /// The same solver stepping with `kernel`'s vector width (by default the one
    /// `KINSIEVE_KERNEL` asks for, else the widest the CPU has): the values are the same bit
    /// for bit, only the speed differs.
    pub fn with_kernel(mut self, kernel: Kernel) -> Solver {
        self.kernel = kernel;
        self
    }

    /// The kernel whose vector width the stages are compiled for.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The diffusion coefficient D (0 without remixing).
    pub fn diffusion(&self) -> f64 {
        self.diffusion
    }

    /// Current cell averages.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// The scheme, closure, k, length and CFL number the solver was built with.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The CFL number in use (the given one, or the scheme's default).
    pub fn cfl(&self) -> f64 {
        self.config.cfl.unwrap_or(self.config.scheme.default_cfl())
    }

    /// The swap frequency f of every interior interface, as given.
    pub fn frequencies(&self) -> &[f64] {
        self.flux.frequencies()
    }

    /// A copy of everything that advancing changes, for [`Solver::restore`].
    pub fn snapshot(&self) -> State {
        State {
            phi: self.phi.clone(),
            tau: self.tau,
            steps: self.steps,
            steady: self.steady,
            inputs: self.inputs_fingerprint(),
        }
    }

    /// Put back a [`State`] taken from this solver (or a copy of it): advancing from it again
    /// repeats what followed it, bit for bit. A state of another solver is refused, naming
    /// `state`: one of other cells, inputs (scheme, closure, k, length, CFL number,
    /// frequencies, diffusion), or of another amount of the conserved quantity (another start).
    pub fn restore(&mut self, state: &State) -> Result<()> {
        let refuse = |why: String| {
            Err(Error::invalid(
                "state",
                format!("{why}; restore a state this solver took"),
            ))
        };
        if state.phi.len() != self.phi.len() {
            return refuse(format!(
                "the state has {} cells, the solver {}",
                state.phi.len(),
                self.phi.len()
            ));
        }
        if state.inputs != self.inputs_fingerprint() {
            return refuse("the state is of a solver with other inputs".into());
        }
        let (theirs, ours) = (compensated_sum(&state.phi) * self.h, self.mass());
        if !same_amount(theirs, ours, self.phi.len()) {
            return refuse(format!(
                "the state holds the amount {theirs}, this solver {ours} (another start)"
            ));
        }
        self.phi.copy_from_slice(&state.phi);
        self.tau = state.tau;
        self.steps = state.steps;
        self.steady = state.steady;
        Ok(())
    }

    /// A fingerprint of everything but the state that decides how the solver steps: its
    /// configuration, frequencies and diffusion (FNV-1a over their bits).
    fn inputs_fingerprint(&self) -> u64 {
        let names = [self.config.scheme.name(), self.flux.closure().name()];
        let scalars = [
            self.config.k,
            self.config.length,
            self.cfl(),
            self.diffusion,
        ];
        let words = names
            .iter()
            .flat_map(|name| name.bytes().map(u64::from))
            .chain(scalars.iter().map(|v| v.to_bits()))
            .chain(self.flux.frequencies().iter().map(|v| v.to_bits()));
        words.fold(0xcbf2_9ce4_8422_2325, |hash, word| {
            (hash ^ word).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    /// Current time.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Time steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// True once a full time step has left every cell unchanged to the last bit: the state is
    /// then final, and later output times are reached without stepping.
    pub fn is_steady(&self) -> bool {
        self.steady || self.dt_max.is_infinite()
    }

    /// The largest time step the CFL condition allows (infinite when nothing moves).
    pub fn dt_max(&self) -> f64 {
        self.dt_max
    }

    /// The conserved quantity `Σ φ_j h` (∫ φ dψ; ∫ u φ dζ for a velocity), summed with
    /// Neumaier's compensation so that it resolves changes of one ulp per cell.
    pub fn mass(&self) -> f64 {
        compensated_sum(&self.phi) * self.h
    }

    /// Advance to exactly `target` (≥ the current τ).
    pub fn advance_to(&mut self, target: f64) -> Result<()> {
        self.advance_to_with(target, &mut |_| true)
    }

    /// Advance to exactly `target`, calling `progress(τ)` every few million cell updates; a
    /// `false` from it stops the run with [`Error::Interrupted`].
    ///
    /// Full steps over a steady state are skipped (exactly: see the module notes); a request
    /// beyond [`MAX_CELL_UPDATES`] that does not settle within [`STEADY_SEARCH_UPDATES`] is
    /// refused with [`Error::InvalidParameter`] naming `tau`.
    ///
    /// A refused request leaves the solver where it was; an interrupted one leaves it at the
    /// τ it had reached, from which advancing again continues exactly.
    pub fn advance_to_with(
        &mut self,
        target: f64,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<()> {
        self.request(|solver| solver.walk_to(target, progress))
    }

    /// Run one request: its steady-state allowance ends with it, and a refusal
    /// ([`Error::InvalidParameter`]) puts the state back as it was before the request.
    fn request<T>(&mut self, run: impl FnOnce(&mut Solver) -> Result<T>) -> Result<T> {
        let before = self.snapshot();
        let result = run(self);
        self.search_steps_left = None;
        if matches!(result, Err(Error::InvalidParameter { .. })) {
            self.restore(&before).expect("a state of this solver");
        }
        result
    }

    /// Step to exactly `target` within the current request.
    fn walk_to(&mut self, target: f64, progress: &mut dyn FnMut(f64) -> bool) -> Result<()> {
        if !(target.is_finite() && target >= self.tau) {
            return Err(Error::invalid(
                "tau",
                format!(
                    "cannot advance from τ = {} to τ = {}; output times must be finite \
                     and increasing",
                    short(self.tau),
                    short(target)
                ),
            ));
        }
        if self.dt_max.is_infinite() {
            self.tau = target;
            return Ok(());
        }
        self.plan(target);
        let steps_per_check = (CELL_UPDATES_PER_CHECK / self.updates_per_step()).max(1);
        let mut since_check = 0;
        while self.tau < target {
            if self.steady {
                self.jump_to(target);
                break;
            }
            let remaining = target - self.tau;
            let dt = if remaining <= self.dt_max {
                remaining
            } else {
                self.dt_max
            };
            let next = if dt == remaining {
                target
            } else {
                self.tau + dt
            };
            if next == self.tau {
                return Err(self.step_below_resolution());
            }
            self.spend_search_step(target)?;
            let changed = self.step(dt);
            // Only an unchanged full step proves a fixed point of the full step.
            self.steady = !changed && dt == self.dt_max;
            self.steps += 1;
            self.tau = next;
            since_check += 1;
            if since_check == steps_per_check {
                since_check = 0;
                if !progress(self.tau) {
                    return Err(Error::Interrupted);
                }
            }
        }
        Ok(())
    }

    /// Advance through the output times `tau` (strictly increasing, none before the current
    /// τ) and return the cell averages at each, shape `(tau.len(), cells)`; `progress` as for
    /// [`Solver::advance_to_with`], and also called at every output.
    ///
    /// The whole request is budgeted at once, so that a late last output fails before the
    /// early ones are computed. The values are those of [`Solver::advance_to`] to each output
    /// in turn, bit for bit.
    pub fn record_with(
        &mut self,
        tau: &[f64],
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Array2<f64>> {
        self.request(|solver| solver.walk_through(tau, progress))
    }

    /// Step through the output times `tau` within one request, keeping φ at each.
    fn walk_through(
        &mut self,
        tau: &[f64],
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Array2<f64>> {
        validate_tau(tau)?;
        if tau[0] < self.tau {
            return Err(Error::invalid(
                "tau",
                format!(
                    "tau[0] = {} is before the solver's current τ = {}; output times must not \
                     precede it",
                    short(tau[0]),
                    short(self.tau)
                ),
            ));
        }
        if self.dt_max.is_finite() {
            self.plan(tau[tau.len() - 1]);
        }
        let n = self.phi.len();
        let values = zeroed_vec(
            "the continuum output",
            "len(tau) or cells",
            tau.len().saturating_mul(n),
        )?;
        let mut out =
            Array2::from_shape_vec((tau.len(), n), values).expect("len(tau) × cells values");
        for (row, &t) in tau.iter().enumerate() {
            self.walk_to(t, progress)?;
            out.row_mut(row)
                .iter_mut()
                .zip(&self.phi)
                .for_each(|(o, &p)| *o = p);
            if !progress(t) {
                return Err(Error::Interrupted);
            }
        }
        Ok(out)
    }

    /// Cell updates of one time step: cells × Runge–Kutta stages.
    fn updates_per_step(&self) -> u64 {
        self.config.scheme.stages() * self.phi.len() as u64
    }

    /// Cell updates needed to reach `target` from the current τ by stepping.
    fn updates_to(&self, target: f64) -> f64 {
        ((target - self.tau) / self.dt_max).ceil() * self.updates_per_step() as f64
    }

    /// Enter the steady-state search when reaching `target` would exceed the budget.
    fn plan(&mut self, target: f64) {
        if self.search_steps_left.is_none() && self.updates_to(target) > MAX_CELL_UPDATES as f64 {
            self.search_steps_left = Some((STEADY_SEARCH_UPDATES / self.updates_per_step()).max(1));
        }
    }

    /// Count one step against the search allowance; refuse once it is spent.
    fn spend_search_step(&mut self, target: f64) -> Result<()> {
        match self.search_steps_left.as_mut() {
            None => Ok(()),
            Some(0) => Err(self.over_budget(target)),
            Some(left) => {
                *left -= 1;
                Ok(())
            }
        }
    }

    /// Move a steady state to `target` without stepping, counting the steps it stands for.
    fn jump_to(&mut self, target: f64) {
        let skipped = ((target - self.tau) / self.dt_max).ceil();
        self.steps = self.steps.saturating_add(skipped as u64);
        self.tau = target;
    }

    fn over_budget(&self, target: f64) -> Error {
        let steps = (target - self.tau) / self.dt_max;
        Error::invalid(
            "tau",
            format!(
                "reaching τ = {target:e} from τ = {:e} needs about {steps:.2e} time steps of \
                 {:.3e} ({} cells, {} stage(s) per step), more than the budget of {MAX_CELL_UPDATES} \
                 cell updates, and the state is still changing at τ = {:e}; ask for an earlier tau, \
                 or use fewer cells or a larger cfl",
                self.tau,
                self.dt_max,
                self.phi.len(),
                self.config.scheme.stages(),
                self.tau
            ),
        )
    }

    fn step_below_resolution(&self) -> Error {
        Error::invalid(
            "tau",
            format!(
                "the time step {:.3e} is below the resolution of τ = {:e}, so τ cannot advance; \
                 ask for earlier output times, or use fewer cells or a larger cfl",
                self.dt_max, self.tau
            ),
        )
    }

    /// One time step of length `dt`: one forward-Euler-shaped stage for Godunov and
    /// MUSCL–Hancock, the SSP Runge–Kutta method of order three for WENO5; true when any cell
    /// changed. The convex combinations are written as `a + w (b - a)`, which returns `a`
    /// exactly where a stage changed nothing, so steady regions do not drift by an ulp per step.
    fn step(&mut self, dt: f64) -> bool {
        let job = StepJob {
            stage: Stage {
                flux: &self.flux,
                scheme: self.config.scheme,
                lambda: dt / self.h,
                diffusion_over_h: self.diffusion / self.h,
            },
            phi: &mut self.phi,
            work: &mut self.work,
        };
        match self.kernel {
            Kernel::Avx512(cpu) => cpu.widen(job),
            Kernel::Avx2(cpu) => cpu.widen(job),
            Kernel::Scalar => job.run(),
        }
    }
}

/// One time step ([`Solver::step`]) as a job that can be compiled for a wider vector.
struct StepJob<'a> {
    stage: Stage<'a>,
    phi: &'a mut Vec<f64>,
    work: &'a mut Work,
}

impl WidenedJob for StepJob<'_> {
    type Output = bool;

    #[inline(always)]
    fn run(self) -> bool {
        let StepJob {
            stage,
            phi,
            work: w,
        } = self;
        let mut s1 = std::mem::take(&mut w.stage1);
        let mut s2 = std::mem::take(&mut w.stage2);
        let changed = match stage.scheme {
            Scheme::Godunov | Scheme::Muscl => {
                let changed = euler(&stage, phi, &mut s1, w);
                std::mem::swap(phi, &mut s1);
                changed
            }
            Scheme::Weno5 => {
                euler(&stage, phi, &mut s1, w);
                euler(&stage, &s1, &mut s2, w);
                for (b, &p) in s2.iter_mut().zip(phi.iter()) {
                    *b = settle(p + 0.25 * (*b - p));
                }
                euler(&stage, &s2, &mut s1, w);
                blend(phi, &s1, 2.0 / 3.0)
            }
        };
        w.stage1 = s1;
        w.stage2 = s2;
        changed
    }
}

/// `phi += weight (stage - phi)`, clamped to [0, 1]; true when any cell changed.
#[inline(always)]
fn blend(phi: &mut [f64], stage: &[f64], weight: f64) -> bool {
    let mut changed = false;
    for (p, &b) in phi.iter_mut().zip(stage) {
        let new = settle(*p + weight * (b - *p));
        changed |= new.to_bits() != p.to_bits();
        *p = new;
    }
    changed
}

/// True when the two states differ in any bit of any cell.
#[inline(always)]
fn differs(a: &[f64], b: &[f64]) -> bool {
    a.iter()
        .zip(b)
        .fold(false, |any, (x, y)| any | (x.to_bits() != y.to_bits()))
}

/// What one forward-Euler stage needs besides the state.
struct Stage<'a> {
    flux: &'a Flux,
    scheme: Scheme,
    /// Δτ / h.
    lambda: f64,
    /// D / h: the diffusive flux is `D/h (φ_{j+1} - φ_j)` (0 without remixing).
    diffusion_over_h: f64,
}

/// One forward-Euler stage `dst = src + λ (D_{j+½} - D_{j-½})` with limited fluxes (for
/// MUSCL–Hancock, fluxes of the half-step predicted faces); true when any cell changed.
#[inline(always)]
fn euler(stage: &Stage<'_>, src: &[f64], dst: &mut [f64], w: &mut Work) -> bool {
    // Compiled once per closure: no branch on the closure in the loops over the cells.
    match stage.flux.law() {
        FluxLaw::MeanField(law) => euler_with(law, stage, src, dst, w),
        FluxLaw::Automaton(law) => euler_with(law, stage, src, dst, w),
    }
}

/// [`euler`] with the flux law `law` of `stage.flux`.
#[inline(always)]
fn euler_with<L: Law>(
    law: L,
    stage: &Stage<'_>,
    src: &[f64],
    dst: &mut [f64],
    w: &mut Work,
) -> bool {
    let (scheme, lambda, d) = (stage.scheme, stage.lambda, stage.diffusion_over_h);
    godunov::fluxes(law, src, &mut w.low);
    add_diffusion(src, d, &mut w.low);
    let limited = match scheme {
        Scheme::Godunov => &w.low,
        Scheme::Muscl if d == 0.0 => {
            muscl::reconstruct(src, &mut w.bottom, &mut w.top);
            muscl::predicted_fluxes(
                law,
                0.5 * lambda,
                &w.bottom,
                &w.top,
                &mut w.up,
                &mut w.down,
                &mut w.high,
            );
            return finish_limited(src, dst, lambda, w);
        }
        Scheme::Muscl => {
            muscl::reconstruct(src, &mut w.bottom, &mut w.top);
            muscl::predict(
                law,
                0.5 * lambda,
                d,
                src,
                &mut w.bottom,
                &mut w.top,
                &mut w.half,
                &mut w.up,
            );
            godunov::fluxes_from_faces(law, &w.bottom, &w.top, &mut w.high);
            // The diffusive flux of the predicted averages (midpoint in time).
            add_diffusion_at_half_step(src, &w.half, d, &mut w.high);
            bounds::limit(src, lambda, &w.low, &mut w.high, &mut w.up, &mut w.down);
            &w.high
        }
        Scheme::Weno5 => {
            weno5::reconstruct(src, &mut w.bottom, &mut w.top);
            godunov::fluxes_from_faces(law, &w.bottom, &w.top, &mut w.high);
            add_diffusion(src, d, &mut w.high);
            return finish_limited(src, dst, lambda, w);
        }
    };
    let n = src.len();
    let q = &mut w.transfer;
    q[0] = 0.0;
    q[n] = 0.0;
    let interior = q[1..n].iter_mut().zip(&limited[1..n]).zip(src.windows(2));
    for ((t, &flux), pair) in interior {
        *t = transfer(lambda, flux, pair[0], pair[1]);
    }
    apply_transfers(src, dst, q)
}

/// The end of a high-order stage: the fluxes `w.high` limited against `w.low`
/// ([`bounds::limit`]), turned into transfers and applied, in one pass for the first two.
#[inline(always)]
fn finish_limited(src: &[f64], dst: &mut [f64], lambda: f64, w: &mut Work) -> bool {
    let (low, high, q) = (&w.low, &w.high, &mut w.transfer);
    let finish = |flux, below, above| transfer(lambda, flux, below, above);
    bounds::limit_into(src, lambda, low, high, &mut w.up, &mut w.down, q, finish);
    apply_transfers(src, dst, q)
}

/// The amount `λ D` an interface flux `flux` moves between the cells `below` and `above` in
/// one stage, in whole ulps ([`representable`]).
#[inline(always)]
fn transfer(lambda: f64, flux: f64, below: f64, above: f64) -> f64 {
    representable(lambda * flux, below, above)
}

/// `dst = src + (q_{j+½} - q_{j-½})`, settled; true when any cell changed.
#[inline(always)]
fn apply_transfers(src: &[f64], dst: &mut [f64], q: &[f64]) -> bool {
    let mut changed = false;
    for ((d, &s), pair) in dst.iter_mut().zip(src).zip(q.windows(2)) {
        *d = settle(s + (pair[1] - pair[0]));
        changed |= d.to_bits() != s.to_bits();
    }
    changed
}

/// [`add_diffusion`] for the averages half a step on, `src + half`.
#[inline(always)]
fn add_diffusion_at_half_step(
    src: &[f64],
    half: &[f64],
    diffusion_over_h: f64,
    fluxes: &mut [f64],
) {
    if diffusion_over_h == 0.0 {
        return;
    }
    for i in 1..src.len() {
        let (lower, upper) = (src[i - 1] + half[i - 1], src[i] + half[i]);
        fluxes[i] += diffusion_over_h * (upper - lower);
    }
}

/// Add the downward diffusive flux `D/h (φ_{j+1} - φ_j)` to every interior interface of
/// `fluxes` (layout of [`godunov::fluxes`]); nothing at all when `diffusion_over_h` is 0, so
/// runs without remixing are unchanged bit for bit.
#[inline(always)]
fn add_diffusion(src: &[f64], diffusion_over_h: f64, fluxes: &mut [f64]) {
    if diffusion_over_h == 0.0 {
        return;
    }
    for i in 1..src.len() {
        fluxes[i] += diffusion_over_h * (src[i] - src[i - 1]);
    }
}

/// Concentrations below this are set to 0. The high-order schemes would otherwise leave
/// tails of ever smaller values in the pure regions (down to subnormal numbers, which cost
/// about a hundred times more per operation, and squares of them in WENO's indicators), which
/// made their cost grow faster than the cells. The mass this drops is below 1e-150 per cell.
const NEGLIGIBLE: f64 = 1e-150;

/// A stage value clamped to [0, 1] (which only removes round-off: the limiter guarantees the
/// bounds) with negligible concentrations flushed to 0.
#[inline(always)]
fn settle(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v < NEGLIGIBLE {
        0.0
    } else {
        v
    }
}

/// `amount` truncated towards zero to a whole number of ulps of the larger of the two cell
/// values `a, b ≥ 0` it moves between.
///
/// Both cells then change by exactly representable amounts: a cell stuck one ulp below 1 can
/// no longer swallow (by rounding) the tiny transfers that its neighbour, with a finer ulp,
/// does lose, which would leak mass at every step forever. The flux changes by less than one
/// ulp of φ, far below any truncation error.
#[inline(always)]
fn representable(amount: f64, a: f64, b: f64) -> f64 {
    // Branch-free, so that the loop over the interfaces vectorises: the exponent field of
    // max(a, b) (which is ≥ 0, so its bits are the field and the mantissa), as raw bits.
    const FIELD: u64 = 0x7ff << 52;
    let larger = a.max(b);
    let field = larger.to_bits() & FIELD;
    // ulp = 2^(e - 52) has field e - 52; 1/ulp has field 2098 - e, in [52, 2045] where it
    // is used (normal), so the product is the quotient amount / ulp bit for bit.
    let ulp = f64::from_bits(field.wrapping_sub(52 << 52));
    let inverse = f64::from_bits((2098u64 << 52).wrapping_sub(field));
    let truncated = truncate(amount * inverse) * ulp;
    // Cell values below 2^-970 (field ≤ 52): nothing to protect.
    if larger < TINY_CELL {
        amount
    } else {
        truncated
    }
}

/// 2^-970, the smallest value with exponent field 53: [`representable`] leaves transfers
/// between smaller cell values alone.
const TINY_CELL: f64 = f64::from_bits(53 << 52);

/// `x.trunc()` without the library call that the baseline x86-64 target makes of it (it has
/// no rounding instruction): below 2^52, adding and subtracting 2^52 rounds |x| to the nearest
/// integer, one less where that rounded up; above 2^52 every f64 is an integer. The sign is
/// put back last (so -0.3 gives -0, as trunc does).
#[inline(always)]
fn truncate(x: f64) -> f64 {
    const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0; // 2^52
    let magnitude = x.abs();
    let nearest = (magnitude + INTEGERS_FROM) - INTEGERS_FROM;
    let down = if nearest > magnitude {
        nearest - 1.0
    } else {
        nearest
    };
    let whole = if magnitude < INTEGERS_FROM {
        down
    } else {
        magnitude
    };
    whole.copysign(x)
}

/// True when two amounts of the conserved quantity over `cells` cells are one amount: equal
/// but for the round-off that stepping accumulates (far below what any other start differs by).
fn same_amount(a: f64, b: f64, cells: usize) -> bool {
    (a - b).abs() <= 1e-9 * (a.abs().max(b.abs()) + 1.0 / cells as f64)
}

/// Σ x with Neumaier's compensated summation.
pub fn compensated_sum(x: &[f64]) -> f64 {
    let (mut sum, mut comp) = (0.0f64, 0.0f64);
    for &v in x {
        let t = sum + v;
        comp += if sum.abs() >= v.abs() {
            (sum - t) + v
        } else {
            (v - t) + sum
        };
        sum = t;
    }
    sum + comp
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

/// Solve from `phi0` with interface frequencies `f` and return the cell averages at every
/// output time, shape `(tau.len(), cells)`.
pub fn solve(f: &[f64], phi0: &[f64], tau: &[f64], config: &Config) -> Result<Array2<f64>> {
    solve_with(f, phi0, tau, config, &mut |_| true)
}

/// [`solve`] with a progress callback, called with the current τ every few million cell
/// updates and at every output; returning `false` stops with [`Error::Interrupted`]. A new
/// [`Solver`] recording every output: there is one way of stepping.
pub fn solve_with(
    f: &[f64],
    phi0: &[f64],
    tau: &[f64],
    config: &Config,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Array2<f64>> {
    validate_tau(tau)?;
    Solver::new(f, phi0, config)?.record_with(tau, progress)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncate_is_trunc() {
        let values = [
            0.0,
            -0.0,
            0.3,
            -0.3,
            0.5,
            1.5,
            2.5,
            -2.5,
            0.999_999_999_999_999_9,
            1.0,
            7.0,
            123_456.789,
            -98_765.432_1,
            4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            -4_503_599_627_370_497.0,
            1e300,
            -1e-300,
            f64::MIN_POSITIVE,
            5e-324,
        ];
        for x in values {
            assert_eq!(truncate(x).to_bits(), x.trunc().to_bits(), "{x:e}");
        }
        let mut x = 1.0e-6f64;
        while x < 1e17 {
            for v in [x, -x, x * 1.37, -x * 2.91] {
                assert_eq!(truncate(v).to_bits(), v.trunc().to_bits(), "{v:e}");
            }
            x *= 1.618;
        }
    }

    #[test]
    fn representable_is_a_whole_number_of_ulps() {
        // The reference: the division by the ulp of the larger cell value.
        let reference = |amount: f64, a: f64, b: f64| {
            let exponent = (a.max(b).to_bits() >> 52) & 0x7ff;
            if exponent <= 52 {
                return amount;
            }
            let ulp = f64::from_bits((exponent - 52) << 52);
            (amount / ulp).trunc() * ulp
        };
        let cells = [
            0.0,
            1e-300,
            1e-200,
            3e-17,
            0.25,
            0.3,
            0.5,
            0.999_999_999_999_999_9,
            1.0,
        ];
        let amounts = [0.0, -0.0, 1e-310, 1e-20, -3.3e-17, 1e-3, -0.125, 0.7];
        for &a in &cells {
            for &b in &cells {
                for &m in &amounts {
                    let got = representable(m, a, b);
                    assert_eq!(
                        got.to_bits(),
                        reference(m, a, b).to_bits(),
                        "{m:e} {a:e} {b:e}"
                    );
                }
            }
        }
    }
}
