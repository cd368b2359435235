//! Sums of the conserved quantity: Neumaier's compensated sum, and whether two amounts are one.

/// True when two amounts of the conserved quantity over `cells` cells are one amount: equal
/// but for the round-off that stepping accumulates (far below what any other start differs by).
pub(super) fn same_amount(a: f64, b: f64, cells: usize) -> bool {
    (a - b).abs() <= 1e-9 * (a.abs().max(b.abs()) + 1.0 / cells as f64)
}

/// Σ x with Neumaier's compensated summation.
pub fn compensated_sum(x: &[f64]) -> f64 {
    let (mut sum, mut comp) = (0.0f64, 0.0f64);
    for &v in x {
        let t = sum + v;
        comp += if sum.abs() >= v.abs() {
            (sum - t) + v
        } else {
            (v - t) + sum
        };
        sum = t;
    }
    sum + comp
}
