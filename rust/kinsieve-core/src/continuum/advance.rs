//! Advancing a solver: the time-step loop to each output time, the skip over a steady state,
//! and the work budget that refuses a request that would not settle.

use super::config::validate_tau;
use super::solver::Solver;
use super::stage::{Stage, StepJob};
use crate::error::{short, Error, Result};
use crate::kernel::Kernel;
use crate::memory::zeroed_vec;
use crate::simd::WidenedJob;
use ndarray::Array2;

/// Cell updates between two calls of the progress callback (about a few milliseconds of work).
pub(super) const CELL_UPDATES_PER_CHECK: u64 = 1 << 22;

/// Most cell updates (cells × Runge–Kutta stages × time steps) the solver takes on its way to
/// an output time without further ado: 2^34 ≈ 1.7e10, a few minutes of work.
pub const MAX_CELL_UPDATES: u64 = 1 << 34;

/// Cell updates that a request beyond [`MAX_CELL_UPDATES`] may spend looking for a steady
/// state before it is refused: 2^26 ≈ 6.7e7, about a second of work. Enough for constant f and
/// Bagnold on the default 400 cells to settle; columns whose f vanishes at a wall (the shear
/// band) approach their final state geometrically slowly there and need explicit times.
pub const STEADY_SEARCH_UPDATES: u64 = 1 << 26;

impl Solver {
    /// Advance to exactly `target` (≥ the current τ).
    pub fn advance_to(&mut self, target: f64) -> Result<()> {
        self.advance_to_with(target, &mut |_| true)
    }

    /// Advance to exactly `target`, calling `progress(τ)` every few million cell updates; a
    /// `false` from it stops the run with [`Error::Interrupted`].
    ///
    /// Full steps over a steady state are skipped (exactly: see the notes of
    /// [`crate::continuum`]); a request beyond [`MAX_CELL_UPDATES`] that does not settle within
    /// [`STEADY_SEARCH_UPDATES`] is refused with [`Error::InvalidParameter`] naming `tau`.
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
    pub(super) fn step(&mut self, dt: f64) -> bool {
        let job = StepJob {
            stage: Stage {
                flux: &self.flux,
                scheme: self.config.scheme,
                lambda: dt / self.h,
                diffusion_over_h: self.diffusion / self.h,
                rule: self
                    .rule_diffusion
                    .as_ref()
                    .map(|rule| (rule, 1.0 / self.h)),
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
