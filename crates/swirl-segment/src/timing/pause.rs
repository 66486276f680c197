//! Pauses at intermediate sub-goals: the arrival of a pause
//! ([`SegmentParams::pause_min_steps`]), a pause before a start from rest
//! ([`SegmentParams::pause_after_ramp`]) and pauses that stand out of their
//! region's other runs ([`SegmentParams::pause_excess`]).
use super::ramp::ramp_start;
use crate::dwell::still_stats;
use crate::geometry::{mean_rows, row_dist2};

/// The radius of the ball a pause stays in, as a share of the arrival
/// radius: an approach crosses it in a few steps.
pub(crate) const PAUSE_BALL_SHARE: f64 = 0.5;

/// The largest net displacement of a pause's run, as a share of its path,
/// when its ball is widened (`pause_noise`).
pub(crate) const PAUSE_WINDING: f64 = 0.3;

/// The arrival at a pause that ends at step `t` of a row-major `T × q`
/// series: when at least `min_run` states up to `t` stay within `r / 2` of
/// the state at `t` (one state outside tolerated), the first step from `lo`
/// on within `r` of their centre (at most `t`); otherwise `t`. An approach passes
/// through a ball of radius `r / 2` in a few steps; a demonstration that
/// holds at a sub-goal stays in it. With `noise = Some(f)` both radii widen
/// to `f` median steps of the run before `t` when larger, and a winding run
/// is then required (`pause_noise`); with `smooth` > 1 the ball test sees
/// the mean of the `smooth` states up to each state (`pause_smooth`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn pause_arrival(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    r: f64,
    min_run: usize,
    noise: Option<f64>,
    smooth: usize,
) -> usize {
    if q == 0 || z.len() < (t + 1) * q || lo > t {
        return t;
    }
    // At high noise the radii widen to `f` median steps of the run.
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let first = t.saturating_sub(min_run.max(2) - 1).max(lo).max(1);
    let widened = noise.and_then(|f| {
        let mut s: Vec<f64> = (first..=t).map(step).collect();
        s.sort_by(|a, b| a.total_cmp(b));
        let m = *s.get((s.len().max(1) - 1) / 2)?;
        (f * m > PAUSE_BALL_SHARE * r).then(|| f * m / PAUSE_BALL_SHARE)
    });
    let r = widened.unwrap_or(r);
    // The states before `t` within `r / 2` of its state (one outside
    // tolerated), the centre fixed at `z_t`.
    let zt = &z[t * q..(t + 1) * q];
    let frac = PAUSE_BALL_SHARE;
    let near = |u: usize, c: &[f64], rr: f64| row_dist2(z, q, u, c) <= rr * rr;
    // With `smooth` > 1 the ball test sees each state as the mean of the
    // `smooth` states up to it (from `lo` on): the noise shrinks, a drift
    // does not.
    let zs: std::borrow::Cow<'_, [f64]> = if smooth > 1 {
        (0..=t)
            .flat_map(|u| {
                let a = (u + 1).saturating_sub(smooth).max(lo.min(u));
                mean_rows(z, q, a..u + 1)
            })
            .collect::<Vec<f64>>()
            .into()
    } else {
        z.into()
    };
    let w = t + 1 - still_run_len(&zs, q, t, lo, frac * r);
    if t + 1 - w < min_run {
        return t;
    }
    // A widened ball also requires a winding run: a slow approach moves
    // one way, a pause's states scatter.
    if widened.is_some() {
        let path: f64 = (w + 1..=t).map(step).sum();
        if row_dist2(z, q, w, zt).sqrt() > PAUSE_WINDING * path {
            return t;
        }
    }
    let c = mean_rows(z, q, w..t + 1);
    let within = |u: usize| near(u, &c, r);
    // Walk back over the states near the centre, then forward to the first
    // of them within `r`.
    let mut u = w;
    while u > lo && within(u - 1) {
        u -= 1;
    }
    (u..=t).find(|&v| within(v)).unwrap_or(t)
}

/// The length of the still run that ends at step `t` of the row-major
/// `T × q` series `z`: `t` and the states before it, from `lo` on, within
/// `rr` of `z_t`, one state outside tolerated.
pub(crate) fn still_run_len(z: &[f64], q: usize, t: usize, lo: usize, rr: f64) -> usize {
    let zt = &z[t * q..(t + 1) * q];
    let near = |u: usize| row_dist2(z, q, u, zt) <= rr * rr;
    let mut w = t;
    while w > lo {
        if near(w - 1) {
            w -= 1;
        } else if w > lo + 1 && near(w - 2) {
            w -= 2;
        } else {
            break;
        }
    }
    t + 1 - w
}

/// A pause judged against the other demonstrations (`pause_excess`): at
/// every intermediate region, the demonstrations whose still run up to
/// their time is at least `excess` states longer than the lower quartile
/// run of all of them, and at least `ratio` times it, get the pause's
/// arrival ([`pause_arrival`]) as their time. `times[i]` are demonstration
/// `i`'s times (on its kept span), `z[i]` its standardized kept columns.
pub(crate) fn pause_by_excess(
    times: &mut [Vec<usize>],
    z: &[Vec<f64>],
    q: usize,
    r: f64,
    (excess, ratio): (usize, f64),
    still: Option<(usize, f64, Option<f64>)>,
) {
    let k = times.first().map_or(0, Vec::len);
    for j in 0..k.saturating_sub(1) {
        let lo = |i: usize, times: &[Vec<usize>]| {
            if j == 0 { 0 } else { times[i][j - 1] + 1 }
        };
        let runs: Vec<usize> = (0..times.len())
            .map(|i| {
                let (t, a) = (times[i][j], lo(i, times));
                if a > t || z[i].len() < (t + 1) * q {
                    0
                } else {
                    still_run_len(&z[i], q, t, a, PAUSE_BALL_SHARE * r)
                }
            })
            .collect();
        let mut sorted = runs.clone();
        sorted.sort_unstable();
        let reference = sorted[(sorted.len() - 1) / 4];
        for i in 0..times.len() {
            let n = runs[i];
            let (t, a) = (times[i][j], lo(i, times));
            // The run's last half holds still (the end dwell's test).
            let holds = |(most, trend, drift): (usize, f64, Option<f64>)| {
                let m = n.div_ceil(2).clamp(4, most.max(4)).min(n);
                still_stats(&z[i], q, t + 1 - m, t)
                    .is_some_and(|(rho, sd)| rho <= trend || drift.is_some_and(|b| rho * sd <= b))
            };
            if n >= 2
                && n >= reference + excess
                && n as f64 >= ratio * reference as f64
                && still.is_none_or(holds)
            {
                times[i][j] = pause_arrival(&z[i], q, t, a, r, n, None, 0);
            }
        }
    }
}

/// A pause before a start from rest (`pause_after_ramp`): the state `u` a
/// demonstration started from before step `t` ([`ramp_start`] on the
/// row-major `T × q` series `zs`, factor `f`, at least two steps of descent,
/// the optional stop and climb shares), and the pause test `pause` run
/// there. The pause's arrival when that test finds one (a step before
/// `u`); otherwise `t`: a start from rest without a pause before it moves
/// nothing.
pub(crate) fn pause_before_start(
    zs: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    pause: impl Fn(usize) -> usize,
    (f, stop, climb): (f64, Option<f64>, Option<f64>),
) -> usize {
    let u = ramp_start(zs, q, t, lo, (f, 2, stop, climb));
    if u >= t {
        return t;
    }
    let v = pause(u);
    if v < u { v } else { t }
}
