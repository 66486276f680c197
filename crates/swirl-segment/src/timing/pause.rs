//! Pauses at intermediate sub-goals: the arrival of a pause
//! (`pause_min_steps`) and a pause before a start from rest
//! (`pause_after_ramp`).
use super::ramp::ramp_start;
use crate::geometry::{mean_rows, row_dist2};

/// The radius of the ball a pause stays in, as a share of the arrival
/// radius: an approach crosses it in a few steps.
pub(crate) const PAUSE_BALL_SHARE: f64 = 0.5;

/// The arrival at a pause that ends at step `t` of a row-major `T × q`
/// series: when at least `min_run` states up to `t` stay within `r / 2` of
/// the state at `t` (one state outside tolerated), the first step from `lo`
/// on within `r` of their centre (at most `t`); otherwise `t`. An approach passes
/// through a ball of radius `r / 2` in a few steps; a demonstration that
/// holds at a sub-goal stays in it.
pub(crate) fn pause_arrival(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    r: f64,
    min_run: usize,
) -> usize {
    if q == 0 || z.len() < (t + 1) * q || lo > t {
        return t;
    }
    // The states before `t` within `r / 2` of its state (one outside
    // tolerated), the centre fixed at `z_t`.
    let frac = PAUSE_BALL_SHARE;
    let near = |u: usize, c: &[f64], rr: f64| row_dist2(z, q, u, c) <= rr * rr;
    let w = t + 1 - still_run_len(z, q, t, lo, frac * r);
    if t + 1 - w < min_run {
        return t;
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
