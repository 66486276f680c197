//! Stage 2, the dwells: the still start and end of each demonstration left
//! out before the windows, and the end arrival
//! (`trim_dwell`, `dwell_*`, `arrival_radius`, `end_arrival_*`).
pub(crate) mod still;

pub(crate) use still::end_stats;

use swirl_core::Demonstration;

use crate::noise::{moving_average, noise_ratio, noise_stats, on_lattice};
use crate::pipeline::Context;
use still::{arrival_within, dwell_bounds, within_spread};

/// Decide the dwells at the start and the end of every demonstration and
/// leave them out: fills the context's demonstrations, offsets, lengths,
/// `lattice` and `end_times`, and cuts the kept columns' series to match.
pub(crate) fn trim(cx: &mut Context<'_>, demos: &[&dyn Demonstration], offsets: &[usize]) {
    let prm = cx.prm;
    let n_demos = cx.n_demos;
    let q = cx.q;
    let cols = &mut cx.cols;
    let lens0: Vec<usize> = demos.iter().map(|d| d.len()).collect();
    // Dwell at the start and the end, judged on the kept columns.
    let min_len = prm.window.max(2) + 1;
    // Whether the demonstrations dwell at an end is decided on all of
    // them (the median stillness of their end states); each one's dwell
    // then extends by its own deviation.
    let n0 = prm.dwell_min_steps;
    // At high noise the end-dwell spread bound follows the step noise
    // (`denoise_dwell`), judged on the series before any dwell is left out.
    // Lattice states (grid cells) are never smoothed; leaving out a
    // dwell only removes rows, so this is decided once, here.
    let lattice = prm.denoise_ratio.is_some() && q > 0 && on_lattice(demos, &cols.kept);
    let spread_bound = {
        let fixed = prm.dwell_max_spread;
        let noisy = match (prm.denoise_dwell, prm.denoise_ratio) {
            (Some(c), Some(r0)) if q > 0 && !lattice => {
                let (rho, s2) = noise_stats(&cols.z, q);
                (rho > r0).then(|| c * s2.sqrt())
            }
            _ => None,
        };
        noisy.map_or(fixed, |v| v.max(fixed)) * (q as f64).sqrt()
    };
    let decide = |at_end: bool| -> Vec<Option<f64>> {
        if !prm.trim_dwell || q == 0 {
            return vec![None; n_demos];
        }
        let st: Vec<Option<(f64, f64)>> = cols
            .z
            .iter()
            .map(|z| {
                end_stats(
                    z,
                    q,
                    if at_end { n0 } else { prm.dwell_start_steps },
                    min_len,
                    at_end,
                )
            })
            .collect();
        // At the end, a drift small beside the arrival ball is still
        // (`dwell_max_drift`), however small the noise.
        let drift_bound = prm
            .dwell_max_drift
            .zip(prm.arrival_radius)
            .filter(|_| at_end)
            .map(|(f, r)| f * r);
        let st: Vec<Option<(f64, f64)>> = st
            .into_iter()
            .map(|s| {
                s.map(|(ratio, sd)| {
                    let still = drift_bound.is_some_and(|b| ratio * sd <= b);
                    (if still { 0.0 } else { ratio }, sd)
                })
            })
            .collect();
        let mut r: Vec<f64> = st
            .iter()
            .map(|s| s.map_or(f64::INFINITY, |s| s.0))
            .collect();
        r.sort_by(|a, b| a.total_cmp(b));
        let med = r[(r.len() - 1) / 2];
        // The median deviation of the end states, for the spread test
        // decided on all demonstrations.
        let mut sds: Vec<f64> = st
            .iter()
            .map(|s| s.map_or(f64::INFINITY, |s| s.1))
            .collect();
        sds.sort_by(|a, b| a.total_cmp(b));
        let med_sd = sds[(sds.len() - 1) / 2];
        let each = if at_end { prm.dwell_spread_each } else { None };
        st.iter()
            .map(|s| {
                s.filter(|&(ratio, _)| {
                    if at_end || !prm.dwell_start_each {
                        med <= prm.dwell_max_trend && ratio <= prm.dwell_max_trend_each
                    } else {
                        ratio <= prm.dwell_max_trend_each
                    }
                })
                // A dwell stays within a small part of the data's spread
                // (the kept columns are standardized: √q in all).
                .filter(|&(_, sd)| {
                    within_spread(
                        prm.dwell_radius * sd,
                        prm.dwell_radius * med_sd,
                        if at_end {
                            spread_bound
                        } else {
                            prm.dwell_max_spread * (q as f64).sqrt()
                        },
                        each,
                    )
                })
                .map(|s| s.1)
            })
            .collect()
    };
    let starts = if prm.dwell_start {
        decide(false)
    } else {
        vec![None; n_demos]
    };
    let ends = decide(true);
    // The end arrival of noisy demonstrations on smoothed states
    // (`end_arrival_smooth`), judged before any dwell is left out.
    // Whether the smoothing of high noise applies to the whole
    // demonstrations (before any dwell is left out); computed only
    // for the options below that ask.
    let noisy = std::cell::OnceCell::new();
    let noisy = || {
        *noisy.get_or_init(|| match prm.denoise_ratio {
            Some(r0) if q > 0 && !lattice => noise_ratio(&cols.z, q) > r0,
            _ => false,
        })
    };
    let end_smooth = prm.end_arrival_smooth.filter(|&w| w > 1 && noisy());
    let time_only = prm.end_arrival_smooth_time_only;
    let mut end_times: Vec<Option<usize>> = vec![None; n_demos];
    let trims: Vec<(usize, usize)> = cols
        .z
        .iter()
        .enumerate()
        .map(|(i, z)| {
            if q > 0 {
                // `end`: the hold's deviation for the still run; `hold`:
                // the one the arrival radius widens to.
                let bounds_with = |z: &[f64], end: Option<f64>, hold: Option<f64>| {
                    dwell_bounds(
                        z,
                        q,
                        min_len,
                        prm.dwell_radius,
                        starts[i],
                        end,
                        prm.arrival_radius.map(|r| {
                            (
                                arrival_within(r, hold, prm.arrival_noise),
                                prm.dwell_min_steps,
                            )
                        }),
                    )
                };
                let kept = bounds_with(z, ends[i], ends[i]);
                match (end_smooth, ends[i]) {
                    (Some(w), Some(_)) => {
                        let zs = moving_average(z, q, w);
                        // The hold's deviation on the smoothed states.
                        let sd = end_stats(&zs, q, n0, min_len, true)
                            .map(|s| s.1)
                            .or(ends[i]);
                        let (_, b) = bounds_with(&zs, sd, sd);
                        if time_only {
                            // Only the last time moves (step 16).
                            end_times[i] = b.checked_sub(kept.0);
                            kept
                        } else if b + 1 >= kept.0 + min_len {
                            (kept.0, b)
                        } else {
                            kept
                        }
                    }
                    _ => kept,
                }
            } else {
                (0, lens0[i] - 1)
            }
        })
        .collect();
    for (z, &(a, b)) in cols.z.iter_mut().zip(&trims) {
        if q > 0 {
            *z = z[a * q..(b + 1) * q].to_vec();
        }
    }
    let owned: Vec<swirl_core::Trajectory> = demos
        .iter()
        .zip(&trims)
        .map(|(d, &(a, b))| swirl_core::Trajectory::from_demo(*d).slice(a..b + 1))
        .collect();
    cx.off = offsets.iter().zip(&trims).map(|(o, t)| o + t.0).collect();
    cx.lens = owned.iter().map(|d| d.len()).collect();
    cx.demos = owned;
    cx.lattice = lattice;
    cx.end_times = end_times;
}
