//! The run loop: chunks of steps, records, gates, early stop, progress.
//!
//! A run advances the automaton chunk by chunk. Between chunks it hands control to the caller's
//! progress callback (which may stop the run) and checks whether the answer is already known:
//! every gate passed, or no column able to change any more. Results never depend on the chunk
//! size or the number of threads.

use std::ops::ControlFlow;

use crate::automaton::Automaton;
use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::observe::{record_steps, Gates};

/// Work per chunk, in site updates, for a kernel that advances one column word at a time
/// (lockstep kernels get as many times more as they advance words at once); a chunk takes
/// about 10 ms, short enough for Ctrl-C and progress bars, long enough that a column word
/// stays in cache for many steps and the per-chunk costs stay small.
const CHUNK_SITE_UPDATES: u64 = 1 << 27;

/// Largest chunk in steps: bounds the per-chunk flux tally and how far a run overshoots the
/// step at which its answer became known.
const MAX_CHUNK_STEPS: u64 = 256;

/// What to run and what to record.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// Steps (half-steps) to take at most.
    pub steps: u64,
    /// Record the profile every this many steps (and at the start and end).
    pub record_every: u64,
    /// Gates to time; the run stops once all of them that can be passed are.
    pub gates: Option<Gates>,
    /// Stop when no column can change any more (the remaining records repeat the final state).
    pub stop_when_frozen: bool,
    /// Worker threads; `None` uses rayon's global pool.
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
}

/// Where a run is, handed to the progress callback between chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Steps taken.
    pub step: u64,
    /// Steps planned.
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
    /// Steps it took to know the answer: all planned steps, the step of the last gate's chunk,
    /// or the step at which the lattice was seen to be frozen (chunks after that cost nothing
    /// but the records).
    pub steps_taken: u64,
    /// Why the run ended.
    pub stop: Stop,
    /// The kernel that advanced the lattice (`"scalar"`, `"avx2"` or `"avx512"`).
    pub kernel: &'static str,
}

/// Run `automaton` through `plan`, calling `progress` between chunks.
///
/// Records at steps beyond the end of a gate run are dropped (the answer was known); records
/// beyond the end of a frozen run repeat the final state, which is exact.
pub fn run(
    automaton: &mut Automaton,
    mut plan: RunPlan,
    mut progress: impl FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunRecord> {
    let height = automaton.lattice().height();
    let schedule = record_steps(plan.steps, plan.record_every, height)?;
    let pool = thread_pool(plan.threads)?;
    let chunk = chunk_steps(height, automaton.lattice().columns(), automaton.kernel());
    let mut row_counts = automaton.lattice().row_counts();
    let mut next_record = 1;
    let mut stop = Stop::Completed;
    while automaton.step() < plan.steps {
        if let Some(why) = known_answer(automaton, &plan) {
            stop = why;
            break;
        }
        let start = automaton.step();
        let steps = chunk.min(plan.steps - start);
        let first = next_record;
        while next_record < schedule.len() && schedule[next_record] <= start + steps {
            next_record += 1;
        }
        let record_after = &schedule[first..next_record];
        let tally = match &pool {
            Some(pool) => pool.install(|| automaton.advance(steps, record_after)),
            None => automaton.advance(steps, record_after),
        };
        row_counts.extend_from_slice(&tally.row_counts);
        if let Some(gates) = plan.gates.as_mut() {
            gates.absorb(start, &tally.flux);
        }
        if progress(Progress {
            step: automaton.step(),
            steps: plan.steps,
        })
        .is_break()
        {
            return Err(Error::Interrupted);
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
    }
    // The run is over, however it ended: let a progress bar reach its end.
    let done = Progress {
        step: plan.steps,
        steps: plan.steps,
    };
    if progress(done).is_break() {
        return Err(Error::Interrupted);
    }
    let steps_taken = match stop {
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

/// Steps per chunk for a lattice of this size under `kernel`.
fn chunk_steps(height: usize, columns: usize, kernel: Kernel) -> u64 {
    let work = CHUNK_SITE_UPDATES * kernel.width() as u64;
    (work / (height as u64 * columns as u64).max(1)).clamp(1, MAX_CHUNK_STEPS)
}

fn thread_pool(threads: Option<usize>) -> Result<Option<rayon::ThreadPool>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(Error::invalid("threads", "must be at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(Some)
            .map_err(|e| Error::invalid("threads", format!("cannot start {n} threads: {e}"))),
    }
}
