//! The model-based reward learner: MaxEnt-IRL per segment.
use serde::{Deserialize, Serialize};
use swirl_core::{
    Demonstration, Model, RewardLearner, RewardSeq, Segmentation, TabularMdp, TransitionRegion,
};

use crate::discretize::{
    Grid, GridParams, StateLocator, angle_dims, copied_dims, discretize, discretize_for,
};
use crate::error::{Result, RewardError};
use crate::features::{FeatureKind, FeatureMap};
use crate::maxent::{Dynamics, FeatureMatrix, FitOptions, MaxEntProblem, Optimizer, StartMass};
use crate::quadratic::{check_segmentation, columns_of, quadratic_reward, segment_states};
use crate::rewards::{FitSummary, LearnedRewards, LocalReward, RewardScale, SegmentReward};

/// Parameters of the MaxEnt-IRL learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaxEntParams {
    /// Feature map of the linear reward (default [`FeatureKind::Goal`]).
    pub features: FeatureKind,
    /// Optimizer (default L-BFGS with memory 10).
    pub optimizer: Optimizer,
    /// Stop when the per-step feature mismatch `‖(f̄ − E[f])/T̄ − λθ‖_∞` is
    /// at most this (default 1e-4).
    pub tolerance: f64,
    /// Iteration cap (default 500).
    pub max_iters: usize,
    /// Per-step L2 penalty λ on θ (default 1e-2): keeps θ finite and of a
    /// usable scale when the demonstrations' feature counts lie on (or
    /// beyond, after discretization) the edge of what the model can produce,
    /// e.g. when every demonstration takes the one shortest path.
    pub l2: f64,
    /// Discretization of continuous domains (ignored when the model is tabular).
    pub grid: GridParams,
    /// Read the model's angle components ([`crate::discretize::angle_dims`]
    /// that the observation copies) as angles in the features (default true).
    pub angles: bool,
}

impl Default for MaxEntParams {
    fn default() -> Self {
        let o = FitOptions::default();
        MaxEntParams {
            features: FeatureKind::default(),
            optimizer: o.optimizer,
            tolerance: o.tolerance,
            max_iters: o.max_iters,
            l2: o.l2,
            grid: GridParams::default(),
            angles: true,
        }
    }
}

impl MaxEntParams {
    /// The optimizer options.
    pub fn fit_options(&self) -> FitOptions {
        FitOptions {
            optimizer: self.optimizer,
            tolerance: self.tolerance,
            max_iters: self.max_iters,
            l2: self.l2,
        }
    }
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        self.fit_options().validate()?;
        self.grid.validate()?;
        if let FeatureKind::Rbf { per_dim } = self.features
            && per_dim < 2
        {
            return Err(RewardError::param("features.per_dim", "must be at least 2"));
        }
        Ok(())
    }
}

/// The tabular model MaxEnt-IRL runs on: the model's own when it is
/// tabular, else its discretization on `grid`. Validated (rows sum to 1).
pub fn tabular_model(model: &dyn Model, grid: &GridParams) -> Result<TabularMdp> {
    let mdp = match model.tabular() {
        Some(m) => m,
        None => discretize(model, grid)?.mdp,
    };
    mdp.validate()?;
    Ok(mdp)
}

/// Ridge of the goal features' precision (the model-free reward's default).
const GOAL_RIDGE: f64 = 1e-3;

/// The tabular model of [`MaxEntLearner::model_for`].
#[derive(Clone, Debug, PartialEq)]
pub struct LearnModel {
    /// The MDP MaxEnt-IRL runs on.
    pub mdp: TabularMdp,
    /// Its grid, when it discretizes a continuous model.
    pub grid: Option<Grid>,
    /// Observation components the features read as angles.
    pub angles: Vec<usize>,
}

/// MaxEnt-IRL per segment (the paper's model-based Phase II); with
/// [`swirl_core::SingleSegment`]'s one-region segmentation, wrapped in
/// [`swirl_core::StationaryLearner`], it is the whole-demonstration
/// MaxEnt-IRL baseline (one stationary reward, no stage).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaxEntLearner {
    params: MaxEntParams,
}

impl MaxEntLearner {
    /// A learner with checked parameters.
    pub fn new(params: MaxEntParams) -> Result<Self> {
        params.validate()?;
        Ok(MaxEntLearner { params })
    }

    /// The parameters.
    pub fn params(&self) -> &MaxEntParams {
        &self.params
    }

    /// Learn a linear reward for every segment. `model` is required.
    pub fn learn_rewards(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        model: Option<&dyn Model>,
    ) -> Result<LearnedRewards> {
        let model = model.ok_or(RewardError::NoModel)?;
        check_segmentation(demos, segmentation)?;
        let m = self.model_for(model, demos)?;
        self.learn_on_with(demos, segmentation, &m.mdp, &m.angles)
    }

    /// The tabular model [`learn_rewards`](Self::learn_rewards) learns on
    /// for `model` and these demonstrations: the model's own when it is
    /// tabular, else its discretization ([`discretize_for`], fitted to
    /// `demos` by default) with its grid; and the observation components
    /// read as angles.
    pub fn model_for(&self, model: &dyn Model, demos: &[&dyn Demonstration]) -> Result<LearnModel> {
        let angles = if self.params.angles {
            let a = angle_dims(model);
            copied_dims(model)
                .iter()
                .enumerate()
                .filter_map(|(j, k)| k.filter(|_| a[j]))
                .collect()
        } else {
            Vec::new()
        };
        if let Some(m) = model.tabular() {
            m.validate()?;
            return Ok(LearnModel {
                mdp: m,
                grid: None,
                angles,
            });
        }
        let d = discretize_for(model, &self.params.grid, demos)?;
        Ok(LearnModel {
            mdp: d.mdp,
            grid: Some(d.grid),
            angles,
        })
    }

    /// Learn on a given tabular model (whose observations live in the
    /// demonstrations' feature space), no component read as an angle.
    pub fn learn_on(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        mdp: &TabularMdp,
    ) -> Result<LearnedRewards> {
        self.learn_on_with(demos, segmentation, mdp, &[])
    }

    /// [`learn_on`](Self::learn_on) with the observation components
    /// `angles` read as angles by the features.
    pub fn learn_on_with(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        mdp: &TabularMdp,
        angles: &[usize],
    ) -> Result<LearnedRewards> {
        check_segmentation(demos, segmentation)?;
        let dynamics = Dynamics::new(mdp)?;
        let d = demos[0].dim();
        if mdp.obs_dim != d {
            return Err(RewardError::Invalid(format!(
                "the model observes {} features but the demonstrations have {d} columns",
                mdp.obs_dim
            )));
        }
        let mut pooled = Vec::new();
        for demo in demos {
            for t in 0..demo.len() {
                pooled.extend_from_slice(demo.state(t));
            }
        }
        // One map for every segment, or (goal features) one per segment.
        let shared = match self.params.features {
            FeatureKind::Goal => None,
            kind => Some(kind.build_with(&pooled, d, angles)?),
        };
        let standard = FeatureKind::Linear.build(&pooled, d)?;
        let feature_matrix = |map: &FeatureMap| -> Result<FeatureMatrix> {
            let k = map.len();
            let mut fdata = Vec::with_capacity(mdp.n_states * k);
            let mut f = Vec::new();
            for s in 0..mdp.n_states {
                map.eval_into(mdp.observation(s), &mut f);
                fdata.extend_from_slice(&f);
            }
            FeatureMatrix::state(mdp.n_states, mdp.n_actions, k, fdata)
        };
        let shared_features = shared.as_ref().map(&feature_matrix).transpose()?;
        let locator = StateLocator::new(mdp)?;
        let located: Vec<Vec<Vec<(usize, f64)>>> = demos
            .iter()
            .map(|demo| {
                (0..demo.len())
                    .map(|t| locator.locate(demo.state(t)))
                    .collect()
            })
            .collect();
        let options = self.params.fit_options();
        let mut segments = Vec::with_capacity(segmentation.len());
        for (j, region) in segmentation.regions.iter().enumerate() {
            let states = segment_states(demos, segmentation, j);
            let own = match &shared {
                Some(_) => None,
                None => {
                    let internal = || RewardError::Invalid("goal features: internal shape".into());
                    let LocalReward::Quadratic { mean, precision } =
                        quadratic_reward(&states, d, region.center(), GOAL_RIDGE)
                            .map_err(|e| RewardError::segment(j, e.to_string()))?
                    else {
                        return Err(internal());
                    };
                    let FeatureMap::Linear { center, scale } = standard.clone() else {
                        return Err(internal());
                    };
                    let map = FeatureMap::goal(mean, precision, center, scale, angles.to_vec())?;
                    let fm = feature_matrix(&map)?;
                    Some((map, fm))
                }
            };
            let (map, features) = match (&shared, &shared_features, &own) {
                (Some(m), Some(f), _) => (m, f),
                (_, _, Some((m, f))) => (m, f),
                _ => return Err(RewardError::Invalid("goal features: internal shape".into())),
            };
            let (reward, fit) = self.fit_segment(
                j,
                demos,
                segmentation,
                &located,
                &dynamics,
                features,
                map,
                &options,
                &mdp.terminal,
            )?;
            let scale = RewardScale::over_states(&reward, &states, d);
            segments.push(SegmentReward {
                region: region.clone(),
                reward,
                fit: Some(fit),
                scale,
                quality: None,
            });
        }
        LearnedRewards::new("maxent", columns_of(demos, segmentation), segments)
    }

    fn fit_segment(
        &self,
        j: usize,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        located: &[Vec<Vec<(usize, f64)>>],
        dynamics: &Dynamics,
        features: &FeatureMatrix,
        map: &FeatureMap,
        options: &FitOptions,
        terminal: &[bool],
    ) -> Result<(LocalReward, FitSummary)> {
        let k = features.n_features();
        let n = demos.len() as f64;
        let mut empirical = vec![0.0; k];
        let mut starts = Vec::with_capacity(demos.len());
        let mut states = 0;
        for i in 0..demos.len() {
            let range = segmentation.segment_ranges(i)[j].clone();
            states += range.len();
            for t in range.clone() {
                for &(s, w) in &located[i][t] {
                    for (e, fv) in empirical.iter_mut().zip(features.row(s)) {
                        *e += w * fv / n;
                    }
                }
            }
            starts.push(StartMass {
                length: range.len(),
                mass: located[i][range.start]
                    .iter()
                    .map(|&(s, w)| (s, w / n))
                    .collect(),
            });
        }
        if states < k {
            return Err(RewardError::segment(
                j,
                format!("{states} states, fewer than the {k} reward features"),
            ));
        }
        let problem = MaxEntProblem::new(dynamics, features, empirical, starts)
            .map_err(|e| RewardError::segment(j, e.to_string()))?;
        let fit = problem
            .fit(options, None)
            .map_err(|e| RewardError::segment(j, e.to_string()))?;
        let diag = located_diagnostics(demos.len(), segmentation, located, features, terminal, j);
        let tbar = problem.mean_length().max(1.0);
        let rel = |v: &mut dyn Iterator<Item = (usize, f64)>| {
            v.map(|(i, x)| x.abs() / diag.spread[i])
                .fold(0.0f64, f64::max)
        };
        let gap_rel = rel(&mut fit
            .empirical
            .iter()
            .zip(&fit.expected)
            .map(|(e, x)| (e - x) / tbar)
            .enumerate());
        let slack_rel = rel(&mut fit.theta.iter().map(|t| options.l2 * t).enumerate());
        let summary = FitSummary {
            states,
            horizon: problem.horizon(),
            model_states: dynamics.n_states(),
            iterations: fit.iterations,
            converged: fit.converged,
            gap: fit.gap,
            gap_rel: Some(gap_rel),
            slack_rel: Some(slack_rel),
            cell_moves: diag.cell_moves,
            terminal_share: Some(diag.terminal_share),
        };
        Ok((
            LocalReward::Linear {
                theta: fit.theta,
                features: map.clone(),
            },
            summary,
        ))
    }
}

/// What the demonstrations look like on the model, for one segment.
struct LocatedDiagnostics {
    /// Standard deviation of every feature over the segment's located
    /// states (1 where it is below 1e-6·(1 + |mean|): a feature the
    /// demonstrations hold constant is measured in its own units).
    spread: Vec<f64>,
    /// Share of the segment's steps whose located states change (`None`
    /// for a segment of single-state sub-trajectories).
    cell_moves: Option<f64>,
    /// Share of the segment's located weight on terminal states.
    terminal_share: f64,
}

fn located_diagnostics(
    n_demos: usize,
    segmentation: &Segmentation,
    located: &[Vec<Vec<(usize, f64)>>],
    features: &FeatureMatrix,
    terminal: &[bool],
    j: usize,
) -> LocatedDiagnostics {
    let k = features.n_features();
    let (mut w_sum, mut term) = (0.0, 0.0);
    let mut mean = vec![0.0; k];
    let mut sq = vec![0.0; k];
    let (mut steps, mut moves) = (0usize, 0usize);
    for (i, loc) in located.iter().enumerate().take(n_demos) {
        let range = segmentation.segment_ranges(i)[j].clone();
        for t in range.clone() {
            for &(s, w) in &loc[t] {
                w_sum += w;
                if terminal[s] {
                    term += w;
                }
                for (q, f) in features.row(s).iter().enumerate() {
                    mean[q] += w * f;
                    sq[q] += w * f * f;
                }
            }
            if t + 1 < range.end {
                steps += 1;
                moves += usize::from(loc[t] != loc[t + 1]);
            }
        }
    }
    let w_sum = w_sum.max(f64::MIN_POSITIVE);
    let spread = (0..k)
        .map(|q| {
            let m = mean[q] / w_sum;
            let sd = (sq[q] / w_sum - m * m).max(0.0).sqrt();
            if sd > 1e-6 * (1.0 + m.abs()) { sd } else { 1.0 }
        })
        .collect();
    LocatedDiagnostics {
        spread,
        cell_moves: (steps > 0).then(|| moves as f64 / steps as f64),
        terminal_share: (term / w_sum).clamp(0.0, 1.0),
    }
}

impl RewardLearner for MaxEntLearner {
    fn learn(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        model: Option<&dyn Model>,
    ) -> swirl_core::Result<Option<Box<dyn RewardSeq>>> {
        Ok(Some(Box::new(self.learn_rewards(
            demos,
            segmentation,
            model,
        )?)))
    }
}
