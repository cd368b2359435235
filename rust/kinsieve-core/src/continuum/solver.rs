//! The continuum solver: built from a problem's inputs, holding the current state, with
//! snapshots to put back; and the solves of one call.

use super::config::{check_cells, validate_tau, Config};
use super::flux::{Closure, Flux, RemixDiffusion};
use super::mixture::{missing_height, remix_diffusivity};
use super::stage::Work;
use super::sums::{compensated_sum, same_amount};
use crate::error::{short, Error, Result};
use crate::kernel::Kernel;
use ndarray::Array2;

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
    pub(super) flux: Flux,
    /// The inputs besides the profile and the start, kept so that a checkpoint can rebuild
    /// the solver.
    pub(super) config: Config,
    /// Cell width in the conserved coordinate.
    pub(super) h: f64,
    /// Largest stable time step.
    pub(super) dt_max: f64,
    /// Diffusion coefficient D of `D ∂ψψ φ` (remixing), 0 without.
    pub(super) diffusion: f64,
    /// The remixing rule's own diffusion (the automaton closure with remixing), None without.
    pub(super) rule_diffusion: Option<RemixDiffusion>,
    pub(super) phi: Vec<f64>,
    pub(super) tau: f64,
    pub(super) steps: u64,
    /// The current state is a fixed point of a full step of `dt_max`, bit for bit.
    pub(super) steady: bool,
    /// Steps left to find a steady state once a request exceeded the budget (None: no limit).
    /// It belongs to one request: every request starts without it.
    pub(super) search_steps_left: Option<u64>,
    pub(super) work: Work,
    /// The vector width the stages are compiled for (every width gives the same values, bit
    /// for bit).
    pub(super) kernel: Kernel,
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
            rule_diffusion: None,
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
    /// The automaton closure is refused with a constant diffusion: it takes the remixing
    /// rule's own ([`Solver::with_remixing`]).
    ///
    /// The diffusive flux `D (φ_{j+1} - φ_j)/h` is added to the first-order and the high-order
    /// interface fluxes alike, so the limiter still blends two conservative fluxes, and the
    /// time step shrinks to `cfl h / (max|F'| + 2D/h)`: the first-order update with diffusion
    /// is then monotone (every cell's own coefficient `1 - λ max|F'| - 2λD/h` stays ≥ 0), which
    /// is what the bound-preserving limiter needs.
    ///
    /// [`remix_diffusivity`]: super::remix_diffusivity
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
                "closure='automaton' takes the remixing rule's own diffusion: give it remix \
                 and height (with_remixing), not a diffusion coefficient",
            ));
        }
        if diffusion > 0.0 {
            self.diffusion = diffusion;
            self.dt_max = self.cfl() * self.h / (self.flux.max_speed() + 2.0 * diffusion / self.h);
        }
        Ok(self)
    }

    /// The same solver for the rule with remixing `remix` (q) in a column of `height` rows N:
    /// the closure's own current and diffusion. Mean field: its flux with the diffusion
    /// [`remix_diffusivity`] `q/(kN)` ([`Solver::with_diffusion`]). Automaton: the exact
    /// current of the remixing rule ([`remix_current`]) and its collective diffusion
    /// ([`remix_diffusion`], which depends on φ) at every interface, added as the constant
    /// diffusion is, at the mean of the two cells; the time step shrinks to
    /// `cfl h / (max|F'| + 2 max D / h)`. `remix` 0 leaves the solver unchanged, bit for bit;
    /// otherwise `height` is needed (≥ 2) and, for the automaton, `f + q <= 1` and `q < 1`.
    ///
    /// [`remix_current`]: super::flux::remix_current
    /// [`remix_diffusion`]: super::flux::remix_diffusion
    pub fn with_remixing(mut self, remix: f64, height: Option<u64>) -> Result<Solver> {
        if remix == 0.0 {
            return Ok(self);
        }
        let height = height.ok_or_else(missing_height)?;
        if self.flux.closure() == Closure::MeanField {
            let diffusion = remix_diffusivity(height, self.config.k, remix)?;
            return self.with_diffusion(diffusion);
        }
        if self.diffusion > 0.0 {
            return Err(Error::invalid(
                "remix",
                "the solver already has a diffusion; remixing sets its own",
            ));
        }
        let f = self.flux.frequencies().to_vec();
        let rule = RemixDiffusion::new(&f, self.config.k, remix, height)?;
        self.flux = Flux::remixing(&f, self.config.k, Closure::Automaton, remix)?;
        let rate = self.flux.max_speed() + 2.0 * rule.max() / self.h;
        self.dt_max = if rate > 0.0 {
            self.cfl() * self.h / rate
        } else {
            f64::INFINITY
        };
        self.rule_diffusion = Some(rule);
        Ok(self)
    }

    /// The remixing q of the automaton closure's current and diffusion (0 without, and for
    /// mean field, whose remixing is its [`Solver::diffusion`]).
    pub fn remix(&self) -> f64 {
        self.flux.remix()
    }

    /// The rows N of the automaton closure's remixing diffusion (None without).
    pub fn remix_height(&self) -> Option<u64> {
        self.rule_diffusion.as_ref().map(RemixDiffusion::height)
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
            self.flux.remix(),
            self.remix_height().map_or(0.0, |n| n as f64),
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
