//! The sharpest turn near a time ([`SegmentParams::corner_time`]).
use crate::geometry::row_dist2;

/// The step near `t` where a row-major `T × q` series turns most
/// (`corner_time`): among the steps `u` within `m` of `t`, from `lo` on and
/// with `k` steps on both sides, the one whose net displacements over the
/// `k` steps before and after have the smallest cosine, when that cosine
/// is at most `c` (ties: the step nearest `t`, the earlier first);
/// otherwise `t`. A step with no motion on either side has no angle.
/// With `steady = Some(ρ)` (`corner_steady`) a step is a candidate only
/// when both displacements are at least `ρ` times the largest net
/// displacement over `k` steps that ends within the
/// [`CORNER_STEADY_SPAN`] steps before it: the demonstration passes it at
/// speed, where a slow stretch's displacements are short and turn at
/// random; with `at_speed` (`corner_at_speed`) `t` itself must pass that
/// test too, or it stays (a switch at rest or at a slowdown is no corner).
pub(crate) fn corner_near(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    (k, m, c): (usize, usize, f64),
    steady: Option<f64>,
    at_speed: bool,
) -> usize {
    let len = z.len() / q.max(1);
    if q == 0 || k == 0 || len < 2 * k + 1 {
        return t;
    }
    let first = t.saturating_sub(m).max(lo).max(k);
    let last = (t + m).min(len - 1 - k);
    let disp = |a: usize, b: usize| row_dist2(z, q, b, &z[a * q..(a + 1) * q]).sqrt();
    // Both net displacements at `u` at least `ρ` times the largest over
    // `k` steps ending within the span before it (`k ≤ u ≤ len − 1 − k`).
    let steady_at = |u: usize, rho: f64| -> bool {
        let top = (u.saturating_sub(CORNER_STEADY_SPAN).max(k)..=u)
            .map(|v| disp(v - k, v))
            .fold(0.0, f64::max);
        disp(u - k, u).min(disp(u, u + k)) >= rho * top
    };
    if let (true, Some(rho)) = (at_speed, steady)
        && (t < k || t + k > len - 1 || !steady_at(t, rho))
    {
        return t;
    }
    let cosine = |u: usize| -> Option<f64> {
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for j in 0..q {
            let a = z[u * q + j] - z[(u - k) * q + j];
            let b = z[(u + k) * q + j] - z[u * q + j];
            ab += a * b;
            aa += a * a;
            bb += b * b;
        }
        if let Some(rho) = steady
            && !steady_at(u, rho)
        {
            return None;
        }
        (aa > 0.0 && bb > 0.0).then(|| ab / (aa * bb).sqrt())
    };
    let mut best: Option<(f64, usize)> = None;
    for u in first..=last {
        let Some(v) = cosine(u) else { continue };
        let better = match best {
            None => true,
            Some((bv, bu)) => v < bv || (v == bv && u.abs_diff(t) < bu.abs_diff(t)),
        };
        if better {
            best = Some((v, u));
        }
    }
    match best {
        Some((v, u)) if v <= c => u,
        _ => t,
    }
}

/// How many steps before a corner's candidate step `corner_steady` looks
/// back for the demonstration's largest displacement over `k` steps.
pub(crate) const CORNER_STEADY_SPAN: usize = 30;
