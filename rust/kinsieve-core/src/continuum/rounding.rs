//! The rounding of stage values: transfers in whole ulps, so that no cell swallows what its
//! neighbour loses, and values settled into [0, 1] with negligible ones flushed to 0.

/// Concentrations below this are set to 0. The high-order schemes would otherwise leave
/// tails of ever smaller values in the pure regions (down to subnormal numbers, which cost
/// about a hundred times more per operation, and squares of them in WENO's indicators), which
/// made their cost grow faster than the cells. The mass this drops is below 1e-150 per cell.
const NEGLIGIBLE: f64 = 1e-150;

/// A stage value clamped to [0, 1] (which only removes round-off: the limiter guarantees the
/// bounds) with negligible concentrations flushed to 0.
#[inline(always)]
pub(super) fn settle(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v < NEGLIGIBLE {
        0.0
    } else {
        v
    }
}

/// `amount` truncated towards zero to a whole number of ulps of the larger of the two cell
/// values `a, b ≥ 0` it moves between.
///
/// Both cells then change by exactly representable amounts: a cell stuck one ulp below 1 can
/// no longer swallow (by rounding) the tiny transfers that its neighbour, with a finer ulp,
/// does lose, which would leak mass at every step forever. The flux changes by less than one
/// ulp of φ, far below any truncation error.
#[inline(always)]
pub(super) fn representable(amount: f64, a: f64, b: f64) -> f64 {
    // Branch-free, so that the loop over the interfaces vectorises: the exponent field of
    // max(a, b) (which is ≥ 0, so its bits are the field and the mantissa), as raw bits.
    const FIELD: u64 = 0x7ff << 52;
    let larger = a.max(b);
    let field = larger.to_bits() & FIELD;
    // ulp = 2^(e - 52) has field e - 52; 1/ulp has field 2098 - e, in [52, 2045] where it
    // is used (normal), so the product is the quotient amount / ulp bit for bit.
    let ulp = f64::from_bits(field.wrapping_sub(52 << 52));
    let inverse = f64::from_bits((2098u64 << 52).wrapping_sub(field));
    let truncated = truncate(amount * inverse) * ulp;
    // Cell values below 2^-970 (field ≤ 52): nothing to protect.
    if larger < TINY_CELL {
        amount
    } else {
        truncated
    }
}

/// 2^-970, the smallest value with exponent field 53: [`representable`] leaves transfers
/// between smaller cell values alone.
const TINY_CELL: f64 = f64::from_bits(53 << 52);

/// `x.trunc()` without the library call that the baseline x86-64 target makes of it (it has
/// no rounding instruction): below 2^52, adding and subtracting 2^52 rounds |x| to the nearest
/// integer, one less where that rounded up; above 2^52 every f64 is an integer. The sign is
/// put back last (so -0.3 gives -0, as trunc does).
#[inline(always)]
fn truncate(x: f64) -> f64 {
    const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0; // 2^52
    let magnitude = x.abs();
    let nearest = (magnitude + INTEGERS_FROM) - INTEGERS_FROM;
    let down = if nearest > magnitude {
        nearest - 1.0
    } else {
        nearest
    };
    let whole = if magnitude < INTEGERS_FROM {
        down
    } else {
        magnitude
    };
    whole.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncate_is_trunc() {
        let values = [
            0.0,
            -0.0,
            0.3,
            -0.3,
            0.5,
            1.5,
            2.5,
            -2.5,
            0.999_999_999_999_999_9,
            1.0,
            7.0,
            123_456.789,
            -98_765.432_1,
            4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            -4_503_599_627_370_497.0,
            1e300,
            -1e-300,
            f64::MIN_POSITIVE,
            5e-324,
        ];
        for x in values {
            assert_eq!(truncate(x).to_bits(), x.trunc().to_bits(), "{x:e}");
        }
        let mut x = 1.0e-6f64;
        while x < 1e17 {
            for v in [x, -x, x * 1.37, -x * 2.91] {
                assert_eq!(truncate(v).to_bits(), v.trunc().to_bits(), "{v:e}");
            }
            x *= 1.618;
        }
    }

    #[test]
    fn representable_is_a_whole_number_of_ulps() {
        // The reference: the division by the ulp of the larger cell value.
        let reference = |amount: f64, a: f64, b: f64| {
            let exponent = (a.max(b).to_bits() >> 52) & 0x7ff;
            if exponent <= 52 {
                return amount;
            }
            let ulp = f64::from_bits((exponent - 52) << 52);
            (amount / ulp).trunc() * ulp
        };
        let cells = [
            0.0,
            1e-300,
            1e-200,
            3e-17,
            0.25,
            0.3,
            0.5,
            0.999_999_999_999_999_9,
            1.0,
        ];
        let amounts = [0.0, -0.0, 1e-310, 1e-20, -3.3e-17, 1e-3, -0.125, 0.7];
        for &a in &cells {
            for &b in &cells {
                for &m in &amounts {
                    let got = representable(m, a, b);
                    assert_eq!(
                        got.to_bits(),
                        reference(m, a, b).to_bits(),
                        "{m:e} {a:e} {b:e}"
                    );
                }
            }
        }
    }
}
