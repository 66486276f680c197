//! The variational fit.
use super::*;

impl DpGmm {
    /// Validate the parameters.
    pub fn new(params: DpGmmParams) -> Result<DpGmm> {
        params.validate()?;
        Ok(DpGmm { params })
    }

    /// The parameters.
    pub fn params(&self) -> &DpGmmParams {
        &self.params
    }

    /// Fit `n` row-major points of dimension `dim`.
    pub fn fit(&self, data: &[f64], dim: usize) -> Result<DpGmmFit> {
        self.fit_with(data, dim, PARALLEL_MIN_POINTS)
    }

    /// [`DpGmm::fit`], with the E-step's chunks run in parallel from
    /// `parallel_min` points on.
    pub(super) fn fit_with(
        &self,
        data: &[f64],
        dim: usize,
        parallel_min: usize,
    ) -> Result<DpGmmFit> {
        let p = &self.params;
        if dim == 0 {
            return Err(SegmentError::input("", "DP-GMM data has dimension 0"));
        }
        if !data.len().is_multiple_of(dim) || data.is_empty() {
            return Err(SegmentError::input(
                "",
                format!("DP-GMM data of {} values is not n × {dim}", data.len()),
            ));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(SegmentError::Numeric("DP-GMM data is not finite".into()));
        }
        let n = data.len() / dim;
        let d = dim;
        let k = p.truncation.min(n);
        let df = d as f64;
        let nu0 = p.dof.unwrap_or(df + 2.0);
        let nu_min = match p.covariance {
            CovarianceType::Full => df - 1.0,
            CovarianceType::Spherical => 0.0,
        };
        if nu0 <= nu_min {
            return Err(SegmentError::param(
                "dof",
                format!("must exceed {nu_min} for dimension {d}, got {nu0}"),
            ));
        }
        // Prior.
        let m0 = swirl_core::stats::mean(data, d);
        let mut cov = swirl_core::stats::covariance(data, d);
        let tr = (0..d).map(|i| cov[i * d + i]).sum::<f64>() / df;
        let floor = p.reg_covar * tr.max(1e-300) + 1e-300;
        for i in 0..d {
            cov[i * d + i] += floor.max(p.reg_covar);
        }
        let prior = Prior::new(p, &cov, d, nu0, m0)?;

        // Initialization: k-means++ and Lloyd, hard responsibilities.
        let labels0 = match p.leader_radius {
            Some(r) => leader(data, d, k, r, p.seed),
            None => kmeans(data, d, k, p.kmeans_iter, p.seed),
        };
        let mut resp = vec![0.0; n * k];
        for (i, &l) in labels0.iter().enumerate() {
            resp[i * k + l] = 1.0;
        }
        let mut stats = self.stats(data, d, k, &resp, 0.0);
        let mut empty = EmptyCache::default();
        let mut alpha = AlphaState {
            a: p.concentration_shape,
            b: p.concentration_rate,
            mean: p.concentration,
        };
        let mut sticks = vec![(1.0, 1.0); k.saturating_sub(1)];
        let mut comps: Vec<Comp> = Vec::with_capacity(k);
        self.m_step(
            &prior,
            &stats,
            d,
            k,
            &mut sticks,
            &mut comps,
            &mut alpha,
            &mut empty,
        )?;
        let mut elbo = vec![self.elbo(&prior, &stats, d, k, &sticks, &comps, &alpha, &mut empty)];
        let mut converged = false;
        let mut active = vec![true; k];
        let blocks = lane_blocks(data, d);
        for _ in 0..p.max_iter {
            // Components holding (numerically) nothing leave the E-step for good.
            for c in 0..k {
                if stats.n[c] < p.dead_mass * n as f64 {
                    active[c] = false;
                }
            }
            let eln_pi = expected_ln_pi(&sticks, k);
            stats = self.e_step(
                data,
                &blocks,
                d,
                k,
                &comps,
                &eln_pi,
                &active,
                &mut resp,
                n >= parallel_min,
            );
            self.m_step(
                &prior,
                &stats,
                d,
                k,
                &mut sticks,
                &mut comps,
                &mut alpha,
                &mut empty,
            )?;
            let l = self.elbo(&prior, &stats, d, k, &sticks, &comps, &alpha, &mut empty);
            if !l.is_finite() {
                return Err(SegmentError::Numeric(
                    "DP-GMM lower bound is not finite".into(),
                ));
            }
            let prev = *elbo.last().unwrap();
            elbo.push(l);
            if (l - prev).abs() < p.tol * n as f64 {
                converged = true;
                break;
            }
        }
        let labels: Vec<usize> = resp.chunks_exact(k).map(argmax).collect();
        let mut used = vec![false; k];
        labels.iter().for_each(|&l| used[l] = true);
        let eln_pi = expected_ln_pi(&sticks, k);
        let _ = eln_pi;
        let weights = expected_pi(&sticks, k);
        let mut means = Vec::with_capacity(k * d);
        let mut covariances = Vec::with_capacity(k * d * d);
        for c in &comps {
            means.extend_from_slice(&c.mean);
            match p.covariance {
                CovarianceType::Full => {
                    covariances.extend(c.psi.iter().map(|v| v / c.nu));
                }
                CovarianceType::Spherical => {
                    let var = 1.0 / c.aux;
                    for i in 0..d {
                        for j in 0..d {
                            covariances.push(if i == j { var } else { 0.0 });
                        }
                    }
                }
            }
        }
        Ok(DpGmmFit {
            dim: d,
            components: k,
            labels,
            responsibilities: resp,
            weights,
            means,
            covariances,
            counts: stats.n.clone(),
            elbo,
            converged,
            concentration: alpha.mean,
            effective_components: used.iter().filter(|&&u| u).count(),
        })
    }

    pub(super) fn stats(&self, data: &[f64], d: usize, k: usize, resp: &[f64], rlnr: f64) -> Stats {
        let full = self.params.covariance == CovarianceType::Full;
        let mut tot = Stats::zeros(k, d, full);
        for (x, r) in data.chunks(CHUNK * d).zip(resp.chunks(CHUNK * k)) {
            let mut s = Stats::zeros(k, d, full);
            for (xi, ri) in x.chunks_exact(d).zip(r.chunks_exact(k)) {
                for c in 0..k {
                    s.add_point(xi, c, ri[c], d, full);
                }
            }
            tot.add(&s);
        }
        tot.rlnr = rlnr;
        tot.finish(k, d, full);
        tot
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn m_step(
        &self,
        prior: &Prior,
        st: &Stats,
        d: usize,
        k: usize,
        sticks: &mut [(f64, f64)],
        comps: &mut Vec<Comp>,
        alpha: &mut AlphaState,
        empty: &mut EmptyCache,
    ) -> Result<()> {
        let p = &self.params;
        // Sticks.
        let mut tail: f64 = st.n.iter().sum();
        for (c, s) in sticks.iter_mut().enumerate() {
            tail -= st.n[c];
            *s = (1.0 + st.n[c], alpha.mean + tail.max(0.0));
        }
        // Components.
        comps.clear();
        let df = d as f64;
        let full = p.covariance == CovarianceType::Full;
        for c in 0..k {
            let is_empty = st.is_empty(c, d, full);
            if is_empty && let Some(e) = &empty.comp {
                comps.push(e.clone());
                continue;
            }
            let nk = st.n[c];
            let beta = prior.beta0 + nk;
            let nu = prior.nu0 + nk;
            let sx = &st.sx[c * d..(c + 1) * d];
            let mean: Vec<f64> = (0..d)
                .map(|j| (prior.beta0 * prior.m0[j] + sx[j]) / beta)
                .collect();
            // Σ r (x − m0)(x − m0)ᵀ − β_k (m − m0)(m − m0)ᵀ + β0 ... : use the
            // identity Ψ_k = Ψ0 + Σ r x xᵀ + β0 m0 m0ᵀ − β_k m_k m_kᵀ.
            match p.covariance {
                CovarianceType::Full => {
                    let sxx = &st.sxx[c * d * d..(c + 1) * d * d];
                    let mut psi = prior.psi0.clone();
                    for a in 0..d {
                        for b in 0..d {
                            psi[a * d + b] += sxx[a * d + b]
                                + prior.beta0 * prior.m0[a] * prior.m0[b]
                                - beta * mean[a] * mean[b];
                        }
                    }
                    for a in 0..d {
                        for b in 0..a {
                            let v = 0.5 * (psi[a * d + b] + psi[b * d + a]);
                            psi[a * d + b] = v;
                            psi[b * d + a] = v;
                        }
                    }
                    let chol = match Cholesky::new(&psi, d) {
                        Ok(ch) => ch,
                        Err(_) => {
                            // Round-off in the identity above: rebuild from the
                            // prior plus a tiny ridge.
                            Cholesky::with_ridge(&psi, d, prior.ridge).map_err(|e| {
                                SegmentError::Numeric(format!("DP-GMM scale matrix: {e}"))
                            })?
                        }
                    };
                    let ln_det_psi = chol.log_det();
                    let linv = lower_inverse(chol.factor(), d);
                    let mut eld = df * std::f64::consts::LN_2 - ln_det_psi;
                    for i in 0..d {
                        eld += digamma(0.5 * (nu - i as f64));
                    }
                    comps.push(Comp {
                        beta,
                        nu,
                        mean,
                        psi,
                        linv,
                        ln_det_prec: eld,
                        aux: -ln_det_psi,
                    });
                }
                CovarianceType::Spherical => {
                    let sq: f64 = st.sxx[c];
                    let m0sq: f64 = prior.m0.iter().map(|v| v * v).sum();
                    let msq: f64 = mean.iter().map(|v| v * v).sum();
                    let scatter = (sq + prior.beta0 * m0sq - beta * msq).max(0.0);
                    let a_k = prior.a0 + 0.5 * nk * df;
                    let b_k = prior.b0 + 0.5 * scatter;
                    let eln = digamma(a_k) - b_k.ln();
                    comps.push(Comp {
                        beta,
                        nu,
                        mean,
                        psi: vec![b_k],
                        linv: vec![],
                        ln_det_prec: df * eln,
                        aux: a_k / b_k,
                    });
                }
            }
        }
        // Concentration.
        if p.estimate_concentration && k > 1 {
            let s: f64 = sticks
                .iter()
                .map(|&(g1, g2)| digamma(g2) - digamma(g1 + g2))
                .sum();
            alpha.a = p.concentration_shape + (k - 1) as f64;
            alpha.b = p.concentration_rate - s;
            alpha.mean = alpha.a / alpha.b;
        }
        Ok(())
    }

    /// Responsibilities of every point and their sufficient statistics
    /// (with `Σ r ln r`), in one pass.
    ///
    /// `blocks` holds the points transposed in blocks of [`LANES`] (see
    /// [`lane_blocks`]): the quadratic forms of one component are computed
    /// for `LANES` points at once, each lane with exactly the operations of
    /// the one-point form, so the compiler's SIMD code gives the same bits.
    /// Inactive components get exactly 0 and take no part in the
    /// log-sum-exp. One exponential per live pair: `r = e / Σ e` with
    /// `e = exp(ln p − max)`, and `ln r = ln p − lse` is taken from the log
    /// domain (no logarithm per pair). The statistics are accumulated point
    /// by point in the order [`DpGmm::stats`] uses (within chunks of `CHUNK`
    /// points, then over the chunks), so they are the same bits as a separate
    /// pass over `resp`. The body is instantiated for every dimension up to
    /// 16, where the compiler unrolls the small loops. With `parallel` the
    /// chunks run on the rayon pool; each chunk's sums start from zero and
    /// are added in chunk order, so the result is the same bits for any
    /// number of threads and with or without `parallel`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn e_step(
        &self,
        data: &[f64],
        blocks: &[f64],
        d: usize,
        k: usize,
        comps: &[Comp],
        eln_pi: &[f64],
        active: &[bool],
        resp: &mut [f64],
        parallel: bool,
    ) -> Stats {
        let full = self.params.covariance == CovarianceType::Full;
        let df = d as f64;
        let live: Vec<usize> = (0..k).filter(|&c| active[c]).collect();
        let consts: Vec<f64> = comps
            .iter()
            .enumerate()
            .map(|(c, cp)| {
                eln_pi[c] + 0.5 * cp.ln_det_prec - 0.5 * df * LN_2PI - 0.5 * df / cp.beta
            })
            .collect();
        let e = EStep {
            data,
            blocks,
            k,
            full,
            comps,
            consts: &consts,
            live: &live,
        };
        let arch = pulp::Arch::new();
        let run = |(ci, r): (usize, &mut [f64])| {
            arch.dispatch(EChunk {
                e: &e,
                d,
                ci,
                resp: r,
            })
        };
        let parts: Vec<Stats> = if parallel {
            resp.par_chunks_mut(CHUNK * k)
                .enumerate()
                .map(run)
                .collect()
        } else {
            resp.chunks_mut(CHUNK * k).enumerate().map(run).collect()
        };
        // Summed in chunk order from zero: the same bits for any schedule.
        let mut tot = Stats::zeros(k, d, full);
        let mut rlnr = -0.0;
        for part in &parts {
            rlnr += part.rlnr;
            tot.add(part);
        }
        tot.rlnr = rlnr;
        tot.finish(k, d, full);
        tot
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn elbo(
        &self,
        prior: &Prior,
        st: &Stats,
        d: usize,
        k: usize,
        sticks: &[(f64, f64)],
        comps: &[Comp],
        alpha: &AlphaState,
        empty: &mut EmptyCache,
    ) -> f64 {
        let p = &self.params;
        let eln_pi = expected_ln_pi(sticks, k);
        let mut l = 0.0;
        // E[ln p(z|v)] − E[ln q(z)].
        for c in 0..k {
            l += st.n[c] * eln_pi[c];
        }
        l -= st.rlnr;
        // Sticks: E[ln p(v|α)] − E[ln q(v)].
        let (eln_alpha, e_alpha) = if p.estimate_concentration && k > 1 {
            (digamma(alpha.a) - alpha.b.ln(), alpha.mean)
        } else {
            (alpha.mean.ln(), alpha.mean)
        };
        for &(g1, g2) in sticks {
            let dg = digamma(g1 + g2);
            let elv = digamma(g1) - dg;
            let el1v = digamma(g2) - dg;
            l += eln_alpha + (e_alpha - 1.0) * el1v;
            l -= ln_gamma(g1 + g2) - ln_gamma(g1) - ln_gamma(g2)
                + (g1 - 1.0) * elv
                + (g2 - 1.0) * el1v;
        }
        // α: E[ln p(α)] − E[ln q(α)].
        if p.estimate_concentration && k > 1 {
            let (a0, b0) = (p.concentration_shape, p.concentration_rate);
            l += a0 * b0.ln() - ln_gamma(a0) + (a0 - 1.0) * eln_alpha - b0 * e_alpha;
            l -= alpha.a * alpha.b.ln() - ln_gamma(alpha.a) + (alpha.a - 1.0) * eln_alpha
                - alpha.b * e_alpha;
        }
        // Components.
        let full = p.covariance == CovarianceType::Full;
        for (c, cp) in comps.iter().enumerate() {
            let is_empty = st.is_empty(c, d, full);
            let cached = if is_empty { empty.terms } else { None };
            let t = if let Some(t) = cached {
                t
            } else {
                let t = self.elbo_terms(prior, st, d, c, cp);
                if is_empty {
                    empty.terms = Some(t);
                }
                t
            };
            l += t[0];
            l += t[1];
            l += t[2];
            l -= t[3];
        }
        l
    }

    /// The four ELBO terms of component `c`: `E[ln p(x|z, μ, Λ)]`,
    /// `E[ln p(μ|Λ)]`, `E[ln p(Λ)]` and `E[ln q(μ, Λ)]` (added, added, added,
    /// subtracted in this order).
    pub(super) fn elbo_terms(
        &self,
        prior: &Prior,
        st: &Stats,
        d: usize,
        c: usize,
        cp: &Comp,
    ) -> [f64; 4] {
        let p = &self.params;
        let df = d as f64;
        {
            let nk = st.n[c];
            let sx = &st.sx[c * d..(c + 1) * d];
            match p.covariance {
                CovarianceType::Full => {
                    // Σ r (x − m)(x − m)ᵀ = Sxx − sx mᵀ − m sxᵀ + N m mᵀ.
                    let sxx = &st.sxx[c * d * d..(c + 1) * d * d];
                    let mut scat = vec![0.0; d * d];
                    for a in 0..d {
                        for b in 0..d {
                            scat[a * d + b] =
                                sxx[a * d + b] - sx[a] * cp.mean[b] - cp.mean[a] * sx[b]
                                    + nk * cp.mean[a] * cp.mean[b];
                        }
                    }
                    let w = linv_gram(&cp.linv, d); // W_k = Ψ_k⁻¹
                    let tr_scat = trace_prod(&w, &scat, d);
                    let dm: Vec<f64> = (0..d).map(|j| cp.mean[j] - prior.m0[j]).collect();
                    let q0 = swirl_core::linalg::quad_form(&w, &dm);
                    let tr0 = trace_prod(&w, &prior.psi0, d);
                    // Likelihood.
                    let t0 = 0.5
                        * (nk * (cp.ln_det_prec - df / cp.beta - df * LN_2PI) - cp.nu * tr_scat);
                    // Prior on (μ, Λ).
                    let t1 = 0.5
                        * (df * (prior.beta0 / (2.0 * std::f64::consts::PI)).ln() + cp.ln_det_prec
                            - df * prior.beta0 / cp.beta
                            - prior.beta0 * cp.nu * q0);
                    let t2 = prior.ln_b0 + 0.5 * (prior.nu0 - df - 1.0) * cp.ln_det_prec
                        - 0.5 * cp.nu * tr0;
                    // − E[ln q(μ, Λ)].
                    let ln_b = wishart_ln_b(cp.aux, cp.nu, d);
                    let entropy =
                        -ln_b - 0.5 * (cp.nu - df - 1.0) * cp.ln_det_prec + 0.5 * cp.nu * df;
                    let t3 = 0.5 * cp.ln_det_prec
                        + 0.5 * df * (cp.beta / (2.0 * std::f64::consts::PI)).ln()
                        - 0.5 * df
                        - entropy;
                    [t0, t1, t2, t3]
                }
                CovarianceType::Spherical => {
                    let e_lam = cp.aux;
                    let eln_lam = cp.ln_det_prec / df;
                    let sxx = st.sxx[c];
                    let msq: f64 = cp.mean.iter().map(|v| v * v).sum();
                    let sxm: f64 = sx.iter().zip(&cp.mean).map(|(a, b)| a * b).sum();
                    let scat = sxx - 2.0 * sxm + nk * msq;
                    let dm2: f64 = (0..d).map(|j| (cp.mean[j] - prior.m0[j]).powi(2)).sum();
                    let t0 =
                        0.5 * (nk * (df * eln_lam - df / cp.beta - df * LN_2PI) - e_lam * scat);
                    let t1 = 0.5
                        * (df * (prior.beta0 / (2.0 * std::f64::consts::PI)).ln() + df * eln_lam
                            - df * prior.beta0 / cp.beta
                            - prior.beta0 * e_lam * dm2);
                    let t2 = prior.a0 * prior.b0.ln() - ln_gamma(prior.a0)
                        + (prior.a0 - 1.0) * eln_lam
                        - prior.b0 * e_lam;
                    let (ak, bk) = (e_lam * cp.psi[0], cp.psi[0]);
                    let t3 = 0.5 * df * eln_lam
                        + 0.5 * df * (cp.beta / (2.0 * std::f64::consts::PI)).ln()
                        - 0.5 * df
                        + ak * bk.ln()
                        - ln_gamma(ak)
                        + (ak - 1.0) * eln_lam
                        - bk * e_lam;
                    [t0, t1, t2, t3]
                }
            }
        }
    }
}
