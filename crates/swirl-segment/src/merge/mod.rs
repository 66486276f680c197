//! Stage 6b, the merge of adjacent window clusters whose local laws agree
//! where their runs meet ([`SegmentParams::merge`], `merge_*`).
pub(crate) mod union;

pub(crate) use union::cluster_steps;

use crate::geometry::passes_smoothly;
use crate::laws::{
    FIXED_POINT_MIN_COSINE, Law, affine_fit, affine_predict, damped_fixed_point, first_order,
    fixed_point, leverage, opposite_turns,
};
use crate::params::MergeVariance;
use crate::pipeline::TscSegmenter;
use union::union_each_apart;

impl TscSegmenter {
    /// Merge adjacent clusters whose affine laws `z_e − z_{e−1} = A z_{e−1} + b`
    /// agree on the states where their runs meet, whose laws lead to one
    /// point, or (`smooth_ok`, `merge_smooth_pass`) where the demonstrations
    /// pass from one to the other without turning or slowing down; laws
    /// fitted on `z`
    /// (`raw`: the kept columns before any smoothing, for the per-demonstration
    /// union test at the normal deviate `each`, `merge_union_each`). Returns
    /// the number of merges.
    pub(crate) fn merge(
        &self,
        labels: &mut [Vec<usize>],
        z: &[Vec<f64>],
        (raw, each, smooth_ok): (&[Vec<f64>], Option<f64>, bool),
        q: usize,
    ) -> usize {
        let prm = &self.params;
        let (left, right) = self.offsets();
        // Step index of window k: e = k + left + right (its last state), pairs (e−1, e).
        let pair = |k: usize| -> Option<usize> {
            let e = k + left + right;
            if e >= 1 { Some(e) } else { None }
        };
        let mut merges = 0;
        // The laws' order: their regressor has `qi` columns.
        let order = prm.merge_order;
        let qi = q * order;
        let e_min = order;
        // A cluster's law depends only on its own steps, so it is fitted once
        // and refitted only when a merge changes the cluster.
        let mut laws: std::collections::BTreeMap<usize, Law> = Default::default();
        let mut initial_sigma2: Option<f64> = None;
        loop {
            let mut ids: Vec<usize> = labels.iter().flatten().cloned().collect();
            ids.sort_unstable();
            ids.dedup();
            if ids.len() < 2 {
                break;
            }
            // Fit a law per cluster.
            let collect = |cs: &[usize]| cluster_steps(labels, z, q, left + right, cs, order);
            for &c in &ids {
                if laws.contains_key(&c) {
                    continue;
                }
                let (x, y) = collect(&[c]);
                let n = y.len() / q;
                let (beta, sse, ch) = affine_fit(&x, &y, qi, q, 1e-6);
                // The mean of the states the cluster's steps start from
                // (the damped fixed point's centre).
                let mut mu = vec![0.0; q];
                for row in x.chunks(qi) {
                    for (m, v) in mu.iter_mut().zip(&row[(order - 1) * q..]) {
                        *m += v / n as f64;
                    }
                }
                laws.insert(c, (beta, sse, n, ch, mu));
            }
            // The noise scale of the clusters before any merge.
            if initial_sigma2.is_none() {
                let (sse, n) = laws
                    .values()
                    .fold((0.0, 0usize), |(s, n), l: &Law| (s + l.1, n + l.2));
                initial_sigma2 = Some((sse / ((n * q) as f64).max(1.0)).max(1e-300));
            }
            // Disagreement on the meeting states of every adjacent pair.
            let mut pairs: std::collections::BTreeMap<(usize, usize), (f64, usize)> =
                Default::default();
            // Fixed points of the laws, and per pair the summed distance of
            // the meeting states to the nearer of the two.
            let fps: std::collections::BTreeMap<usize, Option<Vec<f64>>> =
                if prm.merge_fixed_point.is_some() {
                    ids.iter()
                        .map(|&c| {
                            let beta = first_order(&laws[&c].0, q, order);
                            let exact = fixed_point(&beta, q);
                            let damped =
                                prm.merge_fixed_point_damping.and_then(|(lambda, always)| {
                                    if exact.is_some() && !always {
                                        return None;
                                    }
                                    let law = &laws[&c];
                                    if law.2 == 0 {
                                        return None;
                                    }
                                    damped_fixed_point(&beta, q, &law.4, lambda)
                                });
                            (c, damped.or(exact))
                        })
                        .collect()
                } else {
                    Default::default()
                };
            // Per pair: summed distance to the nearer fixed point, and the
            // smaller of the two laws' summed cosines between the predicted
            // step and the direction to their fixed point.
            let mut reach: std::collections::BTreeMap<(usize, usize), (f64, f64, f64)> =
                Default::default();
            let cosine = |step: &[f64], x: &[f64], p: &[f64]| -> f64 {
                let (mut dot, mut n1, mut n2) = (0.0, 0.0, 0.0);
                for ((s, a), b) in step.iter().zip(x).zip(p) {
                    dot += s * (b - a);
                    n1 += s * s;
                    n2 += (b - a) * (b - a);
                }
                let den = (n1 * n2).sqrt();
                if den > 0.0 { dot / den } else { 0.0 }
            };
            let dist = |x: &[f64], p: &[f64]| -> f64 {
                x.iter()
                    .zip(p)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            let m = prm.merge_context;
            // Per pair: the places where one cluster follows the other that
            // the demonstration passes without turning or slowing down, and
            // all such places (`merge_smooth_pass`).
            let mut passes: std::collections::BTreeMap<(usize, usize), (usize, usize)> =
                Default::default();
            let mut pa = vec![0.0; q];
            let mut pb = vec![0.0; q];
            for (d, l) in labels.iter().enumerate() {
                for k in 0..l.len().saturating_sub(1) {
                    if l[k] == l[k + 1] {
                        continue;
                    }
                    let (a, b) = (l[k].min(l[k + 1]), l[k].max(l[k + 1]));
                    if let Some(limits) = prm.merge_smooth_pass.filter(|_| smooth_ok) {
                        // The first step of the second cluster's run.
                        let t = k + 1 + left + right;
                        let e = passes.entry((a, b)).or_insert((0, 0));
                        e.1 += 1;
                        e.0 += usize::from(passes_smoothly(&z[d], q, t, m, limits));
                    }
                    let lo = (k + 1).saturating_sub(m);
                    let hi = (k + m).min(l.len() - 1);
                    let (la, lb) = (&laws[&a], &laws[&b]);
                    let own = |l: &Law| (l.1 / ((l.2 * q) as f64).max(1.0)).max(1e-300);
                    let sigma2 = match prm.merge_variance {
                        MergeVariance::Pair => {
                            ((la.1 + lb.1) / (((la.2 + lb.2) * q) as f64).max(1.0)).max(1e-300)
                        }
                        MergeVariance::Initial => initial_sigma2.unwrap_or(1.0),
                        MergeVariance::Smaller => own(la).min(own(lb)),
                    };
                    let entry = pairs.entry((a, b)).or_insert((0.0, 0));
                    for kk in lo..=hi {
                        if let Some(e) = pair(kk).filter(|&e| e >= e_min) {
                            // The regressor, and the state the step starts from.
                            let xi = &z[d][(e - order) * q..e * q];
                            let x = &z[d][(e - 1) * q..e * q];
                            affine_predict(&la.0, xi, qi, q, &mut pa);
                            affine_predict(&lb.0, xi, qi, q, &mut pb);
                            let diff = pa
                                .iter()
                                .zip(&pb)
                                .map(|(u, v)| (u - v).powi(2))
                                .sum::<f64>();
                            let var = if prm.merge_leverage {
                                1.0 + leverage(&la.3, xi) + leverage(&lb.3, xi)
                            } else {
                                1.0
                            };
                            entry.0 += diff / (q as f64 * sigma2 * var);
                            entry.1 += 1;
                            if let (Some(Some(u)), Some(Some(v))) = (fps.get(&a), fps.get(&b)) {
                                let e = reach.entry((a, b)).or_insert((0.0, 0.0, 0.0));
                                e.0 += dist(x, u).min(dist(x, v));
                                e.1 += cosine(&pa, x, u);
                                e.2 += cosine(&pb, x, v);
                            }
                        }
                    }
                }
            }
            let mut best: Option<((usize, usize), f64)> = None;
            for (&(a, b), &(s, cnt)) in &pairs {
                if cnt == 0 {
                    continue;
                }
                let dis = s / cnt as f64;
                // Two laws that lead to one point lead to one sub-goal (a
                // change of speed on the way, a pause on arrival).
                // Seen from where they meet: the distance between the two
                // fixed points against the meeting states' distance to them.
                let same_goal = prm.merge_fixed_point.is_some_and(|tol| {
                    match (fps.get(&a), fps.get(&b), reach.get(&(a, b))) {
                        (Some(Some(u)), Some(Some(v)), Some(&(r, ca, cb))) => {
                            let n = cnt as f64;
                            dist(u, v) <= tol * r / n && ca.min(cb) / n >= FIXED_POINT_MIN_COSINE
                        }
                        _ => false,
                    }
                });
                // A boundary passed without turning or slowing down.
                let smooth = passes.get(&(a, b)).is_some_and(|&(p, n)| {
                    n >= prm.merge_smooth_pass_places.max(1) && 3 * p >= 2 * n
                }) && prm.merge_smooth_pass_turns.is_none_or(|share| {
                    q >= 2
                        && !opposite_turns(
                            &first_order(&laws[&a].0, q, order),
                            &first_order(&laws[&b].0, q, order),
                            q,
                            share,
                        )
                });
                if same_goal || smooth {
                    if best.is_none_or(|(_, v)| dis < v) {
                        best = Some(((a, b), dis));
                    }
                    continue;
                }
                if dis >= prm.merge_threshold {
                    continue;
                }
                if let Some(tau) = prm.merge_union {
                    // One law must explain both clusters' steps.
                    let (x, y) = collect(&[a, b]);
                    let (_, sse_u, _) = affine_fit(&x, &y, qi, q, 1e-6);
                    let sep = laws[&a].1 + laws[&b].1;
                    if sse_u > sep + tau * sep {
                        continue;
                    }
                }
                if each.is_some_and(|zq| {
                    union_each_apart(labels, raw, q, left + right, (a, b), zq, order)
                }) {
                    continue;
                }
                if best.is_none_or(|(_, v)| dis < v) {
                    best = Some(((a, b), dis));
                }
            }
            match best {
                Some(((a, b), _)) => {
                    for l in labels.iter_mut() {
                        for v in l.iter_mut() {
                            if *v == b {
                                *v = a;
                            }
                        }
                    }
                    laws.remove(&a);
                    laws.remove(&b);
                    merges += 1;
                }
                _ => break,
            }
        }
        merges
    }
}
