//! The geometry of a path at one step: distances, means of rows, whether
//! it turns, bends back or slows down there. Shared by the merge, the
//! region filters and the timing tests.

/// Squared Euclidean distance of row `u` of a row-major `T × q` series to `c`.
pub(crate) fn row_dist2(z: &[f64], q: usize, u: usize, c: &[f64]) -> f64 {
    z[u * q..(u + 1) * q]
        .iter()
        .zip(c)
        .map(|(a, b)| (a - b).powi(2))
        .sum()
}

/// Mean of the rows `range` of a row-major `T × q` series (each row divided
/// by their number, then summed).
pub(crate) fn mean_rows(z: &[f64], q: usize, range: std::ops::Range<usize>) -> Vec<f64> {
    let n = range.len() as f64;
    let mut c = vec![0.0; q];
    for u in range {
        for (a, b) in c.iter_mut().zip(&z[u * q..(u + 1) * q]) {
            *a += b / n;
        }
    }
    c
}

/// Steps before a region's time over which its largest step is taken
/// (`arrival_slowdown_1d`).
pub(crate) const ARRIVAL_PEAK_STEPS: usize = 30;

/// The smallest step within `near` steps of `t` of a row-major `T × q`
/// series (Euclidean length) as a share of the largest step over the
/// `ARRIVAL_PEAK_STEPS` steps before (`None` at the first step or when the
/// demonstration did not move).
pub(crate) fn step_share(z: &[f64], q: usize, t: usize, near: usize) -> Option<f64> {
    let len = z.len().checked_div(q).unwrap_or(0);
    if t == 0 || t >= len {
        return None;
    }
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let peak = (t.saturating_sub(ARRIVAL_PEAK_STEPS).max(1)..=t)
        .map(step)
        .fold(0.0, f64::max);
    let near = (t.saturating_sub(near).max(1)..=(t + near).min(len - 1))
        .map(step)
        .fold(f64::INFINITY, f64::min);
    (peak > 0.0).then(|| near / peak)
}

/// Whether a row-major `T × q` series passes step `t` without turning or
/// slowing down (`merge_smooth_pass`): the cosine between its net
/// displacements over the `m` steps before and after `t` is at least `c`,
/// and the smallest step within one step of `t` is at least `s` of the
/// largest over the [`ARRIVAL_PEAK_STEPS`] steps before (`step_share`).
/// `false` when `t` is within `m` steps of an end.
pub(crate) fn passes_smoothly(z: &[f64], q: usize, t: usize, m: usize, (c, s): (f64, f64)) -> bool {
    let Some((turn, share)) = turn_and_share(z, q, t, m) else {
        return false;
    };
    turn >= c && share >= s
}

/// At step `t` of a row-major `T × q` series: the cosine between the net
/// displacements over the `m` steps before and after `t` (0 when one is
/// zero), and the step share within one step of `t` (`step_share`, 0 when
/// undefined). `None` within `m` steps of an end.
pub(crate) fn turn_and_share(z: &[f64], q: usize, t: usize, m: usize) -> Option<(f64, f64)> {
    let len = z.len().checked_div(q).unwrap_or(0);
    if t <= m || t + m >= len {
        return None;
    }
    let turn = move_cosine(z, q, t - 1 - m, t, t + m).unwrap_or(0.0);
    Some((turn, step_share(z, q, t, 1).unwrap_or(0.0)))
}

/// The cosine between the net displacement from step `from` to `t − 1` and
/// the one from `t` to `to` of a row-major `T × q` series; `None` when
/// either is zero.
pub(crate) fn move_cosine(z: &[f64], q: usize, from: usize, t: usize, to: usize) -> Option<f64> {
    let (mut dot, mut nb, mut na) = (0.0, 0.0, 0.0);
    for j in 0..q {
        let before = z[(t - 1) * q + j] - z[from * q + j];
        let after = z[to * q + j] - z[t * q + j];
        dot += before * after;
        nb += before * before;
        na += after * after;
    }
    (nb > 0.0 && na > 0.0).then(|| dot / (nb * na).sqrt())
}
