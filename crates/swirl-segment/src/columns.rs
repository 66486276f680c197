//! Stage 1, column screening and standardization
//! ([`SegmentParams::drop_white_columns`], [`SegmentParams::drop_velocity_columns`],
//! [`SegmentParams::standardize`]).
use swirl_core::Demonstration;

use crate::input::col_name;
use crate::laws::affine_fit;
use crate::pipeline::TscSegmenter;

/// A column left out of the clustering and why.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DroppedColumn {
    /// Column name.
    pub column: String,
    /// `constant`, `velocity` or `white`.
    pub reason: &'static str,
}

/// Column screening and standardization of the pooled states.
pub(crate) struct Columns {
    pub(crate) kept: Vec<usize>,
    pub(crate) dropped: Vec<DroppedColumn>,
    /// Standardized kept columns per demo, row-major `T × p'`.
    pub(crate) z: Vec<Vec<f64>>,
}

impl TscSegmenter {
    pub(crate) fn screen_columns(&self, demos: &[&dyn Demonstration]) -> Columns {
        let p = demos[0].dim();
        let prm = &self.params;
        let total: usize = demos.iter().map(|d| d.len()).sum();
        let mut mean = vec![0.0; p];
        let mut lo = vec![f64::INFINITY; p];
        let mut hi = vec![f64::NEG_INFINITY; p];
        for d in demos {
            for t in 0..d.len() {
                for (j, &v) in d.state(t).iter().enumerate() {
                    mean[j] += v;
                    lo[j] = lo[j].min(v);
                    hi[j] = hi[j].max(v);
                }
            }
        }
        mean.iter_mut().for_each(|m| *m /= total as f64);
        let mut var = vec![0.0; p];
        for d in demos {
            for t in 0..d.len() {
                for (j, &v) in d.state(t).iter().enumerate() {
                    var[j] += (v - mean[j]).powi(2);
                }
            }
        }
        var.iter_mut().for_each(|v| *v /= total as f64);
        let sd: Vec<f64> = var.iter().map(|v| v.sqrt()).collect();
        let mut dropped = Vec::new();
        let mut kept: Vec<usize> = Vec::new();
        for j in 0..p {
            let span = hi[j] - lo[j];
            if !(span > 1e-12 * hi[j].abs().max(lo[j].abs())) || sd[j] == 0.0 {
                dropped.push(DroppedColumn {
                    column: col_name(demos, j),
                    reason: "constant",
                });
            } else {
                kept.push(j);
            }
        }
        let std = |d: &dyn Demonstration, t: usize, j: usize| (d.state(t)[j] - mean[j]) / sd[j];
        if prm.drop_white_columns && kept.len() > 1 {
            let mut white = Vec::new();
            for &j in &kept {
                let (mut num, mut den) = (0.0, 0.0);
                for d in demos {
                    for t in 0..d.len() {
                        let a = std(*d, t, j);
                        den += a * a;
                        if t > 0 {
                            num += a * std(*d, t - 1, j);
                        }
                    }
                }
                let r1 = num / den.max(1e-300);
                if r1 < prm.white_autocorrelation {
                    white.push((j, r1));
                }
            }
            // Never leave out every column.
            if white.len() == kept.len() {
                white.sort_by(|a, b| b.1.total_cmp(&a.1));
                white.remove(0);
            }
            for (j, _) in white {
                kept.retain(|&k| k != j);
                dropped.push(DroppedColumn {
                    column: col_name(demos, j),
                    reason: "white",
                });
            }
        }
        if prm.drop_velocity_columns && kept.len() > 1 {
            loop {
                if kept.len() <= 1 {
                    break;
                }
                let mut best: Option<(usize, f64)> = None;
                for &j in &kept {
                    let others: Vec<usize> = kept.iter().cloned().filter(|&k| k != j).collect();
                    let q = 2 * others.len();
                    let mut x = Vec::with_capacity(total * q);
                    let mut y = Vec::with_capacity(total);
                    for d in demos {
                        for t in 1..d.len() {
                            for &k in &others {
                                x.push(std(*d, t, k));
                            }
                            for &k in &others {
                                x.push(std(*d, t - 1, k));
                            }
                            y.push(std(*d, t, j));
                        }
                    }
                    let (_, sse, _) = affine_fit(&x, &y, q, 1, 1e-12);
                    let ym = y.iter().sum::<f64>() / y.len() as f64;
                    let sst: f64 = y.iter().map(|v| (v - ym).powi(2)).sum();
                    let r2 = 1.0 - sse / sst.max(1e-300);
                    if r2 >= prm.velocity_r2 && best.is_none_or(|(_, b)| r2 > b) {
                        best = Some((j, r2));
                    }
                }
                match best {
                    Some((j, _)) => {
                        kept.retain(|&k| k != j);
                        dropped.push(DroppedColumn {
                            column: col_name(demos, j),
                            reason: "velocity",
                        });
                    }
                    None => break,
                }
            }
        }
        let z = demos
            .iter()
            .map(|d| {
                let mut v = Vec::with_capacity(d.len() * kept.len());
                for t in 0..d.len() {
                    for &j in &kept {
                        v.push(if prm.standardize {
                            std(*d, t, j)
                        } else {
                            d.state(t)[j]
                        });
                    }
                }
                v
            })
            .collect();
        Columns { kept, dropped, z }
    }
}

/// One warning per column left out of the clustering.
pub(crate) fn dropped_warnings(cols: &Columns) -> Vec<String> {
    cols.dropped
        .iter()
        .map(|c| match c.reason {
            "constant" => format!("column `{}` is constant; left out of the clustering", c.column),
            "velocity" => format!(
                "column `{}` is a linear function of the others at t and t-1 (a velocity); left out of the clustering",
                c.column
            ),
            _ => format!("column `{}` is temporally white (noise); left out of the clustering", c.column),
        })
        .collect()
}
