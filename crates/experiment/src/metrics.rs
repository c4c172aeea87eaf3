//! Summaries of a curve against distance: the contiguous range around focus where a criterion holds.

/// The index of the row whose distance is nearest `focus_in`.
pub fn nearest<T>(rows: &[T], focus_in: f64, distance_in: impl Fn(&T) -> f64) -> Option<usize> {
    rows.iter()
        .enumerate()
        .min_by(|a, b| {
            (distance_in(a.1) - focus_in)
                .abs()
                .total_cmp(&(distance_in(b.1) - focus_in).abs())
        })
        .map(|(i, _)| i)
}

/// The contiguous run of rows around the one nearest `focus_in` that pass `ok`: its end distances and length
/// (none, 0 if the row nearest focus fails).
pub fn contiguous_range<T>(
    rows: &[T],
    focus_in: f64,
    distance_in: impl Fn(&T) -> f64,
    ok: impl Fn(&T) -> bool,
) -> (Option<(f64, f64)>, f64) {
    let Some(start) = nearest(rows, focus_in, &distance_in) else {
        return (None, 0.0);
    };
    if !ok(&rows[start]) {
        return (None, 0.0);
    }
    let (mut lo, mut hi) = (start, start);
    while lo > 0 && ok(&rows[lo - 1]) {
        lo -= 1;
    }
    while hi + 1 < rows.len() && ok(&rows[hi + 1]) {
        hi += 1;
    }
    let range = (distance_in(&rows[lo]), distance_in(&rows[hi]));
    (Some(range), range.1 - range.0)
}
