//! Q-learning against value iteration, and the RBF learner on a value
//! function its features span.
mod common;

use common::MdpEnv;
use rand::RngExt;
use swirl_core::{PolicyTask, TrainBudget, seed};
use swirl_policy::{
    LearningRate, QLearner, QParams, RbfParams, RbfRep, Representation, SparseFeatures, ValueRep,
};

/// Tabular Q-learning converges to Q* of value iteration on small random
/// MDPs: 6 states × 3 actions, γ = 0.9, uniform exploration (ε = 1; Q-learning
/// is off-policy), 3M steps in episodes of 50 from uniform random starts,
/// Boyan schedule α₀ = 0.5, N₀ = 2000. Tolerance: max |Q − Q*| ≤ 0.1, with
/// |Q*| up to 10 (1% of the value range).
#[test]
fn tabular_q_converges_to_value_iteration() {
    const STEPS: u64 = 3_000_000;
    const TOL: f64 = 0.1;
    for case in 0..3u64 {
        let mut env = MdpEnv::random(6, 3, 100 + case, 50);
        let q_star = env.q_star(0.9);
        let params = QParams {
            epsilon: 1.0,
            alpha0: 0.5,
            n0: 2000.0,
            representation: Representation::Tabular,
            ..QParams::grid()
        };
        let task = PolicyTask {
            demos: &[],
            rewards: None,
            budget: TrainBudget {
                steps: STEPS,
                eval_every: STEPS,
                eval_episodes: 1,
            },
            seed: case,
        };
        let (mut pol, _) = QLearner::new(params).learn_q(&mut env, &task).unwrap();
        let mut err: f64 = 0.0;
        for s in 0..6 {
            let q = pol.q_values(&[s as f64], 0).unwrap().to_vec();
            for a in 0..3 {
                err = err.max((q[a] - q_star[s * 3 + a]).abs());
            }
        }
        assert!(err <= TOL, "case {case}: max |Q - Q*| = {err}");
    }
}

/// A one-step task (every episode terminates after one action) whose reward
/// is exactly linear in the RBF features, `r(s, a) = θ_a·φ(s)`: Q = r, which
/// the features span, and the learner must recover it (noise-free LMS with a
/// constant rate converges to the exact fit). Tolerance 1e-4 on rewards of
/// magnitude ≤ 1.
#[test]
fn rbf_fits_a_linear_value_function_it_spans() {
    use swirl_core::{Env, StepOutcome};
    #[derive(Clone)]
    struct Bandit {
        rep: RbfRep,
        theta: Vec<f64>,
        obs: Vec<f64>,
        rng: seed::Rng,
        f: SparseFeatures,
    }
    impl Bandit {
        fn r(&mut self, a: usize) -> f64 {
            let obs = self.obs.clone();
            self.rep.features(&obs, None, 0, &mut self.f).unwrap();
            let mut r = 0.0;
            for (&i, &v) in self.f.idx.iter().zip(&self.f.val) {
                r += v * self.theta[i as usize * 2 + a];
            }
            r
        }
    }
    impl Env for Bandit {
        fn name(&self) -> &str {
            "bandit"
        }
        fn obs_dim(&self) -> usize {
            2
        }
        fn n_actions(&self) -> usize {
            2
        }
        fn obs_bounds(&self) -> Vec<(f64, f64)> {
            vec![(0.0, 1.0), (-1.0, 1.0)]
        }
        fn obs_names(&self) -> Vec<String> {
            vec!["x".into(), "y".into()]
        }
        fn state_names(&self) -> Vec<String> {
            self.obs_names()
        }
        fn reset(&mut self, s: Option<u64>) -> &[f64] {
            if let Some(s) = s {
                self.rng = seed::rng(s);
            }
            self.obs = vec![self.rng.random(), self.rng.random_range(-1.0..1.0)];
            &self.obs
        }
        fn step(&mut self, a: usize) -> StepOutcome {
            let reward = self.r(a);
            StepOutcome {
                reward,
                terminated: true,
                truncated: false,
            }
        }
        fn observation(&self) -> &[f64] {
            &self.obs
        }
        fn state(&self) -> &[f64] {
            &self.obs
        }
        fn set_state(&mut self, s: &[f64]) -> swirl_core::Result<()> {
            self.obs = s.to_vec();
            Ok(())
        }
        fn success(&self) -> bool {
            false
        }
        fn max_steps(&self) -> usize {
            1
        }
        fn clone_box(&self) -> Box<dyn Env> {
            Box::new(self.clone())
        }
    }
    const TOL: f64 = 1e-4;
    let rbf = RbfParams {
        n_centres: 12,
        width_divisor: 4.0,
        ..RbfParams::default()
    };
    let seed_value = 7;
    let probe = Bandit {
        rep: RbfRep::new(rbf.clone(), vec![(0.0, 1.0)], 0, &mut seed::rng(0)).unwrap(),
        theta: vec![],
        obs: vec![0.0, 0.0],
        rng: seed::rng(0),
        f: SparseFeatures::default(),
    };
    // The same centres the learner will draw.
    let rep = QLearner::rbf_for(&rbf, &probe, 0, seed_value).unwrap();
    let mut trng = seed::rng(99);
    let theta: Vec<f64> = (0..12 * 2).map(|_| trng.random_range(-1.0..1.0)).collect();
    let mut env = Bandit {
        rep,
        theta,
        ..probe
    };
    let params = QParams {
        epsilon: 1.0,
        alpha0: 1.0,
        schedule: LearningRate::Constant,
        discount: 0.0,
        representation: Representation::Rbf(rbf),
        ..QParams::car()
    };
    let task = PolicyTask {
        demos: &[],
        rewards: None,
        budget: TrainBudget {
            steps: 1_000_000,
            eval_every: 1_000_000,
            eval_episodes: 1,
        },
        seed: seed_value,
    };
    let (mut pol, _) = QLearner::new(params).learn_q(&mut env, &task).unwrap();
    let mut err: f64 = 0.0;
    let mut rng = seed::rng(5);
    for _ in 0..300 {
        env.obs = vec![rng.random(), rng.random_range(-1.0..1.0)];
        let obs = env.obs.clone();
        let q = pol.q_values(&obs, 0).unwrap().to_vec();
        for a in 0..2 {
            err = err.max((q[a] - env.r(a)).abs());
        }
    }
    assert!(err <= TOL, "max |Q - r| = {err}");
}

/// Counts finished episodes and successful terminations on the wrapped
/// environment itself; its clones (the learner's evaluation copy) do not
/// count.
struct Counting {
    inner: common::SeqGrid,
    counting: bool,
    episodes: u64,
    successes: u64,
}

impl swirl_core::Env for Counting {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }
    fn n_actions(&self) -> usize {
        self.inner.n_actions()
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        self.inner.obs_bounds()
    }
    fn obs_names(&self) -> Vec<String> {
        self.inner.obs_names()
    }
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        self.inner.reset(seed)
    }
    fn step(&mut self, action: usize) -> swirl_core::StepOutcome {
        let out = self.inner.step(action);
        if self.counting && (out.terminated || out.truncated) {
            self.episodes += 1;
            self.successes += (out.terminated && self.inner.success()) as u64;
        }
        out
    }
    fn observation(&self) -> &[f64] {
        self.inner.observation()
    }
    fn state(&self) -> &[f64] {
        self.inner.state()
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        self.inner.set_state(state)
    }
    fn success(&self) -> bool {
        self.inner.success()
    }
    fn max_steps(&self) -> usize {
        self.inner.max_steps()
    }
    fn discrete_state(&self) -> Option<usize> {
        self.inner.discrete_state()
    }
    fn n_discrete_states(&self) -> Option<usize> {
        self.inner.n_discrete_states()
    }
    fn clone_box(&self) -> Box<dyn swirl_core::Env> {
        Box::new(Counting {
            inner: self.inner.clone(),
            counting: false,
            episodes: 0,
            successes: 0,
        })
    }
}

/// The curve's count of learning episodes and of those that completed the
/// task equals a count kept by the environment itself, on a task where some
/// but not all learning episodes succeed (plain Q-learning on the ordered
/// corridor reaches the far goal only through its exploration).
#[test]
fn learning_episode_counts_match_the_environment() {
    for (seed, steps) in [(3u64, 20_000u64), (4, 7_777)] {
        let mut env = Counting {
            inner: common::SeqGrid::corridor(),
            counting: true,
            episodes: 0,
            successes: 0,
        };
        let task = PolicyTask {
            demos: &[],
            rewards: None,
            budget: TrainBudget {
                steps,
                eval_every: steps,
                eval_episodes: 2,
            },
            seed,
        };
        let params = QParams {
            epsilon: 1.0,
            ..QParams::grid()
        };
        let curve = QLearner::new(params).learn_q(&mut env, &task).unwrap().1;
        assert_eq!(curve.learning_episodes, env.episodes);
        assert_eq!(curve.learning_successes, env.successes);
        assert!(env.successes > 0 && env.successes < env.episodes);
    }
}
