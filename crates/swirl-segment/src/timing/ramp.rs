//! A start from rest just before a time: the ramp walk of
//! `pause_after_ramp`.
use crate::geometry::{ARRIVAL_PEAK_STEPS, row_dist2};

/// Steps walked back by [`ramp_start`] at most.
pub(crate) const RAMP_LOOKBACK: usize = 15;

/// The state a demonstration started from rest before step `t` of a
/// row-major `T × q` series: walking back from `t` while
/// the smoothed step (the mean of the two steps ending at a state) keeps
/// shortening, at most [`RAMP_LOOKBACK`] steps and not before `lo`, to the
/// slowest `u`; when that is at least `n` steps back and the smoothed step
/// at `t` is at least `f` times the one at `u`, the state before the
/// slower of the two steps at `u`; otherwise `t`. With `stop = Some(ρ)` the
/// smoothed step at `u` must also be at most `ρ` of the largest step over
/// the [`ARRIVAL_PEAK_STEPS`] steps before `u`; with `climb = Some(γ)` the
/// smoothed step at `t` at least `γ` of that largest step.
pub(crate) fn ramp_start(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    (f, n, stop, climb): (f64, usize, Option<f64>, Option<f64>),
) -> usize {
    let len = z.len().checked_div(q).unwrap_or(0);
    if t < 3 || t >= len {
        return t;
    }
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let smooth = |u: usize| 0.5 * (step(u) + step(u - 1));
    // The slowest state reached going back; `u − 2 ≥ lo` keeps the result
    // at or after `lo`.
    let floor = (lo + 2).max(2);
    let mut u = t;
    while u > floor && t - u < RAMP_LOOKBACK && smooth(u - 1) < smooth(u) {
        u -= 1;
    }
    let peak = (u.saturating_sub(ARRIVAL_PEAK_STEPS).max(1)..=u)
        .map(step)
        .fold(0.0, f64::max);
    let stopped = stop.is_none_or(|rho| smooth(u) <= rho * peak);
    let climbs = climb.is_none_or(|g| smooth(t) >= g * peak);
    if t - u >= n && smooth(t) >= f * smooth(u) && stopped && climbs {
        if step(u - 1) < step(u) { u - 2 } else { u - 1 }
    } else {
        t
    }
}
