//! The balanced initialiser's memory: what it uses stays within what it tells the size guard.
//!
//! Alone in its test binary, so the process's peak resident memory is the initialiser's.

use kinsieve_core::init::{balanced, peak_bytes};

/// The process's peak resident memory in bytes (Linux), to check the estimate against.
#[cfg(target_os = "linux")]
fn peak_resident_bytes() -> u128 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    let kib: u128 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    kib * 1024
}

#[test]
#[cfg(target_os = "linux")]
fn memory_of_a_short_wide_start_is_estimated_and_a_few_bytes_per_column() {
    // Height 2 once cost about 63 bytes per column whatever the estimate said; now the
    // estimate covers what is used and both stay near the 8 + 8 bytes per column of the
    // transpose and its line order (the lattice itself is 2 bits per column).
    let (height, columns) = (2, 1_000_000);
    let before = peak_resident_bytes();
    let m = balanced(height, columns, 0.5, 3).unwrap();
    let used = peak_resident_bytes().saturating_sub(before);
    let estimate = peak_bytes(height, columns, rayon::current_num_threads());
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
