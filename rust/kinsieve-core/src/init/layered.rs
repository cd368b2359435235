//! The layered starts: pure small particles above pure large ones, or below them.

use crate::bitmatrix::BitMatrix;

/// Pure small particles in the top `small_rows_on_top` rows, pure large below.
///
/// # Panics
/// When `small_rows_on_top > height`.
pub fn layered(height: usize, columns: usize, small_rows_on_top: usize) -> BitMatrix {
    assert!(
        small_rows_on_top <= height,
        "{small_rows_on_top} small rows do not fit in a height of {height}"
    );
    let mut m = BitMatrix::new(height, columns);
    (height - small_rows_on_top..height).for_each(|row| m.fill_row(row));
    m
}

/// The mirror of [`layered`]: pure small in the bottom `small_rows_at_bottom` rows, pure large
/// on top (the fully segregated end state).
///
/// # Panics
/// When `small_rows_at_bottom > height`.
pub fn layered_small_bottom(
    height: usize,
    columns: usize,
    small_rows_at_bottom: usize,
) -> BitMatrix {
    assert!(
        small_rows_at_bottom <= height,
        "{small_rows_at_bottom} small rows do not fit in a height of {height}"
    );
    let mut m = BitMatrix::new(height, columns);
    (0..small_rows_at_bottom).for_each(|row| m.fill_row(row));
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layered_starts_put_small_where_asked() {
        let top = layered(5, 70, 2);
        let bottom = layered_small_bottom(5, 70, 2);
        let rows = |m: &BitMatrix| (0..5).map(|r| m.row_count(r)).collect::<Vec<_>>();
        assert_eq!(rows(&top), vec![0, 0, 0, 70, 70]);
        assert_eq!(rows(&bottom), vec![70, 70, 0, 0, 0]);
        assert_eq!(layered(3, 4, 0).count_ones(), 0);
        assert_eq!(layered(3, 4, 3).count_ones(), 12);
    }

    #[test]
    #[should_panic(expected = "do not fit")]
    fn layered_refuses_more_small_rows_than_the_height() {
        layered(3, 4, 4);
    }
}
