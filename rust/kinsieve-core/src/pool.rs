//! The worker pools every parallel computation of the core runs in; never rayon's global pool.
//!
//! Three promises rest on this module:
//!
//! - **Forked children work.** A process forked after a run (the default of Python's
//!   `multiprocessing` and `ProcessPoolExecutor` on Linux) inherits the parent's pools without
//!   their threads: work handed to one of them never runs. Every pool remembers the process
//!   that built it, and a child builds its own. rayon's global pool cannot be rebuilt, so the
//!   core never hands work to it (and never asks it for its thread count, which would start
//!   it).
//! - **Callers at once run at once.** A pool is checked out for the length of one computation
//!   and handed back after, so two runs started together from two threads each get their own
//!   workers instead of queueing on one pool's.
//! - **Starting threads is paid once.** Returned pools are kept (a few, of any thread counts)
//!   for the next computation.
//!
//! An entry point runs its work with [`with_threads`]: the work itself stays on the calling
//! thread (so a progress callback can handle the caller's signals there) and its parallel
//! sections, [`parallel`], run in the checked-out pool.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, PoisonError, TryLockError};

use rayon::ThreadPool;

use crate::error::{Error, Result};

/// Most worker threads a computation may ask for. Results never depend on the thread count,
/// so more threads than cores only cost time; the bound keeps a typo from spawning a million
/// threads.
pub const MAX_THREADS: usize = 1024;

/// Resident memory a worker adds once it works, whatever the work: the first heap of its
/// allocator arena and the stack pages it touches. Memory estimates of parallel work count it
/// per worker.
pub const WORKER_BYTES: u128 = 256 << 10;

/// Idle pools kept for reuse, over all thread counts; the least recently returned go first.
const KEPT_POOLS: usize = 4;

/// Check a thread count: `None` (one worker per core) or 1 to [`MAX_THREADS`].
pub fn check_threads(threads: Option<usize>) -> Result<()> {
    match threads {
        Some(0) => Err(Error::invalid("threads", "must be at least 1")),
        Some(n) if n > MAX_THREADS => Err(Error::invalid(
            "threads",
            format!("must be at most {MAX_THREADS}, got {n}; results do not depend on it"),
        )),
        _ => Ok(()),
    }
}

/// Worker threads that `threads` stands for: the count itself, or for `None` what rayon
/// would choose (`RAYON_NUM_THREADS`, else one per core).
pub fn resolved_threads(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(default_threads)
}

fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|n| n.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .min(MAX_THREADS)
}

/// Run `work` on the calling thread with a pool of `threads` workers (`None`: one per core)
/// checked out for it: the [`parallel`] sections inside run there. The pool goes back to the
/// cache afterwards, so nested and concurrent calls each hold one of their own. A bad thread
/// count, or threads that cannot be started, is an error before `work` begins.
pub fn with_threads<R>(threads: Option<usize>, work: impl FnOnce() -> Result<R>) -> Result<R> {
    check_threads(threads)?;
    let count = resolved_threads(threads);
    let pool = checkout(count)?;
    let previous = CURRENT.with(|current| current.replace(Some(Arc::clone(&pool))));
    // Restore the caller's pool and hand ours back even if `work` unwinds.
    let _restore = Restore {
        previous,
        pool: Some(pool),
    };
    work()
}

/// Run `section` in the pool of the enclosing [`with_threads`], or in place when already on a
/// pool's worker; outside both, in a pool of one worker per core checked out for it. The
/// parallel iterators inside run on that pool's workers.
pub fn parallel<R: Send>(section: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        return section();
    }
    match callers_pool() {
        Some(pool) => pool.install(section),
        // No thread can be started: the section runs here, its parallel iterators in rayon's
        // own pool (correct, only not fork-safe).
        None => section(),
    }
}

/// rayon's `in_place_scope` on the pool [`parallel`] would use: `op` runs on the calling
/// thread (which may so keep reporting progress) and what it spawns runs on that pool.
pub fn in_place_scope<'scope, R>(op: impl FnOnce(&rayon::Scope<'scope>) -> R) -> R {
    match callers_pool() {
        Some(pool) => pool.in_place_scope(op),
        None => rayon::in_place_scope(op),
    }
}

/// The enclosing [`with_threads`] pool, else a pool of one worker per core checked out until
/// the lease is dropped; `None` when no pool can be started.
fn callers_pool() -> Option<Lease> {
    match current_pool() {
        Some(pool) => Some(Lease { pool, owned: false }),
        None => checkout(default_threads())
            .ok()
            .map(|pool| Lease { pool, owned: true }),
    }
}

/// A pool in use by one call, handed back to the cache on drop when the call checked it out.
struct Lease {
    pool: Arc<Owned>,
    owned: bool,
}

impl std::ops::Deref for Lease {
    type Target = ThreadPool;
    fn deref(&self) -> &ThreadPool {
        &self.pool
    }
}

impl Drop for Lease {
    fn drop(&mut self) {
        if self.owned {
            checkin(Arc::clone(&self.pool));
        }
    }
}

/// Worker threads of the pool the caller's parallel sections run in: its own pool on a worker
/// thread, the enclosing [`with_threads`] pool, or the default count.
pub fn current_threads() -> usize {
    if rayon::current_thread_index().is_some() {
        return rayon::current_num_threads();
    }
    current_pool().map_or_else(default_threads, |pool| pool.threads)
}

thread_local! {
    /// The pool checked out by this thread's innermost [`with_threads`].
    static CURRENT: RefCell<Option<Arc<Owned>>> = const { RefCell::new(None) };
}

/// The calling thread's checked-out pool, if it was built by this process.
fn current_pool() -> Option<Arc<Owned>> {
    CURRENT
        .with(|current| current.borrow().clone())
        .filter(|pool| pool.pid == std::process::id())
}

/// A pool and the process whose threads it has.
struct Owned {
    pid: u32,
    threads: usize,
    pool: ThreadPool,
}

impl std::ops::Deref for Owned {
    type Target = ThreadPool;
    fn deref(&self) -> &ThreadPool {
        &self.pool
    }
}

/// On leaving a [`with_threads`]: the caller's pool back in place, ours back in the cache.
struct Restore {
    previous: Option<Arc<Owned>>,
    pool: Option<Arc<Owned>>,
}

impl Drop for Restore {
    fn drop(&mut self) {
        let previous = self.previous.take();
        CURRENT.with(|current| *current.borrow_mut() = previous);
        if let Some(pool) = self.pool.take() {
            checkin(pool);
        }
    }
}

/// The idle pools, least recently returned first, and the process they belong to.
struct Cache {
    idle: Vec<Arc<Owned>>,
}

static CACHE: Mutex<Cache> = Mutex::new(Cache { idle: Vec::new() });

/// The process the cached pools were built in (0 before any).
static CACHE_PID: AtomicU32 = AtomicU32::new(0);

/// An idle pool of `threads` workers from the cache, or a new one.
fn checkout(threads: usize) -> Result<Arc<Owned>> {
    if let Some(mut cache) = lock_cache() {
        if let Some(at) = cache.idle.iter().rposition(|p| p.threads == threads) {
            return Ok(cache.idle.remove(at));
        }
    }
    build(threads)
}

/// Return `pool` to the cache, dropping the least recently returned beyond [`KEPT_POOLS`].
fn checkin(pool: Arc<Owned>) {
    if pool.pid != std::process::id() {
        // A pool of the parent of this forked process has no threads here: dropping it would
        // signal workers that do not exist, so it is left alone.
        std::mem::forget(pool);
        return;
    }
    if let Some(mut cache) = lock_cache() {
        cache.idle.push(pool);
        if cache.idle.len() > KEPT_POOLS {
            cache.idle.remove(0);
        }
    }
}

/// The cache of this process: a forked child finds its parent's pools there and forgets
/// them. `None` when a child finds the cache locked, since the thread that held the lock does
/// not exist in the child: the child then works with pools of its own, uncached.
fn lock_cache() -> Option<std::sync::MutexGuard<'static, Cache>> {
    let pid = std::process::id();
    let mut cache = if CACHE_PID.load(Ordering::Acquire) == pid {
        CACHE.lock().unwrap_or_else(PoisonError::into_inner)
    } else {
        match CACHE.try_lock() {
            Ok(cache) => cache,
            Err(TryLockError::Poisoned(poisoned)) => poisoned.into_inner(),
            Err(TryLockError::WouldBlock) => return None,
        }
    };
    if CACHE_PID.load(Ordering::Acquire) != pid {
        std::mem::take(&mut cache.idle)
            .into_iter()
            .for_each(std::mem::forget);
        CACHE_PID.store(pid, Ordering::Release);
    }
    Some(cache)
}

fn build(threads: usize) -> Result<Arc<Owned>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("kinsieve-{i}"))
        .build()
        .map_err(|e| Error::invalid("threads", format!("cannot start {threads} threads: {e}")))?;
    reserve_worker_arenas(&pool);
    Ok(Arc::new(Owned {
        pid: std::process::id(),
        threads,
        pool,
    }))
}

/// Have every worker of a new pool allocate once, before any work is handed to it: the
/// allocator reserves address space for each thread on its first allocation (glibc: an arena
/// of 64 MiB), and a memory check made inside the pool's computation must already see it in
/// `VmSize`, or a start that passed its check under an address-space limit could fail when it
/// hands back its lattice, a minute later.
fn reserve_worker_arenas(pool: &ThreadPool) {
    pool.broadcast(|_| drop(std::hint::black_box(Box::new(0u8))));
}

#[cfg(test)]
mod tests {
    use std::sync::Condvar;
    use std::time::Duration;

    use super::*;

    #[test]
    fn a_returned_pool_is_reused() {
        let threads = with_threads(Some(3), || Ok(current_pool().map(|p| p.threads)));
        assert_eq!(threads.unwrap(), Some(3));
        let address = || with_threads(Some(3), || Ok(current_pool().map(|p| Arc::as_ptr(&p))));
        assert_eq!(address().unwrap(), address().unwrap());
    }

    #[test]
    fn nested_calls_hold_pools_of_their_own() {
        let (outer, inner) = with_threads(Some(2), || {
            let outer = current_pool().map(|p| Arc::as_ptr(&p));
            let inner = with_threads(Some(2), || Ok(current_pool().map(|p| Arc::as_ptr(&p))))?;
            Ok((outer, inner))
        })
        .unwrap();
        assert_ne!(outer, inner);
    }

    #[test]
    fn parallel_sections_run_on_the_checked_out_pool() {
        let threads = with_threads(Some(3), || Ok(parallel(rayon::current_num_threads)));
        assert_eq!(threads.unwrap(), 3);
        assert_eq!(with_threads(Some(5), || Ok(current_threads())).unwrap(), 5);
    }

    /// Two sections that each wait for the other: they finish only if both run at once.
    fn meet(place: &(Mutex<usize>, Condvar)) -> bool {
        let mut arrived = place.0.lock().unwrap();
        *arrived += 1;
        place.1.notify_all();
        let patience = Duration::from_secs(30);
        let (_arrived, waited) = place
            .1
            .wait_timeout_while(arrived, patience, |arrived| *arrived < 2)
            .unwrap();
        !waited.timed_out()
    }

    #[test]
    fn concurrent_callers_with_one_worker_each_run_at_the_same_time() {
        // With one shared pool per thread count, the second caller's section would queue
        // behind the first's, which waits for it: they would never meet.
        let place = Arc::new((Mutex::new(0), Condvar::new()));
        let callers: Vec<_> = (0..2)
            .map(|_| {
                let place = Arc::clone(&place);
                std::thread::spawn(move || {
                    with_threads(Some(1), || Ok(parallel(|| meet(&place)))).unwrap()
                })
            })
            .collect();
        let met = callers.into_iter().map(|c| c.join().unwrap());
        assert!(met.collect::<Vec<_>>().iter().all(|&m| m));
    }

    #[test]
    fn thread_counts_are_bounded() {
        assert!(check_threads(Some(0)).is_err());
        assert!(check_threads(Some(MAX_THREADS)).is_ok());
        let err = with_threads(Some(MAX_THREADS + 1), || Ok(())).unwrap_err();
        assert!(err.to_string().contains("threads"), "{err}");
    }
}
