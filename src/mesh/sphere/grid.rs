//! A base face's points at `n` steps per edge, made as splitting it level by level
//! would make them (the wedge numbers them, `sphere/wedge.rs`).

use glam::DVec3;

/// Fills a face's grid coarse to fine: each new point is the normalised sum of the two
/// ends of the coarser edge it halves, exactly as a level-by-level split makes it (so a
/// base edge shared by two faces gets the same points from both). Point `(i, j)` sits
/// at `a + i·(b − a)/n + j·(c − a)/n` before projection, for `i + j ≤ n`.
pub(super) fn fill(points: &mut [DVec3], n: usize, [a, b, c]: [DVec3; 3]) {
    let row = n + 1;
    (points[0], points[n * row], points[n]) = (a, b, c);
    let mut h = n / 2;
    while h >= 1 {
        for i in (0..=n).step_by(h) {
            fill_row(points, n, i, h);
        }
        h /= 2;
    }
}

/// The new points of row `i` at step `h` (see [`fill`]). On a row that is an odd
/// multiple of `h`, even steps halve the vertical edge from row `i − h` to `i + h` and
/// odd ones the diagonal; on the other rows odd steps halve the row's own edge. Row `i`
/// has `n − i + 1` points; `n − i` is then an odd multiple of `h`, so the vertical edges
/// all end inside row `i + h` (which has `h` fewer points).
fn fill_row(points: &mut [DVec3], n: usize, i: usize, h: usize) {
    let (row, len) = (n + 1, n - i + 1);
    let mid = |e0: DVec3, e1: DVec3| (e0 + e1).normalize();
    if (i / h).is_multiple_of(2) {
        let cur = &mut points[i * row..i * row + len];
        let mut j = h;
        while j < len {
            cur[j] = mid(cur[j - h], cur[j + h]);
            j += 2 * h;
        }
        return;
    }
    let (head, tail) = points.split_at_mut(i * row);
    let (cur, rest) = tail.split_at_mut(row);
    let prev = &head[(i - h) * row..(i - h) * row + len + h];
    let next = &rest[(h - 1) * row..(h - 1) * row + len - h];
    // `while` rather than `step_by`, which costs more than the sums here.
    let mut j = 0;
    while j < next.len() {
        cur[j] = mid(prev[j], next[j]);
        j += 2 * h;
    }
    j = h;
    while j < len {
        cur[j] = mid(next[j - h], prev[j + h]);
        j += 2 * h;
    }
}
