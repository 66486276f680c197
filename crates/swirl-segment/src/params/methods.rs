//! The plain pipeline, the pruning rule, one field from text, and validation.
use super::*;

impl SegmentParams {
    /// The plain pipeline as the authors ran it: stacked windows, no column
    /// screening, ν₀ = 2d + 1, truncation 50, the 90% weight cut, no merging,
    /// no end-of-demonstration transitions, full covariances and a time
    /// DP-GMM in every state cluster, ρ = 0.9, every transition shapes the
    /// region and the reported time is the first entry.
    pub fn plain() -> Self {
        SegmentParams {
            representation: Representation::Stacked,
            drop_velocity_columns: false,
            drop_white_columns: false,
            truncation: 50,
            dof: Dof::TwoDPlus1,
            weight_mass: 0.9,
            merge: false,
            merge_fixed_point: None,
            merge_fixed_point_damping: None,
            merge_union_each_ratio: None,
            seed_ensemble: 1,
            end_transitions: false,
            transition_covariance: CovarianceType::Full,
            transition_leader_init: None,
            transition_prior_sd_1d: None,
            time_split: TimeSplit::Always,
            time_split_normalized: false,
            time_split_normalized_1d: false,
            prune: Some(0.9),
            representative: false,
            end_representative: false,
            end_representative_1d: false,
            slow_representative_1d: false,
            arrival_slowdown_1d: None,
            arrival_slowdown_nd: None,
            denoise_ratio: None,
            denoise_dwell: None,
            pause_after_ramp: None,
            own_transitions: false,
            entry_kept_columns: false,
            ordered_representatives: false,
            trim_dwell: false,
            two_law_time: None,
            ..Default::default()
        }
    }

    /// The pruning fraction for `n` demonstrations and the minimum number of
    /// demonstrations a kept cluster must hold.
    pub fn prune_rule(&self, n: usize) -> (f64, usize) {
        let rho = self
            .prune
            .unwrap_or_else(|| (1.0 - 1.0 / n as f64).clamp(0.5, 0.8));
        let need = ((rho * n as f64) - 1e-9).ceil().max(1.0) as usize;
        let need = if self.prune.is_none() {
            need.max(n.min(2))
        } else {
            need
        };
        (rho, need.min(n).max(1))
    }

    /// These parameters with one field set from text (`swirl segment --set
    /// FIELD=VALUE`): the value is JSON (`3.2`, `null`, `[0.85, 0.4]`), and
    /// a bare word that is not JSON is a string (`always`). The error is one
    /// line: the field is unknown, or the value does not fit it. Does not
    /// [`validate`](Self::validate).
    pub fn with_field(self, field: &str, value: &str) -> std::result::Result<Self, String> {
        let mut all = serde_json::to_value(self).map_err(|e| e.to_string())?;
        if REMOVED_FIELDS.contains(&field) {
            return Err(removed_message(field));
        }
        let Some(slot) = all.as_object_mut().and_then(|o| o.get_mut(field)) else {
            return Err(format!(
                "`{field}` is not a field of the Phase I parameters"
            ));
        };
        *slot = serde_json::from_str(value)
            .unwrap_or_else(|_| serde_json::Value::String(value.to_string()));
        serde_json::from_value(all).map_err(|e| e.to_string())
    }

    /// Check every field; called by [`TscSegmenter::new`](crate::TscSegmenter::new).
    pub fn validate(&self) -> Result<()> {
        let pos = SegmentError::require_positive;
        // An optional factor of at least 1.
        let factor = |name: &'static str, v: Option<f64>| match v {
            Some(f) if !(f.is_finite() && f >= 1.0) => {
                Err(SegmentError::param(name, "must be a factor of at least 1"))
            }
            _ => Ok(()),
        };
        if self.window == 0 {
            return Err(SegmentError::param("window", "must be at least 1"));
        }
        if self.window > 64 {
            return Err(SegmentError::param("window", "must be at most 64"));
        }
        if self.two_law_margin.is_some_and(|p| !(p > 0.0 && p < 1.0)) {
            return Err(SegmentError::param(
                "two_law_margin",
                "must be a probability strictly between 0 and 1",
            ));
        }
        if self.two_law_time == Some(0) {
            return Err(SegmentError::param(
                "two_law_time",
                "must be at least 1 step",
            ));
        }
        if !(self.velocity_r2 > 0.0 && self.velocity_r2 <= 1.0) {
            return Err(SegmentError::param("velocity_r2", "must be in (0, 1]"));
        }
        if !(self.white_autocorrelation.abs() < 1.0) {
            return Err(SegmentError::param(
                "white_autocorrelation",
                "must be in (-1, 1)",
            ));
        }
        if let Kernel::Rbf { gamma: Some(g) } = self.kernel {
            pos("gamma", g)?;
        }
        if self.kpca_components == Some(0) {
            return Err(SegmentError::param("kpca_components", "must be at least 1"));
        }
        if self.kpca_landmarks == 0 {
            return Err(SegmentError::param("kpca_landmarks", "must be at least 1"));
        }
        if self.truncation == 0 {
            return Err(SegmentError::param("truncation", "must be at least 1"));
        }
        pos("concentration", self.concentration)?;
        pos("concentration_shape", self.concentration_shape)?;
        pos("concentration_rate", self.concentration_rate)?;
        if let Dof::Value(v) = self.dof
            && !v.is_finite()
        {
            return Err(SegmentError::param("dof", "must be finite"));
        }
        if !(self.weight_mass > 0.0 && self.weight_mass <= 1.0) {
            return Err(SegmentError::param("weight_mass", "must be in (0, 1]"));
        }
        pos("tol", self.tol)?;
        if self.max_iter == 0 {
            return Err(SegmentError::param("max_iter", "must be at least 1"));
        }
        pos("merge_threshold", self.merge_threshold)?;
        if let Some((c, sh)) = self.merge_smooth_pass
            && !(c.is_finite() && (-1.0..=1.0).contains(&c) && sh.is_finite() && sh >= 0.0)
        {
            return Err(SegmentError::param(
                "merge_smooth_pass",
                "needs a cosine in [-1, 1] and a share >= 0",
            ));
        }
        if self.seed_ensemble == 0 {
            return Err(SegmentError::param("seed_ensemble", "needs at least 1 run"));
        }
        if let Some((lambda, _)) = self.merge_fixed_point_damping
            && !(lambda.is_finite() && lambda > 0.0)
        {
            return Err(SegmentError::param(
                "merge_fixed_point_damping",
                "needs a finite ridge > 0",
            ));
        }
        if let Some(share) = self.merge_smooth_pass_turns
            && !(share.is_finite() && (0.0..=1.0).contains(&share))
        {
            return Err(SegmentError::param(
                "merge_smooth_pass_turns",
                "must be a share in [0, 1]",
            ));
        }
        factor("pause_after_ramp", self.pause_after_ramp)?;
        if let Some((rho, gamma)) = self.pause_after_ramp_start
            && !(rho.is_finite() && rho > 0.0 && gamma.is_finite() && gamma > 0.0)
        {
            return Err(SegmentError::param(
                "pause_after_ramp_start",
                "both shares must be positive",
            ));
        }
        if !(1..=2).contains(&self.merge_order) {
            return Err(SegmentError::param("merge_order", "must be 1 or 2"));
        }
        if self.merge_context == 0 {
            return Err(SegmentError::param("merge_context", "must be at least 1"));
        }
        pos("transition_prior_sd", self.transition_prior_sd)?;
        if let Some((r, w)) = self.denoise_wide {
            pos("denoise_wide", r)?;
            if w < 3 || w.is_multiple_of(2) {
                return Err(SegmentError::param(
                    "denoise_wide",
                    "its width must be odd and at least 3",
                ));
            }
        }
        if let Some(c) = self.denoise_dwell {
            pos("denoise_dwell", c)?;
        }
        if let Some(r) = self.denoise_ratio {
            pos("denoise_ratio", r)?;
            if self.denoise_width < 3 || self.denoise_width.is_multiple_of(2) {
                return Err(SegmentError::param(
                    "denoise_width",
                    "must be odd and at least 3",
                ));
            }
        }
        if let Some(r) = self.merge_union_each_ratio {
            pos("merge_union_each_ratio", r)?;
        }
        if let Some(z) = self.merge_union_each {
            pos("merge_union_each", z)?;
        }
        if let Some(sd) = self.transition_prior_sd_1d {
            pos("transition_prior_sd_1d", sd)?;
        }
        pos("transition_mean_precision", self.transition_mean_precision)?;
        if let Some(r) = self.prune
            && !(r > 0.0 && r <= 1.0)
        {
            return Err(SegmentError::param(
                "prune",
                format!("must be in (0, 1], got {r}"),
            ));
        }
        if !(self.region_ridge >= 0.0 && self.region_ridge.is_finite()) {
            return Err(SegmentError::param(
                "region_ridge",
                "must be >= 0 and finite",
            ));
        }
        pos("dwell_radius", self.dwell_radius)?;
        pos("dwell_max_trend", self.dwell_max_trend)?;
        pos("dwell_max_trend_each", self.dwell_max_trend_each)?;
        if let Some(f) = self.dwell_max_drift {
            pos("dwell_max_drift", f)?;
        }
        pos("dwell_max_spread", self.dwell_max_spread)?;
        if let Some(f) = self.dwell_spread_each {
            pos("dwell_spread_each", f)?;
        }
        if self.pause_min_steps == Some(0) {
            return Err(SegmentError::param("pause_min_steps", "must be at least 1"));
        }
        if let Some(r) = self.arrival_radius {
            pos("arrival_radius", r)?;
        }
        if let Some(f) = self.arrival_noise {
            pos("arrival_noise", f)?;
        }
        if let Some(f) = self.arrival_slowdown_1d {
            pos("arrival_slowdown_1d", f)?;
        }
        if let Some(f) = self.arrival_slowdown_nd {
            pos("arrival_slowdown_nd", f)?;
        }
        if self.dwell_min_steps < 3 || self.dwell_start_steps < 3 {
            return Err(SegmentError::param(
                "dwell_min_steps",
                "must be at least 3 (also dwell_start_steps)",
            ));
        }
        if !(self.region_probability > 0.0 && self.region_probability < 1.0) {
            return Err(SegmentError::param(
                "region_probability",
                "must be in (0, 1)",
            ));
        }
        Ok(())
    }
}
