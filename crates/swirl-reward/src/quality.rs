//! Reward quality without Q-learning: does the policy a local reward
//! induces reach the segment's sub-goal?
//!
//! For one segment, [`reach_quality`] solves two rewards on the same tabular
//! model (the exact one of a grid world, or the discretization MaxEnt-IRL
//! learns on) by discounted value iteration and rolls their greedy policies
//! out in the real environment from the segment's own start states:
//!
//! - the **learned** reward `R_j(s)` on every model state; terminal states
//!   and the states whose observation lies in the segment's region are
//!   absorbing and keep earning their reward (the segment ends at its
//!   region, as Phase III switches to the next local reward there);
//! - the **task** reward: 1 in every model state whose observation lies in
//!   the segment's region, 0 elsewhere, with those states absorbing (so the
//!   policy reaches the region as soon and as surely as the model allows)
//!   and terminal states absorbing at 0.
//!
//! Beside them, the demonstrator's **replay**: each demonstration's own
//! recorded actions from the segment's start to the end of the
//! demonstration, open loop. Every figure is the share of rollouts (all
//! starts × `rollouts` noise seeds each) whose observation enters the
//! region (`TransitionRegion::contains`) within `horizon` steps, before the
//! environment ends the episode. A rollout that starts inside the region
//! counts as reaching it.
use serde::{Deserialize, Serialize};
use swirl_core::{Env, TabularMdp, TransitionRegion, seed};

use crate::discretize::{Grid, StateLocator};
use crate::error::{Result, RewardError};
use crate::rewards::LocalReward;

/// Parameters of the reach check.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QualityParams {
    /// Rollouts per start state (environment noise differs between them).
    pub rollouts: usize,
    /// The rollout horizon is this times the segment's longest
    /// sub-trajectory (at least 1 step).
    pub horizon_factor: f64,
    /// Discount of the value iteration that solves both rewards.
    pub discount: f64,
    /// Seed of the environment noise.
    pub seed: u64,
}

impl Default for QualityParams {
    fn default() -> Self {
        QualityParams {
            rollouts: 10,
            horizon_factor: 2.0,
            discount: 0.99,
            seed: 0,
        }
    }
}

impl QualityParams {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        if self.rollouts == 0 {
            return Err(RewardError::param("quality.rollouts", "must be positive"));
        }
        if !(self.horizon_factor > 0.0) || !self.horizon_factor.is_finite() {
            return Err(RewardError::param(
                "quality.horizon_factor",
                "must be finite and positive",
            ));
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(RewardError::param("quality.discount", "must be in (0, 1)"));
        }
        Ok(())
    }
}

/// One start of a segment: the full environment state there and the
/// demonstrator's actions from it (to the end of its demonstration).
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentStart {
    /// Full simulator state (`Env::set_state`).
    pub state: Vec<f64>,
    /// The demonstrator's recorded actions from this state on, when known.
    pub actions: Option<Vec<usize>>,
}

/// The reach figures of one segment (shares in `[0, 1]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachQuality {
    /// Rollout horizon (steps).
    pub horizon: usize,
    /// Rollouts per figure (starts × rollouts per start).
    pub rollouts: usize,
    /// States of the model the rewards were solved on.
    pub model_states: usize,
    /// Share reaching the region under the learned reward's greedy policy.
    pub learned: f64,
    /// Share reaching it under the task reward's greedy policy on the same model.
    pub task: f64,
    /// Share reaching it on the demonstrator's open-loop replay (`None`
    /// when the demonstrations carry no actions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replay: Option<f64>,
}

/// Discounted value iteration for the state reward `reward` over `iters`
/// sweeps from `V = 0`; `absorbing` states loop on themselves whatever the
/// action. Returns `Q(s, a)`, row-major `|S| × |A|`.
pub fn greedy_values(
    mdp: &TabularMdp,
    reward: &[f64],
    absorbing: &[bool],
    discount: f64,
    iters: usize,
) -> Vec<f64> {
    let (ns, na) = (mdp.n_states, mdp.n_actions);
    let mut v = vec![0.0; ns];
    let mut q = vec![0.0; ns * na];
    for _ in 0..iters.max(1) {
        for s in 0..ns {
            for a in 0..na {
                let ev = if absorbing[s] {
                    v[s]
                } else {
                    mdp.transitions[s * na + a]
                        .iter()
                        .map(|&(n, p)| p * v[n])
                        .sum()
                };
                q[s * na + a] = reward[s] + discount * ev;
            }
        }
        for s in 0..ns {
            v[s] = q[s * na..(s + 1) * na]
                .iter()
                .cloned()
                .fold(f64::NEG_INFINITY, f64::max);
        }
    }
    q
}

/// How a rollout's environment is mapped onto model states.
#[derive(Clone, Copy, Debug)]
pub enum Locate<'a> {
    /// The model state(s) whose observation is nearest the environment's
    /// observation ([`StateLocator`]; exact for the grid worlds).
    Observation,
    /// The grid cell holding the environment's full state (a
    /// [`discretize`](crate::discretize::discretize)d model; one lookup, and
    /// hidden state components, such as PP-PO's speed, pick their cell).
    Grid(&'a Grid),
}

/// A greedy policy over model states: the action maximizing the located
/// states' weighted `Q`.
struct Greedy<'a> {
    q: Vec<f64>,
    na: usize,
    locator: &'a StateLocator,
    locate: Locate<'a>,
}

impl Greedy<'_> {
    fn act(&self, obs: &[f64], state: &[f64]) -> usize {
        let located = match self.locate {
            Locate::Observation => self.locator.locate(obs),
            Locate::Grid(g) => vec![(g.cell_of(state), 1.0)],
        };
        let mut best = (0, f64::NEG_INFINITY);
        for a in 0..self.na {
            let v: f64 = located
                .iter()
                .map(|&(s, w)| w * self.q[s * self.na + a])
                .sum();
            if v > best.1 {
                best = (a, v);
            }
        }
        best.0
    }
}

/// A rollout's action rule: `(step, observation, full state) → action`,
/// `None` to stop.
type Actor<'a> = dyn FnMut(usize, &[f64], &[f64]) -> Option<usize> + 'a;

/// Roll `act` out from `start` for at most `horizon` steps; whether the
/// observation entered `region` (before the episode ended).
fn reaches(
    env: &mut dyn Env,
    start: &[f64],
    noise_seed: u64,
    horizon: usize,
    region: &dyn TransitionRegion,
    act: &mut Actor<'_>,
) -> Result<bool> {
    env.reset(Some(noise_seed));
    env.set_state(start)
        .map_err(|e| RewardError::Invalid(format!("a segment start state: {e}")))?;
    if region.contains(env.observation()) {
        return Ok(true);
    }
    for t in 0..horizon {
        let Some(a) = act(t, env.observation(), env.state()) else {
            return Ok(false);
        };
        let out = env.step(a);
        if region.contains(env.observation()) {
            return Ok(true);
        }
        if out.terminated || out.truncated {
            return Ok(false);
        }
    }
    Ok(false)
}

/// The reach figures of one segment's `reward` (see the module docs):
/// `mdp` is the model both rewards are solved on, `longest` the segment's
/// longest sub-trajectory (states), `env` the real environment, whose
/// observations the reward and the region read, and `locate` how its
/// state is mapped onto the model's.
#[allow(clippy::too_many_arguments)]
pub fn reach_quality(
    mdp: &TabularMdp,
    locate: Locate<'_>,
    reward: &LocalReward,
    region: &dyn TransitionRegion,
    starts: &[SegmentStart],
    longest: usize,
    env: &mut dyn Env,
    params: &QualityParams,
) -> Result<ReachQuality> {
    params.validate()?;
    mdp.validate()?;
    if starts.is_empty() {
        return Err(RewardError::Invalid(
            "the reach check needs at least one start state".into(),
        ));
    }
    if env.n_actions() != mdp.n_actions {
        return Err(RewardError::Invalid(format!(
            "the environment has {} actions but the model {}",
            env.n_actions(),
            mdp.n_actions
        )));
    }
    if env.obs_dim() != mdp.obs_dim || reward.input_dim() != mdp.obs_dim {
        return Err(RewardError::Invalid(format!(
            "the environment observes {} features, the model {} and the reward reads {}",
            env.obs_dim(),
            mdp.obs_dim,
            reward.input_dim()
        )));
    }
    if let Locate::Grid(g) = locate
        && g.n_cells() != mdp.n_states
    {
        return Err(RewardError::Invalid(format!(
            "the grid has {} cells but the model {} states",
            g.n_cells(),
            mdp.n_states
        )));
    }
    if let Locate::Grid(g) = locate
        && env.state().len() != g.dim()
    {
        return Err(RewardError::Invalid(format!(
            "the environment's state has {} components but the grid {}",
            env.state().len(),
            g.dim()
        )));
    }
    let horizon = ((longest.max(1) as f64) * params.horizon_factor).ceil() as usize;
    let horizon = horizon.max(1);
    let locator = StateLocator::new(mdp)?;
    let ns = mdp.n_states;
    let learned_r: Vec<f64> = (0..ns).map(|s| reward.eval(mdp.observation(s))).collect();
    let in_region: Vec<bool> = (0..ns)
        .map(|s| region.contains(mdp.observation(s)))
        .collect();
    let task_r: Vec<f64> = in_region.iter().map(|&b| f64::from(u8::from(b))).collect();
    let task_abs: Vec<bool> = (0..ns).map(|s| in_region[s] || mdp.terminal[s]).collect();
    let iters = horizon.max(100);
    let learned = Greedy {
        q: greedy_values(mdp, &learned_r, &task_abs, params.discount, iters),
        na: mdp.n_actions,
        locator: &locator,
        locate,
    };
    let task = Greedy {
        q: greedy_values(mdp, &task_r, &task_abs, params.discount, iters),
        na: mdp.n_actions,
        locator: &locator,
        locate,
    };
    if let Some(&bad) = starts
        .iter()
        .filter_map(|st| st.actions.as_ref())
        .flatten()
        .find(|&&a| a >= mdp.n_actions)
    {
        return Err(RewardError::Invalid(format!(
            "a demonstration action {bad} is out of range (the environment has {} actions)",
            mdp.n_actions
        )));
    }
    let mut hits = [0usize; 3];
    let mut replayed = 0usize;
    let mut total = 0usize;
    for (i, st) in starts.iter().enumerate() {
        for k in 0..params.rollouts {
            let noise = seed::derive(seed::derive(params.seed, i as u64), k as u64);
            total += 1;
            hits[0] += usize::from(reaches(
                env,
                &st.state,
                noise,
                horizon,
                region,
                &mut |_, o, x| Some(learned.act(o, x)),
            )?);
            hits[1] += usize::from(reaches(
                env,
                &st.state,
                noise,
                horizon,
                region,
                &mut |_, o, x| Some(task.act(o, x)),
            )?);
            if let Some(actions) = &st.actions {
                replayed += 1;
                hits[2] += usize::from(reaches(
                    env,
                    &st.state,
                    noise,
                    horizon,
                    region,
                    &mut |t, _, _| actions.get(t).copied(),
                )?);
            }
        }
    }
    let share = |h: usize, n: usize| h as f64 / n as f64;
    Ok(ReachQuality {
        horizon,
        rollouts: total,
        model_states: ns,
        learned: share(hits[0], total),
        task: share(hits[1], total),
        replay: (replayed == total).then(|| share(hits[2], total)),
    })
}
