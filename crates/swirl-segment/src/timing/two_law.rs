//! The time between two laws ([`SegmentParams::two_law_time`]).
use crate::geometry::row_dist2;
use crate::laws::affine_fit;

/// Steps after a time over which a demonstration that stays within
/// `arrival_radius` of its state held there (`two_law_still`).
pub(crate) const TWO_LAW_HELD_STEPS: usize = 3;

/// The last step `u` of a row-major `T × q` series such that every state
/// up to `u` is within `r` of the first (`two_law_still`): where the
/// demonstration leaves its start.
pub(crate) fn held_from_start(z: &[f64], q: usize, r: f64) -> usize {
    let len = z.len() / q.max(1);
    let z0 = &z[..q];
    (1..len)
        .find(|&u| row_dist2(z, q, u, z0) > r * r)
        .map_or(len.saturating_sub(1), |u| u - 1)
}

/// Whether the `n` states after `t` all stay within `r` of the state at
/// `t` (false when the series ends before).
pub(crate) fn held_after(z: &[f64], q: usize, t: usize, r: f64, n: usize) -> bool {
    let len = z.len() / q.max(1);
    t + n < len && (t + 1..=t + n).all(|u| row_dist2(z, q, u, &z[t * q..(t + 1) * q]) <= r * r)
}

/// The summed squared residuals of one affine law
/// `z_e − z_{e−1} = A z_{e−1} + b` fitted to the steps `e` in
/// `a + 1 ..= b` of a row-major `T × q` series (ridge 1e-6, the merge's).
/// The regressors are the rows `a .. b` of `z` itself; `y` is scratch for
/// the steps, reused across calls.
pub(crate) fn piece_sse(z: &[f64], q: usize, a: usize, b: usize, y: &mut Vec<f64>) -> f64 {
    y.clear();
    y.extend((a * q..b * q).map(|k| z[k + q] - z[k]));
    affine_fit(&z[a * q..b * q], y, q, q, 1e-6).1
}

/// The time between two laws (`two_law_time`): among the steps `u` within
/// `m` of `t`, strictly between `lo` and `hi` with at least `2 (q + 1)`
/// steps on each side, the one where an affine law fitted to the steps
/// `lo + 1 ..= u` and another fitted to `u + 1 ..= hi` leave the smallest
/// summed squared residuals (ties: the nearest to `t`, then the earlier);
/// `t` itself when no step qualifies.
/// With `own` (`two_law_guard`), `t` stays unless it is itself a
/// candidate.
pub(crate) fn two_law_split_within(
    z: &[f64],
    q: usize,
    (lo, hi): (usize, usize),
    t: usize,
    m: usize,
    own: bool,
    margin: Option<f64>,
) -> usize {
    let len = z.len() / q.max(1);
    let hi = hi.min(len.saturating_sub(1));
    let need = 2 * (q + 1);
    let has_room = |u: usize| u >= lo + need && u + need <= hi;
    if hi < lo + 2 * need || (own && !has_room(t)) {
        return t;
    }
    // The two pieces' summed squared residuals split at `u`, and the
    // number of steps they span.
    let mut y = Vec::with_capacity((hi - lo) * q);
    let mut split_sse = |u: usize| {
        let (a, b) = (lo, hi);
        let first = piece_sse(z, q, a, u, &mut y);
        (first + piece_sse(z, q, u, b, &mut y), b - a)
    };
    let (first, last) = (t.saturating_sub(m).max(lo + need), (t + m).min(hi - need));
    let mut best: Option<(usize, f64, usize)> = None;
    for u in first..=last {
        let (v, steps) = split_sse(u);
        let better = match best {
            None => true,
            Some((b, bv, _)) => v < bv || (v == bv && u.abs_diff(t) < b.abs_diff(t)),
        };
        if better {
            best = Some((u, v, steps));
        }
    }
    let Some((u, v, steps)) = best else {
        return t;
    };
    // The move must explain at least the `p` quantile of a chi-square
    // with `q` degrees of freedom, in residual variances, more than the
    // time it replaces (`two_law_margin`); a time without room for its own
    // pieces cannot be compared and stays.
    if let Some(p) = margin
        && u != t
    {
        if !has_room(t) {
            return t;
        }
        let vt = split_sse(t).0;
        let dof = (steps * q).saturating_sub(2 * q * (q + 1)).max(1);
        let s2 = v / dof as f64;
        if vt - v < swirl_core::stats::chi2_quantile(p, q) * s2 {
            return t;
        }
    }
    u
}
