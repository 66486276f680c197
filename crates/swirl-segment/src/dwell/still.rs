//! Still runs and end holds: the tests behind the dwell trimming and the
//! end arrival.
use crate::geometry::{mean_rows, row_dist2};

/// The last index of the run of states that stays near `z[from]`, walking
/// from `from` in direction `step` (±1): states within `r` of the run's
/// centre (first `z[from]`, then the mean of the run, twice), a single state
/// outside the ball tolerated.
pub(crate) fn still_run(z: &[f64], q: usize, from: usize, forward: bool, r: f64) -> usize {
    let t = z.len() / q;
    let row = |u: usize| &z[u * q..(u + 1) * q];
    let dist2 = |u: usize, c: &[f64]| row_dist2(z, q, u, c);
    let next = |u: usize| -> Option<usize> {
        if forward {
            (u + 1 < t).then_some(u + 1)
        } else {
            u.checked_sub(1)
        }
    };
    let mut c = row(from).to_vec();
    let mut end = from;
    for _ in 0..3 {
        end = from;
        let mut u = from;
        while let Some(v) = next(u) {
            if dist2(v, &c) <= r * r {
                end = v;
                u = v;
            } else if let Some(w) = next(v)
                && dist2(w, &c) <= r * r
            {
                end = w;
                u = w;
            } else {
                break;
            }
        }
        let (lo, hi) = if forward { (from, end) } else { (end, from) };
        let n = (hi - lo + 1) as f64;
        c.iter_mut().for_each(|v| *v = 0.0);
        for u in lo..=hi {
            for (a, b) in c.iter_mut().zip(row(u)) {
                *a += b / n;
            }
        }
    }
    end
}

/// How still the states `lo..=hi` hold: the distance between the mean of
/// their first third and the mean of their last third in units of their
/// deviation `√Σσ_j²` around their mean (a steady drift over the run gives
/// `(2/3)√12 ≈ 2.3`, pure noise about 1), and that deviation. `None` when
/// the states do not vary at all.
pub(crate) fn still_stats(z: &[f64], q: usize, lo: usize, hi: usize) -> Option<(f64, f64)> {
    let n = hi - lo + 1;
    if n < 3 {
        return None;
    }
    let m = (n / 3).max(1);
    let mut var = 0.0;
    let mut drift = 0.0;
    for j in 0..q {
        let col = |u: usize| z[u * q + j];
        let mean = (lo..=hi).map(col).sum::<f64>() / n as f64;
        var += (lo..=hi).map(|u| (col(u) - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let a = (lo..lo + m).map(col).sum::<f64>() / m as f64;
        let b = (hi + 1 - m..=hi).map(col).sum::<f64>() / m as f64;
        drift += (b - a).powi(2);
    }
    let sd = var.sqrt();
    (sd > 0.0).then(|| (drift.sqrt() / sd, sd))
}

/// [`still_stats`] of the `n` states at the start (`at_end == false`) or
/// the end of a row-major `T × q` series, when it has room for both.
pub(crate) fn end_stats(
    z: &[f64],
    q: usize,
    n: usize,
    min_len: usize,
    at_end: bool,
) -> Option<(f64, f64)> {
    let t = z.len() / q;
    if t < min_len + 2 * n {
        return None;
    }
    if at_end {
        still_stats(z, q, t - n, t - 1)
    } else {
        still_stats(z, q, 0, n - 1)
    }
}

/// How the end arrival is found ([`end_arrival`]): the arrival radius and
/// the number of last states whose centre it is taken around.
pub(crate) type EndArrival = (f64, usize);

/// The steps `[a, b]` of a demonstration between its dwell at the start and
/// its dwell at the end, keeping at least `min_len` steps. `start` and `end`
/// are the deviations of the held states when that end dwells; the dwell
/// then extends over every state within `radius` deviations of the run's
/// centre ([`still_run`]).
pub(crate) fn dwell_bounds(
    z: &[f64],
    q: usize,
    min_len: usize,
    radius: f64,
    start: Option<f64>,
    end: Option<f64>,
    arrival: Option<EndArrival>,
) -> (usize, usize) {
    let t = z.len() / q;
    let b = end.map_or(t - 1, |sd| match arrival {
        Some((r, n)) => end_arrival(z, q, radius * sd, r, n),
        None => still_run(z, q, t - 1, false, radius * sd),
    });
    let a = start.map_or(0, |sd| still_run(z, q, 0, true, radius * sd));
    if b + 1 >= a + min_len {
        (a, b)
    } else if b + 1 >= min_len {
        (0, b)
    } else {
        (0, t - 1)
    }
}

/// Whether a dwell of radius `own` is small enough: at most `bound`, or,
/// with a factor `each`, the median radius `median` of all demonstrations'
/// dwells at most `bound` and `own` at most `each × bound`.
pub(crate) fn within_spread(own: f64, median: f64, bound: f64, each: Option<f64>) -> bool {
    match each {
        Some(f) => median <= bound && own <= f * bound,
        None => own <= bound,
    }
}

/// The arrival radius `r`, widened to `f` hold deviations when the
/// demonstrations hold with a deviation `sd` and a factor `f` is given: a
/// noisy hold is reached when the state comes within its own spread.
pub(crate) fn arrival_within(r: f64, sd: Option<f64>, f: Option<f64>) -> f64 {
    match (sd, f) {
        (Some(sd), Some(f)) if sd.is_finite() => r.max(f * sd),
        _ => r,
    }
}

/// The arrival at the dwell at the end of a row-major `T × q` series: walking
/// back over the still run (radius the larger of `still` and `r`), then
/// forward to the first state within `r` of the centre of the last `n`
/// states. A sub-goal is reached within `r` of where the demonstration holds,
/// however small or large the noise of the hold.
pub(crate) fn end_arrival(z: &[f64], q: usize, still: f64, r: f64, n: usize) -> usize {
    let t = z.len() / q;
    let w = still_run(z, q, t - 1, false, still.max(r));
    let n = n.clamp(1, t);
    let c = mean_rows(z, q, t - n..t);
    let within = |u: usize| row_dist2(z, q, u, &c) <= r * r;
    (w..t).find(|&u| within(u)).unwrap_or(w)
}
