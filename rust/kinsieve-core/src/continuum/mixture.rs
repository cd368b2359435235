//! Mixtures of S ≥ 2 sizes and diffusive remixing: Gray & Ancey's (2011) multi-component
//! equation with the flux of the automaton's rule, and Gray & Chugunov's (2006) remixing
//! diffusion.
//!
//! # The rule and its flux
//!
//! Species are numbered from the smallest (0). A tried bond holding the smaller `u` above the
//! larger `l` swaps with probability `f·s_ul + q`, the reverse order with probability `q`
//! (`s` the sieve, `q` the remixing). With the bond's two sites independent (mean field) the
//! segregation part carries species i down at the rate, in τ units,
//!
//! ```text
//! F_i = g x_i Σ_j A_ij x_j,   A_ij = s_ij (i < j), -s_ji (i > j), 0 (i = j),   g = f/k,
//! ```
//!
//! and `∂_τ x_i = ∂_ζ F_i`. A is antisymmetric, so `Σ_i F_i = 0`. With the sieve all ones
//! every partial sum `y_i = x_0 + … + x_i` (the species up to i against the rest) is a binary
//! automaton of its own, so its flux is the binary one, and with `closure = automaton` the
//! automaton's exact current: `F_i = [J(y_i) - J(y_{i-1})]/k` ([`super::flux`]).
//!
//! # Remixing
//!
//! The q-part of the rule exchanges any two different neighbours symmetrically. Across a bond
//! it moves species i down at the mean rate `q Σ_{j≠i}(x_i⁺ x_j - x_j⁺ x_i) = q (x_i⁺ - x_i)`
//! (the fractions sum to one), i.e. `q ∂_h x_i` per full step; with a full step `Δτ = k/N` and
//! `∂_h = ∂_ζ / N`, every species diffuses with the same [`remix_diffusivity`]
//! `D = q/(kN)` in ζ, τ units, which is why `height` enters. That is the mean field's
//! diffusion. With the sieve all ones and `closure = automaton` each partial sum is a binary
//! ASEP of the remixing rule and takes its exact current and collective diffusion instead
//! ([`Solver::with_remixing`]); with another sieve remixing goes with the mean field.
//!
//! # Schemes
//!
//! * Sieve all ones: the S − 1 partial sums are evolved by S − 1 binary [`Solver`]s, each with
//!   the diffusion (every one has the same time step, which depends on f, D and the CFL number
//!   only). The smallest species is then the binary solution from `φ0 = x_0`, bit for bit, and
//!   the fractions are the differences of the partial sums. The first-order scheme is monotone,
//!   so it keeps the partial sums ordered (`y_{i-1} ≤ y_i`: every fraction ≥ 0). The
//!   high-order limiter bounds each partial sum in [0, 1] but does not order them: WENO5 lets
//!   them cross (by up to 5e-5 in random ternary starts, so it is refused for three species
//!   or more), MUSCL–Hancock does above CFL 0.8 (so it takes [`ORDERED_MUSCL_CFL`] by default
//!   for three species or more), and any crossing beyond round-off is refused as an error
//!   naming `scheme` ([`mixture_scheme`] picks MUSCL when none is asked for).
//! * Any other sieve: the local Lax–Friedrichs (Rusanov) flux on the fractions, first order,
//!   forward Euler (`scheme = godunov`). With `v_i = g (A x)_i` (|v_i| ≤ g max s) and a
//!   dissipation `α ≥ |v_i|` on both sides of an interface, every cell's update is a sum of
//!   non-negative multiples of its own and its neighbours' fractions when
//!   `Δτ (α + 2D/h)/h ≤ 1`: every fraction stays ≥ 0, the fluxes telescope (each species is
//!   conserved to round-off) and they sum to zero over the species (the sum stays 1).
//!   α is the Gershgorin bound `max_i |(Ax)_i| + x_i Σ_j |A_ij|` of the flux Jacobian's
//!   eigenvalues at the two states, and the time step uses its global bound `2 g max s`.
//! * The automaton's current of any sieve, measured on rings ([`super::measured`]), goes
//!   through the same scheme ([`solve_mixture_measured`]): its flux in place of the mean
//!   field, α and the time step's bound raised by the table's largest slope.
//!
//! # Hyperbolicity
//!
//! For three species the equation loses hyperbolicity for some sieves (complex characteristic
//! speeds, e.g. at x = (0.35, 0.3, 0.35) with s01 = s12 = 0.7, s02 = 0.3): the initial value
//! problem is ill-posed there and no scheme converges. [`Sieve::check_hyperbolic`] evaluates
//! the discriminant of the 2 × 2 Jacobian on a grid of the simplex and refuses such a sieve;
//! it holds whenever s02 ≥ max(s01, s12). For four species and more only a sieve with all its
//! entries equal (a rescaled all-ones sieve, hyperbolic like it) is accepted.

use super::advance::{CELL_UPDATES_PER_CHECK, MAX_CELL_UPDATES, STEADY_SEARCH_UPDATES};
use super::config::{validate_tau, Config, Scheme};
use super::flux::{tasep_current, Closure};
use super::measured::MeasuredCurrent;
use super::solver::Solver;
use crate::error::{short, Error, Result};
use crate::memory::{check_size, zeroed_vec};
pub use crate::sieve::Sieve;
use ndarray::{Array2, Array3, ArrayView2};

/// How far the fractions of a cell may sum from 1.
const SUM_TOLERANCE: f64 = 1e-12;

/// Grid points per unit of the simplex on which the ternary discriminant is checked.
const HYPERBOLICITY_GRID: usize = 200;

/// How far below zero a fraction from the high-order partial sums may fall (round-off of the
/// differences) before the ordering counts as broken.
const ORDER_TOLERANCE: f64 = 1e-15;

/// The refusal of remixing without a column's rows N.
pub(super) fn missing_height() -> Error {
    Error::invalid(
        "height",
        "remix > 0 needs height=N: the remixing diffusion is O(1/N)",
    )
}

/// Diffusion coefficient `D = q/(kN)` of the remixing continuum in ζ, τ units (see the
/// module notes): `height` N ≥ 2, `k` in (0, 1], `remix` q in (0, 1].
pub fn remix_diffusivity(height: u64, k: f64, remix: f64) -> Result<f64> {
    if height < 2 {
        return Err(Error::invalid(
            "height",
            format!("height = {height}; remixing needs the column's rows N >= 2 (D = q/(kN))"),
        ));
    }
    if !(k.is_finite() && k > 0.0 && k <= 1.0) {
        return Err(Error::invalid(
            "k",
            format!(
                "k = {}; it must lie in (0, 1] (a swap probability scale)",
                short(k)
            ),
        ));
    }
    if !(remix.is_finite() && remix > 0.0 && remix <= 1.0) {
        return Err(Error::invalid(
            "remix",
            format!(
                "remix = {}; diffusion needs q in (0, 1] (remix=0 is pure segregation)",
                short(remix)
            ),
        ));
    }
    Ok(remix / (k * height as f64))
}

impl Sieve {
    /// The largest used entry.
    fn max(&self) -> f64 {
        self.pairs()
            .map(|(u, l)| self.get(u, l))
            .fold(0.0, f64::max)
    }

    /// `A_ij`: `s_ij` above the diagonal, `-s_ji` below, 0 on it.
    #[inline]
    fn coupling(&self, i: usize, j: usize) -> f64 {
        match i.cmp(&j) {
            std::cmp::Ordering::Less => self.get(i, j),
            std::cmp::Ordering::Greater => -self.get(j, i),
            std::cmp::Ordering::Equal => 0.0,
        }
    }

    /// Refuse a sieve whose mean-field equation is not hyperbolic (see the module notes).
    pub fn check_hyperbolic(&self) -> Result<()> {
        let first = self.get(0, 1);
        if self.pairs().all(|(u, l)| self.get(u, l) == first) {
            return Ok(());
        }
        if self.species() > 3 {
            return Err(Error::invalid(
                "sieve",
                format!(
                    "for {} species only a sieve with every entry equal is accepted: whether an \
                     uneven sieve keeps the equation hyperbolic is checked for three species only",
                    self.species()
                ),
            ));
        }
        let m = HYPERBOLICITY_GRID;
        for a in 0..=m {
            for b in 0..=(m - a) {
                let x = [
                    a as f64 / m as f64,
                    b as f64 / m as f64,
                    (m - a - b) as f64 / m as f64,
                ];
                let disc = self.ternary_discriminant(&x);
                if disc < -1e-12 {
                    return Err(Error::invalid(
                        "sieve",
                        format!(
                            "the mean-field ternary equation is not hyperbolic at the fractions \
                             ({:.3}, {:.3}, {:.3}) (complex characteristic speeds): the initial \
                             value problem is ill-posed there; a sieve with s02 >= max(s01, s12) \
                             avoids it",
                            x[0], x[1], x[2]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Discriminant `(a - d)² + 4bc` of the Jacobian of (F_0, F_1) in (x_0, x_1) with
    /// x_2 = 1 - x_0 - x_1: negative exactly when the speeds are complex.
    fn ternary_discriminant(&self, x: &[f64; 3]) -> f64 {
        let drift: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| self.coupling(i, j) * x[j]).sum())
            .collect();
        let full = |i: usize, j: usize| {
            let diagonal = if i == j { drift[i] } else { 0.0 };
            diagonal + x[i] * self.coupling(i, j)
        };
        let reduced = |i: usize, j: usize| full(i, j) - full(i, 2);
        let (a, b, c, d) = (reduced(0, 0), reduced(0, 1), reduced(1, 0), reduced(1, 1));
        (a - d) * (a - d) + 4.0 * b * c
    }

    /// Mean-field `F_i = x_i Σ_j A_ij x_j` at one state (g = 1).
    pub(super) fn mean_field(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let drift: f64 = (0..self.species())
                .map(|j| self.coupling(i, j) * x[j])
                .sum();
            *o = x[i] * drift;
        }
    }

    /// Gershgorin bound on the flux Jacobian's eigenvalues at `x` (g = 1); also ≥ |(Ax)_i|.
    fn speed_bound(&self, x: &[f64]) -> f64 {
        (0..self.species())
            .map(|i| {
                let (mut drift, mut row) = (0.0, 0.0);
                for (j, &xj) in x.iter().enumerate() {
                    let a = self.coupling(i, j);
                    drift += a * xj;
                    row += a.abs();
                }
                drift.abs() + x[i] * row
            })
            .fold(0.0, f64::max)
    }
}

/// The downward flux of every species of the constant profile (g = 1, f = k) at the states
/// `fractions` (S × points, each point summing to 1): mean field, or with the sieve all ones
/// the automaton's exact current through the partial sums (see the module notes).
pub fn mixture_flux(
    fractions: ArrayView2<'_, f64>,
    sieve: &Sieve,
    closure: Closure,
    k: f64,
) -> Result<Array2<f64>> {
    let (species, points) = fractions.dim();
    check_species(species, sieve)?;
    if !(k.is_finite() && k > 0.0 && k <= 1.0) {
        return Err(Error::invalid(
            "k",
            format!("k = {}; it must lie in (0, 1]", short(k)),
        ));
    }
    check_closure(closure, sieve)?;
    let mut out = Array2::zeros((species, points));
    let mut x = vec![0.0; species];
    let mut flux = vec![0.0; species];
    for p in 0..points {
        x.iter_mut()
            .zip(fractions.column(p))
            .for_each(|(a, &b)| *a = b);
        match closure {
            Closure::MeanField => sieve.mean_field(&x, &mut flux),
            Closure::Automaton => partial_sum_current(&x, k, &mut flux),
        }
        out.column_mut(p)
            .iter_mut()
            .zip(&flux)
            .for_each(|(a, &b)| *a = b);
    }
    Ok(out)
}

/// `F_i = [J(y_i; k) - J(y_{i-1}; k)]/k` with `y_i` the partial sums, clamped to [0, 1].
fn partial_sum_current(x: &[f64], k: f64, out: &mut [f64]) {
    let (mut partial, mut below) = (0.0f64, 0.0f64);
    for (o, &xi) in out.iter_mut().zip(x) {
        partial += xi;
        let current = tasep_current(partial.clamp(0.0, 1.0), k) / k;
        *o = current - below;
        below = current;
    }
}

/// The fractions and the sieve must be of one number of species.
fn check_species(species: usize, sieve: &Sieve) -> Result<()> {
    if species == sieve.species() {
        return Ok(());
    }
    Err(Error::invalid(
        "sieve",
        format!(
            "the sieve is for {} species, the fractions hold {species}",
            sieve.species()
        ),
    ))
}

/// The automaton's current is exact for the mixture only with the sieve all ones.
fn check_closure(closure: Closure, sieve: &Sieve) -> Result<()> {
    if closure == Closure::Automaton && !sieve.all_ones() {
        return Err(Error::invalid(
            "closure",
            "closure='automaton' is exact only with the sieve all ones (each partial sum of \
             species is then a binary automaton); use closure='mean_field' for this sieve",
        ));
    }
    Ok(())
}

/// The scheme a mixture is solved with: `requested`, checked, or by default WENO5 for two
/// species (one partial sum, no ordering to keep), MUSCL for more with the sieve all ones,
/// and the first-order local Lax–Friedrichs scheme (`Godunov`) for any other sieve.
pub fn mixture_scheme(sieve: &Sieve, requested: Option<Scheme>) -> Result<Scheme> {
    let ones = sieve.all_ones();
    let default = match (ones, sieve.species()) {
        (true, 2) => Scheme::Weno5,
        (true, _) => Scheme::Muscl,
        (false, _) => Scheme::Godunov,
    };
    let scheme = requested.unwrap_or(default);
    if !ones && scheme != Scheme::Godunov {
        return Err(Error::invalid(
            "scheme",
            format!(
                "a sieve other than all ones is solved by the first-order local Lax-Friedrichs \
                 scheme only; pass scheme=\"godunov\" or none (got {:?})",
                scheme.name()
            ),
        ));
    }
    if ones && sieve.species() > 2 && scheme == Scheme::Weno5 {
        return Err(Error::invalid(
            "scheme",
            "WENO5 does not keep the partial sums of three or more species ordered (a fraction \
             can fall below 0 by ~5e-5); use \"muscl\" or \"godunov\", or none",
        ));
    }
    Ok(scheme)
}

/// Solve the mixture from `start` (S × cells fractions, each cell summing to 1) with the
/// interface frequencies `f` (cells − 1), the `sieve` and the remixing `remix` (q) of a
/// column of `height` rows N (needed when q > 0; [`Solver::with_remixing`] says what each
/// closure makes of them); the fractions at every output time, `(tau.len(), S, cells)`.
/// `progress` as for [`Solver::advance_to_with`].
#[allow(clippy::too_many_arguments)]
pub fn solve_mixture(
    f: &[f64],
    start: ArrayView2<'_, f64>,
    sieve: &Sieve,
    tau: &[f64],
    config: &Config,
    remix: f64,
    height: Option<u64>,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Array3<f64>> {
    let cells = check_inputs(start, sieve, tau)?;
    check_closure(config.closure, sieve)?;
    mixture_scheme(sieve, Some(config.scheme))?;
    if sieve.all_ones() {
        partial_sums(f, start, tau, config, (remix, height), progress)
    } else {
        sieve.check_hyperbolic()?;
        let diffusion = if remix == 0.0 {
            0.0
        } else {
            remix_diffusivity(height.ok_or_else(missing_height)?, config.k, remix)?
        };
        Rusanov::new(f, sieve, None, config, diffusion, cells)?.solve(start, tau, progress)
    }
}

/// Solve the mixture of `current`'s sieve as [`solve_mixture`] does, with the automaton's
/// current measured on rings ([`MeasuredCurrent`]) in place of the mean field: the closure
/// `automaton` of a sieve other than all ones, by the local Lax–Friedrichs scheme.
pub fn solve_mixture_measured(
    f: &[f64],
    start: ArrayView2<'_, f64>,
    current: &MeasuredCurrent,
    tau: &[f64],
    config: &Config,
    diffusion: f64,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Array3<f64>> {
    let sieve = current.sieve();
    let cells = check_inputs(start, sieve, tau)?;
    if config.scheme != Scheme::Godunov {
        return Err(Error::invalid(
            "scheme",
            "the measured current is solved by the first-order local Lax-Friedrichs scheme \
             only; pass scheme=\"godunov\" or none",
        ));
    }
    sieve.check_hyperbolic()?;
    Rusanov::new(f, sieve, Some(current), config, diffusion, cells)?.solve(start, tau, progress)
}

/// What both mixture solves check first: the output times, the start against the sieve and
/// the size of the output; the number of cells.
fn check_inputs(start: ArrayView2<'_, f64>, sieve: &Sieve, tau: &[f64]) -> Result<usize> {
    validate_tau(tau)?;
    check_start(start, sieve)?;
    let (species, cells) = start.dim();
    check_size(
        "the mixture output",
        "len(tau), cells or species",
        (tau.len() as u128) * (species as u128) * (cells as u128) * 8,
    )?;
    Ok(cells)
}

/// Every value in [0, 1] and every cell's fractions summing to 1 (to [`SUM_TOLERANCE`]).
fn check_start(start: ArrayView2<'_, f64>, sieve: &Sieve) -> Result<()> {
    let (species, cells) = start.dim();
    check_species(species, sieve)?;
    if cells == 0 {
        return Err(Error::invalid("cells", "the grid needs at least one cell"));
    }
    for j in 0..cells {
        let column = start.column(j);
        if let Some(v) = column
            .iter()
            .find(|v| !(v.is_finite() && (0.0..=1.0).contains(*v)))
        {
            return Err(Error::invalid(
                "fractions",
                format!(
                    "cell {j} starts with a fraction {}; every fraction must lie in [0, 1]",
                    short(*v)
                ),
            ));
        }
        let sum: f64 = column.sum();
        if (sum - 1.0).abs() > SUM_TOLERANCE {
            return Err(Error::invalid(
                "fractions",
                format!("cell {j}'s fractions sum to {sum:.17}; they must sum to 1 (to 1e-12)"),
            ));
        }
    }
    Ok(())
}

/// Sieve all ones: each partial sum a binary solver; the fractions their differences.
fn partial_sums(
    f: &[f64],
    start: ArrayView2<'_, f64>,
    tau: &[f64],
    config: &Config,
    (remix, height): (f64, Option<u64>),
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Array3<f64>> {
    let (species, cells) = start.dim();
    let config = &ordered_config(config, species);
    let mut partial = vec![0.0; cells];
    let mut sums = Vec::with_capacity(species - 1);
    for i in 0..species - 1 {
        for (p, &x) in partial.iter_mut().zip(start.row(i)) {
            // The smallest species itself, bit for bit; later sums clamped against round-off.
            *p = if i == 0 { x } else { (*p + x).min(1.0) };
        }
        let solver = Solver::new(f, &partial, config)?.with_remixing(remix, height)?;
        let mut solver = solver;
        sums.push(solver.record_with(tau, progress)?);
    }
    let mut out = Array3::zeros((tau.len(), species, cells));
    for t in 0..tau.len() {
        for j in 0..cells {
            let mut below = 0.0;
            for (i, sum) in sums.iter().enumerate() {
                out[[t, i, j]] = sum[[t, j]] - below;
                below = sum[[t, j]];
            }
            out[[t, species - 1, j]] = 1.0 - below;
        }
    }
    check_order(&out, config.scheme)?;
    Ok(out)
}

/// The CFL number MUSCL takes by default for three species or more. MUSCL–Hancock keeps one
/// partial sum in [0, 1] up to CFL 1 but not two in order: from x = (0.3, 0.3, 0.4) at 200
/// cells they cross by up to 5e-7 at CFL 0.95–1 and by 3e-13 at 0.9. At 0.8 they stayed
/// ordered to round-off over 200 solves (five ternary and quaternary starts, 50 to 800
/// cells, both closures, simple shear and Bagnold, to τ = 1.5); a smaller CFL number only
/// smears the shocks more (L1 at 800 cells, τ = 0.4: 7.2e-4 at 0.8, 9.7e-4 at 0.5).
pub const ORDERED_MUSCL_CFL: f64 = 0.8;

/// `config` for the partial sums of `species` species: MUSCL without a CFL number of its own
/// takes [`ORDERED_MUSCL_CFL`] when there are two partial sums or more to keep in order.
fn ordered_config(config: &Config, species: usize) -> Config {
    let mut config = *config;
    if species > 2 && config.scheme == Scheme::Muscl && config.cfl.is_none() {
        config.cfl = Some(ORDERED_MUSCL_CFL);
    }
    config
}

/// Refuse fractions below zero by more than round-off (partial sums out of order).
fn check_order(out: &Array3<f64>, scheme: Scheme) -> Result<()> {
    match out.iter().copied().fold(f64::INFINITY, f64::min) {
        lowest if lowest < -ORDER_TOLERANCE => Err(Error::invalid(
            "scheme",
            format!(
                "the {} scheme let the partial sums of the species cross (a fraction reached \
                 {lowest:e}); use scheme=\"godunov\", which keeps them ordered, or a \
                 smaller cfl",
                scheme.name()
            ),
        )),
        _ => Ok(()),
    }
}

/// The first-order local Lax–Friedrichs scheme on the fractions of a general sieve.
struct Rusanov<'a> {
    sieve: &'a Sieve,
    /// The measured current and every interface's place among its levels; None: mean field.
    measured: Option<(&'a MeasuredCurrent, Vec<(usize, f64)>)>,
    /// g = f/k per interior interface.
    g: Vec<f64>,
    /// Δτ of a full step.
    dt_max: f64,
    /// Cell width.
    h: f64,
    diffusion: f64,
}

impl<'a> Rusanov<'a> {
    fn new(
        f: &[f64],
        sieve: &'a Sieve,
        measured: Option<&'a MeasuredCurrent>,
        config: &Config,
        diffusion: f64,
        cells: usize,
    ) -> Result<Rusanov<'a>> {
        // The binary solver checks f, k, the CFL number and the grid; build one to reuse them.
        let phi = vec![0.0; cells];
        let binary = Solver::new(f, &phi, config)?.with_diffusion(diffusion)?;
        let h = config.length / cells as f64;
        let g: Vec<f64> = f.iter().map(|&v| v / config.k).collect();
        let g_max = g.iter().copied().fold(0.0, f64::max);
        let speed = 2.0 * g_max * sieve.max() + g_max * measured.map_or(0.0, |m| m.slope_bound());
        let rate = speed + 2.0 * diffusion / h;
        let dt_max = if rate > 0.0 {
            binary.cfl() * h / rate
        } else {
            f64::INFINITY
        };
        let measured = match measured {
            None => None,
            Some(table) => {
                let levels = f
                    .iter()
                    .map(|&v| table.level_of(v))
                    .collect::<Result<_>>()?;
                Some((table, levels))
            }
        };
        Ok(Rusanov {
            sieve,
            measured,
            g,
            dt_max,
            h,
            diffusion,
        })
    }

    fn solve(
        &self,
        start: ArrayView2<'_, f64>,
        tau: &[f64],
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Array3<f64>> {
        let (species, cells) = start.dim();
        // Cell-major state: x[j * S + i].
        let mut x: Vec<f64> = (0..cells).flat_map(|j| start.column(j).to_vec()).collect();
        let last = tau[tau.len() - 1];
        let updates_per_step = (cells * species) as u64;
        let updates = (last / self.dt_max).ceil() * updates_per_step as f64;
        // Over the budget, step only as long as the steady-state search allows (as the binary
        // solver does): a column that settles is then returned at any later τ.
        let mut search_left = (updates > MAX_CELL_UPDATES as f64)
            .then(|| (STEADY_SEARCH_UPDATES / updates_per_step).max(1));
        let mut steady = false;
        let mut transfer = zeroed_vec("the mixture fluxes", "cells", x.len())?;
        let mut previous = zeroed_vec("the mixture state", "cells", x.len())?;
        let mut out = Array3::zeros((tau.len(), species, cells));
        let steps_per_check = (CELL_UPDATES_PER_CHECK / (cells * species) as u64).max(1);
        let (mut now, mut since_check) = (0.0f64, 0u64);
        for (row, &target) in tau.iter().enumerate() {
            while now < target && self.dt_max.is_finite() && !steady {
                let remaining = target - now;
                let dt = remaining.min(self.dt_max);
                let next = if dt == remaining { target } else { now + dt };
                if next == now {
                    return Err(Error::invalid(
                        "tau",
                        format!(
                            "the time step {:.3e} is below the resolution of τ = {now:e}, so τ \
                             cannot advance; ask for earlier output times, or use fewer cells or \
                             a larger cfl",
                            self.dt_max
                        ),
                    ));
                }
                match search_left.as_mut() {
                    Some(0) => return Err(self.over_budget(last, now)),
                    Some(left) => *left -= 1,
                    None => {}
                }
                previous.copy_from_slice(&x);
                self.step(&mut x, &mut transfer, species, dt / self.h);
                let changed = super::stage::differs(&previous, &x);
                // Only an unchanged full step proves a fixed point of every later step.
                steady = !changed && dt == self.dt_max;
                now = next;
                since_check += 1;
                if since_check == steps_per_check {
                    since_check = 0;
                    if !progress(now) {
                        return Err(Error::Interrupted);
                    }
                }
            }
            now = target;
            for j in 0..cells {
                for i in 0..species {
                    out[[row, i, j]] = x[j * species + i];
                }
            }
            if !progress(target) {
                return Err(Error::Interrupted);
            }
        }
        Ok(out)
    }

    fn over_budget(&self, last: f64, now: f64) -> Error {
        Error::invalid(
            "tau",
            format!(
                "reaching τ = {last:e} needs about {:.2e} time steps of {:.3e}, more than the \
                 budget of {MAX_CELL_UPDATES} cell updates, and the state is still changing at \
                 τ = {now:e}; ask for an earlier tau, or use fewer cells or a larger cfl",
                last / self.dt_max,
                self.dt_max
            ),
        )
    }

    /// One forward-Euler step with `lambda = Δτ/h`; `transfer[m * S + i]` is the amount of
    /// species i moved down across interior interface m (below cell m + 1).
    fn step(&self, x: &mut [f64], transfer: &mut [f64], species: usize, lambda: f64) {
        let cells = x.len() / species;
        let mut lower_flux = vec![0.0; species];
        let mut upper_flux = vec![0.0; species];
        let diffusion_over_h = self.diffusion / self.h;
        for m in 0..cells.saturating_sub(1) {
            let lower = &x[m * species..(m + 1) * species];
            let upper = &x[(m + 1) * species..(m + 2) * species];
            let g = self.g[m];
            let bound = self
                .sieve
                .speed_bound(lower)
                .max(self.sieve.speed_bound(upper));
            let alpha = match &self.measured {
                None => {
                    self.sieve.mean_field(lower, &mut lower_flux);
                    self.sieve.mean_field(upper, &mut upper_flux);
                    g * bound
                }
                Some((table, levels)) => {
                    table.fluxes(lower, levels[m], &mut lower_flux);
                    table.fluxes(upper, levels[m], &mut upper_flux);
                    g * (bound + table.slope_bound())
                }
            };
            for i in 0..species {
                let jump = upper[i] - lower[i];
                let flux = 0.5 * g * (lower_flux[i] + upper_flux[i])
                    + (0.5 * alpha + diffusion_over_h) * jump;
                transfer[m * species + i] = lambda * flux;
            }
        }
        for m in 0..cells.saturating_sub(1) {
            for i in 0..species {
                let moved = transfer[m * species + i];
                x[m * species + i] += moved;
                x[(m + 1) * species + i] -= moved;
            }
        }
        // The update is a non-negative combination, so only round-off can leave [0, 1];
        // negligible tails are flushed to 0 as in the binary schemes.
        x.iter_mut().for_each(|v| *v = super::rounding::settle(*v));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_an_ill_posed_ternary_sieve() {
        let bad = [0.0, 0.7, 0.3, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0];
        let err = Sieve::new(3, &bad).unwrap().check_hyperbolic().unwrap_err();
        assert!(err.to_string().contains("not hyperbolic"), "{err}");
        let good = [0.0, 0.5, 0.9, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0];
        assert!(Sieve::new(3, &good).unwrap().check_hyperbolic().is_ok());
    }

    #[test]
    fn a_checkpoint_keeps_the_diffusion_and_continues_bit_for_bit() {
        let f = vec![0.5; 39];
        let phi: Vec<f64> = (0..40).map(|j| if j < 20 { 0.2 } else { 0.7 }).collect();
        let config = Config::default();
        let d = remix_diffusivity(30, 0.5, 0.2).unwrap();
        let mut solver = Solver::new(&f, &phi, &config)
            .unwrap()
            .with_diffusion(d)
            .unwrap();
        solver.advance_to(0.3).unwrap();
        let grid = super::super::saved::Grid::uniform(40, 1.0);
        let bytes = solver.to_checkpoint("", &grid).unwrap();
        let mut loaded = Solver::from_checkpoint(&bytes).unwrap().solver;
        assert_eq!(loaded.diffusion(), d);
        solver.advance_to(0.9).unwrap();
        loaded.advance_to(0.9).unwrap();
        assert_eq!(solver.phi(), loaded.phi());
        assert!((solver.mass() - 0.45 * 1.0).abs() < 1e-14);
    }

    #[test]
    fn diffusion_alone_flattens_a_step_conservatively() {
        let phi: Vec<f64> = (0..50).map(|j| if j < 25 { 1.0 } else { 0.0 }).collect();
        let mut solver = Solver::new(&[0.0; 49], &phi, &Config::default())
            .unwrap()
            .with_diffusion(0.05)
            .unwrap();
        // The slowest mode decays as exp(-D π² τ): 2.7e-9 of its start at τ = 40.
        solver.advance_to(40.0).unwrap();
        assert!(solver.phi().iter().all(|&v| (v - 0.5).abs() < 1e-8));
        assert!((solver.mass() - 0.5).abs() < 1e-14);
        assert!(Solver::new(&[0.5], &[0.5, 0.5], &Config::default())
            .unwrap()
            .with_diffusion(f64::NAN)
            .is_err());
    }

    /// Uniform numbers in [0, 1) from a fixed linear congruential sequence.
    fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn lax_friedrichs_keeps_random_mixtures_bounded_and_conserved() {
        let mut state = 7;
        for trial in 0..20 {
            let (s01, s12) = (uniform(&mut state), uniform(&mut state));
            let s02 = s01.max(s12) + (1.0 - s01.max(s12)) * uniform(&mut state);
            let sieve = Sieve::new(3, &[0.0, s01, s02, 0.0, 0.0, s12, 0.0, 0.0, 0.0]).unwrap();
            let cells = 40;
            let mut start = Array2::zeros((3, cells));
            for j in 0..cells {
                let (a, b) = (uniform(&mut state), uniform(&mut state));
                let (low, high) = (a.min(b), a.max(b));
                start[[0, j]] = low;
                start[[1, j]] = high - low;
                start[[2, j]] = 1.0 - high;
            }
            let f: Vec<f64> = (1..cells)
                .map(|i| 0.5 * uniform(&mut state) + 0.1 * i as f64 / cells as f64)
                .collect();
            let config = Config {
                scheme: Scheme::Godunov,
                ..Config::default()
            };
            let remix = if trial % 2 == 0 { 0.0 } else { 0.01 };
            let out = solve_mixture(
                &f,
                start.view(),
                &sieve,
                &[0.3, 1.0],
                &config,
                remix,
                Some(2),
                &mut |_| true,
            )
            .unwrap();
            assert!(
                out.iter().all(|&v| (0.0..=1.0).contains(&v)),
                "trial {trial}"
            );
            for t in 0..2 {
                for i in 0..3 {
                    let before: f64 = start.row(i).sum();
                    let after: f64 = (0..cells).map(|j| out[[t, i, j]]).sum();
                    assert!((after - before).abs() < 1e-13, "trial {trial} species {i}");
                }
                for j in 0..cells {
                    let sum: f64 = (0..3).map(|i| out[[t, i, j]]).sum();
                    assert!((sum - 1.0).abs() < 1e-14, "trial {trial} cell {j}");
                }
            }
        }
    }

    #[test]
    fn mean_field_fluxes_sum_to_zero_and_reduce_with_ones() {
        let sieve = Sieve::ones(3).unwrap();
        let x = ndarray::arr2(&[[0.2], [0.3], [0.5]]);
        let flux = mixture_flux(x.view(), &sieve, Closure::MeanField, 0.5).unwrap();
        assert!((flux[[0, 0]] - 0.2 * 0.8).abs() < 1e-15);
        assert!((flux[[0, 0]] + flux[[1, 0]] - 0.5 * 0.5).abs() < 1e-15);
        assert!(flux.sum().abs() < 1e-15);
    }
}
