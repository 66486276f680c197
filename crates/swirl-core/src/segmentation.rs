//! The output of Phase I: ordered regions and, per demonstration, when each
//! region was reached.
use serde::{Deserialize, Serialize};

use crate::demo::Demonstration;
use crate::error::{Error, Result};
use crate::region::{EllipsoidRegion, TransitionRegion};
use crate::stats;

/// Ordered sub-goal regions and the time step at which every demonstration
/// reaches each of them.
///
/// JSON shape: `{"regions": [{"mean", "covariance", "time"}, ..],
/// "transitions": [[t, ..], ..], ..}` where `transitions[i][j]` is the step at
/// which demonstration `i` reaches region `j`. Segment `j` of demonstration
/// `i` runs from the step after it reached region `j−1` (or from 0) up to
/// and including `transitions[i][j]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segmentation {
    /// Sub-goal regions in task order.
    pub regions: Vec<EllipsoidRegion>,
    /// Per demonstration, the step at which it reaches each region.
    pub transitions: Vec<Vec<usize>>,
    /// Feature names of the space the regions live in.
    #[serde(default)]
    pub columns: Vec<String>,
    /// Length of each demonstration, to check a segmentation is used with its demonstrations.
    #[serde(default)]
    pub lengths: Vec<usize>,
    /// Where each demonstration came from.
    #[serde(default)]
    pub sources: Vec<String>,
    /// Free-form diagnostics of the segmenter (effective components, pruned clusters, ...).
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub diagnostics: serde_json::Value,
}

impl Segmentation {
    /// The segmentation marginalized onto the columns `idx` (every region by
    /// [`EllipsoidRegion::marginal`]; transition times, lengths, sources and
    /// diagnostics kept): how a segmentation found in the full state is used
    /// on a partially observed domain.
    pub fn marginal(&self, idx: &[usize]) -> Result<Segmentation> {
        Ok(Segmentation {
            regions: self
                .regions
                .iter()
                .map(|r| r.marginal(idx))
                .collect::<Result<_>>()?,
            transitions: self.transitions.clone(),
            columns: idx
                .iter()
                .filter_map(|&i| self.columns.get(i).cloned())
                .collect(),
            lengths: self.lengths.clone(),
            sources: self.sources.clone(),
            diagnostics: self.diagnostics.clone(),
        })
    }

    /// Number of regions (= number of segments).
    pub fn len(&self) -> usize {
        self.regions.len()
    }
    /// Whether there are no regions.
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }

    /// The step ranges `[start, end)` of every segment of demonstration `i`.
    ///
    /// Every range is non-empty and inside the demonstration (its recorded
    /// length): a segment that a demonstration passes through in no step at
    /// all (it reaches two regions at the same step, typically its last) is
    /// given the single state at which it reached its region.
    pub fn segment_ranges(&self, i: usize) -> Vec<std::ops::Range<usize>> {
        let len = self.lengths.get(i).copied().unwrap_or(usize::MAX).max(1);
        let mut start = 0;
        self.transitions[i]
            .iter()
            .map(|&t| {
                let end = (t + 1).max(start + 1).min(len);
                let r = start.min(end - 1)..end;
                start = end;
                r
            })
            .collect()
    }

    /// Check that this segmentation belongs to `demos`: same number, same
    /// lengths (when recorded), transitions inside and non-decreasing.
    pub fn check_against(&self, demos: &[&dyn Demonstration]) -> Result<()> {
        if self.transitions.len() != demos.len() {
            return Err(Error::Invalid(format!(
                "the segmentation describes {} demonstrations but {} were given",
                self.transitions.len(),
                demos.len()
            )));
        }
        for (i, (tr, d)) in self.transitions.iter().zip(demos).enumerate() {
            let name = if d.source().is_empty() {
                format!("demonstration {i}")
            } else {
                d.source().to_string()
            };
            if let Some(&len) = self.lengths.get(i)
                && len != d.len()
            {
                return Err(Error::input(
                    &name,
                    format!("has {} steps but the segmentation expects {len}", d.len()),
                ));
            }
            if tr.len() != self.regions.len() {
                return Err(Error::input(
                    &name,
                    format!(
                        "{} transitions for {} regions",
                        tr.len(),
                        self.regions.len()
                    ),
                ));
            }
            if tr.windows(2).any(|w| w[0] > w[1]) || tr.iter().any(|&t| t >= d.len()) {
                return Err(Error::input(
                    &name,
                    "transition times are out of order or outside the demonstration",
                ));
            }
            if let Some(r) = self.regions.first()
                && r.dim() != d.dim()
            {
                return Err(Error::input(
                    &name,
                    format!("has {} columns but the regions have {}", d.dim(), r.dim()),
                ));
            }
        }
        Ok(())
    }

    /// The one-segment segmentation of the MaxEnt-IRL baseline: a single
    /// region fitted to the demonstrations' final states, reached at each
    /// demonstration's last step. `ridge` regularizes the covariance.
    pub fn single(demos: &[&dyn Demonstration], ridge: f64) -> Result<Segmentation> {
        if demos.is_empty() {
            return Err(Error::Invalid("no demonstration given".into()));
        }
        let d = demos[0].dim();
        let mut ends = Vec::new();
        for demo in demos {
            if demo.is_empty() {
                return Err(Error::input(demo.source(), "no states"));
            }
            ends.extend_from_slice(demo.state(demo.len() - 1));
        }
        let mean = stats::mean(&ends, d);
        let mut cov = stats::covariance(&ends, d);
        for i in 0..d {
            cov[i * d + i] += ridge.max(1e-12);
        }
        let times: Vec<f64> = demos.iter().map(|x| (x.len() - 1) as f64).collect();
        let lo = times.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = times.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let region = EllipsoidRegion::new(mean, cov, [lo, hi], None)?;
        Ok(Segmentation {
            regions: vec![region],
            transitions: demos.iter().map(|x| vec![x.len() - 1]).collect(),
            columns: demos[0].columns().map(|c| c.to_vec()).unwrap_or_default(),
            lengths: demos.iter().map(|x| x.len()).collect(),
            sources: demos.iter().map(|x| x.source().to_string()).collect(),
            diagnostics: serde_json::Value::Null,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::{Trajectory, as_dyn};

    #[test]
    fn single_segment_covers_whole_demos() {
        let a = Trajectory::from_rows(1, vec![0.0, 1.0, 2.0], None).unwrap();
        let b = Trajectory::from_rows(1, vec![0.0, 1.0, 1.5, 2.2], None).unwrap();
        let demos = [a, b];
        let s = Segmentation::single(&as_dyn(&demos), 1e-3).unwrap();
        assert_eq!(s.transitions, vec![vec![2], vec![3]]);
        assert_eq!(s.segment_ranges(1), vec![0..4]);
        s.check_against(&as_dyn(&demos)).unwrap();
        assert!(s.check_against(&as_dyn(&demos[..1])).is_err());
    }

    #[test]
    fn segment_ranges_partition_the_demo() {
        let r = EllipsoidRegion::new(vec![0.0], vec![1.0], [0.0, 1.0], None).unwrap();
        let s = Segmentation {
            regions: vec![r.clone(), r],
            transitions: vec![vec![3, 9]],
            columns: vec![],
            lengths: vec![10],
            sources: vec![],
            diagnostics: serde_json::Value::Null,
        };
        assert_eq!(s.segment_ranges(0), vec![0..4, 4..10]);
    }

    #[test]
    fn regions_reached_at_the_same_last_step_get_non_empty_ranges() {
        let r = EllipsoidRegion::new(vec![0.0], vec![1.0], [0.0, 1.0], None).unwrap();
        let s = Segmentation {
            regions: vec![r.clone(), r.clone(), r],
            transitions: vec![vec![3, 9, 9], vec![9, 9, 9]],
            columns: vec![],
            lengths: vec![10, 10],
            sources: vec![],
            diagnostics: serde_json::Value::Null,
        };
        assert_eq!(s.segment_ranges(0), vec![0..4, 4..10, 9..10]);
        assert_eq!(s.segment_ranges(1), vec![0..10, 9..10, 9..10]);
        for i in 0..2 {
            for r in s.segment_ranges(i) {
                assert!(!r.is_empty() && r.end <= 10);
            }
        }
    }
}
