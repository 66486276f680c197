//! Stage 6, the window labels: single flips smoothed, the merge, the
//! boundary refinement and the absorption of short runs
//! ([`SegmentParams::smooth_single_flips`], [`SegmentParams::refine_boundaries`],
//! [`SegmentParams::min_segment`]).
use serde_json::json;

use crate::laws::{affine_fit, affine_predict};
use crate::merge::cluster_steps;
use crate::noise::on_lattice;
use crate::pipeline::{Context, TscSegmenter};

pub(crate) fn smooth(l: &mut [usize]) {
    for k in 1..l.len().saturating_sub(1) {
        if l[k - 1] == l[k + 1] && l[k] != l[k - 1] {
            l[k] = l[k - 1];
        }
    }
}

/// Absorb runs shorter than `min` into the preceding run (the first run into the next).
pub(crate) fn absorb_short(l: &mut [usize], min: usize) {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut s = 0;
    for k in 1..=l.len() {
        if k == l.len() || l[k] != l[s] {
            runs.push((s, k));
            s = k;
        }
    }
    for r in 0..runs.len() {
        let (a, b) = runs[r];
        if b - a < min && runs.len() > 1 {
            let v = if r > 0 { l[a - 1] } else { l[runs[1].0] };
            l[a..b].iter_mut().for_each(|x| *x = v);
        }
    }
}

impl TscSegmenter {
    /// Change-point refinement (`refine_boundaries`): refit each window
    /// cluster's law, then move each boundary of each demonstration, left to
    /// right, by at most `m` windows within its two runs to where the summed
    /// squared residuals (first law before, second after) are smallest;
    /// ties keep the boundary. Returns the number of boundaries moved.
    pub(crate) fn refine_boundaries(
        &self,
        labels: &mut [Vec<usize>],
        z: &[Vec<f64>],
        q: usize,
        m: usize,
    ) -> usize {
        let (left, right) = self.offsets();
        // The step pair (e − 1, e) of window k, e = k + left + right.
        let step = |d: usize, k: usize| -> Option<(&[f64], Vec<f64>)> {
            let e = k + left + right;
            (e >= 1 && (e + 1) * q <= z[d].len()).then(|| {
                let x = &z[d][(e - 1) * q..e * q];
                let y = (0..q).map(|j| z[d][e * q + j] - x[j]).collect();
                (x, y)
            })
        };
        let mut ids: Vec<usize> = labels.iter().flatten().cloned().collect();
        ids.sort_unstable();
        ids.dedup();
        if ids.len() < 2 {
            return 0;
        }
        let mut laws = std::collections::BTreeMap::new();
        for &c in &ids {
            let (x, y) = cluster_steps(labels, z, q, left + right, &[c], 1);
            laws.insert(c, affine_fit(&x, &y, q, q, 1e-6).0);
        }
        let mut pred = vec![0.0; q];
        let mut moved = 0;
        for (d, l) in labels.iter_mut().enumerate() {
            let mut resid = |c: usize, k: usize| -> f64 {
                match step(d, k) {
                    Some((x, y)) => {
                        affine_predict(&laws[&c], x, q, q, &mut pred);
                        y.iter().zip(&pred).map(|(a, b)| (a - b).powi(2)).sum()
                    }
                    None => 0.0,
                }
            };
            let mut k = 0;
            while k + 1 < l.len() {
                if l[k] == l[k + 1] {
                    k += 1;
                    continue;
                }
                // Runs [s, k] of label a and [k + 1, e] of label b.
                let (a, b) = (l[k], l[k + 1]);
                let mut s = k;
                while s > 0 && l[s - 1] == a {
                    s -= 1;
                }
                let mut e = k + 1;
                while e + 1 < l.len() && l[e + 1] == b {
                    e += 1;
                }
                let lo = s.max(k.saturating_sub(m));
                let hi = (e - 1).min(k + m);
                // cost(c) for a boundary after window c, over windows lo..=hi+1.
                let ra: Vec<f64> = (lo..=hi + 1).map(|j| resid(a, j)).collect();
                let rb: Vec<f64> = (lo..=hi + 1).map(|j| resid(b, j)).collect();
                let cost = |c: usize| -> f64 {
                    (lo..=hi + 1)
                        .map(|j| if j <= c { ra[j - lo] } else { rb[j - lo] })
                        .sum()
                };
                let mut best = (k, cost(k));
                for c in lo..=hi {
                    let v = cost(c);
                    if v < best.1 {
                        best = (c, v);
                    }
                }
                if best.0 != k {
                    moved += 1;
                    for v in l.iter_mut().take(best.0 + 1).skip(s) {
                        *v = a;
                    }
                    for v in l.iter_mut().take(e + 1).skip(best.0 + 1) {
                        *v = b;
                    }
                }
                k = best.0 + 1;
            }
        }
        moved
    }
}

/// Stage 6: the window labels cleaned: single flips smoothed, adjacent
/// clusters merged (diagnostics key `merges`), boundaries refined
/// (`boundaries_moved`), short runs absorbed; `window_clusters` counts the
/// clusters left.
pub(crate) fn clean(cx: &mut Context<'_>, labels: &mut [Vec<usize>]) {
    let (seg, prm, q, lattice, rho) = (cx.seg, cx.prm, cx.q, cx.lattice, cx.rho);
    let denoised = cx.denoised();
    let demos = &swirl_core::as_dyn(&cx.demos);
    let (cols, zf) = (&cx.cols, cx.zf());
    let mut diag = serde_json::Map::new();
    if prm.smooth_single_flips {
        labels.iter_mut().for_each(|l| smooth(l));
    }
    if prm.merge && q > 0 {
        // Lattice states (grid cells) move a cell a step and turn by
        // whole cells: the smooth-pass test does not apply to them.
        let smooth_lattice = prm.merge_smooth_pass.is_some()
            && (lattice || (prm.denoise_ratio.is_none() && on_lattice(demos, &cols.kept)));
        let each = prm.merge_union_each.filter(|_| {
            denoised
                || !prm.merge_union_each_noisy
                || prm
                    .merge_union_each_ratio
                    .is_some_and(|r| rho.is_some_and(|rho| rho > r))
        });
        let merges = seg.merge(
            labels,
            if prm.denoise_merge { zf } else { &cols.z },
            (&cols.z, each, !smooth_lattice),
            q,
        );
        diag.insert("merges".into(), json!(merges));
        if prm.smooth_single_flips {
            labels.iter_mut().for_each(|l| smooth(l));
        }
    }
    if let (Some(m), true) = (prm.refine_boundaries, q > 0) {
        let moved =
            seg.refine_boundaries(labels, if prm.denoise_merge { zf } else { &cols.z }, q, m);
        diag.insert("boundaries_moved".into(), json!(moved));
    }
    let min_segment = match prm.denoise_min_segment {
        Some(m) if denoised => m.max(prm.min_segment),
        _ => prm.min_segment,
    };
    if min_segment > 1 {
        labels.iter_mut().for_each(|l| absorb_short(l, min_segment));
    }
    let mut distinct: Vec<usize> = labels.iter().flatten().cloned().collect();
    distinct.sort_unstable();
    distinct.dedup();
    diag.insert("window_clusters".into(), json!(distinct.len()));
    cx.diag.append(&mut diag);
}
