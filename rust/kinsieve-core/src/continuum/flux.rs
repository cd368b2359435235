//! Flux closures: the downward flux of small particles across an interface, as a function of
//! the concentration φ there, in the units of τ = k t / (2N).
//!
//! # Scaling
//!
//! One step of the automaton is a half-step; two of them (a full step) try every bond of a
//! column exactly once. Let `J_i` be the number of small particles that cross bond `i` (between
//! rows `i` and `i + 1`) downwards per full step, per column. Row `i` gains `J_i` from above and
//! loses `J_{i-1}` below, so per full step `Δφ_i = J_i - J_{i-1}`. With rows of height
//! `Δζ = 1/N`, `J_i - J_{i-1} ≈ Δζ ∂J/∂ζ`, hence
//!
//! ```text
//! ∂φ/∂t_full = (1/N) ∂J/∂ζ .
//! ```
//!
//! The model's time is `τ = k t / (2N)` with `t` in half-steps, so one full step (`t` += 2)
//! advances τ by `k/N`: `∂/∂t_full = (k/N) ∂/∂τ`. Substituting,
//!
//! ```text
//! ∂φ/∂τ = ∂/∂ζ [ J(φ; f(ζ)) / k ] .
//! ```
//!
//! * Mean field: a bond swaps when its upper site is small, its lower site large, and the
//!   Bernoulli(f) trial succeeds: `J = f φ(1-φ)`, so the flux is `g φ(1-φ)` with `g = f/k`, the
//!   thesis's equation in which the constant-f triple point lies at τ = 1 (t = 2N/k half-steps).
//! * Automaton: the exact stationary current of the sublattice-parallel TASEP per bond per full
//!   step, `J(ρ, p) = [(2-p) - √((2-p)² - 4p²ρ(1-ρ))] / p`. It is evaluated in the rationalised
//!   form `J/k = 4 g s / [(2-p) + √((2-p)² - 4p²s)]`, `s = ρ(1-ρ)`, `p = k g`, which has no
//!   cancellation for small p and tends to the mean-field `g s` as k → 0.
//!
//! * Automaton with remixing `q`: a tried bond swaps a small particle down with `p = f + q` and
//!   up with `q`, a sublattice-parallel ASEP. Its stationary pair measure has `w(10) = 1`,
//!   `w(01) = r = (1-p)/(1-q)`, `w(00) w(11) = r`, and with `h = (1+r)/2` the pair probability
//!   `c = P(10)` is the smaller root of `(h² - r)c² - h c + ρ(1-ρ) = 0`; the current is
//!   `J = c (p - q r)`. Since `1 - r = p - q r = f/(1-q)` and `h² - r = ((1-r)/2)²`, this is
//!   the TASEP current above at the drift `f/(1-q)` ([`remix_drift`]): one formula, and at
//!   `q = 0` the very same floating-point operations.
//!
//! Both fluxes depend on φ only through `s = φ(1-φ)`, increase with s, and are concave in φ with
//! their maximum at φ = ½; the Godunov flux relies on that.

use crate::error::{short, Error, Result};

/// Which flux law closes the continuum equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Closure {
    /// The thesis's mean-field flux `g φ(1-φ)`.
    #[default]
    MeanField,
    /// The exact hydrodynamic current of the automaton, `J(φ; f) / k`.
    Automaton,
}

impl Closure {
    /// Every closure.
    pub const ALL: [Closure; 2] = [Closure::MeanField, Closure::Automaton];

    /// The user-facing name (`"mean_field"`, `"automaton"`).
    pub fn name(self) -> &'static str {
        match self {
            Closure::MeanField => "mean_field",
            Closure::Automaton => "automaton",
        }
    }

    /// Parse a user-facing name.
    pub fn from_name(name: &str) -> Result<Closure> {
        Closure::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| {
                Error::invalid(
                    "closure",
                    format!("unknown closure {name:?}; expected \"mean_field\" or \"automaton\""),
                )
            })
    }
}

/// The exact stationary current of the sublattice-parallel TASEP, per bond per full step, at
/// density `rho` and hopping probability `p` (both in [0, 1]).
///
/// `J = [(2-p) - √((2-p)² - 4p²ρ(1-ρ))] / p`, evaluated without cancellation; `J(ρ, 0) = 0` and
/// `J(ρ, 1) = 2 min(ρ, 1-ρ)`.
pub fn tasep_current(rho: f64, p: f64) -> f64 {
    let s = rho * (1.0 - rho);
    4.0 * p * s / (2.0 - p + tasep_root(s, p))
}

/// The drift `p_eff = f/(1-q)` at which the TASEP current [`tasep_current`] is the exact
/// current of the remixing rule (forward `p = f + q`, backward `q`): `1 - r` and `p - q r`
/// with `r = (1-p)/(1-q)` are both `f/(1-q)`. It is `f` itself, bit for bit, at `q = 0`.
/// Needs `f + q <= 1` and `q < 1` ([`check_remix`]).
#[inline]
pub fn remix_drift(f: f64, q: f64) -> f64 {
    f / (1.0 - q)
}

/// The exact stationary current, per bond per full step, of the remixing rule at density
/// `rho`, swap frequency `f` and remixing `q`: [`tasep_current`] at [`remix_drift`].
pub fn remix_current(rho: f64, f: f64, q: f64) -> f64 {
    tasep_current(rho, remix_drift(f, q))
}

/// The collective diffusion of the remixing rule, in rows² per full step, at density `rho`:
/// `D(ρ) = J(ρ; f, q) / (ρ(1-ρ) ln(1 + f/q))`.
///
/// Two exact facts fix it. A closed column's stationary state is the product measure whose
/// logit falls by `ln(1 + f/q)` per row (detailed balance of each bond), so its zero-flux
/// condition `J(φ) = D(φ) |∂_h φ|` with `∂_h φ = -φ(1-φ) ln(1 + f/q)` holds at every φ
/// only with this D; the continuum's steady state is then that logistic exactly. At `f = 0`
/// the rule swaps every tried pair with probability `q` whatever it holds (a stirring), so
/// the density follows one particle's walk exactly: a persistent walk (after a swap the next
/// tried bond is further on, after none it is behind) with `D = q/(1-q)`, which is the
/// limit of the formula as `f → 0` (and twice the mean field's `q` at `q = ½`). 0 at `q = 0`:
/// the lattice's own diffusion of the thesis's rule is the finite-depth model's business.
/// `D` depends on ρ through `s = ρ(1-ρ)` alone, `4 b / ((2 - b + √((2-b)² - 4b²s)) L)`
/// with `b` = [`remix_drift`] and `L = ln(1 + f/q)`.
pub fn remix_diffusion(rho: f64, f: f64, q: f64) -> f64 {
    if q == 0.0 {
        return 0.0;
    }
    let b = remix_drift(f, q);
    let a = 2.0 - b;
    let root = (a * a - 4.0 * b * b * rho * (1.0 - rho)).max(0.0).sqrt();
    4.0 * drift_per_logit(f, q) / (a + root)
}

/// `b / ln(1 + f/q)` with `b = f/(1-q)` ([`remix_drift`]), and its limit `q/(1-q)` at `f = 0`.
#[inline]
fn drift_per_logit(f: f64, q: f64) -> f64 {
    if f == 0.0 {
        return q / (1.0 - q);
    }
    remix_drift(f, q) / (f / q).ln_1p()
}

/// Refuse a remixing `q` that the rule's current cannot take: `q` in [0, 1), and `f + q <= 1`
/// at every interface (the forward swap is a probability), naming `remix`.
pub fn check_remix(f: &[f64], q: f64) -> Result<()> {
    if !(q.is_finite() && (0.0..1.0).contains(&q)) {
        return Err(Error::invalid(
            "remix",
            format!(
                "remix = {}; the automaton's closure needs q in [0, 1) (at q = 1 every tried \
                 pair swaps and particles travel ballistically, with no diffusion limit)",
                short(q)
            ),
        ));
    }
    if let Some((i, v)) = f.iter().enumerate().find(|(_, v)| **v + q > 1.0) {
        return Err(Error::invalid(
            "remix",
            format!(
                "interface {i} has f = {} and q = {}: f + q must be <= 1 (the forward swap \
                 is a probability); lower remix or k",
                short(*v),
                short(q)
            ),
        ));
    }
    Ok(())
}

/// `∂J/∂ρ = 2p(1 - 2ρ) / √((2-p)² - 4p²ρ(1-ρ))`: the characteristic speed of the automaton's
/// hydrodynamics is `-∂J/∂ρ / k` upwards (J counts downward crossings).
pub fn tasep_current_slope(rho: f64, p: f64) -> f64 {
    2.0 * p * (1.0 - 2.0 * rho) / tasep_root(rho * (1.0 - rho), p)
}

/// `∂²J/∂ρ² = 4p³(1 - 2ρ)² / r³ - 4p / r` with `r = √((2-p)² - 4p²ρ(1-ρ))`; negative (J is
/// concave), and what sets the KPZ constant and the canonical correction of a finite column.
pub fn tasep_current_curvature(rho: f64, p: f64) -> f64 {
    let root = tasep_root(rho * (1.0 - rho), p);
    let slope = 1.0 - 2.0 * rho;
    4.0 * p * p * p * slope * slope / (root * root * root) - 4.0 * p / root
}

/// `φ(1-φ)`: both closures depend on φ through it alone.
#[inline(always)]
pub fn mobility(phi: f64) -> f64 {
    phi * (1.0 - phi)
}

/// `√((2-p)² - 4p²s)` with `s = ρ(1-ρ)`, the root in the current and its derivatives.
#[inline]
fn tasep_root(s: f64, p: f64) -> f64 {
    let a = 2.0 - p;
    (a * a - 4.0 * p * p * s).max(0.0).sqrt()
}

/// The flux law of every interior interface of a grid.
///
/// Interface `i` (0-based) separates cell `i` below from cell `i + 1` above; the walls below
/// cell 0 and above the last cell carry no flux and are not stored.
#[derive(Debug, Clone)]
pub struct Flux {
    closure: Closure,
    /// `g = f / k` per interface.
    g: Vec<f64>,
    /// `p = f` per interface (used by the automaton closure).
    p: Vec<f64>,
    /// The automaton closure's per-interface constants (empty for mean field).
    automaton: AutomatonConstants,
    /// Largest `|∂F/∂φ|` over all interfaces and all φ in [0, 1].
    max_speed: f64,
    /// The remixing q of the automaton's current.
    remix: f64,
}

impl Flux {
    /// Build the flux law from the swap frequency `f` of every interior interface and the
    /// frequency scale `k` of τ = k t/(2N).
    ///
    /// `f` must be finite and non-negative, and at most 1 for the automaton closure (it is a
    /// probability there); `k` must be finite and positive.
    pub fn new(f: &[f64], k: f64, closure: Closure) -> Result<Flux> {
        Flux::remixing(f, k, closure, 0.0)
    }

    /// [`Flux::new`] for the rule with remixing `q`: the automaton closure's current is then
    /// [`remix_current`] (at `q = 0` the same bits as without). The mean field's flux does not
    /// depend on `q` (remixing only diffuses there), so `q` must be 0 with it.
    pub fn remixing(f: &[f64], k: f64, closure: Closure, q: f64) -> Result<Flux> {
        if closure == Closure::MeanField && q != 0.0 {
            return Err(Error::invalid(
                "remix",
                "the mean-field flux does not depend on remix (it only diffuses); build it \
                 with q = 0 and add the diffusion",
            ));
        }
        if !(k.is_finite() && k > 0.0) {
            return Err(Error::invalid(
                "k",
                format!(
                    "k = {}; it must be a finite number greater than 0",
                    short(k)
                ),
            ));
        }
        let cap = match closure {
            Closure::MeanField => f64::INFINITY,
            Closure::Automaton => 1.0,
        };
        if let Some((i, v)) = f
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0 && **v <= cap))
        {
            let allowed = match closure {
                Closure::MeanField => "finite and >= 0",
                Closure::Automaton => "in [0, 1] (a swap probability)",
            };
            return Err(Error::invalid(
                "profile",
                format!(
                    "interface {i} has frequency f = {}; every value must be {allowed}",
                    short(*v)
                ),
            ));
        }
        let g: Vec<f64> = f.iter().map(|&v| v / k).collect();
        if let Some((i, v)) = g.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::invalid(
                "profile",
                format!(
                    "interface {i}: f / k = {:e} / {k:e} = {v} overflows; give smaller \
                     frequencies or a larger k",
                    f[i]
                ),
            ));
        }
        if closure == Closure::Automaton {
            check_remix(f, q)?;
        }
        // The automaton's current at remixing q is the TASEP's at the drift f/(1-q) (q is 0
        // for mean field, where the drift is f and g_drift is g, bit for bit).
        let p: Vec<f64> = f.iter().map(|&v| remix_drift(v, q)).collect();
        let g_drift: Vec<f64> = p.iter().map(|&v| v / k).collect();
        let max_speed = p
            .iter()
            .zip(&g_drift)
            .map(|(&p, &g)| match closure {
                Closure::MeanField => g,
                // F is concave, so |F'| peaks at φ = 0 (and 1): J'(0)/k = 2g/(2-p).
                Closure::Automaton => 2.0 * g / (2.0 - p),
            })
            .fold(0.0, f64::max);
        let automaton = match closure {
            Closure::MeanField => AutomatonConstants::default(),
            Closure::Automaton => AutomatonConstants::new(&g_drift, &p),
        };
        Ok(Flux {
            closure,
            g,
            p: f.to_vec(),
            automaton,
            max_speed,
            remix: q,
        })
    }

    /// The remixing q of the automaton's current (0 for the thesis's rule and mean field).
    pub fn remix(&self) -> f64 {
        self.remix
    }

    /// Number of interior interfaces.
    pub fn len(&self) -> usize {
        self.g.len()
    }

    /// True when the grid has a single cell (no interior interface).
    pub fn is_empty(&self) -> bool {
        self.g.is_empty()
    }

    /// The swap frequency f of every interface, as given.
    pub fn frequencies(&self) -> &[f64] {
        &self.p
    }

    /// The closure in use.
    pub fn closure(&self) -> Closure {
        self.closure
    }

    /// Largest characteristic speed `max |∂F/∂φ|` in units of ζ per τ (before any change of
    /// coordinate); 0 when nothing can move.
    pub fn max_speed(&self) -> f64 {
        self.max_speed
    }

    /// Downward flux across interface `i` at concentration `phi` (in [0, 1]).
    #[inline]
    pub fn eval(&self, i: usize, phi: f64) -> f64 {
        self.eval_mobility(i, mobility(phi))
    }

    /// Downward flux across interface `i` where `φ(1-φ) = s` ([`mobility`]).
    ///
    /// It is non-decreasing in `s` in floating point too (every operation on `s` is a
    /// correctly rounded monotone one), so `min(F(a), F(b)) = F(min(a, b))` bit for bit: the
    /// Godunov flux needs one evaluation, not two.
    #[inline]
    pub fn eval_mobility(&self, i: usize, s: f64) -> f64 {
        match self.law() {
            FluxLaw::MeanField(law) => law.at(i, s),
            FluxLaw::Automaton(law) => law.at(i, s),
        }
    }

    /// The flux law of the closure as its own type, for loops over the interfaces that are
    /// compiled once per closure (no branch on the closure inside them).
    #[inline]
    pub fn law(&self) -> FluxLaw<'_> {
        match self.closure {
            Closure::MeanField => FluxLaw::MeanField(MeanFieldLaw { g: &self.g }),
            Closure::Automaton => FluxLaw::Automaton(AutomatonLaw { c: &self.automaton }),
        }
    }
}

/// A flux law: the downward flux across interior interface `i` where `φ(1-φ) = s`.
pub trait Law: Copy {
    /// The flux across interface `i` at mobility `s` ([`mobility`]).
    fn at(self, i: usize, s: f64) -> f64;

    /// Replace every `s[i]` by the flux across interface `i` at that mobility, for the first
    /// `s.len()` interfaces: [`Law::at`] over a whole array, in a loop without bounds checks
    /// (which vectorises).
    fn apply(self, s: &mut [f64]);

    /// `out_a[i] = F_i(φ(1-φ))` at `φ = a[i]` and `out_b[i]` likewise at `b[i]`, for the first
    /// `out_a.len()` interfaces: the two face values of every interface under its law in one
    /// loop (the values of [`mobility`] then [`Law::at`], bit for bit).
    fn apply_faces(self, a: &[f64], b: &[f64], out_a: &mut [f64], out_b: &mut [f64]);

    /// `out[k] = F_{first + k}(s.at(k))` for every `k < out.len()`: the law of the interfaces
    /// from `first` on at the mobilities `s` makes, in one loop with no array of mobilities in
    /// between (the values of [`Law::at`], bit for bit).
    fn apply_with(self, first: usize, out: &mut [f64], s: impl Mobilities);
}

/// Mobilities made on the fly, one per index, for [`Law::apply_with`]. A trait rather than a
/// closure so that `at` is `#[inline(always)]`: inside a loop that is to vectorise, a call
/// that is not inlined would stop it.
pub trait Mobilities {
    /// The mobility of index `k`.
    fn at(&self, k: usize) -> f64;
}

/// The flux law of a [`Flux`], one variant per closure.
#[derive(Debug, Clone, Copy)]
pub enum FluxLaw<'a> {
    /// `g s`.
    MeanField(MeanFieldLaw<'a>),
    /// `J/k = 4 g s / (2 - p + r)`.
    Automaton(AutomatonLaw<'a>),
}

/// The mean-field flux `g s` of every interface.
#[derive(Debug, Clone, Copy)]
pub struct MeanFieldLaw<'a> {
    g: &'a [f64],
}

impl Law for MeanFieldLaw<'_> {
    #[inline]
    fn at(self, i: usize, s: f64) -> f64 {
        self.g[i] * s
    }

    #[inline(always)]
    fn apply(self, s: &mut [f64]) {
        assert!(s.len() <= self.g.len(), "one flux law per interface");
        for (x, &g) in s.iter_mut().zip(self.g) {
            *x *= g;
        }
    }

    #[inline(always)]
    fn apply_faces(self, a: &[f64], b: &[f64], out_a: &mut [f64], out_b: &mut [f64]) {
        let n = out_a.len();
        let (a, b, out_b, g) = (&a[..n], &b[..n], &mut out_b[..n], &self.g[..n]);
        for i in 0..n {
            out_a[i] = g[i] * mobility(a[i]);
            out_b[i] = g[i] * mobility(b[i]);
        }
    }

    #[inline(always)]
    fn apply_with(self, first: usize, out: &mut [f64], s: impl Mobilities) {
        let g = &self.g[first..first + out.len()];
        for (k, (o, &g)) in out.iter_mut().zip(g).enumerate() {
            *o = s.at(k) * g;
        }
    }
}

/// The automaton's current over k, `J/k = 4 g s / (2 - p + r)` with the root r of
/// [`tasep_current`], of every interface.
#[derive(Debug, Clone, Copy)]
pub struct AutomatonLaw<'a> {
    c: &'a AutomatonConstants,
}

impl Law for AutomatonLaw<'_> {
    #[inline]
    fn at(self, i: usize, s: f64) -> f64 {
        let c = self.c;
        automaton_flux(c.four_g[i], c.a[i], c.a_sq[i], c.four_p_sq[i], s)
    }

    #[inline(always)]
    fn apply(self, s: &mut [f64]) {
        let c = self.c;
        assert!(s.len() <= c.a.len(), "one flux law per interface");
        let constants = c
            .four_g
            .iter()
            .zip(&c.a)
            .zip(c.a_sq.iter().zip(&c.four_p_sq));
        for (x, ((&four_g, &a), (&a_sq, &four_p_sq))) in s.iter_mut().zip(constants) {
            *x = automaton_flux(four_g, a, a_sq, four_p_sq, *x);
        }
    }

    #[inline(always)]
    fn apply_faces(self, a: &[f64], b: &[f64], out_a: &mut [f64], out_b: &mut [f64]) {
        let n = out_a.len();
        let c = self.c;
        let (a, b, out_b) = (&a[..n], &b[..n], &mut out_b[..n]);
        let (four_g, ca, a_sq, four_p_sq) =
            (&c.four_g[..n], &c.a[..n], &c.a_sq[..n], &c.four_p_sq[..n]);
        for i in 0..n {
            let flux = |s| automaton_flux(four_g[i], ca[i], a_sq[i], four_p_sq[i], s);
            out_a[i] = flux(mobility(a[i]));
            out_b[i] = flux(mobility(b[i]));
        }
    }

    #[inline(always)]
    fn apply_with(self, first: usize, out: &mut [f64], s: impl Mobilities) {
        let c = self.c;
        let range = first..first + out.len();
        let (four_g, a, a_sq, four_p_sq) = (
            &c.four_g[range.clone()],
            &c.a[range.clone()],
            &c.a_sq[range.clone()],
            &c.four_p_sq[range],
        );
        for (k, o) in out.iter_mut().enumerate() {
            *o = automaton_flux(four_g[k], a[k], a_sq[k], four_p_sq[k], s.at(k));
        }
    }
}

/// `4g s / (a + √(a² - 4p² s))`: the operations of [`tasep_current`] and `tasep_root`, in
/// the same order, with the factors that do not depend on s computed once.
#[inline(always)]
fn automaton_flux(four_g: f64, a: f64, a_sq: f64, four_p_sq: f64, s: f64) -> f64 {
    let root = (a_sq - four_p_sq * s).max(0.0).sqrt();
    four_g * s / (a + root)
}

/// What the automaton's flux law needs per interface, computed once: with `a = 2 - p`,
/// `4g`, `a`, `a²` and `4p²` (as `(4p)p`), so that `J/k = 4g s / (a + √(a² - 4p² s))` is
/// evaluated with the very roundings of [`tasep_current`].
#[derive(Debug, Clone, Default)]
struct AutomatonConstants {
    four_g: Vec<f64>,
    a: Vec<f64>,
    a_sq: Vec<f64>,
    four_p_sq: Vec<f64>,
}

impl AutomatonConstants {
    fn new(g: &[f64], p: &[f64]) -> AutomatonConstants {
        let a: Vec<f64> = p.iter().map(|&p| 2.0 - p).collect();
        AutomatonConstants {
            four_g: g.iter().map(|&g| 4.0 * g).collect(),
            a_sq: a.iter().map(|&a| a * a).collect(),
            four_p_sq: p.iter().map(|&p| 4.0 * p * p).collect(),
            a,
        }
    }
}

/// The remixing rule's collective diffusion [`remix_diffusion`] of every interior interface,
/// in ζ² per τ (rows² per full step over `kN`), as the automaton closure's solver adds it:
/// `D_i(s) = w_i / (a_i + √(a_i² - 4 b_i² s))` with the drift `b_i` of [`remix_drift`],
/// `a_i = 2 - b_i` and `w_i = 4 b_i / (ln(1 + f_i/q) k N)`.
#[derive(Debug, Clone)]
pub struct RemixDiffusion {
    w: Vec<f64>,
    a: Vec<f64>,
    a_sq: Vec<f64>,
    four_b_sq: Vec<f64>,
    /// The rows N it was built for.
    height: u64,
}

impl RemixDiffusion {
    /// The diffusion of the remixing rule `q` (> 0) with the interface frequencies `f` of a
    /// column of `height` rows N ≥ 2, in the τ of the frequency scale `k`.
    pub fn new(f: &[f64], k: f64, q: f64, height: u64) -> Result<RemixDiffusion> {
        check_remix(f, q)?;
        if q == 0.0 {
            return Err(Error::invalid(
                "remix",
                "remix = 0 has no remixing diffusion; build the solver without it",
            ));
        }
        if height < 2 {
            return Err(Error::invalid(
                "height",
                format!("height = {height}; remixing needs the column's rows N >= 2"),
            ));
        }
        let scale = k * height as f64;
        let b: Vec<f64> = f.iter().map(|&v| remix_drift(v, q)).collect();
        let a: Vec<f64> = b.iter().map(|&b| 2.0 - b).collect();
        Ok(RemixDiffusion {
            w: f.iter()
                .map(|&v| 4.0 * drift_per_logit(v, q) / scale)
                .collect(),
            a_sq: a.iter().map(|&a| a * a).collect(),
            four_b_sq: b.iter().map(|&b| 4.0 * b * b).collect(),
            a,
            height,
        })
    }

    /// The rows N the diffusion is of.
    pub fn height(&self) -> u64 {
        self.height
    }

    /// `D_i` at mobility `s` = φ(1-φ) ([`mobility`]) on interface `i`.
    #[inline(always)]
    pub fn at(&self, i: usize, s: f64) -> f64 {
        let root = (self.a_sq[i] - self.four_b_sq[i] * s).max(0.0).sqrt();
        self.w[i] / (self.a[i] + root)
    }

    /// The largest `D_i` over the interfaces and all φ (at φ = ½, where the root is least).
    pub fn max(&self) -> f64 {
        (0..self.w.len())
            .map(|i| self.at(i, 0.25))
            .fold(0.0, f64::max)
    }
}

impl Law for &Flux {
    #[inline]
    fn at(self, i: usize, s: f64) -> f64 {
        self.eval_mobility(i, s)
    }

    #[inline(always)]
    fn apply(self, s: &mut [f64]) {
        match self.law() {
            FluxLaw::MeanField(law) => law.apply(s),
            FluxLaw::Automaton(law) => law.apply(s),
        }
    }

    #[inline(always)]
    fn apply_faces(self, a: &[f64], b: &[f64], out_a: &mut [f64], out_b: &mut [f64]) {
        match self.law() {
            FluxLaw::MeanField(law) => law.apply_faces(a, b, out_a, out_b),
            FluxLaw::Automaton(law) => law.apply_faces(a, b, out_a, out_b),
        }
    }

    #[inline(always)]
    fn apply_with(self, first: usize, out: &mut [f64], s: impl Mobilities) {
        match self.law() {
            FluxLaw::MeanField(law) => law.apply_with(first, out, s),
            FluxLaw::Automaton(law) => law.apply_with(first, out, s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasep_current_limits() {
        for &rho in &[0.0, 0.1, 0.3, 0.5, 0.8, 1.0] {
            let j1 = tasep_current(rho, 1.0);
            assert!((j1 - 2.0 * f64::min(rho, 1.0 - rho)).abs() < 1e-15);
            assert_eq!(tasep_current(rho, 0.0), 0.0);
            // Small p: close to mean field p ρ(1-ρ).
            let p = 1e-6;
            let mf = p * rho * (1.0 - rho);
            assert!((tasep_current(rho, p) - mf).abs() <= 1e-6 * mf + 1e-300);
        }
    }

    #[test]
    fn tasep_current_matches_unrationalised_form() {
        for &p in &[0.1, 0.5, 0.9] {
            for &rho in &[0.05, 0.3, 0.5] {
                let a: f64 = 2.0 - p;
                let direct = (a - (a * a - 4.0 * p * p * rho * (1.0 - rho)).sqrt()) / p;
                assert!((tasep_current(rho, p) - direct).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn slope_and_curvature_are_the_derivatives_of_the_current() {
        let h = 1e-5;
        for &p in &[0.1, 0.5, 0.9] {
            for &rho in &[0.05, 0.3, 0.5, 0.77] {
                let j = |r: f64| tasep_current(r, p);
                let slope = (j(rho + h) - j(rho - h)) / (2.0 * h);
                let curvature = (j(rho + h) - 2.0 * j(rho) + j(rho - h)) / (h * h);
                assert!(
                    (tasep_current_slope(rho, p) - slope).abs() < 1e-8,
                    "{p} {rho}"
                );
                let c = tasep_current_curvature(rho, p);
                assert!((c - curvature).abs() < 1e-4 * c.abs(), "{p} {rho}");
            }
        }
    }

    #[test]
    fn automaton_flux_is_current_over_k() {
        let k = 0.5;
        let flux = Flux::new(&[0.5, 0.25], k, Closure::Automaton).unwrap();
        for &phi in &[0.0, 0.2, 0.5, 0.9] {
            assert!((flux.eval(0, phi) - tasep_current(phi, 0.5) / k).abs() < 1e-15);
            assert!((flux.eval(1, phi) - tasep_current(phi, 0.25) / k).abs() < 1e-15);
        }
        assert!((flux.max_speed() - 2.0 * 1.0 / 1.5).abs() < 1e-15);
    }

    #[test]
    fn automaton_law_is_the_current_over_k_bit_for_bit() {
        let (k, f) = (0.7, [0.05, 0.33, 0.5, 0.91, 1.0]);
        let flux = Flux::new(&f, k, Closure::Automaton).unwrap();
        for (i, &p) in f.iter().enumerate() {
            for phi in [0.0, 1e-9, 0.1, 0.3, 0.5, 0.77, 1.0] {
                let s = mobility(phi);
                let direct = 4.0 * (p / k) * s / (2.0 - p + tasep_root(s, p));
                assert_eq!(flux.eval(i, phi).to_bits(), direct.to_bits(), "{p} {phi}");
            }
        }
    }

    /// `c (p - q r)` with `c` the smaller root of `(h² - r)c² - h c + s = 0`, as the pair
    /// measure gives it (no rewriting into the TASEP form).
    fn remix_current_from_the_pair_measure(rho: f64, f: f64, q: f64) -> f64 {
        let p = f + q;
        let r = (1.0 - p) / (1.0 - q);
        let h = 0.5 * (1.0 + r);
        let (a2, s) = (h * h - r, rho * (1.0 - rho));
        let c = if a2 == 0.0 {
            s / h
        } else {
            (h - (h * h - 4.0 * a2 * s).sqrt()) / (2.0 * a2)
        };
        c * (p - q * r)
    }

    #[test]
    fn remix_current_is_the_pair_measures_current() {
        for &(f, q) in &[(0.1, 0.2), (0.1, 0.5), (0.1, 0.8), (0.4, 0.3), (0.05, 0.9)] {
            for &rho in &[0.0, 0.1, 0.3, 0.5, 0.77, 1.0] {
                let direct = remix_current_from_the_pair_measure(rho, f, q);
                let ours = remix_current(rho, f, q);
                assert!(
                    (ours - direct).abs() < 1e-13,
                    "{f} {q} {rho}: {ours} {direct}"
                );
            }
        }
        // 2.23x the mean field (p - q) ρ(1-ρ) at ρ = ½, f = 0.1, q = 0.5.
        let ratio = remix_current(0.5, 0.1, 0.5) / (0.1 * 0.25);
        assert!((ratio - 2.2291).abs() < 1e-4, "{ratio}");
    }

    #[test]
    fn remix_current_at_q_zero_is_the_tasep_current_bit_for_bit() {
        for &p in &[0.0, 0.05, 0.1, 0.33, 0.5, 0.91, 1.0] {
            for &rho in &[0.0, 1e-9, 0.1, 0.3, 0.5, 0.77, 1.0] {
                let (ours, tasep) = (remix_current(rho, p, 0.0), tasep_current(rho, p));
                assert_eq!(ours.to_bits(), tasep.to_bits(), "{p} {rho}");
            }
        }
        let (k, f) = (0.7, [0.05, 0.33, 0.5, 0.91, 1.0]);
        let (plain, remixing) = (
            Flux::new(&f, k, Closure::Automaton).unwrap(),
            Flux::remixing(&f, k, Closure::Automaton, 0.0).unwrap(),
        );
        for i in 0..f.len() {
            for phi in [0.0, 0.1, 0.5, 0.9] {
                assert_eq!(
                    plain.eval(i, phi).to_bits(),
                    remixing.eval(i, phi).to_bits()
                );
            }
        }
    }

    #[test]
    fn remix_diffusion_balances_the_current_on_the_stationary_logit_slope() {
        for &(f, q) in &[(0.1, 0.2), (0.1, 0.5), (0.1, 0.8), (0.3, 0.6)] {
            for &rho in &[0.01, 0.3, 0.5, 0.8] {
                let slope = rho * (1.0 - rho) * f64::ln(1.0 + f / q);
                let balance = remix_diffusion(rho, f, q) * slope - remix_current(rho, f, q);
                assert!(balance.abs() < 1e-15, "{f} {q} {rho}: {balance}");
            }
        }
        // The stirring limit f → 0: q/(1-q), twice the mean field's q at q = ½.
        for &q in &[0.2, 0.5, 0.8] {
            let limit = q / (1.0 - q);
            assert!((remix_diffusion(0.3, 0.0, q) - limit).abs() < 1e-15);
            assert!((remix_diffusion(0.3, 1e-7, q) - limit).abs() < 1e-6 * limit);
        }
        assert_eq!(remix_diffusion(0.3, 0.1, 0.0), 0.0);
        let rule = RemixDiffusion::new(&[0.1, 0.0], 0.1, 0.5, 100).unwrap();
        for phi in [0.0, 0.3, 0.5] {
            let expected = remix_diffusion(phi, 0.1, 0.5) / (0.1 * 100.0);
            assert!((rule.at(0, mobility(phi)) - expected).abs() < 1e-15);
        }
        assert!((rule.at(1, 0.2) - 1.0 / 10.0).abs() < 1e-15);
        assert!(RemixDiffusion::new(&[0.6], 0.5, 0.5, 100).is_err());
        assert!(RemixDiffusion::new(&[0.1], 0.5, 1.0, 100).is_err());
        assert!(Flux::remixing(&[0.1], 0.5, Closure::MeanField, 0.2).is_err());
    }

    #[test]
    fn rejects_bad_input() {
        assert!(Flux::new(&[0.5], 0.0, Closure::MeanField).is_err());
        assert!(Flux::new(&[f64::NAN], 0.5, Closure::MeanField).is_err());
        assert!(Flux::new(&[-0.1], 0.5, Closure::MeanField).is_err());
        assert!(Flux::new(&[1.5], 0.5, Closure::Automaton).is_err());
        assert!(Flux::new(&[1.5], 0.5, Closure::MeanField).is_ok());
        assert!(Closure::from_name("meanfield").is_err());
    }
}
