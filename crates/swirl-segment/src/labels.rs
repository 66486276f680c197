//! Stage 6, the window labels: single flips smoothed, the merge and the
//! absorption of short runs at high noise
//! (`smooth_single_flips`, `merge`, `denoise_min_segment`).
use serde_json::json;

use crate::noise::on_lattice;
use crate::pipeline::Context;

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

/// Stage 6: the window labels cleaned: single flips smoothed, adjacent
/// clusters merged (diagnostics key `merges`), short runs absorbed at
/// high noise; `window_clusters` counts the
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
    // Short runs only at high noise (`denoise_min_segment`).
    let min_segment = match prm.denoise_min_segment {
        Some(m) if denoised => m,
        _ => 0,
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
