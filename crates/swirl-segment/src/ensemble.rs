//! The seed ensemble ([`SegmentParams::seed_ensemble`]): the whole pipeline
//! at several seeds, the number of regions most runs find kept.
use serde_json::json;
use swirl_core::{Demonstration, Segmentation};

use crate::error::Result;
use crate::noise::on_lattice;
use crate::params::SegmentParams;
use crate::pipeline::TscSegmenter;

/// The tag the seeds of a seed ensemble's members are derived with
/// (`seed_ensemble`).
pub(crate) const ENSEMBLE_TAG: u64 = 7_000;

/// How the warning of a seed ensemble without a majority starts (the CLI
/// prints it without `--verbose`).
pub const UNSTABLE_COUNT: &str = "unstable number of regions";

/// The seed ensemble's vote over the runs' region counts (in run order):
/// the count most runs find; on a tie, the one nearest the first run's,
/// then the smaller.
pub(crate) fn ensemble_vote(counts: &[usize]) -> usize {
    let votes = |k: usize| counts.iter().filter(|&&c| c == k).count();
    counts
        .iter()
        .copied()
        .max_by(|&a, &b| {
            votes(a)
                .cmp(&votes(b))
                .then(b.abs_diff(counts[0]).cmp(&a.abs_diff(counts[0])))
                .then(b.cmp(&a))
        })
        .unwrap_or(0)
}

/// Whether the first runs' region counts decide the vote of an ensemble of
/// `n`: the leading count has more votes than any other count could reach
/// with every remaining run, so no later run can change the count kept or
/// (the first run finding it) the run returned.
pub(crate) fn ensemble_decided(counts: &[usize], n: usize) -> bool {
    let rest = n.saturating_sub(counts.len());
    let votes = |k: usize| counts.iter().filter(|&&c| c == k).count();
    let Some(&lead) = counts.iter().max_by_key(|&&c| votes(c)) else {
        return n == 0;
    };
    let other = counts
        .iter()
        .filter(|&&c| c != lead)
        .map(|&c| votes(c))
        .max()
        .unwrap_or(0);
    votes(lead) > other + rest
}

impl TscSegmenter {
    /// Run Phase I.
    ///
    /// The demonstrations are processed in a canonical order (by length,
    /// then by a hash of their values), so permuting the input permutes
    /// `transitions` and changes nothing else.
    pub fn run(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        let n = self.params.seed_ensemble;
        if n <= 1 {
            return self.run_once(demos);
        }
        // Not on lattice states (`seed_ensemble_lattice`): there the
        // merge snowballs and the number of regions is not stable.
        if !self.params.seed_ensemble_lattice {
            self.check_input(demos)?;
            let kept = self.screen_columns(demos).kept;
            if !kept.is_empty() && on_lattice(demos, &kept) {
                return self.run_once(demos);
            }
        }
        // The pipeline at `n` seeds: the user's, then seeds derived from it.
        // The number of regions most of them find is kept (on a tie, the
        // one nearest the first run's, then the smaller), and the first run
        // that finds it is returned.
        // The runs are independent: they run on the rayon pool, and their
        // results are collected in run order, so the outcome does not
        // depend on the number of threads. The first `n/2 + 1` run first;
        // the others only when those leave the vote open (when they all
        // agree, no later run can change the count kept or the run
        // returned), so the schedule depends on the results alone.
        use rayon::prelude::*;
        let members: Vec<TscSegmenter> = (0..n)
            .map(|r| TscSegmenter {
                params: SegmentParams {
                    seed: if r == 0 {
                        self.params.seed
                    } else {
                        swirl_core::seed::derive(self.params.seed, ENSEMBLE_TAG + r as u64)
                    },
                    seed_ensemble: 1,
                    ..self.params.clone()
                },
            })
            .collect();
        // Owned copies, which can be shared between threads (the
        // pipeline works on copies anyway).
        let owned: Vec<swirl_core::Trajectory> = demos
            .iter()
            .map(|d| swirl_core::Trajectory::from_demo(*d))
            .collect();
        let batch = |ms: &[TscSegmenter]| -> Result<Vec<Segmentation>> {
            let results: Vec<Result<Segmentation>> = ms
                .par_iter()
                .map(|m| m.run_once(&swirl_core::as_dyn(&owned)))
                .collect();
            // The first error in run order, whatever finished first.
            results.into_iter().collect()
        };
        let first = n / 2 + 1;
        let mut runs = batch(&members[..first])?;
        if !ensemble_decided(&runs.iter().map(|s| s.len()).collect::<Vec<_>>(), n) {
            runs.extend(batch(&members[first..])?);
        }
        let counts: Vec<usize> = runs.iter().map(|s| s.len()).collect();
        let best = ensemble_vote(&counts);
        let chosen = counts.iter().position(|&c| c == best).unwrap_or(0);
        let mut seg = runs.swap_remove(chosen);
        // No count found by most runs: the result depends on the seed.
        let majority = 2 * counts.iter().filter(|&&c| c == best).count() > counts.len();
        if !majority
            && let Some(w) = seg
                .diagnostics
                .get_mut("warnings")
                .and_then(|w| w.as_array_mut())
        {
            let found: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
            w.push(json!(format!(
                "{UNSTABLE_COUNT}: the seed ensemble's runs found {} regions; the first run's is returned, and another --seed can give another number",
                found.join(" / ")
            )));
        }
        if let Some(o) = seg.diagnostics.as_object_mut() {
            o.insert(
                "seed_ensemble".into(),
                json!({"region_counts": counts, "chosen": chosen}),
            );
            o.insert(
                "params".into(),
                serde_json::to_value(&self.params).unwrap_or_default(),
            );
        }
        Ok(seg)
    }
}
