//! Stage 9, one representative transition per demonstration and region,
//! the regions' order, and the filters that drop a region the
//! demonstrations neither slow down at nor turn at.
use serde_json::json;

use crate::cluster::transition_sd;
use crate::geometry::step_share;
use crate::params::SegmentParams;
use crate::pipeline::Context;
use crate::transitions::{Transition, state};

/// Whether a demonstration's end transition is its representative in the
/// cluster that holds it: always with `end_representative`, and with
/// `end_representative_1d` when the clustering keeps a single column.
pub(crate) fn end_representative(prm: &SegmentParams, kept: usize) -> bool {
    prm.end_representative || (prm.end_representative_1d && kept == 1)
}

/// Smooth single-step flips `a, b, a → a, a, a` (one left-to-right pass).
/// One pick per region, in region order, with strictly increasing times:
/// `cands[j]` holds region `j`'s candidates `(id, time, cost)`; a region may
/// be skipped at cost `miss`. Returns the picks of least total cost (ties:
/// the first found in a fixed order), by dynamic programming over the last
/// picked candidate.
pub(crate) fn ordered_picks(cands: &[Vec<(usize, usize, f64)>], miss: f64) -> Vec<Option<usize>> {
    type State = Option<(usize, usize)>; // (time, id) of the last pick
    let mut cur: Vec<(State, f64)> = vec![(None, 0.0)];
    let mut back: Vec<Vec<(State, State, Option<usize>)>> = Vec::with_capacity(cands.len());
    for cand in cands {
        let mut next: Vec<(State, f64, State, Option<usize>)> = Vec::new();
        let mut relax = |st: State, cost: f64, prev: State, pick: Option<usize>| {
            if let Some(e) = next.iter_mut().find(|e| e.0 == st) {
                if cost < e.1 {
                    *e = (st, cost, prev, pick);
                }
            } else {
                next.push((st, cost, prev, pick));
            }
        };
        for &(st, cost) in &cur {
            relax(st, cost + miss, st, None);
            let after = st.map(|(t, _)| t);
            for &(m, t, c) in cand {
                if after.is_none_or(|a| t > a) {
                    relax(Some((t, m)), cost + c, st, Some(m));
                }
            }
        }
        next.sort_by_key(|a| a.0);
        cur = next.iter().map(|e| (e.0, e.1)).collect();
        back.push(next.iter().map(|e| (e.0, e.2, e.3)).collect());
    }
    let mut st = cur
        .iter()
        .fold(None::<(State, f64)>, |best, &(s, c)| match best {
            Some((_, bc)) if bc <= c => best,
            _ => Some((s, c)),
        })
        .and_then(|b| b.0);
    let mut picks = vec![None; cands.len()];
    for j in (0..cands.len()).rev() {
        if let Some(&(_, prev, pick)) = back[j].iter().find(|e| e.0 == st) {
            picks[j] = pick;
            st = prev;
        }
    }
    picks
}

/// A region in the making: its cluster's transitions, each
/// demonstration's representative among them, and its order key (the
/// representatives' median normalized time).
pub(crate) struct Draft {
    pub(crate) members: Vec<usize>,
    /// Per demonstration, an index into the transitions.
    pub(crate) reps: Vec<Option<usize>>,
    pub(crate) order_key: f64,
}

/// Stage 9: one representative per demonstration and cluster, the
/// clusters in task order, the regions the demonstrations do not slow down
/// at (`not_slowing`) or pass smoothly (`passed_smoothly`) left out, and
/// with `ordered_representatives` the representatives chosen in task order.
pub(crate) fn representatives(
    cx: &mut Context<'_>,
    trans: &[Transition],
    clusters: Vec<Vec<usize>>,
) -> Vec<Draft> {
    let (prm, q, n_demos) = (cx.prm, cx.q, cx.n_demos);
    let (cols, lens) = (&cx.cols, &cx.lens);
    let qs = q.max(1);
    let tstate = |x: &Transition| state(&cols.z, q, x);
    let mut diag = serde_json::Map::new();
    let mut drafts: Vec<Draft> = Vec::new();
    for c in clusters {
        // Cluster centre in the standardized state space.
        let mut centre = vec![0.0; qs];
        for &m in &c {
            for (a, v) in centre.iter_mut().zip(tstate(&trans[m])) {
                *a += v / c.len() as f64;
            }
        }
        let mut reps: Vec<Option<usize>> = vec![None; n_demos];
        let is_end = |m: usize| trans[m].t + 1 == lens[trans[m].demo];
        let end_rep = end_representative(prm, q);
        let slow = prm.slow_representative_1d && q == 1;
        for &m in &c {
            let d = trans[m].demo;
            if end_rep && reps[d].is_some_and(is_end) {
                continue;
            }
            if end_rep && is_end(m) {
                reps[d] = Some(m);
                continue;
            }
            let dist = |k: usize| -> f64 {
                tstate(&trans[k])
                    .iter()
                    .zip(&centre)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum()
            };
            let share = |k: usize| -> f64 {
                step_share(
                    &cols.z[trans[k].demo],
                    q,
                    trans[k].t,
                    prm.arrival_slowdown_near,
                )
                .unwrap_or(f64::INFINITY)
            };
            match reps[d] {
                None => reps[d] = Some(m),
                Some(o) => {
                    let better = if slow {
                        match share(m).total_cmp(&share(o)) {
                            std::cmp::Ordering::Less => true,
                            std::cmp::Ordering::Greater => false,
                            std::cmp::Ordering::Equal => dist(m) < dist(o),
                        }
                    } else {
                        dist(m) < dist(o)
                    };
                    if better {
                        reps[d] = Some(m)
                    }
                }
            }
        }
        let mut ts: Vec<f64> = reps
            .iter()
            .flatten()
            .map(|&m| trans[m].t as f64 / (lens[trans[m].demo] - 1) as f64)
            .collect();
        ts.sort_by(|a, b| a.total_cmp(b));
        let med = if ts.len() % 2 == 1 {
            ts[ts.len() / 2]
        } else {
            0.5 * (ts[ts.len() / 2 - 1] + ts[ts.len() / 2])
        };
        drafts.push(Draft {
            members: c,
            reps,
            order_key: med,
        });
    }
    drafts.sort_by(|a, b| a.order_key.total_cmp(&b.order_key));
    // In one dimension, a region where the demonstrations do not slow
    // down is not an arrival (a speed change inside a segment).
    let slowdown = if q == 1 {
        prm.arrival_slowdown_1d
    } else {
        prm.arrival_slowdown_nd.filter(|_| q > 1)
    };
    if let Some(f) = slowdown {
        let near = prm.arrival_slowdown_near;
        let last = drafts.len().saturating_sub(1);
        let mut k = 0;
        let mut dropped = 0;
        drafts.retain(|dr| {
            let keep = k == last || {
                let mut r: Vec<f64> = dr
                    .reps
                    .iter()
                    .flatten()
                    .filter_map(|&m| step_share(&cols.z[trans[m].demo], q, trans[m].t, near))
                    .collect();
                r.sort_by(|a, b| a.total_cmp(b));
                r.is_empty() || r[(r.len() - 1) / 2] <= f
            };
            k += 1;
            dropped += !keep as usize;
            keep
        });
        diag.insert("not_slowing".into(), json!(dropped));
    }
    // Representatives in task order: for every demonstration, one
    // transition per region with increasing times, the set closest to
    // the regions' centres in total (a region may be skipped, at the cost
    // of a transition three prior deviations from its centre).
    if prm.ordered_representatives && !drafts.is_empty() {
        let greedy_reps: Vec<Vec<Option<usize>>> = drafts.iter().map(|d| d.reps.clone()).collect();
        let centres: Vec<Vec<f64>> = drafts
            .iter()
            .map(|dr| {
                let mut c = vec![0.0; qs];
                for &m in &dr.members {
                    for (a, v) in c.iter_mut().zip(tstate(&trans[m])) {
                        *a += v / dr.members.len() as f64;
                    }
                }
                c
            })
            .collect();
        let miss = 9.0 * qs.max(1) as f64 * transition_sd(prm, q).powi(2);
        for i in 0..n_demos {
            // Candidates per region: this demonstration's members, by time.
            let cands: Vec<Vec<(usize, usize, f64)>> = drafts
                .iter()
                .zip(&centres)
                .map(|(dr, c)| {
                    let mut v: Vec<(usize, usize, f64)> = dr
                        .members
                        .iter()
                        .filter(|&&m| trans[m].demo == i)
                        .map(|&m| {
                            let d2 = tstate(&trans[m])
                                .iter()
                                .zip(c)
                                .map(|(a, b)| (a - b).powi(2))
                                .sum::<f64>();
                            (m, trans[m].t, d2)
                        })
                        .collect();
                    v.sort_by_key(|x| x.1);
                    v
                })
                .collect();
            let picks = ordered_picks(&cands, miss);
            for (dr, pick) in drafts.iter_mut().zip(picks) {
                dr.reps[i] = pick;
            }
        }
        // A region no demonstration could take in order keeps its
        // nearest transitions (its times then come from the entry test).
        for (dr, greedy) in drafts.iter_mut().zip(greedy_reps) {
            if dr.reps.iter().all(|r| r.is_none()) {
                dr.reps = greedy;
            }
        }
    }
    cx.diag.append(&mut diag);
    drafts
}
