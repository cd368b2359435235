//! The stages of one time step: the limited forward-Euler stage of every scheme and the SSP
//! Runge–Kutta step built of three of them, as a job compiled for each vector width.

use super::bounds;
use super::config::Scheme;
use super::flux::{mobility, Flux, FluxLaw, Law, RemixDiffusion};
use super::godunov;
use super::muscl;
use super::rounding::{representable, settle};
use super::weno5;
use crate::simd::WidenedJob;

/// Scratch arrays of one forward-Euler stage.
#[derive(Debug, Clone)]
pub(super) struct Work {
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
    pub(super) fn new(n: usize) -> Work {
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

/// One time step ([`Solver::step`]) as a job that can be compiled for a wider vector.
///
/// [`Solver::step`]: super::Solver::step
pub(super) struct StepJob<'a> {
    pub(super) stage: Stage<'a>,
    pub(super) phi: &'a mut Vec<f64>,
    pub(super) work: &'a mut Work,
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
pub(super) fn differs(a: &[f64], b: &[f64]) -> bool {
    a.iter()
        .zip(b)
        .fold(false, |any, (x, y)| any | (x.to_bits() != y.to_bits()))
}

/// What one forward-Euler stage needs besides the state.
pub(super) struct Stage<'a> {
    pub(super) flux: &'a Flux,
    pub(super) scheme: Scheme,
    /// Δτ / h.
    pub(super) lambda: f64,
    /// D / h: the diffusive flux is `D/h (φ_{j+1} - φ_j)` (0 without remixing).
    pub(super) diffusion_over_h: f64,
    /// The remixing rule's own diffusion `D_i(φ̄)` and `1/h` (the automaton closure with
    /// remixing; `diffusion_over_h` is 0 then).
    pub(super) rule: Option<(&'a RemixDiffusion, f64)>,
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
    let (scheme, lambda, d, rule) = (
        stage.scheme,
        stage.lambda,
        stage.diffusion_over_h,
        stage.rule,
    );
    godunov::fluxes(law, src, &mut w.low);
    add_diffusion(src, d, &mut w.low);
    add_rule_diffusion(src, rule, &mut w.low);
    let limited = match scheme {
        Scheme::Godunov => &w.low,
        Scheme::Muscl if d == 0.0 && rule.is_none() => {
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
            // The diffusive flux of the predicted averages (midpoint in time). The rule's
            // own diffusion is left out of the predictor (first order in time, on a term
            // O(1/N)) and added here at the predicted averages.
            add_diffusion_at_half_step(src, &w.half, d, &mut w.high);
            if let Some((rule, inverse_h)) = rule {
                add_rule_diffusion_with(rule, inverse_h, &mut w.high, |i| {
                    (src[i - 1] + w.half[i - 1], src[i] + w.half[i])
                });
            }
            bounds::limit(src, lambda, &w.low, &mut w.high, &mut w.up, &mut w.down);
            &w.high
        }
        Scheme::Weno5 => {
            weno5::reconstruct(src, &mut w.bottom, &mut w.top);
            godunov::fluxes_from_faces(law, &w.bottom, &w.top, &mut w.high);
            add_diffusion(src, d, &mut w.high);
            add_rule_diffusion(src, rule, &mut w.high);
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

/// Add the remixing rule's downward diffusive flux `D_i(φ̄) (φ_{i} - φ_{i-1}) / h` to every
/// interior interface `i` of `fluxes`, `φ̄` the mean of the two cells; nothing without it.
#[inline(always)]
fn add_rule_diffusion(src: &[f64], rule: Option<(&RemixDiffusion, f64)>, fluxes: &mut [f64]) {
    if let Some((rule, inverse_h)) = rule {
        add_rule_diffusion_with(rule, inverse_h, fluxes, |i| (src[i - 1], src[i]));
    }
}

/// [`add_rule_diffusion`] at the cell pairs `(below, above) = pair(i)` of interface `i`.
#[inline(always)]
fn add_rule_diffusion_with(
    rule: &RemixDiffusion,
    inverse_h: f64,
    fluxes: &mut [f64],
    pair: impl Fn(usize) -> (f64, f64),
) {
    for i in 1..fluxes.len() - 1 {
        let (below, above) = pair(i);
        let s = mobility(0.5 * (below + above));
        fluxes[i] += rule.at(i - 1, s) * inverse_h * (above - below);
    }
}
