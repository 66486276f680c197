//! Recovery of a known linear reward on gridworlds from demonstrations
//! sampled from its maximum-entropy policy.
mod common;

use common::{gridworld, hard_q};
use rand::RngExt;
use swirl_core::{
    Demonstration, EllipsoidRegion, Model, RewardSeq, Segmentation, Segmenter, SingleSegment,
    TabularMdp, Trajectory, as_dyn, seed,
};
use swirl_reward::maxent::*;
use swirl_reward::{FeatureKind, FeatureMap, LearnedRewards, MaxEntLearner, MaxEntParams};

/// Sample a path of `horizon` states from the soft policy `pol`.
fn sample_path(
    mdp: &TabularMdp,
    pol: &SoftPolicy,
    start: usize,
    horizon: usize,
    rng: &mut seed::Rng,
) -> (Vec<usize>, Vec<usize>) {
    let na = mdp.n_actions;
    let (mut states, mut actions) = (Vec::new(), Vec::new());
    let mut s = start;
    for t in 0..horizon {
        let p = pol.probs(horizon - t, s);
        let u: f64 = rng.random();
        let mut a = na - 1;
        let mut c = 0.0;
        for (i, &pi) in p.iter().enumerate() {
            c += pi;
            if u < c {
                a = i;
                break;
            }
        }
        states.push(s);
        actions.push(a);
        let u: f64 = rng.random();
        let mut c = 0.0;
        let row = &mdp.transitions[s * na + a];
        let mut next = row[row.len() - 1].0;
        for &(n, q) in row {
            c += q;
            if u < c {
                next = n;
                break;
            }
        }
        s = next;
    }
    (states, actions)
}

/// θ of the bowl `−w Σ_j (z_j − g_j)²` (up to a constant) in Quadratic features.
fn bowl(map: &FeatureMap, goal: &[f64], w: f64) -> Vec<f64> {
    let FeatureMap::Quadratic { center, scale, .. } = map else {
        unreachable!()
    };
    let d = goal.len();
    let mut theta = vec![0.0; 2 * d];
    for j in 0..d {
        let g = (goal[j] - center[j]) / scale[j];
        theta[j] = 2.0 * w * g;
        theta[d + j] = -w;
    }
    theta
}

fn state_features(mdp: &TabularMdp, map: &FeatureMap) -> FeatureMatrix {
    let mut data = Vec::new();
    for s in 0..mdp.n_states {
        data.extend(map.eval(mdp.observation(s)));
    }
    FeatureMatrix::state(mdp.n_states, mdp.n_actions, map.len(), data).unwrap()
}

/// Share of states whose greedy action under `learned` is optimal under `truth`.
fn policy_agreement(mdp: &TabularMdp, truth: &[f64], learned: &[f64]) -> f64 {
    let na = mdp.n_actions;
    let qt = hard_q(mdp, truth, 0.95, 400);
    let ql = hard_q(mdp, learned, 0.95, 400);
    let mut agree = 0;
    for s in 0..mdp.n_states {
        let row_l = &ql[s * na..(s + 1) * na];
        let a_l = (0..na)
            .max_by(|&a, &b| row_l[a].total_cmp(&row_l[b]))
            .unwrap();
        let row_t = &qt[s * na..(s + 1) * na];
        let best = row_t.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if row_t[a_l] >= best - 1e-9 * (1.0 + best.abs()) {
            agree += 1;
        }
    }
    agree as f64 / mdp.n_states as f64
}

#[test]
fn gridworld_linear_reward_is_recovered() {
    let mdp = gridworld(8, 8, 0.1);
    let dynamics = Dynamics::new(&mdp).unwrap();
    let map = FeatureKind::Quadratic.build(&mdp.observations, 2).unwrap();
    let features = state_features(&mdp, &map);
    let truth = bowl(&map, &[5.0, 2.0], 0.8);
    let horizon = 15;
    let pol = {
        let mut r = Vec::new();
        features.reward(&truth, &mut r);
        soft_backward(&dynamics, &r, horizon)
    };
    let mut rng = seed::rng(2024);
    let paths: Vec<StatePath> = (0..2000)
        .map(|_| {
            let start = rng.random_range(0..mdp.n_states);
            let (states, actions) = sample_path(&mdp, &pol, start, horizon, &mut rng);
            StatePath {
                states,
                actions: Some(actions),
            }
        })
        .collect();
    let problem = MaxEntProblem::from_paths(&dynamics, &features, &paths).unwrap();
    let opts = FitOptions {
        tolerance: 1e-6,
        l2: 0.0,
        ..FitOptions::default()
    };
    let fit = problem.fit(&opts, None).unwrap();
    assert!(
        fit.converged,
        "gap {} after {} iterations",
        fit.gap, fit.iterations
    );
    // Feature counts match within the stopping tolerance (per step).
    let expected = problem.expected_counts(&fit.theta);
    for (e, m) in expected.iter().zip(problem.empirical()) {
        assert!(
            (e - m).abs() / horizon as f64 <= opts.tolerance,
            "{e} vs {m}"
        );
    }
    let rt: Vec<f64> = (0..mdp.n_states)
        .map(|s| map.dot(&truth, mdp.observation(s)))
        .collect();
    let rl: Vec<f64> = (0..mdp.n_states)
        .map(|s| map.dot(&fit.theta, mdp.observation(s)))
        .collect();
    let agreement = policy_agreement(&mdp, &rt, &rl);
    eprintln!(
        "recovery: {} iterations, gap {:.2e}, θ true {truth:?}, learned {:?}, policy agreement {agreement}",
        fit.iterations, fit.gap, fit.theta
    );
    assert!(agreement >= 0.95, "policy agreement {agreement}");
}

/// A tabular model wrapper, as a domain with known finite dynamics exposes it.
struct Tab(TabularMdp);

impl Model for Tab {
    fn state_dim(&self) -> usize {
        self.0.obs_dim
    }
    fn n_actions(&self) -> usize {
        self.0.n_actions
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 8.0); self.0.obs_dim]
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        obs.clear();
        obs.extend_from_slice(state);
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        out.clear();
        let s = (state[0] as usize) * 8 + state[1] as usize;
        for &(n, p) in &self.0.transitions[s * self.0.n_actions + action] {
            out.push((self.0.observation(n).to_vec(), p));
        }
    }
    fn is_terminal(&self, _state: &[f64]) -> bool {
        false
    }
    fn tabular(&self) -> Option<TabularMdp> {
        Some(self.0.clone())
    }
}

fn argmax_cell(rewards: &LearnedRewards, segment: usize, mdp: &TabularMdp) -> Vec<f64> {
    (0..mdp.n_states)
        .map(|s| mdp.observation(s).to_vec())
        .max_by(|a, b| {
            rewards
                .reward(segment, a, 0)
                .total_cmp(&rewards.reward(segment, b, 0))
        })
        .unwrap()
}

#[test]
fn per_segment_maxent_finds_each_subgoal() {
    let mdp = gridworld(8, 8, 0.1);
    let dynamics = Dynamics::new(&mdp).unwrap();
    let map = FeatureKind::Quadratic.build(&mdp.observations, 2).unwrap();
    let features = state_features(&mdp, &map);
    let goals = [[6.0, 1.0], [1.0, 6.0]];
    let seg_len = 14;
    let pols: Vec<SoftPolicy> = goals
        .iter()
        .map(|g| {
            let mut r = Vec::new();
            features.reward(&bowl(&map, g, 1.5), &mut r);
            soft_backward(&dynamics, &r, seg_len + 1)
        })
        .collect();
    let mut rng = seed::rng(77);
    let mut demos = Vec::new();
    for i in 0..6 {
        let start = rng.random_range(0..mdp.n_states);
        let (mut states, mut actions) = sample_path(&mdp, &pols[0], start, seg_len, &mut rng);
        let last = *states.last().unwrap();
        // The second segment continues from the last state of the first.
        let (s2, a2) = sample_path(&mdp, &pols[1], last, seg_len + 1, &mut rng);
        states.extend_from_slice(&s2[1..]);
        actions.pop();
        actions.extend_from_slice(&a2);
        let data: Vec<f64> = states
            .iter()
            .flat_map(|&s| mdp.observation(s).to_vec())
            .collect();
        demos.push(
            Trajectory::new(vec!["row".into(), "col".into()], data, Some(actions))
                .unwrap()
                .with_source(format!("demo{i}")),
        );
    }
    let region = |g: &[f64; 2], t: f64| {
        EllipsoidRegion::new(g.to_vec(), vec![0.5, 0.0, 0.0, 0.5], [t, t], None).unwrap()
    };
    let segmentation = Segmentation {
        regions: vec![
            region(&goals[0], (seg_len - 1) as f64),
            region(&goals[1], (2 * seg_len - 1) as f64),
        ],
        transitions: vec![vec![seg_len - 1, 2 * seg_len - 1]; demos.len()],
        columns: vec!["row".into(), "col".into()],
        lengths: vec![2 * seg_len; demos.len()],
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    };
    let learner = MaxEntLearner::new(MaxEntParams::default()).unwrap();
    let model = Tab(mdp.clone());
    let dyn_demos = as_dyn(&demos);
    let rewards = learner
        .learn_rewards(&dyn_demos, &segmentation, Some(&model))
        .unwrap();
    assert_eq!(rewards.len(), 2);
    for (j, g) in goals.iter().enumerate() {
        let best = argmax_cell(&rewards, j, &mdp);
        let dist = (best[0] - g[0]).abs().max((best[1] - g[1]).abs());
        eprintln!(
            "segment {j}: reward peaks at {best:?}, sub-goal {g:?}, fit {:?}",
            rewards.segments()[j].fit
        );
        assert!(
            dist <= 1.0,
            "segment {j}: peak {best:?} far from sub-goal {g:?}"
        );
        assert!(rewards.segments()[j].fit.as_ref().unwrap().converged);
    }
    // The whole-demonstration baseline: the same learner on one segment.
    let single = SingleSegment::default().segment(&dyn_demos).unwrap();
    let base = learner
        .learn_rewards(&dyn_demos, &single, Some(&model))
        .unwrap();
    assert_eq!(base.len(), 1);
    assert!(base.segments()[0].fit.as_ref().unwrap().converged);
    // The RewardLearner trait path gives the same rewards.
    use swirl_core::RewardLearner;
    let boxed = learner
        .learn(&dyn_demos, &segmentation, Some(&model))
        .unwrap()
        .unwrap();
    let x = [3.5, 2.25];
    assert_eq!(boxed.reward(1, &x, 0), rewards.reward(1, &x, 0));
    // Serialization round trip (JSON and RON) keeps every reward.
    let json = serde_json::to_string(&rewards).unwrap();
    let back: LearnedRewards = serde_json::from_str(&json).unwrap();
    assert_eq!(back, rewards);
    let ron_text = swirl_core::io::to_string(&rewards, swirl_core::io::Format::Ron).unwrap();
    let back: LearnedRewards =
        swirl_core::io::from_str(&ron_text, swirl_core::io::Format::Ron, "r.ron").unwrap();
    assert_eq!(back.reward(0, &x, 0), rewards.reward(0, &x, 0));
    let _ = demos[0].len();
}
