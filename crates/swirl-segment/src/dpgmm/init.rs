//! Initializations (k-means++, leader clustering) and the adjusted Rand index.
use super::*;

/// Deterministic seeded k-means++ with Lloyd refinement; returns labels in `0..k`.
///
/// Distances are computed four points at a time, each in coordinate
/// order (the same bits as one point at a time).
pub fn kmeans(data: &[f64], d: usize, k: usize, iters: usize, seed: u64) -> Vec<usize> {
    let n = data.len() / d;
    let mut rng = swirl_core::seed::rng(seed);
    let row = |i: usize| &data[i * d..(i + 1) * d];
    let blocks = lane_blocks(data, d);
    // `f(i, dist2(point i, c))` for every point, in order.
    pub(super) fn each_dist(
        blocks: &[f64],
        n: usize,
        d: usize,
        c: &[f64],
        mut f: impl FnMut(usize, f64),
    ) {
        for (b, xb) in blocks.chunks_exact(d * LANES).enumerate() {
            let v = dist2_lanes(xb, c, d);
            for l in 0..LANES.min(n - b * LANES) {
                f(b * LANES + l, v[l]);
            }
        }
    }
    let mut centers: Vec<f64> = Vec::with_capacity(k * d);
    let first = rng.random_range(0..n);
    centers.extend_from_slice(row(first));
    let mut best = vec![0.0; n];
    each_dist(&blocks, n, d, row(first), |i, v| best[i] = v);
    while centers.len() < k * d {
        let total: f64 = best.iter().sum();
        let pick = if total > 0.0 {
            let mut u = rng.random::<f64>() * total;
            let mut pick = n - 1;
            for (i, &b) in best.iter().enumerate() {
                if u < b {
                    pick = i;
                    break;
                }
                u -= b;
            }
            pick
        } else {
            rng.random_range(0..n)
        };
        let c = row(pick).to_vec();
        each_dist(&blocks, n, d, &c, |i, v| {
            if v < best[i] {
                best[i] = v;
            }
        });
        centers.extend_from_slice(&c);
    }
    // Nearest centre of every point (the first of equals).
    let assign = |centers: &[f64]| -> Vec<usize> {
        let mut out = vec![0; n];
        for (b, xb) in blocks.chunks_exact(d * LANES).enumerate() {
            let mut bv = [f64::INFINITY; LANES];
            let mut bi = [0; LANES];
            for c in 0..k {
                let v = dist2_lanes(xb, &centers[c * d..(c + 1) * d], d);
                for l in 0..LANES {
                    if v[l] < bv[l] {
                        bv[l] = v[l];
                        bi[l] = c;
                    }
                }
            }
            let m = LANES.min(n - b * LANES);
            out[b * LANES..b * LANES + m].copy_from_slice(&bi[..m]);
        }
        out
    };
    let mut labels = assign(&centers);
    for _ in 0..iters {
        let mut sums = vec![0.0; k * d];
        let mut counts = vec![0usize; k];
        for (i, &l) in labels.iter().enumerate() {
            counts[l] += 1;
            for j in 0..d {
                sums[l * d + j] += data[i * d + j];
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                for j in 0..d {
                    centers[c * d + j] = sums[c * d + j] / counts[c] as f64;
                }
            }
        }
        let new = assign(&centers);
        if new == labels {
            break;
        }
        labels = new;
    }
    labels
}

/// Seeded leader clustering: labels in `0..min(k, leaders)`; once `k`
/// leaders exist, points join the nearest one.
pub fn leader(data: &[f64], d: usize, k: usize, radius: f64, seed: u64) -> Vec<usize> {
    use rand::seq::SliceRandom;
    let n = data.len() / d;
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut swirl_core::seed::rng(seed));
    let row = |i: usize| &data[i * d..(i + 1) * d];
    let r2 = radius * radius;
    let mut leaders: Vec<usize> = Vec::new();
    let mut labels = vec![0; n];
    for &i in &order {
        let mut best = (f64::INFINITY, 0);
        for (c, &l) in leaders.iter().enumerate() {
            let v: f64 = row(i)
                .iter()
                .zip(row(l))
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            if v < best.0 {
                best = (v, c);
            }
        }
        if best.0 <= r2 || leaders.len() >= k {
            labels[i] = best.1;
        } else {
            labels[i] = leaders.len();
            leaders.push(i);
        }
    }
    labels
}

/// Adjusted Rand index of two labelings of the same points.
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> f64 {
    assert_eq!(a.len(), b.len());
    let n = a.len();
    let ka = a.iter().max().map_or(0, |m| m + 1);
    let kb = b.iter().max().map_or(0, |m| m + 1);
    let mut table = vec![0u64; ka * kb];
    for (&x, &y) in a.iter().zip(b) {
        table[x * kb + y] += 1;
    }
    let c2 = |v: u64| (v * v.saturating_sub(1)) as f64 / 2.0;
    let sum_ij: f64 = table.iter().map(|&v| c2(v)).sum();
    let sum_a: f64 = (0..ka)
        .map(|i| c2((0..kb).map(|j| table[i * kb + j]).sum()))
        .sum();
    let sum_b: f64 = (0..kb)
        .map(|j| c2((0..ka).map(|i| table[i * kb + j]).sum()))
        .sum();
    let total = c2(n as u64);
    let expected = sum_a * sum_b / total.max(1.0);
    let max = 0.5 * (sum_a + sum_b);
    if (max - expected).abs() < 1e-12 {
        return 1.0;
    }
    (sum_ij - expected) / (max - expected)
}
