//! Property tests of the learner's invariants.
mod common;

use std::sync::Arc;

use common::{GoalSeq, MdpEnv, SeqGrid};
use proptest::prelude::*;
use rand::RngExt;
use swirl_core::{Policy, PolicyTask, RewardSeq, Stage, TrainBudget, seed};
use swirl_policy::{
    ObsIndex, QLearner, QModel, QParams, QPolicy, RateClock, RepModel, Representation, RewardMode,
    TabularRep, argmax_first, behaviour_action,
};

fn corridor_rewards() -> Arc<dyn RewardSeq> {
    let env = SeqGrid::corridor();
    let (g0, g1) = (env.goal_obs(0), env.goal_obs(1));
    Arc::new(GoalSeq {
        stage_cost: 0.5,
        ..GoalSeq::new(&[&g0, &g1], 0.1, 0.1)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// The same seed gives the identical learning curve (and weights).
    #[test]
    fn same_seed_same_curve(s in any::<u64>(), shaping in any::<bool>()) {
        let run = || {
            let mut env = SeqGrid::corridor();
            let task = PolicyTask {
                demos: &[],
                rewards: Some(corridor_rewards()),
                budget: TrainBudget { steps: 5_000, eval_every: 1_000, eval_episodes: 3 },
                seed: s,
            };
            let params = QParams {
                reward_mode: if shaping { RewardMode::Shaping } else { RewardMode::Replace },
                ..QParams::grid()
            };
            let (p, c) = QLearner::new(params).learn_q(&mut env, &task).unwrap();
            (c, p.model().weights.clone())
        };
        let (c1, w1) = run();
        let (c2, w2) = run();
        prop_assert_eq!(c1.points.len(), 5);
        prop_assert_eq!(c1, c2);
        prop_assert_eq!(w1, w2);
    }

    /// With no segments (plain Q-learning) the per-stage clock is the run's
    /// episode count: the curve and the weights are identical under both
    /// clocks (the per-stage counts themselves are unit-tested in `qlearn`).
    #[test]
    fn the_stage_clock_leaves_plain_q_learning_unchanged(s in any::<u64>(), rbf in any::<bool>()) {
        let run = |clock: RateClock, rewards: Option<Arc<dyn RewardSeq>>| {
            let mut env = SeqGrid::corridor();
            let task = PolicyTask {
                demos: &[],
                rewards,
                budget: TrainBudget { steps: 4_000, eval_every: 1_000, eval_episodes: 3 },
                seed: s,
            };
            let params = QParams {
                rate_clock: clock,
                reward_mode: RewardMode::Shaping,
                representation: if rbf {
                    Representation::Rbf(swirl_policy::RbfParams { n_centres: 50, ..Default::default() })
                } else {
                    Representation::Tabular
                },
                ..QParams::grid()
            };
            let (p, c) = QLearner::new(params).learn_q(&mut env, &task).unwrap();
            (c, p.model().weights.clone())
        };
        let plain_stage = run(RateClock::StageEpisodes, None);
        let plain_global = run(RateClock::Episodes, None);
        prop_assert_eq!(plain_stage.0.points.len(), 4);
        prop_assert_eq!(&plain_stage, &plain_global);
    }

    /// Along any observation sequence the policy's stage never skips a
    /// region and never goes back: it rises by at most one per observation,
    /// exactly when the observation lies in the current region (the first
    /// observation of an episode is not tested).
    #[test]
    fn stage_never_skips_or_goes_back(cells in prop::collection::vec((0usize..3, 0usize..9), 1..60)) {
        let rewards = corridor_rewards();
        let model = QModel {
            representation: RepModel::Tabular(TabularRep::new(27, 3).unwrap()),
            n_actions: 4,
            segments: 2,
            weights: vec![0.0; 27 * 3 * 4],
            obs_index: Some(ObsIndex::from_table(
                2,
                &(0..27).flat_map(|s| [(s / 9) as f64, (s % 9) as f64]).collect::<Vec<_>>(),
                &[true; 27],
            )),
        };
        let mut pol = QPolicy::new(model, Some(rewards.clone())).unwrap();
        pol.reset();
        let mut prev = 0usize;
        for (t, &(r, c)) in cells.iter().enumerate() {
            let obs = [r as f64, c as f64];
            let inside = prev < 2 && rewards.region(prev).contains(&obs);
            pol.act(&obs);
            let now = pol.stage().reached();
            prop_assert!(now >= prev, "stage went back");
            prop_assert!(now <= prev + 1, "stage skipped");
            prop_assert_eq!(now == prev + 1, t > 0 && inside);
            prev = now;
        }
        // And core's tracker agrees with the policy's.
        let mut st = Stage::new();
        for &(r, c) in cells.iter().skip(1) {
            st.observe(rewards.as_ref(), &[r as f64, c as f64]);
        }
        prop_assert_eq!(st.reached(), prev);
    }

    /// ε = 0 and a fixed Q give a deterministic policy: the greedy policy
    /// repeats its actions exactly and takes the argmax; the ε-greedy
    /// behaviour with ε = 0 takes the argmax whatever the RNG (no ties).
    #[test]
    fn epsilon_zero_fixed_q_is_deterministic(s in any::<u64>(), obs in prop::collection::vec(0usize..6, 1..40)) {
        let mut rng = seed::rng(s);
        let weights: Vec<f64> = (0..6 * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        let model = QModel {
            representation: RepModel::Tabular(TabularRep::new(6, 1).unwrap()),
            n_actions: 3,
            segments: 0,
            weights: weights.clone(),
            obs_index: Some(ObsIndex::from_table(1, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0], &[true; 6])),
        };
        let mut pol = QPolicy::new(model, None).unwrap();
        let run = |pol: &mut QPolicy| -> Vec<usize> {
            pol.reset();
            obs.iter().map(|&o| pol.act(&[o as f64])).collect()
        };
        let a1 = run(&mut pol);
        let a2 = run(&mut pol);
        prop_assert_eq!(&a1, &a2);
        for (&o, &a) in obs.iter().zip(&a1) {
            prop_assert_eq!(a, argmax_first(&weights[o * 3..o * 3 + 3]));
            let mut r1 = seed::rng(s ^ 1);
            let mut r2 = seed::rng(s ^ 2);
            let q = &weights[o * 3..o * 3 + 3];
            prop_assert_eq!(behaviour_action(q, 0.0, &mut r1), a);
            prop_assert_eq!(behaviour_action(q, 0.0, &mut r2), a);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// Potential-based shaping leaves the greedy policy of a converged
    /// tabular learner unchanged: on a random 4-state MDP with a 1-segment
    /// reward sequence, plain and shaped Q-learning (2M steps each) pick the
    /// value-iteration optimal action in every (state, stage) whose optimal
    /// action beats the runner-up by at least 0.3 in Q* (stage 1: the
    /// states reachable from the region).
    #[test]
    fn shaping_preserves_the_greedy_policy(s in 0u64..1000) {
        let gamma = 0.9;
        let mut env = MdpEnv::random(4, 2, s, 40);
        let q_star = env.q_star(gamma);
        // One segment: region = state 1; local reward pulls towards state 1.
        let rewards: Arc<dyn RewardSeq> = Arc::new(GoalSeq::new(&[&[1.0]], 0.1, 1.0));
        let mut greedy = vec![];
        for mode in [None, Some(RewardMode::Shaping)] {
            let params = QParams {
                epsilon: 1.0,
                alpha0: 0.5,
                n0: 2000.0,
                discount: gamma,
                reward_mode: mode.unwrap_or_default(),
                representation: Representation::Tabular,
                ..QParams::grid()
            };
            let task = PolicyTask {
                demos: &[],
                // Plain: no rewards, but the same (s, v) table, so compare
                // the shaped table at both stages with the plain one.
                rewards: mode.map(|_| rewards.clone()),
                budget: TrainBudget { steps: 2_000_000, eval_every: 2_000_000, eval_episodes: 1 },
                seed: s,
            };
            let (mut p, _) = QLearner::new(params).learn_q(&mut env, &task).unwrap();
            let stages = if mode.is_some() { 2 } else { 1 };
            let mut g = vec![];
            for st in 0..stages {
                for x in 0..4 {
                    g.push((st, x, argmax_first(p.q_values(&[x as f64], st).unwrap())));
                }
            }
            greedy.push(g);
        }
        // Stage 1 only exists if some transition enters the region (state 1;
        // a start there does not count), then in the states reachable from it.
        let mut reach = [false; 4];
        let entered = env.mdp.transitions.iter().flatten().any(|t| t.0 == 1 && t.1 > 0.0);
        let mut todo = if entered { vec![1usize] } else { vec![] };
        while let Some(x) = todo.pop() {
            if !reach[x] {
                reach[x] = true;
                for a in 0..2 {
                    todo.extend(env.mdp.transitions[x * 2 + a].iter().filter(|t| t.1 > 0.0).map(|t| t.0));
                }
            }
        }
        for (st, x, a) in greedy[0].iter().chain(&greedy[1]).copied() {
            if st == 1 && !reach[x] {
                continue;
            }
            let q = &q_star[x * 2..x * 2 + 2];
            let best = argmax_first(q);
            if (q[0] - q[1]).abs() >= 0.3 {
                prop_assert_eq!(a, best, "state {} stage {}: Q* = {:?}", x, st, q);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// A learned Q-model (the policy file of `swirl train`, tabular and RBF)
    /// written as JSON or RON reads back equal.
    #[test]
    fn q_model_files_round_trip(seed in any::<u64>(), rbf in any::<bool>()) {
        use swirl_core::io::{Format, from_str, to_string};
        let domain = if rbf { "pp-po" } else { "gridworld" };
        let mut env = swirl_envs::DomainConfig::from_name(domain).unwrap().build_env().unwrap();
        let mut params = if rbf { swirl_policy::QParams::car() } else { swirl_policy::QParams::grid() };
        if let swirl_policy::Representation::Rbf(r) = &mut params.representation {
            r.n_centres = 20;
        }
        let task = swirl_core::PolicyTask {
            demos: &[],
            rewards: None,
            budget: swirl_core::TrainBudget { steps: 300, eval_every: 300, eval_episodes: 1 },
            seed,
        };
        let (policy, _) = swirl_policy::QLearner::new(params).learn_q(env.as_mut(), &task).unwrap();
        let model = policy.model().clone();
        for f in [Format::Json, Format::Ron] {
            let text = to_string(&model, f).unwrap();
            let back: swirl_policy::QModel = from_str(&text, f, "policy").unwrap();
            prop_assert_eq!(&back, &model);
        }
    }
}

/// `a·R + b` of an inner reward sequence, with a recorded scale `(m, s)`
/// for the inner reward carried through the same affine map.
struct Affine {
    inner: GoalSeq,
    a: f64,
    b: f64,
    scale: Option<(f64, f64)>,
}

impl RewardSeq for Affine {
    fn len(&self) -> usize {
        self.inner.len()
    }
    fn region(&self, segment: usize) -> &dyn swirl_core::TransitionRegion {
        self.inner.region(segment)
    }
    fn reward(&self, segment: usize, x: &[f64], action: usize) -> f64 {
        self.a * self.inner.reward(segment, x, action) + self.b
    }
    fn potential_scale(&self, _segment: usize) -> Option<(f64, f64)> {
        self.scale.map(|(m, s)| (self.a * m + self.b, self.a * s))
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// With a recorded scale the potential does not depend on the reward's
    /// scale or offset: `a·R + b` (a > 0) with its scale mapped alike gives
    /// the same Φ, to 1e-12 (absolute, Φ ≤ c = 0.5), in every stage.
    #[test]
    fn the_scaled_potential_is_affine_invariant(
        a in 1e-3f64..1e3,
        b in -1e3f64..1e3,
        m in -5.0f64..0.0,
        s in 0.1f64..5.0,
        cell in 0usize..12,
        reached in 0usize..3,
    ) {
        let env = SeqGrid::corridor();
        let (g0, g1) = (env.goal_obs(0), env.goal_obs(1));
        let unit = Affine { inner: GoalSeq::new(&[&g0, &g1], 0.1, 1.0), a: 1.0, b: 0.0, scale: Some((m, s)) };
        let mapped = Affine { inner: GoalSeq::new(&[&g0, &g1], 0.1, 1.0), a, b, scale: Some((m, s)) };
        let x = [cell as f64, 0.0];
        let mut stage = Stage::new();
        let centres = [g0, g1];
        for c in centres.iter().take(reached) {
            stage.observe(&unit, &c[..]);
        }
        let p = QParams::default();
        let phi = |r: &Affine, normalize: bool| swirl_policy::qlearn::potential(
            r, &x, stage, 4, p.shaping_scale, p.shaping_temperature, normalize);
        let (u, v) = (phi(&unit, true), phi(&mapped, true));
        prop_assert!((u - v).abs() <= 1e-12, "{u} vs {v}");
        prop_assert!((0.0..=p.shaping_scale).contains(&u));
    }
}
