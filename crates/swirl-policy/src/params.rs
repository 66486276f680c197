//! Hyper-parameters of the Q-learner and of its value representations.
//!
//! Defaults are the ones the authors ran (RLPy's Q-learning, see
//! `docs/POLICY.md`): discount 0.9, ε = 0.3, the Boyan learning-rate
//! schedule `α = α₀·(N₀+1)/(N₀+(episode+1)^1.1)` divided by the L1 norm of
//! the active features, α₀ = 0.1 and N₀ = 100 on grids ([`QParams::grid`],
//! also `Default`), α₀ = 0.7 and N₀ = 700 with 1000 Gaussian RBFs on the
//! car ([`QParams::car`]).
use serde::{Deserialize, Serialize};

use crate::error::{PolicyError, Result};

/// How the learned local rewards enter the learning signal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardMode {
    /// The paper's mode: the reward of a step is the current segment's local
    /// reward `R_j(s', a)` (the true reward is not used for learning).
    #[default]
    Replace,
    /// Potential-based shaping (Ng, Harada, Russell 1999): the reward is the
    /// true reward plus `γ·Φ(s', v') − Φ(s, v)`, with the potential `Φ`
    /// built from the local rewards. Leaves the optimal policies of the
    /// task unchanged.
    Shaping,
}

/// How the stage `v` enters the RBF value function.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum StageEncoding {
    /// The reference encoding: `v ∈ {0,1}ᵏ` is appended to the state as `k`
    /// extra input dimensions of the RBFs (centres uniform in `[0, 1]` on
    /// them), one weight vector over the joint `(s, v)`. With the reference
    /// stage width (1/25) a centre serves a stage only when all `k` of its
    /// stage coordinates are within 0.16 of the stage's indicator, about
    /// `0.16ᵏ` of the centres, so with several segments the value function
    /// degenerates to a nearest-centre table (docs/POLICY.md).
    Concatenate,
    /// One block of weights per stage over RBFs of `s` alone (the centres
    /// are shared by the blocks): `Q(s, v, a) = w_{stage(v), a} · φ(s)`, a
    /// value function over the joint `(s, v)` with every centre serving
    /// every stage. The default: with no segments it is plain Q-learning's
    /// representation, so SWIRL and the baselines get the same resolution.
    #[default]
    Blocks,
    /// One block of weights for every stage, `Q(s, v, a) = w_a · φ(s)`: the
    /// value function ignores the stage (the stage still moves the reward
    /// and the learning rate's clock). An ablation, to measure what the
    /// per-stage blocks cost or buy; with it the policy is stationary, so a
    /// task that needs different actions in one place before and after a
    /// sub-goal cannot be learned.
    Shared,
}

/// The learning-rate schedule.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LearningRate {
    /// RLPy's "boyan" schedule `α₀·(N₀+1)/(N₀+(episode+1)^1.1)`, where
    /// `episode` counts finished learning episodes.
    #[default]
    Boyan,
    /// A constant `α₀`.
    Constant,
}

/// What the learning-rate schedule counts as its `episode`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RateClock {
    /// The finished learning episodes that reached the stage of the state
    /// being updated. Stage 0 is reached by every episode, so with no
    /// segments (plain Q-learning) this is [`RateClock::Episodes`] exactly;
    /// a later stage's values get the schedule as if their problem began
    /// when the stage was first reached (docs/POLICY.md, *The rate's clock in
    /// a late stage*).
    #[default]
    StageEpisodes,
    /// Every finished learning episode of the run, whatever the stage (RLPy's
    /// count, written for one problem).
    Episodes,
}

/// Parameters of the Gaussian RBF representation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RbfParams {
    /// Number of centres, drawn uniformly in the observation bounds
    /// (and in `[0, 1]` on the stage dimensions under
    /// [`StageEncoding::Concatenate`]). Default 1000 (the authors' car).
    pub n_centres: usize,
    /// Width of every Gaussian along dimension `d` is `range_d / width_divisor`.
    /// Default 25 (the authors' "range divided by 25").
    pub width_divisor: f64,
    /// Width on the stage dimensions (range `[0, 1]`); `None` = `1 / width_divisor`.
    pub stage_width: Option<f64>,
    /// Divide the features by their sum (default true, as the authors did).
    pub normalize: bool,
    /// Truncation radius in widths: a centre contributes only when the
    /// scaled distance `‖(x − μ)/σ‖` is at most `cutoff`, so every dropped
    /// Gaussian is below `exp(−cutoff²/2)` (default 4: 3.4e-4). When no
    /// centre is within the cutoff the nearest centre gets feature 1 (the
    /// limit of normalized Gaussians far from every centre).
    pub cutoff: f64,
    /// How the stage enters the value function.
    pub encoding: StageEncoding,
}

impl Default for RbfParams {
    fn default() -> Self {
        RbfParams {
            n_centres: 1000,
            width_divisor: 25.0,
            stage_width: None,
            normalize: true,
            cutoff: 4.0,
            encoding: StageEncoding::Blocks,
        }
    }
}

impl RbfParams {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        if self.n_centres == 0 || self.n_centres > u32::MAX as usize {
            return Err(PolicyError::param(
                "n_centres",
                "must be positive (and below 2^32)",
            ));
        }
        if !(self.width_divisor > 0.0) || !self.width_divisor.is_finite() {
            return Err(PolicyError::param(
                "width_divisor",
                format!("must be positive and finite, got {}", self.width_divisor),
            ));
        }
        if let Some(w) = self.stage_width
            && (!(w > 0.0) || !w.is_finite())
        {
            return Err(PolicyError::param(
                "stage_width",
                format!("must be positive and finite, got {w}"),
            ));
        }
        if !(self.cutoff >= 1.0) || !self.cutoff.is_finite() {
            return Err(PolicyError::param(
                "cutoff",
                format!("must be finite and at least 1 width, got {}", self.cutoff),
            ));
        }
        Ok(())
    }
}

/// Which value representation the learner uses.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Representation {
    /// Tabular when the environment has discrete states, else RBF with
    /// default [`RbfParams`].
    #[default]
    Auto,
    /// A table over (discrete state, stage, action); needs
    /// `Env::discrete_state`.
    Tabular,
    /// Gaussian RBF linear function approximation.
    Rbf(RbfParams),
}

/// Parameters of Q-learning on the augmented state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QParams {
    /// Discount factor γ ∈ [0, 1). Default 0.9 (the authors' grid and car).
    pub discount: f64,
    /// Exploration probability ε ∈ [0, 1] of the ε-greedy behaviour policy.
    /// Default 0.3 (the authors' prototypes).
    pub epsilon: f64,
    /// Initial learning rate α₀ > 0 (0 freezes the values). Default 0.1 (grid).
    pub alpha0: f64,
    /// N₀ of the Boyan schedule, ≥ 0. Default 100 (grid).
    pub n0: f64,
    /// The learning-rate schedule. Default Boyan.
    pub schedule: LearningRate,
    /// What the schedule's `episode` counts. Default
    /// [`RateClock::StageEpisodes`] (the same as RLPy's count with no segments).
    pub rate_clock: RateClock,
    /// Divide the learning rate by the L1 norm of the active features
    /// (RLPy does; 1 for tabular and normalized RBF features). Default true.
    pub l1_normalize: bool,
    /// Initial value of every weight (every `Q` for tabular). Default 0, as RLPy.
    pub initial_q: f64,
    /// How the learned rewards are used. Default [`RewardMode::Replace`].
    pub reward_mode: RewardMode,
    /// Scale `c` of the shaping potential `Φ = c·(j + σ(R̄_j(s)/T))/(k+1)`
    /// (so `0 ≤ Φ ≤ c`). Default 0.5: half the success reward of the
    /// 0/1 tasks; much larger potentials let the per-step `(γ−1)Φ` and the
    /// terminal `−Φ` swamp the true reward.
    pub shaping_scale: f64,
    /// Temperature `T` of the shaping potential's logistic squash. Default 1.
    pub shaping_temperature: f64,
    /// Standardize each segment's local reward by its scale over the
    /// segment's demonstration states ([`swirl_core::RewardSeq::potential_scale`])
    /// before the squash, when the rewards carry it. Default true: without
    /// it the squash saturates on rewards of large scale (docs/POLICY.md).
    pub shaping_normalize: bool,
    /// The value representation. Default [`Representation::Auto`].
    pub representation: Representation,
}

impl Default for QParams {
    fn default() -> Self {
        QParams::grid()
    }
}

impl QParams {
    /// The authors' grid settings: tabular, α₀ = 0.1, N₀ = 100, ε = 0.3, γ = 0.9.
    pub fn grid() -> Self {
        QParams {
            discount: 0.9,
            epsilon: 0.3,
            alpha0: 0.1,
            n0: 100.0,
            schedule: LearningRate::Boyan,
            rate_clock: RateClock::StageEpisodes,
            l1_normalize: true,
            initial_q: 0.0,
            reward_mode: RewardMode::Replace,
            shaping_scale: 0.5,
            shaping_temperature: 1.0,
            shaping_normalize: true,
            representation: Representation::Auto,
        }
    }

    /// The authors' car settings: 1000 RBFs, α₀ = 0.7, N₀ = 700, ε = 0.3, γ = 0.9.
    pub fn car() -> Self {
        QParams {
            alpha0: 0.7,
            n0: 700.0,
            representation: Representation::Rbf(RbfParams::default()),
            ..QParams::grid()
        }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<()> {
        let unit = |name: &'static str, v: f64, hi_open: bool| {
            let ok = v >= 0.0 && if hi_open { v < 1.0 } else { v <= 1.0 };
            if ok {
                Ok(())
            } else {
                Err(PolicyError::param(
                    name,
                    format!(
                        "must be in [0, 1{}, got {v}",
                        if hi_open { ")" } else { "]" }
                    ),
                ))
            }
        };
        unit("discount", self.discount, true)?;
        unit("epsilon", self.epsilon, false)?;
        if !(self.alpha0 >= 0.0) || !self.alpha0.is_finite() {
            return Err(PolicyError::param(
                "alpha0",
                format!("must be finite and non-negative, got {}", self.alpha0),
            ));
        }
        if !(self.n0 >= 0.0) || !self.n0.is_finite() {
            return Err(PolicyError::param(
                "n0",
                format!("must be finite and non-negative, got {}", self.n0),
            ));
        }
        if !self.initial_q.is_finite() {
            return Err(PolicyError::param("initial_q", "must be finite"));
        }
        if !self.shaping_scale.is_finite() {
            return Err(PolicyError::param("shaping_scale", "must be finite"));
        }
        if !(self.shaping_temperature > 0.0) || !self.shaping_temperature.is_finite() {
            return Err(PolicyError::param(
                "shaping_temperature",
                format!("must be positive, got {}", self.shaping_temperature),
            ));
        }
        if let Representation::Rbf(r) = &self.representation {
            r.validate()?;
        }
        Ok(())
    }

    /// The learning rate for `episode` finished episodes, before the L1 normalization.
    #[inline]
    pub fn learning_rate(&self, episode: u64) -> f64 {
        match self.schedule {
            LearningRate::Constant => self.alpha0,
            LearningRate::Boyan => {
                self.alpha0 * (self.n0 + 1.0) / (self.n0 + ((episode + 1) as f64).powf(1.1))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        QParams::default().validate().unwrap();
        QParams::car().validate().unwrap();
        let p = QParams {
            discount: 1.0,
            ..QParams::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("`discount`"));
        let p = QParams {
            representation: Representation::Rbf(RbfParams {
                n_centres: 0,
                ..RbfParams::default()
            }),
            ..QParams::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("n_centres"));
    }
    #[test]
    fn boyan_schedule_matches_formula() {
        let p = QParams::grid();
        assert!((p.learning_rate(0) - 0.1).abs() < 1e-15);
        let e = 9u64;
        let want = 0.1 * 101.0 / (100.0 + 10f64.powf(1.1));
        assert!((p.learning_rate(e) - want).abs() < 1e-15);
    }
    #[test]
    fn unknown_fields_are_rejected() {
        let e = serde_json::from_str::<QParams>("{\"discount\":0.5,\"gama\":1}").unwrap_err();
        assert!(e.to_string().contains("gama"), "{e}");
        let p: QParams = serde_json::from_str("{\"epsilon\":0.1}").unwrap();
        assert_eq!(p.epsilon, 0.1);
        assert_eq!(p.discount, 0.9);
    }
}
