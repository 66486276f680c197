//! The E-step: responsibilities and sufficient statistics, four points at a time.
use super::*;

impl EStep<'_> {
    /// Responsibilities and statistics of the points of chunk `ci` (points
    /// `ci·CHUNK ..`, `resp` holding their rows), summed from zero: the
    /// chunks are independent, so they may run on any thread and their sums
    /// are added in chunk order. Always inlined, so a constant `d` unrolls
    /// the loops.
    #[inline(always)]
    pub(super) fn chunk(&self, d: usize, ci: usize, resp: &mut [f64]) -> Stats {
        let (k, full, live) = (self.k, self.full, self.live);
        let n = self.data.len() / d;
        let i_start = ci * CHUNK;
        let i_end = (i_start + CHUNK).min(n);
        let nl = live.len();
        // Scratch on the stack up to 16 dimensions (a heap `Vec` here made
        // both Phase I benchmarks measurably slower), on the heap above.
        let mut diff = [[0.0; LANES]; MAX_FIXED_DIM];
        let diff = &mut diff[..d.min(MAX_FIXED_DIM)];
        let mut big = Vec::new();
        let diff: &mut [[f64; LANES]] = if d <= MAX_FIXED_DIM {
            diff
        } else {
            big.resize(d, [0.0; LANES]);
            &mut big
        };
        // logp[li * LANES + lane]: log-density of live component li.
        let mut logp = vec![0.0; nl * LANES];
        let mut expo = vec![0.0; nl * LANES];
        let mut part = Stats::zeros(k, d, full);
        let mut part_rlnr = -0.0;
        let blocks = &self.blocks[i_start * d..i_end.div_ceil(LANES) * LANES * d];
        for (b, xb) in blocks.chunks_exact(d * LANES).enumerate() {
            let i0 = i_start + b * LANES;
            for (li, &c) in live.iter().enumerate() {
                let cp = &self.comps[c];
                for (j, dj) in diff.iter_mut().enumerate() {
                    let mj = cp.mean[j];
                    for (l, v) in dj.iter_mut().enumerate() {
                        *v = xb[j * LANES + l] - mj;
                    }
                }
                let q = if full {
                    let q = tri_norm_sq_lanes(&cp.linv, diff, d);
                    q.map(|v| cp.nu * v)
                } else {
                    let mut s = [-0.0; LANES];
                    for dj in diff.iter() {
                        for l in 0..LANES {
                            s[l] += dj[l] * dj[l];
                        }
                    }
                    s.map(|v| cp.aux * v)
                };
                for l in 0..LANES {
                    logp[li * LANES + l] = self.consts[c] - 0.5 * q[l];
                }
            }
            // One exponential per pair, all lanes at once: r = e / Σ e with
            // e = exp(ln p − max), and ln r = ln p − lse from the log domain.
            let mut max = [f64::NEG_INFINITY; LANES];
            for lp in logp.chunks_exact(LANES) {
                for l in 0..LANES {
                    max[l] = max[l].max(lp[l]);
                }
            }
            let mut sum = [-0.0; LANES];
            for (lp, ex) in logp.chunks_exact(LANES).zip(expo.chunks_exact_mut(LANES)) {
                for l in 0..LANES {
                    let e = exp_or_zero(lp[l] - max[l]);
                    ex[l] = e;
                    sum[l] += e;
                }
            }
            // Σ e ≥ 1 (the maximum's own term is 1).
            let lse: [f64; LANES] = std::array::from_fn(|l| max[l] + ln_at_least_one(sum[l]));
            for l in 0..LANES.min(i_end - i0) {
                let i = i0 + l;
                let xi = &self.data[i * d..(i + 1) * d];
                let ri = &mut resp[(i - i_start) * k..(i - i_start + 1) * k];
                ri.iter_mut().for_each(|v| *v = 0.0);
                for (li, &c) in live.iter().enumerate() {
                    let v = expo[li * LANES + l] / sum[l];
                    ri[c] = v;
                    if v > 0.0 {
                        part_rlnr += v * (logp[li * LANES + l] - lse[l]);
                    }
                    part.add_point(xi, c, v, d, full);
                }
            }
        }
        part.rlnr = part_rlnr;
        part
    }
}
impl pulp::WithSimd for EChunk<'_, '_> {
    type Output = Stats;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Stats {
        let EChunk { e, d, ci, resp } = self;
        macro_rules! fixed {
            ($($v:literal)*) => {
                match d {
                    $($v => e.chunk($v, ci, resp),)*
                    _ => e.chunk(d, ci, resp),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    }
}
impl Stats {
    pub(super) fn zeros(k: usize, d: usize, full: bool) -> Stats {
        Stats {
            n: vec![0.0; k],
            sx: vec![0.0; k * d],
            sxx: vec![0.0; if full { k * d * d } else { k }],
            rlnr: 0.0,
        }
    }

    /// Add point `x` with responsibility `w` to component `c`. Negligible
    /// responsibilities (below `RESP_FLOOR`) are left out: a relative change
    /// of the bound far below the convergence threshold, and most of the cost.
    #[inline(always)]
    pub(super) fn add_point(&mut self, x: &[f64], c: usize, w: f64, d: usize, full: bool) {
        if w < RESP_FLOOR {
            return;
        }
        assert!(x.len() >= d);
        self.n[c] += w;
        let sx = &mut self.sx[c * d..(c + 1) * d];
        for j in 0..d {
            sx[j] += w * x[j];
        }
        if full {
            // The lower triangle (mirrored in `finish`).
            let sxx = &mut self.sxx[c * d * d..(c + 1) * d * d];
            for a in 0..d {
                let wa = w * x[a];
                let row = &mut sxx[a * d..a * d + a + 1];
                for (r, &xb) in row.iter_mut().zip(&x[..=a]) {
                    *r += wa * xb;
                }
            }
        } else {
            self.sxx[c] += w * x.iter().map(|v| v * v).sum::<f64>();
        }
    }

    /// Whether component `c` holds exactly nothing.
    pub(super) fn is_empty(&self, c: usize, d: usize, full: bool) -> bool {
        let sxx = if full {
            &self.sxx[c * d * d..(c + 1) * d * d]
        } else {
            &self.sxx[c..c + 1]
        };
        self.n[c] == 0.0
            && self.sx[c * d..(c + 1) * d].iter().all(|&v| v == 0.0)
            && sxx.iter().all(|&v| v == 0.0)
    }

    pub(super) fn add(&mut self, o: &Stats) {
        self.n.iter_mut().zip(&o.n).for_each(|(a, b)| *a += b);
        self.sx.iter_mut().zip(&o.sx).for_each(|(a, b)| *a += b);
        self.sxx.iter_mut().zip(&o.sxx).for_each(|(a, b)| *a += b);
    }

    /// Mirror the lower triangles of the scatter matrices.
    pub(super) fn finish(&mut self, k: usize, d: usize, full: bool) {
        if full {
            for c in 0..k {
                let m = &mut self.sxx[c * d * d..(c + 1) * d * d];
                for a in 0..d {
                    for b in 0..a {
                        m[b * d + a] = m[a * d + b];
                    }
                }
            }
        }
    }
}
