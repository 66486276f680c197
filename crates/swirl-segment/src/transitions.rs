//! Stage 7, transitions: wherever a demonstration's window label changes,
//! full stops inside a run ([`SegmentParams::stop_transitions`]), and each
//! demonstration's last step ([`SegmentParams::end_transitions`]).
use serde_json::json;

use crate::geometry::{move_cosine, row_dist2, turn_and_share};
use crate::noise::on_lattice;
use crate::pipeline::Context;

/// A transition: a demonstration and a step of its kept (trimmed) series.
pub(crate) struct Transition {
    pub(crate) demo: usize,
    pub(crate) t: usize,
}

/// Steps a full stop keeps from either end of its run ([`full_stop`]).
pub(crate) const STOP_MARGIN: usize = 5;

/// A full stop between two motions inside the run of steps `a..=b` of a
/// row-major `T × q` series (`stop_transitions`): the step `u`, at least
/// [`STOP_MARGIN`] steps from both ends, where the mean of the three step
/// lengths around it is smallest (the first such), when that mean is at
/// most `rho` times the largest step of the run before `u` and at most
/// `rho` times the largest after it, and, with `turn = Some((c, m))`, when
/// the cosine between the net displacements over the `m` steps before and
/// after `u` (at least [`STOP_MARGIN`], cut at the run's ends) is at most
/// `c`; otherwise `None`.
pub(crate) fn full_stop(
    z: &[f64],
    q: usize,
    a: usize,
    b: usize,
    rho: f64,
    turn: Option<(f64, usize)>,
) -> Option<usize> {
    let len = z.len().checked_div(q)?;
    let b = b.min(len.checked_sub(1)?);
    let lo = (a + STOP_MARGIN).max(2);
    let hi = b.checked_sub(STOP_MARGIN)?.min(len.checked_sub(2)?);
    if lo > hi {
        return None;
    }
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let mean3 = |u: usize| (step(u - 1) + step(u) + step(u + 1)) / 3.0;
    let u = (lo..=hi).min_by(|&x, &y| mean3(x).total_cmp(&mean3(y)))?;
    let before = (a.max(1)..=u).map(step).fold(0.0, f64::max);
    let after = (u + 1..=b).map(step).fold(0.0, f64::max);
    let m = mean3(u);
    let turns = turn.is_none_or(|(c, span)| {
        if span <= STOP_MARGIN {
            return turn_and_share(z, q, u, STOP_MARGIN).is_some_and(|(cos, _)| cos <= c);
        }
        // Over up to `span` steps each side, cut at the run's ends.
        let from = (u - 1).saturating_sub(span).max(a);
        move_cosine(z, q, from, u, (u + span).min(b)).is_some_and(|cos| cos <= c)
    });
    (m <= rho * before && m <= rho * after && turns).then_some(u)
}

/// The standardized kept-column state of a transition (`[0]` without kept
/// columns): what the transition clustering clusters.
pub(crate) fn state(z: &[Vec<f64>], q: usize, x: &Transition) -> Vec<f64> {
    if q == 0 {
        vec![0.0]
    } else {
        z[x.demo][x.t * q..(x.t + 1) * q].to_vec()
    }
}

/// Stage 7: the transitions of every demonstration (diagnostics keys
/// `stop_transitions`, `transitions_detected`).
pub(crate) fn detect(cx: &mut Context<'_>, labels: &[Vec<usize>]) -> Vec<Transition> {
    let (prm, q, lattice, n_demos) = (cx.prm, cx.q, cx.lattice, cx.n_demos);
    let denoised = cx.denoised();
    let (left, lens) = (cx.left, &cx.lens);
    let demos = &swirl_core::as_dyn(&cx.demos);
    let (cols, zf) = (&cx.cols, cx.zf());
    let mut diag = serde_json::Map::new();
    // Transitions.
    let mut trans: Vec<Transition> = Vec::new();
    let mut stops_added = 0usize;
    // Not at high noise when `stop_transitions_quiet` says so.
    let quiet = !(prm.stop_transitions_quiet && denoised);
    let stop_rho = prm.stop_transitions.filter(|_| {
        q > 0
            && !lattice
            && !(prm.denoise_ratio.is_none() && on_lattice(demos, &cols.kept))
            && quiet
    });
    for (i, l) in labels.iter().enumerate() {
        let len = lens[i];
        let mut ts: Vec<usize> = Vec::new();
        for k in 1..l.len().saturating_sub(1) {
            if l[k] != l[k + 1] {
                let t = k + left;
                if t + 1 < len {
                    ts.push(t);
                }
            }
        }
        // A full stop between two motions inside a run
        // (`stop_transitions`).
        if let Some(rho) = stop_rho {
            let mut bounds = vec![left];
            bounds.extend(ts.iter().copied());
            bounds.push(len - 1);
            let stops: Vec<usize> = bounds
                .windows(2)
                .filter_map(|w| {
                    full_stop(
                        &zf[i],
                        q,
                        w[0],
                        w[1],
                        rho,
                        prm.stop_transitions_turn
                            .map(|c| (c, prm.stop_transitions_turn_steps)),
                    )
                })
                .collect();
            stops_added += stops.len();
            ts.extend(stops);
            ts.sort_unstable();
        }
        trans.extend(ts.into_iter().map(|t| Transition { demo: i, t }));
        if prm.end_transitions {
            trans.push(Transition {
                demo: i,
                t: len - 1,
            });
        }
    }
    if prm.stop_transitions.is_some() {
        diag.insert("stop_transitions".into(), json!(stops_added));
    }
    diag.insert(
        "transitions_detected".into(),
        json!(
            (0..n_demos)
                .map(|i| trans.iter().filter(|x| x.demo == i).count())
                .collect::<Vec<_>>()
        ),
    );
    cx.diag.append(&mut diag);
    trans
}
