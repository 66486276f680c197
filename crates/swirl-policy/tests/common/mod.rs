//! Small environments and reward sequences for the tests.
#![allow(dead_code)]
use rand::RngExt;
use swirl_core::{Env, RewardSeq, StepOutcome, TabularMdp, TransitionRegion, seed};

/// A finite MDP as an environment: observation = `[state]`, reward table
/// `reward[s·A + a]`, uniform random start, truncation at `horizon`.
#[derive(Clone)]
pub struct MdpEnv {
    pub mdp: TabularMdp,
    pub reward: Vec<f64>,
    pub horizon: usize,
    pub state: usize,
    pub t: usize,
    pub obs: Vec<f64>,
    pub rng: seed::Rng,
}

impl MdpEnv {
    /// A random MDP: every (s, a) goes to 2 random successors with random
    /// probabilities; rewards uniform in [0, 1]; no terminal states.
    pub fn random(n: usize, na: usize, seed_value: u64, horizon: usize) -> Self {
        let mut rng = seed::rng(seed_value);
        let mut transitions = Vec::new();
        for _ in 0..n * na {
            let a = rng.random_range(0..n);
            let b = rng.random_range(0..n);
            let p: f64 = rng.random_range(0.2..0.8);
            if a == b {
                transitions.push(vec![(a, 1.0)]);
            } else {
                transitions.push(vec![(a, p), (b, 1.0 - p)]);
            }
        }
        let reward = (0..n * na).map(|_| rng.random::<f64>()).collect();
        let mdp = TabularMdp {
            n_states: n,
            n_actions: na,
            transitions,
            obs_dim: 1,
            observations: (0..n).map(|s| s as f64).collect(),
            terminal: vec![false; n],
        };
        mdp.validate().unwrap();
        MdpEnv {
            mdp,
            reward,
            horizon,
            state: 0,
            t: 0,
            obs: vec![0.0],
            rng: seed::rng(0),
        }
    }

    /// Optimal Q of the discounted infinite-horizon MDP by value iteration.
    pub fn q_star(&self, gamma: f64) -> Vec<f64> {
        let (n, na) = (self.mdp.n_states, self.mdp.n_actions);
        let mut q = vec![0.0; n * na];
        for _ in 0..10_000 {
            let v: Vec<f64> = (0..n)
                .map(|s| (0..na).map(|a| q[s * na + a]).fold(f64::MIN, f64::max))
                .collect();
            let mut diff: f64 = 0.0;
            for i in 0..n * na {
                let nq = self.reward[i]
                    + gamma
                        * self.mdp.transitions[i]
                            .iter()
                            .map(|&(s2, p)| p * v[s2])
                            .sum::<f64>();
                diff = diff.max((nq - q[i]).abs());
                q[i] = nq;
            }
            if diff < 1e-13 {
                break;
            }
        }
        q
    }
}

impl Env for MdpEnv {
    fn name(&self) -> &str {
        "random-mdp"
    }
    fn obs_dim(&self) -> usize {
        1
    }
    fn n_actions(&self) -> usize {
        self.mdp.n_actions
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, (self.mdp.n_states - 1) as f64)]
    }
    fn obs_names(&self) -> Vec<String> {
        vec!["s".into()]
    }
    fn state_names(&self) -> Vec<String> {
        vec!["s".into()]
    }
    fn reset(&mut self, seed_value: Option<u64>) -> &[f64] {
        if let Some(s) = seed_value {
            self.rng = seed::rng(s);
        }
        self.state = self.rng.random_range(0..self.mdp.n_states);
        self.t = 0;
        self.obs[0] = self.state as f64;
        &self.obs
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        let i = self.state * self.mdp.n_actions + action;
        let reward = self.reward[i];
        let u: f64 = self.rng.random();
        let mut acc = 0.0;
        let row = &self.mdp.transitions[i];
        let mut next = row[row.len() - 1].0;
        for &(s2, p) in row {
            acc += p;
            if u < acc {
                next = s2;
                break;
            }
        }
        self.state = next;
        self.obs[0] = next as f64;
        self.t += 1;
        StepOutcome {
            reward,
            terminated: false,
            truncated: self.t >= self.horizon,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.obs
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        self.state = state[0] as usize;
        self.obs[0] = state[0];
        Ok(())
    }
    fn success(&self) -> bool {
        false
    }
    fn max_steps(&self) -> usize {
        self.horizon
    }
    fn discrete_state(&self) -> Option<usize> {
        Some(self.state)
    }
    fn n_discrete_states(&self) -> Option<usize> {
        Some(self.mdp.n_states)
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// A ball region in observation space.
#[derive(Clone, Debug)]
pub struct Ball {
    pub centre: Vec<f64>,
    pub radius: f64,
}

impl TransitionRegion for Ball {
    fn dim(&self) -> usize {
        self.centre.len()
    }
    fn center(&self) -> &[f64] {
        &self.centre
    }
    fn distance(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(&self.centre)
            .map(|(a, b)| (a - b) * (a - b))
            .sum()
    }
    fn contains(&self, x: &[f64]) -> bool {
        self.distance(x) <= self.radius * self.radius
    }
}

/// Goals in order: region = small ball at each goal, local reward =
/// `−scale·‖x − goal_j‖ − stage_cost·(k − 1 − j)` (distance to the current
/// goal, plus a constant cost per segment still ahead, so that completing a
/// segment never lowers the reward).
#[derive(Clone, Debug)]
pub struct GoalSeq {
    pub goals: Vec<Ball>,
    pub scale: f64,
    pub stage_cost: f64,
    /// Cells with an extra (negative) reward, e.g. pits: `(cell, reward)`.
    pub penalties: Vec<(Vec<f64>, f64)>,
    /// Reward for lying in the current segment's region.
    pub bonus: f64,
}

impl GoalSeq {
    pub fn new(goals: &[&[f64]], radius: f64, scale: f64) -> Self {
        GoalSeq {
            goals: goals
                .iter()
                .map(|g| Ball {
                    centre: g.to_vec(),
                    radius,
                })
                .collect(),
            scale,
            stage_cost: 0.0,
            penalties: vec![],
            bonus: 0.0,
        }
    }
}

impl RewardSeq for GoalSeq {
    fn len(&self) -> usize {
        self.goals.len()
    }
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        &self.goals[segment]
    }
    fn reward(&self, segment: usize, x: &[f64], _action: usize) -> f64 {
        let ahead = (self.goals.len() - 1 - segment) as f64;
        let extra: f64 = self
            .penalties
            .iter()
            .filter(|(c, _)| c.as_slice() == x)
            .map(|p| p.1)
            .sum();
        let inside = if self.goals[segment].contains(x) {
            self.bonus
        } else {
            0.0
        };
        inside - self.scale * self.goals[segment].distance(x).sqrt() - self.stage_cost * ahead
            + extra
    }
}

/// A small grid with two goals to be visited in order, in the manner of the
/// paper's GridWorld: start at the centre of a corridor-shaped map, goal 0
/// at one end, goal 1 at the other. Observation = (row, column). Reward
/// −0.001 per step, +1 (terminal) on reaching goal 1 after goal 0; with
/// probability `noise` the action is replaced by a random one.
#[derive(Clone)]
pub struct SeqGrid {
    pub rows: usize,
    pub cols: usize,
    pub start: (usize, usize),
    pub goals: [(usize, usize); 2],
    pub noise: f64,
    pub pos: (usize, usize),
    pub reached0: bool,
    pub done: bool,
    pub t: usize,
    pub obs: Vec<f64>,
    pub rng: seed::Rng,
}

impl SeqGrid {
    /// A 3 × 9 grid: start (1, 4), goal 0 at (1, 0), goal 1 at (1, 8).
    pub fn corridor() -> Self {
        SeqGrid {
            rows: 3,
            cols: 9,
            start: (1, 4),
            goals: [(1, 0), (1, 8)],
            noise: 0.1,
            pos: (1, 4),
            reached0: false,
            done: false,
            t: 0,
            obs: vec![1.0, 4.0],
            rng: seed::rng(0),
        }
    }
    pub fn goal_obs(&self, i: usize) -> [f64; 2] {
        [self.goals[i].0 as f64, self.goals[i].1 as f64]
    }
}

impl Env for SeqGrid {
    fn name(&self) -> &str {
        "seq-grid"
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, (self.rows - 1) as f64), (0.0, (self.cols - 1) as f64)]
    }
    fn obs_names(&self) -> Vec<String> {
        vec!["row".into(), "col".into()]
    }
    fn state_names(&self) -> Vec<String> {
        vec!["row".into(), "col".into(), "reached0".into()]
    }
    fn reset(&mut self, seed_value: Option<u64>) -> &[f64] {
        if let Some(s) = seed_value {
            self.rng = seed::rng(s);
        }
        self.pos = self.start;
        self.reached0 = false;
        self.done = false;
        self.t = 0;
        self.obs = vec![self.pos.0 as f64, self.pos.1 as f64];
        &self.obs
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        let mut a = action;
        if self.rng.random::<f64>() < self.noise {
            a = self.rng.random_range(0..4);
        }
        let (r, c) = self.pos;
        let (nr, nc) = match a {
            0 => (r.saturating_sub(1), c),
            1 => ((r + 1).min(self.rows - 1), c),
            2 => (r, c.saturating_sub(1)),
            _ => (r, (c + 1).min(self.cols - 1)),
        };
        self.pos = (nr, nc);
        self.obs[0] = nr as f64;
        self.obs[1] = nc as f64;
        self.t += 1;
        let mut reward = -0.001;
        let mut terminated = false;
        if self.pos == self.goals[0] {
            self.reached0 = true;
        }
        if self.pos == self.goals[1] && self.reached0 {
            reward += 1.0;
            terminated = true;
            self.done = true;
        }
        StepOutcome {
            reward,
            terminated,
            truncated: !terminated && self.t >= self.max_steps(),
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.obs
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        self.pos = (state[0] as usize, state[1] as usize);
        Ok(())
    }
    fn success(&self) -> bool {
        self.done
    }
    fn max_steps(&self) -> usize {
        2 * self.rows * self.cols
    }
    fn discrete_state(&self) -> Option<usize> {
        Some(self.pos.0 * self.cols + self.pos.1)
    }
    fn n_discrete_states(&self) -> Option<usize> {
        Some(self.rows * self.cols)
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}
