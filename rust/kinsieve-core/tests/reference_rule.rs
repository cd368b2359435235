//! The bit-packed kernel against a plain scalar implementation of the rule.
//!
//! Both are driven by the same random decisions: a hash of (step, column, bond) says whether a
//! candidate swap fires. The scalar version loops over columns and bonds in the most obvious way;
//! the packed lattice must match it site for site after every step.

// The scalar reference indexes sites by (row, column) exactly as the rule is stated.
#![allow(clippy::needless_range_loop)]

use kinsieve_core::automaton::{active_bonds, bond_parity, half_step};
use kinsieve_core::lattice::Lattice;
use kinsieve_core::rng::mix64;

fn fires(step: u64, column: usize, bond: usize, p: f64) -> bool {
    let h = mix64(mix64(step ^ 0x5eed) ^ mix64(column as u64 + 1) ^ (bond as u64) << 40);
    ((h >> 11) as f64 / (1u64 << 53) as f64) < p
}

/// The rule as the physics notes state it, one site at a time.
fn scalar_step(sites: &mut [Vec<u8>], p: &[f64], step: u64, offset: usize) {
    let (height, columns) = (sites.len(), sites[0].len());
    for x in 0..columns {
        let parity = ((x as u64 + step + offset as u64) % 2) as usize;
        for bond in (parity..height - 1).step_by(2) {
            let (down, up) = (sites[bond][x], sites[bond + 1][x]);
            if up == 1 && down == 0 && fires(step, x, bond, p[bond]) {
                sites[bond][x] = 1;
                sites[bond + 1][x] = 0;
            }
        }
    }
}

/// The packed kernel, with the same decisions laid out lane by lane.
fn packed_step(lattice: &mut Lattice, p: &[f64], step: u64, offset: usize) {
    let bonds = active_bonds(p, &[]);
    let columns = lattice.columns();
    let words = lattice.column_words();
    let lane_columns: Vec<Vec<usize>> = (0..words)
        .map(|w| (0..columns).filter(|&c| lattice.locate(c).0 == w).collect())
        .collect();
    for w in 0..words {
        let class = lattice.class_of_word(w);
        let mut column: Vec<u64> = lattice.column_word(w).to_vec();
        half_step(
            &mut column,
            &bonds[bond_parity(class, step, offset)],
            |bond, _| {
                lane_columns[w]
                    .iter()
                    .filter(|&&c| fires(step, c, bond.bond as usize, p[bond.bond as usize]))
                    .fold(0u64, |m, &c| m | 1 << lattice.locate(c).1)
            },
            |_, _| {},
        );
        for &c in &lane_columns[w] {
            let lane = lattice.locate(c).1;
            for (row, bits) in column.iter().enumerate() {
                let small = bits >> lane & 1 == 1;
                lattice.set(row, c, small);
            }
        }
    }
}

fn check(height: usize, columns: usize, p: Vec<f64>, offset: usize, steps: u64) {
    let mut sites: Vec<Vec<u8>> = (0..height)
        .map(|r| {
            (0..columns)
                .map(|c| (mix64((r * 1000 + c) as u64) & 1) as u8)
                .collect()
        })
        .collect();
    let mut lattice = Lattice::from_fn(height, columns, |r, c| sites[r][c] == 1).unwrap();
    for step in 0..steps {
        scalar_step(&mut sites, &p, step, offset);
        packed_step(&mut lattice, &p, step, offset);
        let flat: Vec<u8> = sites.iter().flatten().copied().collect();
        assert_eq!(lattice.to_bytes(), flat, "diverged at step {step}");
    }
}

#[test]
fn matches_scalar_rule_constant_p() {
    check(9, 150, vec![0.6; 8], 0, 40);
}

#[test]
fn matches_scalar_rule_with_seed_parity_and_zero_bonds() {
    let p: Vec<f64> = (0..11)
        .map(|i| {
            if i % 4 == 3 {
                0.0
            } else {
                0.2 + 0.07 * i as f64
            }
        })
        .collect();
    check(12, 131, p, 1, 40);
}

#[test]
fn deterministic_rule_at_p_one() {
    check(10, 7, vec![1.0; 9], 0, 25);
    check(2, 3, vec![1.0], 1, 4);
}
