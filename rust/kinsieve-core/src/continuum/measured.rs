//! The measured current of a mixture with any sieve: the table of [`crate::ring`] over the
//! simplex of shares and a few bond probabilities f, interpolated for the continuum.
//!
//! # What is interpolated
//!
//! A table level holds, at every node of [`crate::ring::table_nodes`], the current `K_i` of
//! each partial sum `x_0 + … + x_i` per bond per full step. Its mean-field part
//! `f Σ_{j≤i} x_j (A x)_j` is known exactly (quadratic in x), so what is interpolated is the
//! residual `R_i = K_i / f − Σ_{j≤i} x_j (A x)_j`: smaller and flatter than K, and zero wherever
//! the nodes measure no current. The flux of species i over f is then the mean field plus
//! `R_i − R_{i-1}`.
//!
//! * In composition: piecewise linear on the Kuhn (Freudenthal) triangulation of the grid in
//!   the partial-sum coordinates `y_i = grid · (x_0 + … + x_{i-1})`. The simplex
//!   `0 ≤ y_1 ≤ … ≤ y_{S-1} ≤ grid` is a union of its simplices, so every point is a convex
//!   combination of S nodes of the table (for three species, barycentric on a triangle). It is
//!   exact at the nodes and continuous, and it introduces no new extrema.
//! * In f: linear between the two levels around the interface's f; below the lowest level the
//!   lowest level's `K/f` (the current is proportional to f as f → 0 in every column of
//!   the table's own rule at fixed state, so `K/f` is flat there to first order).
//!
//! The speed bound of the local Lax–Friedrichs scheme adds to the mean-field bound the largest
//! slope of the interpolated residual (a Lipschitz constant of the piecewise-linear table).

use super::mixture::Sieve;
use crate::error::{short, Error, Result};
use crate::ring::{node_fractions, table_nodes};
use ndarray::{Array2, ArrayView2};

/// The measured current of one sieve, interpolated (see the module notes).
#[derive(Debug, Clone)]
pub struct MeasuredCurrent {
    sieve: Sieve,
    grid: usize,
    /// The bond probabilities of the levels, ascending, each in (0, 1].
    levels: Vec<f64>,
    /// Per level, the residual of every partial sum at every dense index
    /// `Σ_i c_i (grid + 1)^i`, `(S - 1)` values per index.
    residual: Vec<Vec<f64>>,
    /// A bound on `Σ_l |∂(R_i − R_{i-1})/∂x_l|` over the table.
    slope_bound: f64,
}

impl MeasuredCurrent {
    /// The interpolant of the currents `current[level][node * (S - 1) + i]` measured at the
    /// nodes of `table_nodes(S, grid)` with bond probabilities `levels` (ascending, in (0, 1]).
    pub fn new(
        sieve: &Sieve,
        grid: usize,
        levels: &[f64],
        current: &[Vec<f64>],
    ) -> Result<MeasuredCurrent> {
        let species = sieve.species();
        let nodes = table_nodes(species, grid);
        check_levels(levels, current.len())?;
        let sums = species - 1;
        if let Some(bad) = current.iter().find(|c| c.len() != nodes.len() * sums) {
            return Err(Error::invalid(
                "current",
                format!(
                    "a level of {} values; the table of {species} species on grid {grid} has {} \
                     nodes of {sums} currents each",
                    bad.len(),
                    nodes.len()
                ),
            ));
        }
        let dense = (grid + 1).pow(sums as u32);
        let mut residual = Vec::with_capacity(levels.len());
        for (&f, level) in levels.iter().zip(current) {
            let mut r = vec![0.0; dense * sums];
            for (n, c) in nodes.iter().enumerate() {
                let x = node_fractions(c, grid);
                let mean_field = partial_mean_field(sieve, &x);
                let at = dense_index(c, grid) * sums;
                for i in 0..sums {
                    r[at + i] = level[n * sums + i] / f - mean_field[i];
                }
            }
            residual.push(r);
        }
        let mut table = MeasuredCurrent {
            sieve: sieve.clone(),
            grid,
            levels: levels.to_vec(),
            residual,
            slope_bound: 0.0,
        };
        table.slope_bound = table.largest_slope(&nodes);
        Ok(table)
    }

    /// The sieve the table was measured for.
    pub fn sieve(&self) -> &Sieve {
        &self.sieve
    }

    /// The bound on the slope of the interpolated residual's species fluxes (module notes).
    pub fn slope_bound(&self) -> f64 {
        self.slope_bound
    }

    /// Where `f` falls among the levels: the lower level and the weight of the next one.
    pub fn level_of(&self, f: f64) -> Result<(usize, f64)> {
        let top = self.levels[self.levels.len() - 1];
        if !(f.is_finite() && f >= 0.0 && f <= top) {
            return Err(Error::invalid(
                "profile",
                format!(
                    "f = {} lies outside the measured current's levels (up to {}); measure a \
                     table level at f = {} or above",
                    short(f),
                    short(top),
                    short(f)
                ),
            ));
        }
        let above = self.levels.partition_point(|&l| l < f);
        if above == 0 {
            return Ok((0, 0.0));
        }
        let (low, high) = (self.levels[above - 1], self.levels[above]);
        Ok((above - 1, (f - low) / (high - low)))
    }

    /// The downward flux of every species over f (the units of [`Sieve`]'s mean field, g = 1)
    /// at fractions `x`, at the level position `level` of [`MeasuredCurrent::level_of`].
    pub fn fluxes(&self, x: &[f64], level: (usize, f64), out: &mut [f64]) {
        let sums = self.sieve.species() - 1;
        let mut r = [0.0; crate::rule::MAX_SPECIES];
        self.residual_at(x, level, &mut r[..sums]);
        self.sieve.mean_field(x, out);
        let mut below = 0.0;
        for (i, o) in out.iter_mut().enumerate() {
            let here = if i < sums { r[i] } else { 0.0 };
            *o += here - below;
            below = here;
        }
    }

    /// The species fluxes over f at every state of `fractions` (`S × points`) for bond
    /// probability `f`: [`MeasuredCurrent::fluxes`] over an array.
    pub fn flux_at(&self, fractions: ArrayView2<'_, f64>, f: f64) -> Result<Array2<f64>> {
        let (species, points) = fractions.dim();
        if species != self.sieve.species() {
            return Err(Error::invalid(
                "fractions",
                format!("{species} species for a table of {}", self.sieve.species()),
            ));
        }
        let level = self.level_of(f)?;
        let mut out = Array2::zeros((species, points));
        let (mut x, mut flux) = (vec![0.0; species], vec![0.0; species]);
        for p in 0..points {
            x.iter_mut()
                .zip(fractions.column(p))
                .for_each(|(a, &b)| *a = b);
            self.fluxes(&x, level, &mut flux);
            out.column_mut(p)
                .iter_mut()
                .zip(&flux)
                .for_each(|(a, &b)| *a = b);
        }
        Ok(out)
    }

    /// The interpolated residual of every partial sum at `x` and `level`.
    fn residual_at(&self, x: &[f64], (low, weight): (usize, f64), out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        let sums = out.len();
        let mut vertex = [0usize; crate::rule::MAX_SPECIES];
        for (index, w) in self.kuhn_vertices(x, &mut vertex) {
            let at = index * sums;
            for (i, o) in out.iter_mut().enumerate() {
                let mut v = self.residual[low][at + i];
                if weight > 0.0 {
                    v += weight * (self.residual[low + 1][at + i] - v);
                }
                *o += w * v;
            }
        }
    }

    /// The dense indices and weights of the S nodes around `x` (module notes).
    fn kuhn_vertices(&self, x: &[f64], c: &mut [usize]) -> Vec<(usize, f64)> {
        let m = self.grid;
        let sums = self.sieve.species() - 1;
        let (mut y, mut frac) = (
            [0.0; crate::rule::MAX_SPECIES],
            [0.0; crate::rule::MAX_SPECIES],
        );
        let mut partial = 0.0;
        for i in 0..sums {
            partial += x[i];
            let previous = if i == 0 { 0.0 } else { y[i - 1] };
            y[i] = (partial * m as f64).clamp(previous, m as f64);
            let base = (y[i].floor() as usize).min(m - 1);
            c[i] = base;
            frac[i] = y[i] - base as f64;
        }
        // descending fractional parts, ties the higher index first: every vertex stays in
        // the simplex (c_1 ≤ … ≤ c_{S-1})
        let mut order: Vec<usize> = (0..sums).collect();
        order.sort_by(|&a, &b| frac[b].total_cmp(&frac[a]).then(b.cmp(&a)));
        let mut out = Vec::with_capacity(sums + 1);
        out.push((dense_index(&c[..sums], m), 1.0 - frac[order[0]]));
        for (k, &i) in order.iter().enumerate() {
            c[i] += 1;
            let next = order.get(k + 1).map_or(0.0, |&j| frac[j]);
            out.push((dense_index(&c[..sums], m), frac[i] - next));
        }
        out.retain(|&(_, w)| w > 0.0);
        out
    }

    /// The largest change of a residual between neighbouring nodes, per unit of y, turned into
    /// a bound on the species fluxes' row sums of the Jacobian in x.
    fn largest_slope(&self, nodes: &[Vec<usize>]) -> f64 {
        let sums = self.sieve.species() - 1;
        let m = self.grid;
        let mut largest = 0.0f64;
        for r in &self.residual {
            for c in nodes {
                for j in 0..sums {
                    let mut up = c.clone();
                    up[j] += 1;
                    let valid = up[j] <= m && (j + 1 == sums || up[j] <= up[j + 1]);
                    if !valid {
                        continue;
                    }
                    let (a, b) = (dense_index(c, m) * sums, dense_index(&up, m) * sums);
                    for i in 0..sums {
                        largest = largest.max((r[b + i] - r[a + i]).abs() * m as f64);
                    }
                }
            }
        }
        // y_j sums x_l (l < j); a species flux is the difference of two partial sums
        2.0 * (sums * sums) as f64 * largest
    }
}

/// Levels ascending, each in (0, 1], one current per level.
fn check_levels(levels: &[f64], given: usize) -> Result<()> {
    if levels.is_empty() || levels.len() != given {
        return Err(Error::invalid(
            "levels",
            format!("{} levels of f for {given} measured levels", levels.len()),
        ));
    }
    let ordered = levels.windows(2).all(|w| w[0] < w[1]);
    if !ordered || !levels.iter().all(|&f| f > 0.0 && f <= 1.0) {
        return Err(Error::invalid(
            "levels",
            "the levels of f must increase strictly and lie in (0, 1]",
        ));
    }
    Ok(())
}

/// `Σ_i c_i (grid + 1)^i`.
fn dense_index(c: &[usize], grid: usize) -> usize {
    c.iter().rev().fold(0, |acc, &ci| acc * (grid + 1) + ci)
}

/// The mean-field current of every partial sum over f, `Σ_{j≤i} x_j (A x)_j`.
fn partial_mean_field(sieve: &Sieve, x: &[f64]) -> Vec<f64> {
    let mut flux = vec![0.0; x.len()];
    sieve.mean_field(x, &mut flux);
    flux.iter()
        .scan(0.0, |sum, &v| {
            *sum += v;
            Some(*sum)
        })
        .take(x.len() - 1)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sieve() -> Sieve {
        Sieve::new(3, &[0.0, 0.5, 1.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0]).unwrap()
    }

    /// A table whose "measurement" is a known smooth function of the shares.
    fn synthetic(grid: usize, f: f64, bump: impl Fn(&[f64]) -> [f64; 2]) -> MeasuredCurrent {
        let s = sieve();
        let level: Vec<f64> = table_nodes(3, grid)
            .iter()
            .flat_map(|c| {
                let x = node_fractions(c, grid);
                let mf = partial_mean_field(&s, &x);
                let b = bump(&x);
                [f * (mf[0] + b[0]), f * (mf[1] + b[1])]
            })
            .collect();
        MeasuredCurrent::new(&s, grid, &[f], &[level]).unwrap()
    }

    #[test]
    fn reproduces_linear_residuals_and_the_mean_field_exactly() {
        let table = synthetic(10, 0.5, |x| [0.1 * x[0], 0.05 * (x[0] + x[1])]);
        let s = sieve();
        for x in [
            [0.3, 0.3, 0.4],
            [0.05, 0.9, 0.05],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
        ] {
            let mut got = [0.0; 3];
            table.fluxes(&x, (0, 0.0), &mut got);
            let mut mf = [0.0; 3];
            s.mean_field(&x, &mut mf);
            let r = [0.1 * x[0], 0.05 * (x[0] + x[1])];
            let want = [mf[0] + r[0], mf[1] + r[1] - r[0], mf[2] - r[1]];
            for i in 0..3 {
                assert!(
                    (got[i] - want[i]).abs() < 1e-14,
                    "{x:?} {i}: {got:?} {want:?}"
                );
            }
        }
    }

    #[test]
    fn levels_interpolate_linearly_and_refuse_f_above_the_table() {
        let s = sieve();
        let nodes = table_nodes(3, 4).len();
        let table = MeasuredCurrent::new(
            &s,
            4,
            &[0.2, 0.6],
            &[vec![0.0; nodes * 2], vec![0.0; nodes * 2]],
        )
        .unwrap();
        assert_eq!(table.level_of(0.1).unwrap(), (0, 0.0));
        let (low, w) = table.level_of(0.5).unwrap();
        assert_eq!(low, 0);
        assert!((w - 0.75).abs() < 1e-15);
        assert!(table.level_of(0.7).is_err());
        assert!(MeasuredCurrent::new(
            &s,
            4,
            &[0.6, 0.2],
            &[vec![0.0; nodes * 2], vec![0.0; nodes * 2]]
        )
        .is_err());
        assert!(MeasuredCurrent::new(&s, 4, &[0.6], &[vec![0.0; 3]]).is_err());
    }
}
