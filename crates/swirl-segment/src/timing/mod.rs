//! Stage 11, the times: for every demonstration, the step at which it
//! reaches each region, in region order, and the tests that move a time to
//! the arrival (`own_transitions`, `entry_kept_columns`, `pause_min_steps`,
//! `pause_after_ramp*`, `two_law_*`).
pub(crate) mod pause;
pub(crate) mod ramp;
pub(crate) mod two_law;

use swirl_core::{Demonstration, EllipsoidRegion, TransitionRegion};

use crate::error::{Result, SegmentError};
use crate::pipeline::Context;
use crate::regions::Draft;
use crate::transitions::Transition;
use pause::{pause_arrival, pause_before_start};
use two_law::{TWO_LAW_HELD_STEPS, held_after, held_from_start, two_law_split_within};

/// Each demonstration's times, in region order and non-decreasing, as steps
/// of the caller's demonstration.
pub(crate) fn times(
    cx: &Context<'_>,
    trans: &[Transition],
    drafts: &[Draft],
    regions: &[EllipsoidRegion],
) -> Result<Vec<Vec<usize>>> {
    let (prm, q, lattice, n_demos, p_all) = (cx.prm, cx.q, cx.lattice, cx.n_demos, cx.p_all);
    let denoised = cx.denoised();
    let (cols, zf, off, end_times) = (&cx.cols, cx.zf(), &cx.off, &cx.end_times);
    let demos = &swirl_core::as_dyn(&cx.demos);
    // Per-demo transition times, in region order, non-decreasing.
    let mut transitions = Vec::with_capacity(n_demos);
    // The regions an entry is tested against: the marginals on the kept
    // columns, or the regions themselves.
    let use_kept = prm.entry_kept_columns && !cols.kept.is_empty() && cols.kept.len() < p_all;
    let marginals: Vec<EllipsoidRegion> = if use_kept {
        regions
            .iter()
            .map(|r| r.marginal(&cols.kept))
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| SegmentError::Numeric(e.to_string()))?
    } else {
        Vec::new()
    };
    let entry_regions: &[EllipsoidRegion] = if use_kept { &marginals } else { regions };
    // The hold radius of `two_law_still`.
    let still = prm.arrival_radius.filter(|_| prm.two_law_still);
    for (i, d) in demos.iter().enumerate() {
        let len = d.len();
        let mut out = Vec::with_capacity(regions.len());
        let mut prev: Option<usize> = None;
        // Per time: whether the pause and ramp tests left it as it was.
        let mut untested: Vec<bool> = Vec::with_capacity(regions.len());
        // The state as the entry test sees it (a copy only for the marginals).
        let sub = |t: usize| -> std::borrow::Cow<'_, [f64]> {
            let s = d.state(t);
            if use_kept {
                std::borrow::Cow::Owned(cols.kept.iter().map(|&j| s[j]).collect())
            } else {
                std::borrow::Cow::Borrowed(s)
            }
        };
        for (dr, reg) in drafts.iter().zip(entry_regions) {
            let after = prev.map_or(0, |p| p + 1).min(len - 1);
            let own = if prm.own_transitions {
                dr.reps[i].map(|m| trans[m].t).filter(|&t| t >= after)
            } else {
                None
            };
            let t = own.unwrap_or_else(|| {
                (after..len)
                    .find(|&t| reg.contains(&sub(t)))
                    .unwrap_or_else(|| {
                        // Closest approach after the previous transition.
                        (after..len)
                            .min_by(|&a, &b| {
                                reg.distance(&sub(a)).total_cmp(&reg.distance(&sub(b)))
                            })
                            .unwrap_or(len - 1)
                    })
            });
            let t_raw = t;
            // A pause at an intermediate sub-goal: the arrival, the
            // first step near where the demonstration held.
            let t = match (prm.pause_min_steps, prm.arrival_radius) {
                (Some(m), Some(r)) if q > 0 && t + 1 < len && out.len() + 1 < drafts.len() => {
                    let pause = |at: usize| pause_arrival(&cols.z[i], q, at, after, r, m);
                    let moved = pause(t);
                    // A pause before a start from rest: the test again
                    // at the state the demonstration started from (not at
                    // high noise).
                    match prm.pause_after_ramp {
                        Some(f) if moved == t && !denoised => {
                            let (stop, climb) = prm
                                .pause_after_ramp_start
                                .map_or((None, None), |(rho, gamma)| (Some(rho), Some(gamma)));
                            pause_before_start(&zf[i], q, t, after, pause, (f, stop, climb))
                        }
                        _ => moved,
                    }
                }
                _ => t,
            };
            // The smoothed end arrival as the last time
            // (`end_arrival_smooth_time_only`).
            let t = match end_times[i] {
                Some(e) if out.len() + 1 == drafts.len() && e >= after => e,
                _ => t,
            };
            out.push(t);
            untested.push(t == t_raw);
            prev = Some(t);
        }
        // The time between two laws (`two_law_time`), where no pause or
        // ramp test moved it.
        if let Some(m) = prm
            .two_law_time
            .filter(|_| q > 0 && !lattice && !(prm.two_law_quiet && denoised))
        {
            for j in 0..out.len().saturating_sub(1) {
                if untested[j] {
                    let t_before = out[j];
                    let lo = match (j, still) {
                        (0, Some(r)) => held_from_start(&cols.z[i], q, r),
                        (0, None) => 0,
                        _ => out[j - 1],
                    };
                    let u = two_law_split_within(
                        &cols.z[i],
                        q,
                        (lo, out[j + 1]),
                        out[j],
                        m,
                        prm.two_law_guard,
                        prm.two_law_margin,
                    );
                    // The moved time through the pause test, as any
                    // time at an intermediate sub-goal
                    // (`two_law_guard`).
                    out[j] = match (prm.pause_min_steps, prm.arrival_radius) {
                        (Some(n), Some(r)) if prm.two_law_guard && u != out[j] => {
                            let after = if j == 0 { 0 } else { out[j - 1] + 1 };
                            pause_arrival(&cols.z[i], q, u, after, r, n)
                        }
                        _ => u,
                    };
                    // Not later from where the demonstration held
                    // (`two_law_still`).
                    if let Some(r) = still
                        && out[j] > t_before
                        && held_after(&cols.z[i], q, t_before, r, TWO_LAW_HELD_STEPS)
                    {
                        out[j] = t_before;
                    }
                }
            }
        }
        transitions.push(out);
    }
    for (tr, &o) in transitions.iter_mut().zip(off) {
        for t in tr.iter_mut() {
            *t += o;
        }
    }
    Ok(transitions)
}
