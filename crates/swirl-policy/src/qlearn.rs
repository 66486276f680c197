//! Q-learning on the augmented state `(s, v)` and the greedy policy it learns.
use std::collections::HashMap;
use std::sync::Arc;

use rand::RngExt;
use serde::{Deserialize, Serialize};
use swirl_core::{
    CurvePoint, Env, LearningCurve, Policy, PolicyLearner, PolicyTask, RewardSeq, Stage, Trained,
    evaluate_episodes, seed,
};

use crate::error::{PolicyError, Result};
use crate::features::{RbfRep, SparseFeatures, TabularRep, ValueRep};
use crate::params::{QParams, RateClock, RbfParams, Representation, RewardMode};

/// The representation of a learned [`QPolicy`], serializable.
// One value per policy, built once: boxing the large variant buys nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum RepModel {
    /// A table over (discrete state, stage).
    Tabular(TabularRep),
    /// Gaussian RBF features.
    Rbf(RbfRep),
}

impl RepModel {
    fn n_features(&self) -> usize {
        match self {
            RepModel::Tabular(t) => t.n_features(),
            RepModel::Rbf(r) => r.n_features(),
        }
    }
}

/// Maps the observations of a tabular domain back to discrete state indices,
/// so a tabular policy can act from observations alone (the [`Policy`]
/// interface). Built from the observations met during learning; an
/// observation never met maps to the nearest one met (Euclidean, lowest
/// index on ties).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ObsIndexRecord", into = "ObsIndexRecord")]
pub struct ObsIndex {
    obs_dim: usize,
    states: Vec<usize>,
    obs: Vec<f64>,
    by_hash: HashMap<u64, Vec<u32>>,
}

/// Serialized shape of an [`ObsIndex`]: `(state, observation)` pairs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObsIndexRecord {
    /// Observation dimension.
    pub obs_dim: usize,
    /// `(discrete state, its observation)`.
    pub states: Vec<(usize, Vec<f64>)>,
}

impl TryFrom<ObsIndexRecord> for ObsIndex {
    type Error = PolicyError;
    fn try_from(r: ObsIndexRecord) -> Result<Self> {
        let mut states = Vec::new();
        let mut obs = Vec::new();
        for (s, o) in r.states {
            if o.len() != r.obs_dim {
                return Err(PolicyError::Invalid(format!(
                    "observation of state {s} has {} components, expected {}",
                    o.len(),
                    r.obs_dim
                )));
            }
            states.push(s);
            obs.extend(o);
        }
        Ok(ObsIndex::from_parts(r.obs_dim, states, obs))
    }
}

impl From<ObsIndex> for ObsIndexRecord {
    fn from(i: ObsIndex) -> Self {
        ObsIndexRecord {
            obs_dim: i.obs_dim,
            states: i
                .states
                .iter()
                .enumerate()
                .map(|(p, &s)| (s, i.obs[p * i.obs_dim..(p + 1) * i.obs_dim].to_vec()))
                .collect(),
        }
    }
}

fn hash_obs(o: &[f64]) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for v in o {
        // +0.0 and -0.0 hash alike.
        let b = if *v == 0.0 { 0 } else { v.to_bits() };
        h = seed::splitmix64(h ^ b);
    }
    h
}

impl ObsIndex {
    fn from_parts(obs_dim: usize, states: Vec<usize>, obs: Vec<f64>) -> Self {
        let mut by_hash: HashMap<u64, Vec<u32>> = HashMap::new();
        for p in 0..states.len() {
            by_hash
                .entry(hash_obs(&obs[p * obs_dim..(p + 1) * obs_dim]))
                .or_default()
                .push(p as u32);
        }
        ObsIndex {
            obs_dim,
            states,
            obs,
            by_hash,
        }
    }

    /// Build from a table of observations per state (`seen[s]` marks
    /// which rows are filled). When two states share an observation the
    /// lower state index wins.
    pub fn from_table(obs_dim: usize, table: &[f64], seen: &[bool]) -> Self {
        let mut states = Vec::new();
        let mut obs = Vec::new();
        for (s, &ok) in seen.iter().enumerate() {
            if ok {
                states.push(s);
                obs.extend_from_slice(&table[s * obs_dim..(s + 1) * obs_dim]);
            }
        }
        ObsIndex::from_parts(obs_dim, states, obs)
    }

    /// Number of indexed states.
    pub fn len(&self) -> usize {
        self.states.len()
    }
    /// Whether no state is indexed.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The discrete state of an observation: exact match, else nearest.
    pub fn lookup(&self, o: &[f64]) -> Option<usize> {
        if let Some(c) = self.by_hash.get(&hash_obs(o)) {
            for &p in c {
                let p = p as usize;
                if &self.obs[p * self.obs_dim..(p + 1) * self.obs_dim] == o {
                    return Some(self.states[p]);
                }
            }
        }
        let mut best = (f64::INFINITY, None);
        for p in 0..self.states.len() {
            let d2: f64 = self.obs[p * self.obs_dim..(p + 1) * self.obs_dim]
                .iter()
                .zip(o)
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            if d2 < best.0 {
                best = (d2, Some(self.states[p]));
            }
        }
        best.1
    }
}

/// Everything a greedy Q-policy needs besides the rewards' regions:
/// the representation, the weights and (tabular) the observation index.
/// This is what `swirl train` writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QModel {
    /// The value representation.
    pub representation: RepModel,
    /// Number of actions.
    pub n_actions: usize,
    /// Number of segments `k` of the rewards the policy tracks (0: none).
    pub segments: usize,
    /// Weights, feature-major: `weights[i·n_actions + a]`.
    pub weights: Vec<f64>,
    /// Observation → discrete state, for tabular models.
    pub obs_index: Option<ObsIndex>,
}

impl QModel {
    /// Check shapes.
    pub fn validate(&self) -> Result<()> {
        if self.n_actions == 0 {
            return Err(PolicyError::Invalid(
                "a Q-model needs at least one action".into(),
            ));
        }
        let nf = self.representation.n_features();
        if self.weights.len() != nf * self.n_actions {
            return Err(PolicyError::Invalid(format!(
                "{} weights for {nf} features × {} actions",
                self.weights.len(),
                self.n_actions
            )));
        }
        if self.weights.iter().any(|w| !w.is_finite()) {
            return Err(PolicyError::Numeric(
                "a Q-model weight is not finite".into(),
            ));
        }
        match &self.representation {
            RepModel::Tabular(t) => {
                if self.obs_index.is_none() {
                    return Err(PolicyError::Invalid(
                        "a tabular Q-model needs its observation index".into(),
                    ));
                }
                if t.n_stages != self.segments + 1 {
                    return Err(PolicyError::Invalid(format!(
                        "table has {} stages for {} segments",
                        t.n_stages, self.segments
                    )));
                }
            }
            RepModel::Rbf(r) => {
                if r.segments() != self.segments {
                    return Err(PolicyError::Invalid(format!(
                        "RBF features built for {} segments, model has {}",
                        r.segments(),
                        self.segments
                    )));
                }
            }
        }
        Ok(())
    }
}

/// The greedy policy of a learned Q-function over `(s, v)`. It tracks the
/// stage itself: after `reset` no sub-goal is reached; every observation
/// after the first advances the stage when it lies in the current
/// segment's region (the first observation of an episode is never tested,
/// as in learning). Ties between actions go to the lowest index.
pub struct QPolicy {
    model: QModel,
    rewards: Option<Arc<dyn RewardSeq>>,
    stage: Stage,
    started: bool,
    feats: SparseFeatures,
    q: Vec<f64>,
}

impl std::fmt::Debug for QPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QPolicy")
            .field("model", &self.model)
            .field("stage", &self.stage)
            .finish_non_exhaustive()
    }
}

impl QPolicy {
    /// A policy from a model and the rewards whose regions it tracks
    /// (`None` when the model has no segments).
    pub fn new(model: QModel, rewards: Option<Arc<dyn RewardSeq>>) -> Result<Self> {
        model.validate()?;
        let k = rewards.as_ref().map_or(0, |r| r.n_stages());
        if k != model.segments {
            return Err(PolicyError::Invalid(format!(
                "the policy was learned with {} segments but {k} were given",
                model.segments
            )));
        }
        let q = vec![0.0; model.n_actions];
        Ok(QPolicy {
            model,
            rewards,
            stage: Stage::new(),
            started: false,
            feats: SparseFeatures::with_capacity(64),
            q,
        })
    }
    /// The model (for saving).
    pub fn model(&self) -> &QModel {
        &self.model
    }
    /// The current stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }
    /// `Q(obs, stage, ·)` without changing the policy's stage.
    pub fn q_values(&mut self, obs: &[f64], stage: usize) -> Result<&[f64]> {
        self.compute(obs, stage)?;
        Ok(&self.q)
    }

    fn compute(&mut self, obs: &[f64], stage: usize) -> Result<()> {
        match &self.model.representation {
            RepModel::Tabular(t) => {
                let s = self.model.obs_index.as_ref().and_then(|i| i.lookup(obs));
                t.features(obs, s, stage, &mut self.feats)?;
            }
            RepModel::Rbf(r) => r.features(obs, None, stage, &mut self.feats)?,
        }
        q_values(&self.model.weights, &self.feats, &mut self.q);
        Ok(())
    }
}

impl Policy for QPolicy {
    fn reset(&mut self) {
        self.stage = Stage::new();
        self.started = false;
    }
    fn act(&mut self, obs: &[f64]) -> usize {
        if self.started
            && let Some(r) = &self.rewards
        {
            self.stage.observe(r.as_ref(), obs);
        }
        self.started = true;
        match self.compute(obs, self.stage.reached()) {
            Ok(()) => argmax_first(&self.q),
            // An observation the representation cannot place (wrong length,
            // no indexed state): act 0 rather than panic inside a rollout.
            Err(_) => 0,
        }
    }
}

/// `q[a] = Σᵢ φᵢ·w[i·A + a]`. Each `q[a]` is summed in a register and
/// stored once (zeroing `q` first costs a store-forwarding stall per step).
#[inline]
pub(crate) fn q_values(w: &[f64], f: &SparseFeatures, q: &mut [f64]) {
    let na = q.len();
    if let ([i], [v]) = (f.idx.as_slice(), f.val.as_slice()) {
        let row = &w[*i as usize * na..*i as usize * na + na];
        for a in 0..na {
            q[a] = v * row[a];
        }
        return;
    }
    for a in 0..na {
        let mut s = 0.0;
        for (&i, &v) in f.idx.iter().zip(&f.val) {
            s += v * w[i as usize * na + a];
        }
        q[a] = s;
    }
}

/// The first index of the maximum.
#[inline]
pub fn argmax_first(q: &[f64]) -> usize {
    let mut best = 0;
    for a in 1..q.len() {
        if q[a] > q[best] {
            best = a;
        }
    }
    best
}

/// The ε-greedy behaviour action: uniform with probability `epsilon`,
/// otherwise a maximizer of `q`, ties broken uniformly at random (as RLPy).
/// With `epsilon = 0` and no tie, it is the argmax whatever the RNG.
#[inline]
pub fn behaviour_action(q: &[f64], epsilon: f64, rng: &mut impl rand::Rng) -> usize {
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        return rng.random_range(0..q.len());
    }
    let mut best = 0;
    let mut ties = 1u32;
    for a in 1..q.len() {
        if q[a] > q[best] {
            best = a;
            ties = 1;
        } else if q[a] == q[best] {
            ties += 1;
        }
    }
    if ties == 1 {
        return best;
    }
    let mut pick = rng.random_range(0..ties);
    let m = q[best];
    for a in best..q.len() {
        if q[a] == m {
            if pick == 0 {
                return a;
            }
            pick -= 1;
        }
    }
    best
}

/// Logistic function.
#[inline]
fn logistic(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The shaping potential `Φ(s, v) = c·(j + σ(z/T)) / (k + 1)` where
/// `j` is the number of sub-goals reached, `seg = min(j, k−1)`, `R̄` the
/// local reward averaged over the actions, `z = (R̄ − m)/s` with the
/// segment's reward scale `(m, s)` ([`RewardSeq::potential_scale`]) when
/// `normalize` and the rewards carry one, else `z = R̄`, and `σ` the
/// logistic function. `Φ` lies in `[0, c]`, rises with the local reward
/// inside a segment and jumps up at every sub-goal (from below `j+1` to
/// above it).
pub fn potential(
    rewards: &dyn RewardSeq,
    obs: &[f64],
    stage: Stage,
    n_actions: usize,
    scale: f64,
    temperature: f64,
    normalize: bool,
) -> f64 {
    let seg = stage.segment(rewards.len());
    let k = rewards.n_stages();
    let mut r = 0.0;
    for a in 0..n_actions {
        r += rewards.reward(seg, obs, a);
    }
    r /= n_actions as f64;
    if normalize && let Some((m, s)) = rewards.potential_scale(seg) {
        r = (r - m) / s;
    }
    scale * (stage.reached() as f64 + logistic(r / temperature)) / (k + 1) as f64
}

/// Q-learning (TD(0), ε-greedy) over the augmented state `(s, v)`; with
/// `task.rewards == None` it is plain Q-learning on the true reward.
///
/// Per step `t` from state `(s, v)` with segment `j = v.segment(k)`:
/// choose `a` ε-greedily, step the environment to `s'`, take the reward
/// `r = R_j(s', a)` (mode `Replace`; the segment is the one being pursued
/// when acting, the state the one reached) or
/// `r = r_true + γΦ(s', v') − Φ(s, v)` (mode `Shaping`), advance `v' = v+1`
/// when `s' ∈ ρ_j`, and update
/// `w[·, a] += α/‖φ(s,v)‖₁ · (r + γ·max_b Q(s', v', b) − Q(s, v, a))·φ(s, v)`,
/// with no bootstrap when the episode terminated (bootstrap on truncation).
#[derive(Clone, Debug, Default)]
pub struct QLearner {
    /// Hyper-parameters.
    pub params: QParams,
}

/// Internal conversion of a representation into its serializable form.
trait Wrap: ValueRep + Clone {
    fn wrap(&self) -> RepModel;
}
impl Wrap for TabularRep {
    fn wrap(&self) -> RepModel {
        RepModel::Tabular(self.clone())
    }
}
impl Wrap for RbfRep {
    fn wrap(&self) -> RepModel {
        RepModel::Rbf(self.clone())
    }
}

impl QLearner {
    /// A learner with the given parameters.
    pub fn new(params: QParams) -> Self {
        QLearner { params }
    }

    /// The RBF representation this learner would build for `env` and `k`
    /// segments with `seed` (centres are drawn from
    /// `seed::derive_str(seed, "rbf-centres")`).
    pub fn rbf_for(params: &RbfParams, env: &dyn Env, k: usize, seed: u64) -> Result<RbfRep> {
        let mut rng = seed::rng(seed::derive_str(seed, "rbf-centres"));
        RbfRep::new(params.clone(), env.obs_bounds(), k, &mut rng)
    }

    /// Learn and return the concrete policy and its curve.
    pub fn learn_q(
        &self,
        env: &mut dyn Env,
        task: &PolicyTask<'_>,
    ) -> Result<(QPolicy, LearningCurve)> {
        self.params.validate()?;
        task.budget.validate()?;
        if env.n_actions() == 0 {
            return Err(PolicyError::Invalid(format!(
                "environment `{}` has no actions",
                env.name()
            )));
        }
        let k = match &task.rewards {
            None => 0,
            Some(r) => {
                if r.is_empty() {
                    return Err(PolicyError::Invalid(
                        "the reward sequence has no segments".into(),
                    ));
                }
                let rd = r.region(0).dim();
                if rd != env.obs_dim() {
                    return Err(PolicyError::Invalid(format!(
                        "the rewards' regions have dimension {rd} but `{}` observes {} features",
                        env.name(),
                        env.obs_dim()
                    )));
                }
                r.n_stages()
            }
        };
        let rep = match &self.params.representation {
            Representation::Tabular => Some(()),
            Representation::Auto if env.n_discrete_states().is_some() => Some(()),
            _ => None,
        };
        if rep.is_some() {
            let n = env.n_discrete_states().ok_or_else(|| {
                PolicyError::Invalid(format!(
                    "the tabular representation needs discrete states, which `{}` does not have",
                    env.name()
                ))
            })?;
            self.run(TabularRep::new(n, k + 1)?, env, task, k)
        } else {
            let rp = match &self.params.representation {
                Representation::Rbf(p) => p.clone(),
                _ => RbfParams::default(),
            };
            let rep = QLearner::rbf_for(&rp, env, k, task.seed)?;
            self.run(rep, env, task, k)
        }
    }

    fn run<R: Wrap>(
        &self,
        rep: R,
        env: &mut dyn Env,
        task: &PolicyTask<'_>,
        k: usize,
    ) -> Result<(QPolicy, LearningCurve)> {
        let p = &self.params;
        let na = env.n_actions();
        let dim = env.obs_dim();
        let nf = rep.n_features();
        let mut w = vec![p.initial_q; nf * na];
        let rewards: Option<&dyn RewardSeq> = task.rewards.as_deref();
        let shaping = p.reward_mode == RewardMode::Shaping;
        let gamma = p.discount;
        let budget = task.budget;
        let mut rng = seed::rng(seed::derive_str(task.seed, "q-explore"));
        let train_seed = seed::derive_str(task.seed, "q-episodes");
        let eval_seed = seed::derive_str(task.seed, "eval");
        let mut eval_env = env.clone_box();
        let max_len = env.max_steps().max(1);

        // Observations of discrete states, for the tabular policy's index.
        let n_disc = if R::NEEDS_DISCRETE {
            env.n_discrete_states().unwrap_or(0)
        } else {
            0
        };
        let mut seen = vec![false; n_disc];
        let mut table = vec![0.0; n_disc * dim];
        let note = |env: &dyn Env, seen: &mut [bool], table: &mut [f64]| -> Option<usize> {
            if !R::NEEDS_DISCRETE {
                return None;
            }
            let s = env.discrete_state();
            if let Some(s) = s
                && s < seen.len()
                && !seen[s]
            {
                seen[s] = true;
                let o = env.observation();
                if o.len() == dim {
                    table[s * dim..(s + 1) * dim].copy_from_slice(o);
                }
            }
            s
        };

        let make_policy = |w: &[f64], seen: &[bool], table: &[f64]| -> Result<QPolicy> {
            let model = QModel {
                representation: rep.wrap(),
                n_actions: na,
                segments: k,
                weights: w.to_vec(),
                obs_index: if R::NEEDS_DISCRETE {
                    Some(ObsIndex::from_table(dim, table, seen))
                } else {
                    None
                },
            };
            QPolicy::new(model, task.rewards.clone())
        };

        let mut curve = LearningCurve::default();
        let mut f_cur = SparseFeatures::with_capacity(256);
        let mut f_next = SparseFeatures::with_capacity(256);
        let mut q_cur = vec![0.0; na];
        let mut q_next = vec![0.0; na];
        let pot = |obs: &[f64], st: Stage| -> f64 {
            match rewards {
                Some(rs) if shaping => potential(
                    rs,
                    obs,
                    st,
                    na,
                    p.shaping_scale,
                    p.shaping_temperature,
                    p.shaping_normalize,
                ),
                _ => 0.0,
            }
        };

        let mut episode: u64 = 0;
        let mut ep_len = 0usize;
        env.reset(Some(seed::derive(train_seed, 0)));
        let mut stage = Stage::new();
        let d0 = note(env, &mut seen, &mut table);
        rep.features(env.observation(), d0, 0, &mut f_cur)?;
        q_values(&w, &f_cur, &mut q_cur);
        let mut phi_cur = pot(env.observation(), stage);
        let mut clock = StageClock::new(p, k);

        for t in 0..budget.steps {
            let a = behaviour_action(&q_cur, p.epsilon, &mut rng);
            let out = env.step(a);
            ep_len += 1;
            let truncated = out.truncated || ep_len >= max_len;
            let dn = note(env, &mut seen, &mut table);
            let obs = env.observation();
            let mut next_stage = stage;
            let r = match rewards {
                None => out.reward,
                Some(rs) => {
                    let seg = stage.segment(k);
                    if shaping {
                        next_stage.observe(rs, obs);
                        let phi_next = if out.terminated {
                            0.0
                        } else {
                            pot(obs, next_stage)
                        };
                        let r = out.reward + gamma * phi_next - phi_cur;
                        phi_cur = phi_next;
                        r
                    } else {
                        let r = rs.reward(seg, obs, a);
                        next_stage.observe(rs, obs);
                        r
                    }
                }
            };
            if !r.is_finite() {
                return Err(PolicyError::Numeric(format!(
                    "the learning reward is not finite ({r}) at step {t} (stage {})",
                    stage.reached()
                )));
            }
            let target = if out.terminated {
                r
            } else {
                rep.features(obs, dn, next_stage.reached(), &mut f_next)?;
                q_values(&w, &f_next, &mut q_next);
                let mut m = q_next[0];
                for &x in &q_next[1..] {
                    m = m.max(x);
                }
                r + gamma * m
            };
            clock.reach(next_stage.reached());
            let delta = target - q_cur[a];
            let mut lr = clock.rate(stage.reached());
            if p.l1_normalize {
                let l1 = f_cur.l1();
                if l1 > 0.0 {
                    lr /= l1;
                }
            }
            let step = lr * delta;
            for (&i, &v) in f_cur.idx.iter().zip(&f_cur.val) {
                w[i as usize * na + a] += step * v;
            }
            if out.terminated || truncated {
                curve.learning_successes += (out.terminated && env.success()) as u64;
                episode += 1;
                clock.end_episode(p, episode);
                ep_len = 0;
                env.reset(Some(seed::derive(train_seed, episode)));
                stage = Stage::new();
                let d0 = note(env, &mut seen, &mut table);
                rep.features(env.observation(), d0, 0, &mut f_cur)?;
                phi_cur = pot(env.observation(), stage);
            } else {
                std::mem::swap(&mut f_cur, &mut f_next);
                stage = next_stage;
            }
            q_values(&w, &f_cur, &mut q_cur);

            let done = t + 1;
            if done % budget.eval_every == 0 || done == budget.steps {
                if w.iter().any(|x| !x.is_finite()) {
                    return Err(PolicyError::Numeric(format!(
                        "Q-learning diverged (non-finite weight) before step {done}; lower alpha0"
                    )));
                }
                let mut pol = make_policy(&w, &seen, &table)?;
                let e =
                    evaluate_episodes(eval_env.as_mut(), &mut pol, budget.eval_episodes, eval_seed);
                curve.points.push(CurvePoint {
                    step: done,
                    mean_return: e.mean_return,
                    success_rate: e.success_rate,
                    ended_early: e.ended_early,
                });
            }
        }
        curve.learning_episodes = episode;
        let pol = make_policy(&w, &seen, &table)?;
        Ok((pol, curve))
    }
}

/// The learning rate of each stage under [`QParams::rate_clock`]: per stage,
/// the schedule at the number of finished episodes that reached the stage
/// (stage 0: every episode), or at the run's episode count.
#[derive(Clone, Debug)]
struct StageClock {
    per_stage: bool,
    /// Finished learning episodes that reached each stage `0..=k`.
    reached: Vec<u64>,
    /// The current rate of each stage (before the L1 normalization).
    alphas: Vec<f64>,
    /// The highest stage reached in the current episode.
    top: usize,
}

impl StageClock {
    fn new(p: &QParams, k: usize) -> Self {
        StageClock {
            per_stage: p.rate_clock == RateClock::StageEpisodes,
            reached: vec![0; k + 1],
            alphas: vec![p.learning_rate(0); k + 1],
            top: 0,
        }
    }

    /// The rate of an update made in `stage` (clamped to the last stage).
    #[inline]
    fn rate(&self, stage: usize) -> f64 {
        self.alphas[stage.min(self.alphas.len() - 1)]
    }

    /// The current episode has reached `stage`.
    #[inline]
    fn reach(&mut self, stage: usize) {
        self.top = self.top.max(stage.min(self.alphas.len() - 1));
    }

    /// An episode ended; `episode` is the run's count of finished episodes.
    fn end_episode(&mut self, p: &QParams, episode: u64) {
        for (j, (e, a)) in self
            .reached
            .iter_mut()
            .zip(self.alphas.iter_mut())
            .enumerate()
        {
            if j <= self.top {
                *e += 1;
            }
            *a = p.learning_rate(if self.per_stage { *e } else { episode });
        }
        self.top = 0;
    }
}

impl PolicyLearner for QLearner {
    fn learn(&self, env: &mut dyn Env, task: &PolicyTask<'_>) -> swirl_core::Result<Trained> {
        let (policy, curve) = self.learn_q(env, task)?;
        Ok(Trained {
            policy: Box::new(policy),
            curve,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rates compared exactly where both sides are the same expression; the
    /// schedule at 0 episodes is α₀ to 1e-15 (`α₀·(N₀+1)/(N₀+1)` rounds).
    #[test]
    fn a_stage_first_reached_late_starts_at_alpha0() {
        let p = QParams::grid();
        assert!((p.learning_rate(0) - p.alpha0).abs() <= 1e-15);
        let mut c = StageClock::new(&p, 2);
        for e in 1..=1000 {
            c.reach(0);
            c.end_episode(&p, e);
        }
        assert_eq!(c.rate(0), p.learning_rate(1000));
        assert_eq!(c.rate(1), p.learning_rate(0));
        assert_eq!(c.rate(2), p.learning_rate(0));
        assert_eq!(
            c.rate(7),
            p.learning_rate(0),
            "stages beyond k clamp to the last"
        );
        c.reach(2);
        c.end_episode(&p, 1001);
        assert_eq!(c.rate(0), p.learning_rate(1001));
        assert_eq!(c.rate(1), p.learning_rate(1));
        assert_eq!(c.rate(2), p.learning_rate(1));
        c.reach(1);
        c.end_episode(&p, 1002);
        assert_eq!(c.rate(1), p.learning_rate(2));
        assert_eq!(c.rate(2), p.learning_rate(1));
    }

    #[test]
    fn the_global_clock_counts_every_episode_in_every_stage() {
        let p = QParams {
            rate_clock: RateClock::Episodes,
            ..QParams::grid()
        };
        let mut c = StageClock::new(&p, 3);
        for e in 1..=50 {
            c.end_episode(&p, e);
        }
        for j in 0..=3 {
            assert_eq!(c.rate(j), p.learning_rate(50));
        }
        assert!(c.rate(3) < p.alpha0);
    }
}
