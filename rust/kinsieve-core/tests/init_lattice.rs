//! The balanced start built straight into the automaton's column words is, site for site, the
//! lattice of the balanced matrix, on every trading path (long rows traded in place, lines of
//! one word, lines of a few words gathered, odd line counts, heights across a 64-row block,
//! tiny shapes and large ones built on the pool).

use std::ops::ControlFlow;

use kinsieve_core::init::{balanced, balanced_lattice_with_progress, TRADES_PER_LINE};
use kinsieve_core::lattice::Lattice;

#[test]
fn the_lattice_path_puts_every_site_of_the_matrix_in_place() {
    let shapes = [
        (2, 1, 0.5, 1),
        (6, 70, 0.3, 7),
        (65, 129, 0.5, 3),
        (200, 8192, 0.3, 17),
        (20, 70000, 0.3, 17),
        (1000, 70, 0.3, 17),
        (129, 4097, 0.5, 17),
    ];
    for (height, columns, phi0, seed) in shapes {
        let matrix = balanced(height, columns, phi0, seed).unwrap();
        let expected = Lattice::from_bitmatrix(&matrix).unwrap();
        let direct =
            balanced_lattice_with_progress(height, columns, phi0, seed, TRADES_PER_LINE, |_| {
                ControlFlow::Continue(())
            })
            .unwrap();
        assert_eq!(direct, expected, "{height} × {columns}");
    }
}

#[test]
fn the_lattice_path_refuses_what_the_matrix_path_refuses() {
    let go_on = |_| ControlFlow::Continue(());
    let err = balanced_lattice_with_progress(10, 10, 1.5, 1, TRADES_PER_LINE, go_on).unwrap_err();
    assert!(err.to_string().contains("phi0"), "{err}");
    let err = balanced_lattice_with_progress(0, 10, 0.5, 1, TRADES_PER_LINE, go_on).unwrap_err();
    assert!(err.to_string().contains("height"), "{err}");
}
