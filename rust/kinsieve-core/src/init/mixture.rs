//! Initial lattices of S ≥ 2 species: the balanced start and the layered start of a mixture.
//!
//! Species are numbered from the smallest (0) to the largest (S − 1); `fractions[j]` is the
//! share of species j. Two species are the binary starts of [`crate::init`] exactly: species
//! 0 is small, so `fractions = [a, 1 − a]` gives the lattice of `phi0 = a`, bit for bit.
//!
//! # The balanced start of three or more species
//!
//! *Margins.* With `R_j = count_for_fraction(x_0 + … + x_j, columns)` (and `R_{S−1} =
//! columns`), every row holds exactly `n_j = R_j − R_{j−1}` sites of species j. Every column
//! holds `⌊height · n_j / columns⌋` or `⌈height · n_j / columns⌉` of species j, and
//! `⌊height · R_j / columns⌋` or `⌈height · R_j / columns⌉` of the species 0..=j together;
//! so where `height · n_j` is a multiple of `columns` for every j (the margins allow exact
//! counts), every column holds exactly `m_j = height · n_j / columns` of species j. Rows are
//! always exact; columns are as even as exact rows permit (their counts of each species sum
//! to `height · n_j`). Which columns take the larger counts is uniformly random.
//!
//! *Construction.* Row i of a band lays species 0, 1, … at `columns` consecutive cyclic
//! positions starting at `o_i = ⌊i · columns / height⌋`. The rows holding species j at
//! position p are those whose `i · columns / height` falls in a half-open interval of real
//! length `n_j`; the points `i · columns / height` are spaced `columns / height` apart, so
//! there are `⌊height · n_j / columns⌋` or `⌈…⌉` of them, exactly `m_j` when that is an
//! integer. A uniformly random permutation of the rows and one of the columns follow.
//!
//! *Randomisation.* Trades between two lines (rows, then columns) keep every species' count
//! in both lines and every position's pair of species. A trade sees the positions where the
//! two lines differ as the edges of a *pair graph* on the species (edge x → y where the first
//! line holds x and the second y) and makes two kinds of moves, each as likely as its
//! inverse (see `trade`): it flips cycles of the graph found by a random walk, and for each
//! pair of species a < b it deals the positions of (a, b) and (b, a) again uniformly. Pair
//! deals alone (the binary Curveball move) cannot move the band: any two of its rows hold a
//! single S-cycle of species (a 3 × 3 Latin square has no pair of lines holding a pair of
//! species both ways round), which the cycle flips reverse. Every round (its pairs commute)
//! is doubly stochastic, so the uniform distribution on the matrices the moves connect is
//! stationary, and the walk converges to it. Within two lines the flips connect every deal
//! with the same counts; whether the whole class with these margins is connected is not
//! proved here, but on every class enumerated in `tests/init_mixture.rs` (3 × 3, 4 × 3 and
//! 3 × 6 of three species, the 576 Latin squares of order 4) the starts are uniform by
//! chi-square. Rows are traded `2 × trades_per_line` rounds, then columns as many, as the
//! binary initialiser does, but more of them by default ([`mixture_trades_per_line`]).
//!
//! All random integers come from the [`Purpose::Init`] stream by explicit code (Lemire's
//! method, Fisher–Yates), and every pair of a round trades with its own stream, so a seed
//! gives the same lattice on any number of threads.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rand::Rng;
use rayon::prelude::*;

use super::binary::{balanced_with_progress, TRADES_PER_LINE};
use super::layered::layered;
use super::margins::count_for_fraction;
use super::progress::{InitProgress, Rounds};
use super::random::{below, shuffle};
use crate::automaton::rule::MAX_SPECIES;
use crate::error::{short, Error, Result};
use crate::lattice::Lattice;
use crate::memory::{check_size, zeroed_vec};
use crate::pool;
use crate::rng::{stream, Purpose, StreamRng};

/// How far the fractions may sum from 1.
pub const FRACTION_SUM_TOLERANCE: f64 = 1e-12;

/// What the initialiser's allocations are called in a [`Error::TooLarge`].
const WHAT: &str = "the balanced mixture start";

/// Below this many sites a round is traded on the calling thread (the result is the same).
const PARALLEL_SITES: usize = 1 << 17;

/// Refuse fractions that are not 2 to [`MAX_SPECIES`] numbers in [0, 1] summing to 1 (within
/// [`FRACTION_SUM_TOLERANCE`]), naming `fractions`.
pub fn check_fractions(fractions: &[f64]) -> Result<()> {
    let species = fractions.len();
    if !(2..=MAX_SPECIES).contains(&species) {
        return Err(Error::invalid(
            "fractions",
            format!("a mixture holds 2 to {MAX_SPECIES} species, got {species} fractions"),
        ));
    }
    if let Some((j, x)) = fractions
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && (0.0..=1.0).contains(*x)))
    {
        return Err(Error::invalid(
            "fractions",
            format!("fraction {j} is {}; each must lie in [0, 1]", short(*x)),
        ));
    }
    let sum: f64 = fractions.iter().sum();
    if (sum - 1.0).abs() > FRACTION_SUM_TOLERANCE {
        return Err(Error::invalid(
            "fractions",
            format!("must sum to 1 (to {FRACTION_SUM_TOLERANCE:e}), got sum {sum:.17}"),
        ));
    }
    Ok(())
}

/// The cumulative counts `R_0 ≤ R_1 ≤ … ≤ R_{S−1} = n` of the species 0..=j among `n` sites:
/// `count_for_fraction(x_0 + … + x_j, n)`, the last one `n`.
pub fn cumulative_counts(fractions: &[f64], n: usize) -> Vec<usize> {
    let mut sum = 0.0;
    let mut counts: Vec<usize> = fractions
        .iter()
        .map(|&x| {
            sum += x;
            count_for_fraction(sum, n)
        })
        .collect();
    if let Some(last) = counts.last_mut() {
        *last = n;
    }
    counts
}

/// Sites of each species in every row of the balanced start of `columns` columns (for three
/// or more species; two species follow [`crate::init::balanced_margins`]).
pub fn row_counts(fractions: &[f64], columns: usize) -> Vec<usize> {
    let cumulative = cumulative_counts(fractions, columns);
    let mut below = 0;
    cumulative
        .iter()
        .map(|&r| {
            let n = r - below;
            below = r;
            n
        })
        .collect()
}

/// Default Curveball trades per line for a start of `species` species: the binary count for
/// two (a start of two species is the binary start), [`MIXTURE_TRADES_PER_LINE`] for more.
pub fn mixture_trades_per_line(species: usize) -> usize {
    if species == 2 {
        TRADES_PER_LINE
    } else {
        MIXTURE_TRADES_PER_LINE
    }
}

/// Default Curveball trades per line for three species or more. The pair deals and cycle flips
/// mix slower than the binary trades: at the binary count (four) the chi-square test rejects
/// uniformity over the 576 Latin squares of order 4; ten passes every enumerated class.
pub const MIXTURE_TRADES_PER_LINE: usize = 10;

/// A balanced start of the species `fractions` describe, with the default number of trades
/// ([`mixture_trades_per_line`]); see [`balanced_mixture_with_progress`].
pub fn balanced_mixture(
    height: usize,
    columns: usize,
    fractions: &[f64],
    seed: u64,
) -> Result<Lattice> {
    let trades_per_line = mixture_trades_per_line(fractions.len());
    balanced_mixture_with_progress(height, columns, fractions, seed, trades_per_line, |_| {
        ControlFlow::Continue(())
    })
}

/// The balanced start of a `height × columns` lattice of `fractions.len()` species (see the
/// module notes) with `2 × trades_per_line` rounds of trades along rows and as many along
/// columns, calling `progress` before the first round and after every round, and, in a
/// start of 2^20 sites or more, every 20 ms while the band, a round or a transpose runs
/// (with the rounds done so far); a `Break` stops the work with [`Error::Interrupted`]
/// within a fraction of a second. Two species are [`crate::init::balanced`] at `phi0 = x_0`.
///
/// # Errors
/// Bad `fractions` (named), a bad shape, a start too large for the memory available, and
/// [`Error::Interrupted`].
pub fn balanced_mixture_with_progress(
    height: usize,
    columns: usize,
    fractions: &[f64],
    seed: u64,
    trades_per_line: usize,
    mut progress: impl FnMut(InitProgress) -> ControlFlow<()>,
) -> Result<Lattice> {
    check_fractions(fractions)?;
    Lattice::check_shape(height, columns)?;
    let species = fractions.len();
    if species == 2 {
        let matrix = balanced_with_progress(
            height,
            columns,
            fractions[0],
            seed,
            trades_per_line,
            progress,
        )?;
        return Lattice::from_bitmatrix(&matrix);
    }
    check_size(WHAT, "columns", peak_bytes(height, columns, species))?;
    let mut rng = stream(seed, Purpose::Init, 0);
    let directions = u64::from(height >= 2) + u64::from(columns >= 2);
    let mut rounds = Rounds::new(2 * trades_per_line as u64 * directions, &mut progress);
    let cells = height * columns;
    let mut sites = watch(cells, &mut rounds, |stop| {
        band(height, columns, fractions, &mut rng, stop)
    })?;
    rounds.report()?;
    trade_lines(
        &mut sites,
        columns,
        species,
        trades_per_line,
        &mut rng,
        &mut rounds,
    )?;
    let mut transposed = watch(cells, &mut rounds, |stop| {
        transpose(&sites, height, columns, stop)
    })?;
    drop(sites);
    trade_lines(
        &mut transposed,
        height,
        species,
        trades_per_line,
        &mut rng,
        &mut rounds,
    )?;
    let sites = watch(cells, &mut rounds, |stop| {
        transpose(&transposed, columns, height, stop)
    })?;
    drop(transposed);
    Lattice::from_species(height, columns, species, &sites)
}

/// The most memory the balanced mixture start holds at once: the sites and their transpose
/// (one byte each) while transposing, or the sites and the lattice built from them, with the
/// line orders and per thread the disputed positions of one trade (twice: by pair and dealt).
pub fn peak_bytes(height: usize, columns: usize, species: usize) -> u128 {
    let (h, c) = (height as u128, columns as u128);
    let sites = h * c;
    let lattice = Lattice::column_words_for(columns) as u128 * h * 8 * (species as u128 - 1);
    let threads = pool::current_threads() as u128;
    let scratch =
        threads * (2 * h.max(c) * 8 + 64 * species as u128 * species as u128 + pool::WORKER_BYTES);
    let orders = (h + c) * 8 * 2;
    (2 * sites).max(sites + lattice) + scratch + orders
}

/// The permuted band: row `row_of[i]` lays the species in order at the cyclic positions from
/// `⌊i · columns / height⌋`, and position p is column `column_of[p]` (both orders uniformly
/// random). Row-major species indices.
/// Stops with [`Error::Interrupted`] once `stop` is raised.
fn band(
    height: usize,
    columns: usize,
    fractions: &[f64],
    rng: &mut StreamRng,
    stop: &AtomicBool,
) -> Result<Vec<u8>> {
    let counts = row_counts(fractions, columns);
    let mut row_of: Vec<usize> = (0..height).collect();
    shuffle(&mut row_of, rng);
    let mut column_of: Vec<usize> = (0..columns).collect();
    shuffle(&mut column_of, rng);
    // One row of the band laid from position 0: species by position.
    let mut pattern = Vec::with_capacity(columns);
    for (species, &n) in counts.iter().enumerate() {
        pattern.extend(std::iter::repeat_n(species as u8, n));
    }
    let mut sites = zeroed_vec::<u8>(WHAT, "columns", height * columns)?;
    for (i, &row) in row_of.iter().enumerate() {
        let offset = (i as u128 * columns as u128 / height as u128) as usize;
        let line = &mut sites[row * columns..(row + 1) * columns];
        // a row may be long: the flag is looked at every STOP_SITES sites
        for (chunk, laid) in pattern.chunks(STOP_SITES).enumerate() {
            stopped(stop)?;
            for (k, &species) in laid.iter().enumerate() {
                let position = (offset + chunk * STOP_SITES + k) % columns;
                line[column_of[position]] = species;
            }
        }
    }
    Ok(sites)
}

/// `sites` (`rows × line` row-major) transposed to `line × rows`; [`Error::Interrupted`]
/// once `stop` is raised.
fn transpose(sites: &[u8], rows: usize, line: usize, stop: &AtomicBool) -> Result<Vec<u8>> {
    let mut out = zeroed_vec::<u8>(WHAT, "columns", sites.len())?;
    const BLOCK: usize = 64;
    for r0 in (0..rows).step_by(BLOCK) {
        for c0 in (0..line).step_by(BLOCK) {
            stopped(stop)?;
            for r in r0..(r0 + BLOCK).min(rows) {
                for c in c0..(c0 + BLOCK).min(line) {
                    out[c * rows + r] = sites[r * line + c];
                }
            }
        }
    }
    Ok(out)
}

/// `2 × trades_per_line` rounds of trades between the lines (each `line` sites long) of
/// `sites`: each round shuffles the line order, and lines `order[2i]` and `order[2i + 1]`
/// trade with stream `i` of the round's key. A round of many sites is [`watch`]ed, so that a
/// stop is seen while it runs.
fn trade_lines(
    sites: &mut [u8],
    line: usize,
    species: usize,
    trades_per_line: usize,
    rng: &mut StreamRng,
    rounds: &mut Rounds<'_>,
) -> Result<()> {
    let lines = sites.len() / line;
    if lines < 2 {
        return Ok(());
    }
    let (cells, parallel) = (sites.len(), sites.len() >= PARALLEL_SITES);
    let mut order: Vec<usize> = (0..lines).collect();
    for _ in 0..2 * trades_per_line {
        shuffle(&mut order, rng);
        let key = rng.next_u64();
        let pairs = pair_lines(sites, line, &order);
        watch(cells, rounds, |stop| {
            trade_pairs(pairs, species, key, parallel, stop)
        })?;
        rounds.done += 1;
        rounds.report()?;
    }
    Ok(())
}

/// Two lines that trade.
type LinePair<'a> = (&'a mut [u8], &'a mut [u8]);

/// The lines `order[2i]` and `order[2i + 1]` of `sites` (lines of `line` sites), pair by
/// pair.
fn pair_lines<'a>(sites: &'a mut [u8], line: usize, order: &[usize]) -> Vec<LinePair<'a>> {
    let mut slots: Vec<Option<&mut [u8]>> = sites.chunks_exact_mut(line).map(Some).collect();
    order
        .chunks_exact(2)
        .map(|ab| {
            let a = slots[ab[0]].take().expect("each line is paired once");
            let b = slots[ab[1]].take().expect("each line is paired once");
            (a, b)
        })
        .collect()
}

/// Trade every pair, pair `i` with stream `i` of `key`, on the pool when `parallel`;
/// [`Error::Interrupted`] once `stop` is raised (the lines are then part traded).
fn trade_pairs(
    pairs: Vec<LinePair<'_>>,
    species: usize,
    key: u64,
    parallel: bool,
    stop: &AtomicBool,
) -> Result<()> {
    let trade_pair = |scratch: &mut Scratch, (i, (a, b)): (usize, LinePair<'_>)| {
        stopped(stop)?;
        let traded = trade(
            a,
            b,
            scratch,
            &mut stream(key, Purpose::Init, i as u64),
            stop,
        );
        traded.is_continue().then_some(()).ok_or(Error::Interrupted)
    };
    if parallel {
        pool::parallel(|| {
            pairs
                .into_par_iter()
                .enumerate()
                .try_for_each_init(|| Scratch::new(species), trade_pair)
        })
    } else {
        let mut scratch = Scratch::new(species);
        pairs
            .into_iter()
            .enumerate()
            .try_for_each(|pair| trade_pair(&mut scratch, pair))
    }
}

/// [`Error::Interrupted`] once `stop` is raised.
fn stopped(stop: &AtomicBool) -> Result<()> {
    if stop.load(Ordering::Relaxed) {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}

/// Below this many sites a stage runs unwatched: it ends sooner than a stop would be seen,
/// and the callback is then called exactly once per round.
const WATCHED_SITES: usize = 1 << 20;

/// Sites laid by the band between two looks at the stop flag.
const STOP_SITES: usize = 1 << 16;

/// How often the calling thread reports while a watched stage runs.
const WATCH_INTERVAL: Duration = Duration::from_millis(20);

/// Run `work` (a stage over `sites` sites that stops with [`Error::Interrupted`] once its
/// flag is raised) on the pool while the calling thread reports where the rounds are every
/// [`WATCH_INTERVAL`]: the progress callback needs the calling thread (Python sees Ctrl-C
/// only on its main thread), and a stage of a large start runs for longer than a stop may
/// wait. A report's error raises the flag and is returned once `work` has stopped. Small
/// stages, and stages called on a worker of a pool (which may be its only thread), run in
/// place, unwatched.
fn watch<R: Send>(
    sites: usize,
    rounds: &mut Rounds<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<R> + Send,
) -> Result<R> {
    let stop = AtomicBool::new(false);
    if sites < WATCHED_SITES || rayon::current_thread_index().is_some() {
        return work(&stop);
    }
    let finished = AtomicBool::new(false);
    let caller = std::thread::current();
    let mut outcome = Err(Error::Interrupted);
    let mut reported = Ok(());
    pool::in_place_scope(|scope| {
        scope.spawn(|_| {
            outcome = work(&stop);
            finished.store(true, Ordering::Release);
            caller.unpark();
        });
        while !finished.load(Ordering::Acquire) {
            std::thread::park_timeout(WATCH_INTERVAL);
            if !finished.load(Ordering::Acquire) {
                reported = rounds.report();
                if reported.is_err() {
                    stop.store(true, Ordering::Relaxed);
                    break;
                }
            }
        }
    });
    reported.and(outcome)
}

/// The disputed positions of a trade, by ordered pair of species: `edges[x · S + y]` lists
/// the positions where the first line holds x and the second y (x ≠ y), the edges x → y of
/// the trade's *pair graph*; `out_degree[x]` counts the edges leaving x (the first line's
/// disputed sites of species x, which no trade changes).
struct Scratch {
    species: usize,
    edges: Vec<Vec<usize>>,
    out_degree: Vec<usize>,
    union: Vec<usize>,
}

impl Scratch {
    fn new(species: usize) -> Scratch {
        Scratch {
            species,
            edges: vec![Vec::new(); species * species],
            out_degree: vec![0; species],
            union: Vec::new(),
        }
    }

    /// Empty the lists for the next trade.
    fn clear(&mut self) {
        self.edges.iter_mut().for_each(Vec::clear);
        self.out_degree.fill(0);
    }

    /// Edge `r` (below `out_degree[x]`) of those leaving `x`: its head and its index in its
    /// list.
    fn out_edge(&self, x: usize, mut r: usize) -> (usize, usize) {
        let s = self.species;
        for y in 0..s {
            let n = self.edges[x * s + y].len();
            if r < n {
                return (y, r);
            }
            r -= n;
        }
        unreachable!("r is below the out-degree")
    }
}

/// One trade between lines `a` and `b`, keeping both lines' species counts and every
/// position's pair of species. Every move is symmetric (as likely as its inverse):
///
/// 1. `D` cycle flips (D = disputed positions): walk from a uniformly random edge of the pair
///    graph along uniformly random out-edges until the walk is back at its first vertex, and
///    swap the two lines at the positions of that cycle; a walk that meets a vertex twice
///    first, or a vertex without out-edges, changes nothing. A cycle of distinct species
///    `x_1 … x_L` is proposed with probability `(1/D) · Σ_k Π_{i≠k} 1/d(x_i)` (started at any
///    of its edges), and flipping it changes no out-degree d, so its reverse is proposed
///    from the new state with the same probability.
/// 2. For each pair of species s < t, the positions of (s, t) and of (t, s) are dealt again
///    uniformly, as many (s, t) as before (a partial Fisher–Yates shuffle of the smaller
///    share).
///
/// Any two deals of the two lines with these counts differ by a set of such cycles, so the
/// flips connect every deal of the pair. A `Break` once `stop` is raised (the lines are then
/// left part traded).
fn trade(
    a: &mut [u8],
    b: &mut [u8],
    scratch: &mut Scratch,
    rng: &mut StreamRng,
    stop: &AtomicBool,
) -> ControlFlow<()> {
    let s = scratch.species;
    let mut disputed = 0;
    for (p, (&x, &y)) in a.iter().zip(b.iter()).enumerate() {
        if x != y {
            scratch.edges[usize::from(x) * s + usize::from(y)].push(p);
            scratch.out_degree[usize::from(x)] += 1;
            disputed += 1;
        }
    }
    if disputed >= 2 {
        for flip in 0..disputed {
            if flip % FLIPS_PER_STOP_CHECK == FLIPS_PER_STOP_CHECK - 1
                && stop.load(Ordering::Relaxed)
            {
                scratch.clear();
                return ControlFlow::Break(());
            }
            flip_cycle(scratch, disputed, rng);
        }
        for small in 0..s {
            for large in small + 1..s {
                if stop.load(Ordering::Relaxed) {
                    scratch.clear();
                    return ControlFlow::Break(());
                }
                deal_pair(scratch, small, large, rng);
            }
        }
        for x in 0..s {
            for y in 0..s {
                for &p in &scratch.edges[x * s + y] {
                    a[p] = x as u8;
                    b[p] = y as u8;
                }
            }
        }
    }
    scratch.clear();
    ControlFlow::Continue(())
}

/// Flips between two looks at the stop flag in a long trade (a trade of a line of 10^8 sites
/// flips for seconds).
const FLIPS_PER_STOP_CHECK: usize = 1 << 14;

/// One cycle flip of [`trade`] on the pair graph of `scratch` (`disputed` edges in all).
fn flip_cycle(scratch: &mut Scratch, disputed: usize, rng: &mut StreamRng) {
    let s = scratch.species;
    // the first edge, uniformly among all: its tail by out-degree, then among the tail's
    let mut r = below(rng, disputed);
    let mut start = 0;
    while r >= scratch.out_degree[start] {
        r -= scratch.out_degree[start];
        start += 1;
    }
    let (mut head, index) = scratch.out_edge(start, r);
    let mut path = [(0usize, 0usize, 0usize); MAX_SPECIES];
    path[0] = (start, head, index);
    let mut length = 1;
    let mut visited = 1u32 << start;
    while head != start {
        if visited >> head & 1 == 1 || scratch.out_degree[head] == 0 {
            return;
        }
        visited |= 1 << head;
        let tail = head;
        let (next, index) = scratch.out_edge(tail, below(rng, scratch.out_degree[tail]));
        path[length] = (tail, next, index);
        length += 1;
        head = next;
    }
    // the path's edges have distinct tails, so they lie in distinct lists: take them all
    // out before putting any back (a 2-cycle puts each into the other's list)
    let mut moved = [0usize; MAX_SPECIES];
    for (slot, &(x, y, i)) in moved.iter_mut().zip(&path[..length]) {
        *slot = scratch.edges[x * s + y].swap_remove(i);
    }
    for (&p, &(x, y, _)) in moved.iter().zip(&path[..length]) {
        scratch.edges[y * s + x].push(p);
    }
}

/// Deal the positions of `(small, large)` and `(large, small)` again uniformly, as many of
/// each as before.
fn deal_pair(scratch: &mut Scratch, small: usize, large: usize, rng: &mut StreamRng) {
    let s = scratch.species;
    let (forward, backward) = (small * s + large, large * s + small);
    let first = scratch.edges[forward].len();
    let n = first + scratch.edges[backward].len();
    if first == 0 || first == n {
        return;
    }
    let union = &mut scratch.union;
    union.clear();
    union.extend_from_slice(&scratch.edges[forward]);
    union.extend_from_slice(&scratch.edges[backward]);
    let drawn = first.min(n - first);
    for i in 0..drawn {
        let j = i + below(rng, n - i);
        union.swap(i, j);
    }
    // the drawn positions take the side of the smaller share
    let (to_drawn, to_rest) = if drawn == first {
        (forward, backward)
    } else {
        (backward, forward)
    };
    scratch.edges[to_drawn].clear();
    scratch.edges[to_drawn].extend_from_slice(&union[..drawn]);
    scratch.edges[to_rest].clear();
    scratch.edges[to_rest].extend_from_slice(&union[drawn..]);
}

/// The layered start of a mixture: sorted by size with the smallest on top. Counted from the
/// top, the first `L_0` rows hold species 0, rows `L_{j−1}..L_j` species j, with `L_j =
/// count_for_fraction(x_0 + … + x_j, height)` (`L_{S−1} = height`). Two species are the binary
/// layered start at `phi0 = x_0`.
pub fn layered_mixture(height: usize, columns: usize, fractions: &[f64]) -> Result<Lattice> {
    check_fractions(fractions)?;
    Lattice::check_shape(height, columns)?;
    let species = fractions.len();
    if species == 2 {
        let small_rows = count_for_fraction(fractions[0], height);
        return Lattice::from_bitmatrix(&layered(height, columns, small_rows));
    }
    let cumulative = cumulative_counts(fractions, height);
    let mut sites = zeroed_vec::<u8>("the layered mixture start", "columns", height * columns)?;
    let mut from_top = 0;
    for (j, &end) in cumulative.iter().enumerate() {
        // rows from_top..end counted from the top
        sites[(height - end) * columns..(height - from_top) * columns].fill(j as u8);
        from_top = end;
    }
    Lattice::from_species(height, columns, species, &sites)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cumulative_counts_end_at_the_total() {
        assert_eq!(cumulative_counts(&[0.2, 0.3, 0.5], 10), vec![2, 5, 10]);
        assert_eq!(row_counts(&[0.2, 0.3, 0.5], 10), vec![2, 3, 5]);
        // 1/3 each over 7: cumulative 2.33 → 2, 4.67 → 5
        assert_eq!(row_counts(&[1.0 / 3.0; 3], 7), vec![2, 3, 2]);
        assert_eq!(row_counts(&[0.0, 1.0, 0.0], 4), vec![0, 4, 0]);
    }

    #[test]
    fn a_trade_keeps_every_species_in_both_lines_and_every_position() {
        let a0: Vec<u8> = (0..200).map(|i| (i * 7 % 5) as u8).collect();
        let b0: Vec<u8> = (0..200).map(|i| (i * 3 % 5) as u8).collect();
        let (mut a, mut b) = (a0.clone(), b0.clone());
        let mut scratch = Scratch::new(5);
        let mut rng = stream(1, Purpose::Init, 0);
        let go_on = AtomicBool::new(false);
        let mut seen = std::collections::HashSet::new();
        fn histogram(v: &[u8]) -> Vec<usize> {
            (0..5u8)
                .map(|s| v.iter().filter(|&&x| x == s).count())
                .collect()
        }
        for _ in 0..100 {
            let traded = trade(&mut a, &mut b, &mut scratch, &mut rng, &go_on);
            assert!(traded.is_continue());
            assert_eq!(histogram(&a), histogram(&a0));
            assert_eq!(histogram(&b), histogram(&b0));
            for p in 0..200 {
                let (mut was, mut now) = ([a0[p], b0[p]], [a[p], b[p]]);
                was.sort_unstable();
                now.sort_unstable();
                assert_eq!(was, now, "position {p} changed its pair");
            }
            seen.insert(a.clone());
        }
        assert!(seen.len() > 50, "trades explore the deals");
    }
}
