//! Stage 8, state-then-time clustering of the transition states and the
//! pruning of clusters held by too few demonstrations
//! ([`SegmentParams::time_split`], [`SegmentParams::prune`]).
use serde_json::json;

use crate::dpgmm::CovarianceType;
use crate::error::Result;
use crate::params::{SegmentParams, TimeSplit};
use crate::pipeline::Context;
use crate::transitions::{Transition, state};

/// The time a transition is split by: its step, or with `normalized` its
/// step as a share of its demonstration's length, in percent (the step at
/// which a demonstration reaches a sub-goal scales with its speed).
pub(crate) fn split_time(x: &Transition, lens: &[usize], normalized: bool) -> f64 {
    if normalized {
        let len = lens.get(x.demo).copied().unwrap_or(2).max(2) as f64;
        100.0 * x.t as f64 / (len - 1.0)
    } else {
        x.t as f64
    }
}

/// Whether the time split sees normalized times: always with
/// `time_split_normalized`, and with `time_split_normalized_1d` when the
/// clustering keeps a single column.
pub(crate) fn normalized_split(prm: &SegmentParams, kept: usize) -> bool {
    prm.time_split_normalized || (prm.time_split_normalized_1d && kept == 1)
}

/// The transition clustering's prior sub-goal deviation for `kept` columns
/// (`transition_prior_sd_1d` when a single column is kept).
pub(crate) fn transition_sd(prm: &SegmentParams, kept: usize) -> f64 {
    match prm.transition_prior_sd_1d {
        Some(sd) if kept == 1 => sd,
        _ => prm.transition_prior_sd,
    }
}

/// Whether some demonstration has two transitions in `members` with a
/// transition of another state cluster between them.
pub(crate) fn revisits(members: &[usize], trans: &[Transition], labels: &[usize]) -> bool {
    let c = labels[members[0]];
    let mut by_demo: std::collections::BTreeMap<usize, Vec<(usize, usize)>> = Default::default();
    for (i, tr) in trans.iter().enumerate() {
        by_demo.entry(tr.demo).or_default().push((tr.t, labels[i]));
    }
    by_demo.values_mut().any(|v| {
        v.sort_unstable();
        let mut seen = false;
        let mut left = false;
        for &(_, l) in v.iter() {
            if l == c {
                if seen && left {
                    return true;
                }
                seen = true;
                left = false;
            } else if seen {
                left = true;
            }
        }
        false
    })
}

/// Stage 8: the transition states clustered in state space, a cluster that
/// a demonstration revisits split by time (diagnostics keys
/// `state_clusters`, `time_splits`), clusters held by fewer demonstrations
/// than the pruning rule asks left out (`prune_fraction`,
/// `prune_min_demos`, `pruned`, `end_cluster_restored`). Returns the
/// clusters as indices into `trans`.
pub(crate) fn cluster(cx: &mut Context<'_>, trans: &[Transition]) -> Result<Vec<Vec<usize>>> {
    let (seg, prm, q, n_demos) = (cx.seg, cx.prm, cx.q, cx.n_demos);
    let (cols, lens) = (&cx.cols, &cx.lens);
    let mut diag = serde_json::Map::new();
    let mut warnings = Vec::new();
    let (rho, need) = prm.prune_rule(n_demos);
    diag.insert("prune_fraction".into(), json!(rho));
    diag.insert("prune_min_demos".into(), json!(need));

    // State clustering of transition states (standardized kept columns).
    let qs = q.max(1);
    let tstate = |x: &Transition| state(&cols.z, q, x);
    let mut clusters: Vec<Vec<usize>> = Vec::new(); // indices into trans
    if !trans.is_empty() {
        let data: Vec<f64> = trans.iter().flat_map(tstate).collect();
        let sl = if trans.len() == 1 || q == 0 {
            vec![0; trans.len()]
        } else {
            let gm = seg.dpgmm_with(
                prm.truncation.min(trans.len()),
                prm.transition_covariance,
                Some(prm.dof.value(qs).max(qs as f64 + 1.0)),
                2,
                if prm.standardize {
                    Some(transition_sd(prm, q).powi(2))
                } else {
                    None
                },
                if prm.standardize {
                    prm.transition_mean_precision
                } else {
                    1.0
                },
            )?;
            gm.fit(&data, qs)?.labels
        };
        let ns = sl.iter().max().map_or(0, |m| m + 1);
        let mut state_clusters: Vec<Vec<usize>> = vec![Vec::new(); ns];
        for (i, &l) in sl.iter().enumerate() {
            state_clusters[l].push(i);
        }
        state_clusters.retain(|c| !c.is_empty());
        diag.insert("state_clusters".into(), json!(state_clusters.len()));
        let mut splits = 0;
        for (ci, members) in state_clusters.into_iter().enumerate() {
            let split = match prm.time_split {
                TimeSplit::Never => false,
                TimeSplit::Always => members.len() > 1,
                TimeSplit::Revisit => revisits(&members, trans, &sl),
            };
            if !split {
                clusters.push(members);
                continue;
            }
            splits += 1;
            // Time DP-GMM, times slightly jittered so the variance is never zero.
            let mut rng =
                swirl_core::seed::rng(swirl_core::seed::derive(prm.seed, 100 + ci as u64));
            let times: Vec<f64> = members
                .iter()
                .map(|&m| {
                    let z: f64 =
                        rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                    split_time(&trans[m], lens, normalized_split(prm, q)) + 1e-3 * z
                })
                .collect();
            let gm = seg.dpgmm(
                prm.truncation.min(members.len()),
                CovarianceType::Full,
                None,
                200 + ci as u64,
            )?;
            let tl = gm.fit(&times, 1)?.labels;
            let nt = tl.iter().max().map_or(0, |m| m + 1);
            let mut sub: Vec<Vec<usize>> = vec![Vec::new(); nt];
            for (k, &l) in tl.iter().enumerate() {
                sub[l].push(members[k]);
            }
            clusters.extend(sub.into_iter().filter(|s| !s.is_empty()));
        }
        diag.insert("time_splits".into(), json!(splits));
    }

    // Pruning.
    let mut pruned = Vec::new();
    clusters.retain(|c| {
        let mut ds: Vec<usize> = c.iter().map(|&m| trans[m].demo).collect();
        ds.sort_unstable();
        ds.dedup();
        let keep = ds.len() >= need;
        if !keep {
            pruned.push(json!({"transitions": c.len(), "demos": ds.len()}));
        }
        keep
    });
    diag.insert("pruned".into(), json!(pruned));
    // Every demonstration ends at the task's goal: when the end states
    // were split into clusters that were all pruned, they form one.
    if prm.end_transitions {
        let is_end = |m: usize| trans[m].t + 1 == lens[trans[m].demo];
        if !clusters.iter().any(|c| c.iter().any(|&m| is_end(m))) {
            clusters.push((0..trans.len()).filter(|&m| is_end(m)).collect());
            diag.insert("end_cluster_restored".into(), json!(true));
        }
    }
    if clusters.is_empty() {
        warnings.push(format!(
            "no region: no cluster of transition states holds transitions of {need} of the \
             {n_demos} demonstrations (lower `prune`, or turn `end_transitions` on)"
        ));
    }
    cx.diag.append(&mut diag);
    cx.warnings.append(&mut warnings);
    Ok(clusters)
}
