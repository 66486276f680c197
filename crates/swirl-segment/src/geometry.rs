//! The geometry of a path at one step: distances, means of rows, whether
//! it turns, bends back or slows down there. Shared by the merge, the
//! region filters and the timing tests.
use crate::laws::OPPOSITE_TURN_COSINE;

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
/// largest over the [`ARRIVAL_PEAK_STEPS`] steps before (`step_share`);
/// with `speed = Some(f)` the mean steps over the `m` steps up to `t` and
/// after it also differ by at least the factor `f`. `false` when `t` is
/// within `m` steps of an end.
pub(crate) fn passes_smoothly(
    z: &[f64],
    q: usize,
    t: usize,
    m: usize,
    (c, s): (f64, f64),
    speed: Option<f64>,
) -> bool {
    let Some((turn, share)) = turn_and_share(z, q, t, m) else {
        return false;
    };
    let changes = speed.is_none_or(|f| {
        let mean = |r: std::ops::Range<usize>| {
            let n = r.len().max(1) as f64;
            r.map(|u| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt())
                .sum::<f64>()
                / n
        };
        let (sb, sa) = (mean(t + 1 - m..t + 1), mean(t + 1..t + m + 1));
        sb.max(sa) >= f * sb.min(sa)
    });
    turn >= c && share >= s && changes
}

/// Whether the path of a row-major `T × q` series bends one way before
/// step `t` and the other way after it (`merge_reverse_bend`): with the net
/// displacements `d₁, d₂` over the two blocks of `b` steps before `t` and
/// `d₃, d₄` over the two after, both bends `d₁ ∧ d₂` and `d₃ ∧ d₄` have a
/// sine of at least `sine` and their planes a cosine below
/// `OPPOSITE_TURN_COSINE` (in the plane: opposite signs of the cross
/// products). `None` within `2b` steps of an end or with a zero block.
pub(crate) fn bend_reversal(z: &[f64], q: usize, t: usize, b: usize, sine: f64) -> Option<bool> {
    let len = z.len().checked_div(q).unwrap_or(0);
    if b == 0 || t < 2 * b || t + 2 * b >= len {
        return None;
    }
    let disp = |from: usize, to: usize| -> Vec<f64> {
        (0..q).map(|j| z[to * q + j] - z[from * q + j]).collect()
    };
    let (d1, d2) = (disp(t - 2 * b, t - b), disp(t - b, t));
    let (d3, d4) = (disp(t, t + b), disp(t + b, t + 2 * b));
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
    // The inner product of the bivectors a ∧ b and c ∧ d.
    let wedge =
        |a: &[f64], b: &[f64], c: &[f64], d: &[f64]| dot(a, c) * dot(b, d) - dot(a, d) * dot(b, c);
    let (n1, n2, n3, n4) = (dot(&d1, &d1), dot(&d2, &d2), dot(&d3, &d3), dot(&d4, &d4));
    if n1 * n2 * n3 * n4 <= 0.0 {
        return None;
    }
    let (w1, w2) = (
        wedge(&d1, &d2, &d1, &d2).max(0.0),
        wedge(&d3, &d4, &d3, &d4).max(0.0),
    );
    let (s1, s2) = ((w1 / (n1 * n2)).sqrt(), (w2 / (n3 * n4)).sqrt());
    if s1 < sine || s2 < sine || w1 * w2 <= 0.0 {
        return Some(false);
    }
    Some(wedge(&d1, &d2, &d3, &d4) / (w1 * w2).sqrt() < OPPOSITE_TURN_COSINE)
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
