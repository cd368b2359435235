//! The run loop: chunks of steps, records, gates, early stop, progress.
//!
//! A run advances the automaton chunk by chunk. Between chunks it hands control to the caller's
//! progress callback (which may stop the run) and checks whether the answer is already known:
//! every gate passed, or no column able to change any more. A chunk's length follows the
//! kernel's width and the size of its tallies (see `chunk_steps`); results never depend on
//! the chunk size, the number of threads or the kernel.

use std::ops::ControlFlow;

use crate::automaton::Automaton;
use crate::error::Result;
use crate::kernel::Kernel;
use crate::lattice::Lattice;
use crate::memory::empty_vec;
use crate::observe::{record_steps_from, Gates};
use crate::pool;
use crate::spec::RunSpec;

/// Work per chunk, in site updates, for a kernel that advances one column word at a time
/// (lockstep kernels get as many times more as they advance words at once). On a lattice
/// larger than the cache each chunk streams the whole lattice through memory once, to put
/// each lockstep group's words side by side and back, so fewer chunks stream less: measured
/// from Python on 200 × 262144 × 600 under the constant-f rule (AVX-512, 2 threads),
/// `1 << 29` takes 5–10% less time than `1 << 27`, and `1 << 30` no less than `1 << 29`.
/// A chunk then takes some 20 ms under the constant-f rule and 80 ms under Bagnold's (whose
/// exact decisions draw more), short enough for Ctrl-C and progress bars.
const CHUNK_SITE_UPDATES: u64 = 1 << 29;

/// Largest chunk in steps when gates are watched: bounds the per-chunk flux tally and how far a
/// run overshoots the step at which its gates settled.
const MAX_GATED_CHUNK_STEPS: u64 = 256;

/// Largest chunk in steps without gates: only the work bound matters then (a frozen lattice
/// costs next to nothing per step), but a tiny lattice must still come back for Ctrl-C often.
/// Fewer chunks mean fewer thread hand-offs and lockstep regroupings per run.
const MAX_CHUNK_STEPS: u64 = 4096;

/// Largest tally (fluxes and records of one chunk) a worker fills, in bytes, unless a single
/// step needs more; every worker of a chunk fills one.
pub const TALLY_BYTES: u64 = 4 << 20;

/// What to run and what to record.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// Steps (half-steps) to take at most, from the step the automaton is at.
    pub steps: u64,
    /// Record the profile every this many steps (and at the start and end).
    pub record_every: u64,
    /// Gates to time; the run stops once all of them that can be passed are.
    pub gates: Option<Gates>,
    /// Stop when no column can change any more (the remaining records repeat the final state).
    pub stop_when_frozen: bool,
    /// Worker threads, at most [`pool::MAX_THREADS`]; `None`: one per core.
    pub threads: Option<usize>,
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// All planned steps were taken.
    Completed,
    /// No column could change any more.
    Frozen,
    /// Every gate that can be passed was passed.
    GatesSettled,
    /// The progress callback asked the run to stop; what was recorded so far is kept, and the
    /// automaton stands at the chunk boundary it reached.
    Interrupted,
}

/// Where a run is, handed to the progress callback between chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Steps taken by this run.
    pub step: u64,
    /// Steps planned for this run.
    pub steps: u64,
}

/// What a run recorded.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Step of each record.
    pub record_steps: Vec<u64>,
    /// Small particles per row at each record, `records × height`, row-major.
    pub row_counts: Vec<u64>,
    /// The gates as they ended, if any were asked for.
    pub gates: Option<Gates>,
    /// The step (counted from the automaton's start) by which the answer was known: the end,
    /// the step of the last gate's chunk, the step at which the lattice was seen to be frozen
    /// (chunks after that cost nothing but the records), or where an interrupt stopped it.
    pub steps_taken: u64,
    /// Why the run ended.
    pub stop: Stop,
    /// The kernel that advanced the lattice (`"scalar"`, `"avx2"` or `"avx512"`).
    pub kernel: &'static str,
}

/// Run `automaton` through `plan` from the step it is at, calling `progress` between chunks.
///
/// Records follow the absolute schedule of [`record_steps_from`]: the start state only when the
/// automaton is at step 0, every multiple of `record_every` after its step, and the last step,
/// so that consecutive runs ending on multiples of `record_every` join into the records of one
/// straight run. Records at steps beyond the end of a gate run are dropped (the answer was
/// known); records beyond the end of a frozen run repeat the final state, which is exact, and
/// the automaton is moved to the end step (a frozen automaton draws nothing, so its streams
/// are where advancing would have left them). When `progress` asks to stop, the run ends with
/// [`Stop::Interrupted`] and the records so far, the automaton at the chunk boundary it reached.
///
/// The run holds a pool of `plan.threads` workers of its own (see [`pool`]); the progress
/// callback is called on the calling thread.
pub fn run(
    automaton: &mut Automaton,
    plan: RunPlan,
    progress: impl FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunRecord> {
    pool::with_threads(plan.threads, || run_in_pool(automaton, plan, progress))
}

fn run_in_pool(
    automaton: &mut Automaton,
    mut plan: RunPlan,
    mut progress: impl FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunRecord> {
    let height = automaton.lattice().height();
    let begin = automaton.step();
    // The automaton tallies the swaps across exactly the bonds this plan's gates sit on.
    let watched_bonds = plan
        .gates
        .as_ref()
        .map(Gates::watched_bonds)
        .unwrap_or_default();
    if plan.gates.is_some() {
        automaton.check_gates_allowed()?;
    }
    if !watched_bonds.is_empty() || automaton.watches_any() {
        automaton.watch(&watched_bonds)?;
    }
    let schedule = record_steps_from(begin, plan.steps, plan.record_every, height)?;
    let end = begin + plan.steps;
    let watched = plan.gates.as_ref().map_or(0, |g| g.watched_bonds().len());
    let chunk = chunk_steps(
        height,
        automaton.lattice().columns(),
        automaton.kernel(),
        watched,
        plan.record_every,
    );
    let mut row_counts = empty_vec(
        "the recorded profiles",
        "record_every",
        schedule.len() * height,
    )?;
    let mut next_record = 0;
    if schedule.first() == Some(&begin) {
        row_counts.extend_from_slice(&automaton.lattice().row_counts());
        next_record = 1;
    }
    let mut stop = Stop::Completed;
    let done = |automaton: &Automaton| Progress {
        step: automaton.step() - begin,
        steps: plan.steps,
    };
    while automaton.step() < end {
        if let Some(why) = known_answer(automaton, &plan) {
            stop = why;
            break;
        }
        let start = automaton.step();
        let steps = chunk.min(end - start);
        let first = next_record;
        while next_record < schedule.len() && schedule[next_record] <= start + steps {
            next_record += 1;
        }
        let record_after = &schedule[first..next_record];
        let tally = automaton.advance(steps, record_after);
        row_counts.extend_from_slice(&tally.row_counts);
        if let Some(gates) = plan.gates.as_mut() {
            gates.absorb(start, &tally.flux);
        }
        if progress(done(automaton)).is_break() {
            stop = Stop::Interrupted;
            break;
        }
    }
    let mut recorded = next_record;
    if stop == Stop::Completed {
        stop = known_answer(automaton, &plan).unwrap_or(Stop::Completed);
    }
    if stop == Stop::Frozen {
        // Nothing can change: the remaining records are the final state, exactly.
        let last = automaton.lattice().row_counts();
        for _ in recorded..schedule.len() {
            row_counts.extend_from_slice(&last);
        }
        recorded = schedule.len();
        automaton.skip_frozen_to(end);
    }
    // The run is over, however it ended: let a progress bar reach its end.
    let finished = Progress {
        step: plan.steps,
        steps: plan.steps,
    };
    if stop != Stop::Interrupted && progress(finished).is_break() {
        stop = Stop::Interrupted;
    }
    let steps_taken = match stop {
        // when the lattice froze, even before this run began: the straight run's answer
        Stop::Frozen => automaton.frozen_since().unwrap_or(automaton.step()),
        _ => automaton.step(),
    };
    Ok(RunRecord {
        record_steps: schedule[..recorded].to_vec(),
        row_counts,
        gates: plan.gates,
        steps_taken,
        stop,
        kernel: automaton.kernel().name(),
    })
}

/// Why the run may stop now, if it may.
fn known_answer(automaton: &Automaton, plan: &RunPlan) -> Option<Stop> {
    if plan.gates.as_ref().is_some_and(Gates::all_settled) {
        Some(Stop::GatesSettled)
    } else if (plan.stop_when_frozen || plan.gates.is_some()) && automaton.is_frozen() {
        Some(Stop::Frozen)
    } else {
        None
    }
}

/// Steps per chunk for a lattice of this size under `kernel`, watching `watched` bonds and
/// recording every `record_every` steps: about [`CHUNK_SITE_UPDATES`] of work per word the
/// kernel advances at once, and a tally of at most [`TALLY_BYTES`] per worker unless one step
/// alone needs more.
fn chunk_steps(
    height: usize,
    columns: usize,
    kernel: Kernel,
    watched: usize,
    record_every: u64,
) -> u64 {
    let work = CHUNK_SITE_UPDATES * kernel.width() as u64;
    let most = if watched > 0 {
        MAX_GATED_CHUNK_STEPS
    } else {
        MAX_CHUNK_STEPS
    };
    let mut steps = (work / (height as u64 * columns as u64).max(1)).clamp(1, most);
    while steps > 1 && tally_bytes(steps, height, watched, record_every) > TALLY_BYTES as u128 {
        steps /= 2;
    }
    steps
}

/// Bytes of one worker's tally over `steps` steps: the flux of every watched bond at every
/// step and the row counts of every record in the chunk.
pub fn tally_bytes(steps: u64, height: usize, watched: usize, record_every: u64) -> u128 {
    let records = steps / record_every.max(1) + 1;
    8 * (steps as u128 * watched as u128 + records as u128 * height as u128)
}

/// Everything one automaton run needs.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The start, rule, bond probabilities, seed and parity.
    pub spec: RunSpec,
    /// Steps, records, gates, threads.
    pub plan: RunPlan,
}

/// Run a simulation; returns the record and the final lattice.
pub fn simulate(
    simulation: Simulation,
    progress: impl FnMut(Progress) -> ControlFlow<()>,
) -> Result<(RunRecord, Lattice)> {
    // `run` makes the automaton watch the bonds of the plan's gates.
    let mut automaton = Automaton::from_spec(&simulation.spec)?;
    let record = run(&mut automaton, simulation.plan, progress)?;
    Ok((record, automaton.into_lattice()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_keep_each_tally_small() {
        // 100 000 rows of 64 columns recording every step: one step's records are 0.8 MB, so
        // a chunk is a few steps, not 256.
        let steps = chunk_steps(100_000, 64, Kernel::Scalar, 0, 1);
        assert!(tally_bytes(steps, 100_000, 0, 1) <= TALLY_BYTES as u128);
        assert!(steps < 8, "{steps}");
        // one step that alone is larger than the budget still runs
        assert_eq!(chunk_steps(10_000_000, 1, Kernel::Scalar, 9_999_999, 1), 1);
        // ordinary lattices keep the chunk the work asks for, at most 256 steps with gates
        assert_eq!(chunk_steps(200, 1024, Kernel::Scalar, 199, 1), 256);
        assert_eq!(chunk_steps(200, 1024, Kernel::Scalar, 0, 1000), 2621);
        // without gates a tiny lattice still comes back between chunks
        assert_eq!(
            chunk_steps(2, 1, Kernel::Scalar, 0, 1 << 20),
            MAX_CHUNK_STEPS
        );
    }
}
