//! The balanced initialiser's memory: what it uses stays within what it tells the size guard.
//!
//! Alone in its test binary, so the process's peak resident memory is the initialiser's. The
//! test runs again in a child with glibc's mmap threshold fixed: left to adapt, the threshold
//! rises after the first large free, and later buffers freed on one worker thread and
//! allocated on another stay resident in different arenas, so the peak would measure the
//! allocator's retention rather than what the initialiser holds.

use kinsieve_core::init::{balanced, peak_bytes};

/// The process's peak resident memory in bytes (Linux), to check the estimate against.
#[cfg(target_os = "linux")]
fn peak_resident_bytes() -> u128 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    let kib: u128 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    kib * 1024
}

/// Set in the child that measures.
const MEASURING: &str = "KINSIEVE_MEASURING_INIT_MEMORY";

#[test]
#[cfg(target_os = "linux")]
fn memory_of_a_short_wide_start_is_estimated_and_a_few_bytes_per_column() {
    if std::env::var_os(MEASURING).is_none() {
        let status = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "memory_of_a_short_wide_start_is_estimated_and_a_few_bytes_per_column",
                "--nocapture",
            ])
            .env(MEASURING, "1")
            .env("MALLOC_MMAP_THRESHOLD_", "131072")
            .status()
            .unwrap();
        assert!(status.success(), "the measuring child failed");
        return;
    }
    // Height 2 once cost about 63 bytes per column whatever the estimate said; now the
    // estimate covers what is used and both stay near the 8 + 8 bytes per column of the
    // transpose and its line order (the lattice itself is 2 bits per column).
    let (height, columns) = (2, 1_000_000);
    // Start the workers first: their stacks are the pool's, not the initialiser's.
    kinsieve_core::pool::parallel(|| rayon::broadcast(|_| ()));
    let before = peak_resident_bytes();
    let m = balanced(height, columns, 0.5, 3).unwrap();
    let used = peak_resident_bytes().saturating_sub(before);
    let estimate = peak_bytes(height, columns, kinsieve_core::pool::current_threads());
    assert_eq!(m.count_ones(), columns);
    let per_column = |bytes: u128| bytes as f64 / columns as f64;
    eprintln!(
        "used {:.1} B/column, estimated {:.1}",
        per_column(used),
        per_column(estimate)
    );
    assert!(used <= estimate, "used {used} > estimated {estimate}");
    assert!(per_column(estimate) < 20.0, "{estimate}");
}
