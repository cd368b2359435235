//! The balanced initialiser on every kernel this CPU runs: the same lattice, bit for bit.
//!
//! The scalar kernel defines the results (and must reproduce the pinned lattices of the
//! releases); each lockstep kernel must give the lattice the scalar kernel gives, for shapes
//! that take every trading path: long rows traded in place, lines of one word moved in place,
//! lines of a few words gathered from a second copy, corrections choosing among at most 64
//! positions and among more, uneven splits (small `phi0`), odd line counts, tiny shapes and
//! margins that differ by one. The lockstep kernels draw their fair words in vector lanes and
//! count bits with POPCNT; the scalar kernel does neither.

use std::ops::ControlFlow;

use kinsieve_core::bitmatrix::BitMatrix;
use kinsieve_core::init::{balanced_margins, balanced_on_kernel, TRADES_PER_LINE};
use kinsieve_core::rng::mix64;
use kinsieve_core::Kernel;

fn lattice(height: usize, columns: usize, phi0: f64, seed: u64, kernel: Kernel) -> BitMatrix {
    let mut go_on = |_| ControlFlow::Continue(());
    balanced_on_kernel(
        height,
        columns,
        phi0,
        seed,
        TRADES_PER_LINE,
        kernel,
        &mut go_on,
    )
    .unwrap()
}

fn fingerprint(m: &BitMatrix) -> u64 {
    m.words().iter().fold(0u64, |h, &w| mix64(h ^ w))
}

#[test]
fn every_kernel_reproduces_the_pinned_lattices() {
    // The values of `lattices_stay_the_same_across_releases` and
    // `lattices_stay_the_same_on_every_trading_path` (init_uniformity), on each kernel.
    let pinned = [
        ((6, 70, 0.3, 7), 13_049_300_817_920_483_274u64),
        ((200, 8192, 0.3, 17), 12_945_350_407_075_840_233),
        ((20, 70000, 0.3, 17), 14_633_399_805_269_629_535),
        ((1000, 70, 0.3, 17), 10_180_645_671_510_668_644),
        ((129, 4097, 0.3, 17), 8_308_758_961_073_080_166),
    ];
    for kernel in Kernel::available() {
        for ((height, columns, phi0, seed), expected) in pinned {
            let m = lattice(height, columns, phi0, seed, kernel);
            assert_eq!(
                fingerprint(&m),
                expected,
                "{} kernel, {height} x {columns}",
                kernel.name()
            );
        }
    }
}

#[test]
fn every_kernel_gives_the_scalar_lattice() {
    let shapes = [
        // tiny and degenerate
        (1, 1),
        (2, 2),
        (2, 3),
        (3, 2),
        (5, 7),
        // lines of one word, odd counts, margins that differ by one
        (64, 65),
        (63, 129),
        (65, 64),
        // lines of two to four words (gathered), odd line counts
        (130, 67),
        (200, 1001),
        (257, 515),
        // lines of more than four words, more than 64 positions to choose from
        (700, 301),
        (2048, 97),
        // long rows traded in place, few of them
        (3, 4097),
        (9, 5000),
        (33, 2049),
    ];
    for kernel in Kernel::available() {
        for &(height, columns) in &shapes {
            for (phi0, seed) in [(0.3, 1), (0.5, 2), (0.07, 3), (0.93, 4)] {
                let scalar = lattice(height, columns, phi0, seed, Kernel::Scalar);
                let got = lattice(height, columns, phi0, seed, kernel);
                assert!(
                    got == scalar,
                    "{} kernel differs from scalar at {height} x {columns}, phi0 {phi0}, seed {seed}",
                    kernel.name()
                );
                // And the margins are the balanced ones (up to which lines take the ceiling).
                let margins = balanced_margins(height, columns, phi0);
                let mut rows: Vec<usize> = (0..height).map(|r| got.row_count(r)).collect();
                let mut cols = got.col_counts();
                let (mut want_rows, mut want_cols) = (margins.row_sums, margins.col_sums);
                for v in [&mut rows, &mut cols, &mut want_rows, &mut want_cols] {
                    v.sort_unstable();
                }
                assert_eq!((rows, cols), (want_rows, want_cols), "{height} x {columns}");
            }
        }
    }
}
