//! Input checks and the preparation of the demonstrations: their names,
//! the exact holds stripped at both ends, and the canonical order the
//! pipeline sees them in.
use swirl_core::Demonstration;

use crate::error::{Result, SegmentError};
use crate::pipeline::TscSegmenter;

pub(crate) fn col_name(demos: &[&dyn Demonstration], j: usize) -> String {
    demos[0]
        .columns()
        .and_then(|c| c.get(j).cloned())
        .unwrap_or_else(|| format!("x{j}"))
}

pub(crate) fn source(d: &dyn Demonstration, i: usize) -> String {
    if d.source().is_empty() {
        format!("demonstration {i}")
    } else {
        d.source().to_string()
    }
}

/// The steps `[a, b]` left after removing exact repeats of the first and of
/// the last state, keeping at least `min_len` steps.
pub(crate) fn exact_hold(d: &dyn Demonstration, min_len: usize) -> (usize, usize) {
    let len = d.len();
    let mut b = len - 1;
    while b > 0 && d.state(b - 1) == d.state(len - 1) {
        b -= 1;
    }
    let mut a = 0;
    while a < b && d.state(a + 1) == d.state(0) {
        a += 1;
    }
    if b + 1 - a >= min_len {
        (a, b)
    } else if b + 1 >= min_len {
        (0, b)
    } else {
        (0, len - 1)
    }
}

impl TscSegmenter {
    pub(crate) fn check_input(&self, demos: &[&dyn Demonstration]) -> Result<()> {
        if demos.is_empty() {
            return Err(SegmentError::input("", "no demonstration given"));
        }
        let p = demos[0].dim();
        let w = self.params.window;
        for (i, d) in demos.iter().enumerate() {
            let src = source(*d, i);
            if d.dim() != p {
                return Err(SegmentError::input(
                    src,
                    format!("has {} columns, the first demonstration has {p}", d.dim()),
                ));
            }
            if p == 0 {
                return Err(SegmentError::input(src, "has no columns"));
            }
            if d.len() < w.max(2) {
                return Err(SegmentError::input(
                    src,
                    format!(
                        "has {} steps, fewer than the window of {w} (and at least 2 are needed)",
                        d.len()
                    ),
                ));
            }
            for t in 0..d.len() {
                if let Some(j) = d.state(t).iter().position(|v| !v.is_finite()) {
                    return Err(SegmentError::input(
                        src,
                        format!("step {t} column {j} is not finite"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The order the pipeline processes the demonstrations in: by length, then
/// by a key that hashes each demonstration's values standardized by its own
/// mean and deviation (independent of the other demonstrations and of their
/// order, and unchanged when a column is rescaled exactly, by a power of
/// two), so permuting the input permutes the output and changes nothing else.
pub(crate) fn canonical_order(demos: &[&dyn Demonstration]) -> Vec<usize> {
    let keys: Vec<(usize, u64)> = demos
        .iter()
        .map(|d| {
            let p = d.dim();
            let n = d.len() as f64;
            let mut mean = vec![0.0; p];
            for t in 0..d.len() {
                for (j, v) in d.state(t).iter().enumerate() {
                    mean[j] += v;
                }
            }
            mean.iter_mut().for_each(|m| *m /= n);
            let mut sd = vec![0.0; p];
            for t in 0..d.len() {
                for (j, v) in d.state(t).iter().enumerate() {
                    sd[j] += (v - mean[j]).powi(2);
                }
            }
            sd.iter_mut().for_each(|v| *v = (*v / n).sqrt());
            let mut h: u64 = 0xCBF2_9CE4_8422_2325;
            for t in 0..d.len() {
                for (j, v) in d.state(t).iter().enumerate() {
                    if sd[j] > 0.0 {
                        h ^= ((v - mean[j]) / sd[j]).to_bits();
                        h = h.wrapping_mul(0x0000_0100_0000_01B3);
                    }
                }
            }
            (d.len(), h)
        })
        .collect();
    let mut order: Vec<usize> = (0..demos.len()).collect();
    order.sort_by_key(|&i| (keys[i], i));
    order
}
