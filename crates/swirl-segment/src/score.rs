//! Scoring detected switch times against the truth.
//!
//! A detected time matches a true time of the same demonstration when they
//! differ by at most the tolerance `max(3, round(0.05 · T))` for a
//! demonstration of `T` steps; matches are one-to-one. For sorted times with
//! a fixed tolerance the greedy two-pointer matching is a maximum matching.
//! Precision, recall and F1 pool the matches over all demonstrations.
use serde::Serialize;

/// Match tolerance for a demonstration of `len` steps.
pub fn tolerance(len: usize) -> usize {
    ((0.05 * len as f64).round() as usize).max(3)
}

/// Number of one-to-one matches within `tol` between two sets of times.
pub fn matches(detected: &[usize], truth: &[usize], tol: usize) -> usize {
    let mut d = detected.to_vec();
    let mut t = truth.to_vec();
    d.sort_unstable();
    t.sort_unstable();
    let (mut i, mut j, mut m) = (0, 0, 0);
    while i < d.len() && j < t.len() {
        if d[i].abs_diff(t[j]) <= tol {
            m += 1;
            i += 1;
            j += 1;
        } else if d[i] < t[j] {
            i += 1;
        } else {
            j += 1;
        }
    }
    m
}

/// Pooled precision / recall / F1 of switch times.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Score {
    /// Matched pairs.
    pub matched: usize,
    /// Detected times.
    pub detected: usize,
    /// True times.
    pub truth: usize,
    /// `matched / detected` (1 when nothing was detected and nothing was true).
    pub precision: f64,
    /// `matched / truth`.
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
}

/// Score per-demonstration detected times against the truth.
pub fn score(detected: &[Vec<usize>], truth: &[Vec<usize>], lengths: &[usize]) -> Score {
    assert_eq!(detected.len(), truth.len());
    assert_eq!(detected.len(), lengths.len());
    let mut m = 0;
    let mut nd = 0;
    let mut nt = 0;
    for ((d, t), &len) in detected.iter().zip(truth).zip(lengths) {
        m += matches(d, t, tolerance(len));
        nd += d.len();
        nt += t.len();
    }
    let ratio = |a: usize, b: usize| {
        if b == 0 {
            if a == 0 { 1.0 } else { 0.0 }
        } else {
            a as f64 / b as f64
        }
    };
    let precision = ratio(m, nd);
    let recall = ratio(m, nt);
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    Score {
        matched: m,
        detected: nd,
        truth: nt,
        precision,
        recall,
        f1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_rule() {
        assert_eq!(tolerance(10), 3);
        assert_eq!(tolerance(100), 5);
        assert_eq!(tolerance(1000), 50);
    }

    #[test]
    fn greedy_matching_is_one_to_one_and_maximal() {
        assert_eq!(matches(&[10, 11], &[10], 3), 1);
        assert_eq!(matches(&[10], &[8, 12], 3), 1);
        // Greedy must not waste the early detection on the later truth.
        assert_eq!(matches(&[5, 9], &[7, 12], 3), 2);
        assert_eq!(matches(&[], &[1], 3), 0);
    }

    #[test]
    fn f1_of_known_cases() {
        let s = score(&[vec![10, 50, 99]], &[vec![11, 99]], &[100]);
        assert_eq!(s.matched, 2);
        assert!((s.precision - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.recall, 1.0);
        assert!((s.f1 - 0.8).abs() < 1e-12);
        let s = score(&[vec![]], &[vec![]], &[5]);
        assert_eq!(s.f1, 1.0);
    }
}
