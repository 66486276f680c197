//! [`VecEnv`]: `N` copies of one domain stepped together, with Gymnasium's
//! next-step autoreset (the step after a copy's episode ended resets that
//! copy instead of stepping it: reward 0, neither terminated nor
//! truncated, its action ignored).
//!
//! This is the engine of the Python package's `gym.make_vec("swirl/NAME-v0",
//! num_envs=N)`: one call steps every copy and fills caller-owned buffers,
//! so the bridge allocates its output arrays once per vector step.
//!
//! Each copy keeps its last reset seed and a log of what it did since
//! (an unseeded reset, or the action stepped), 4 bytes a step. The domains
//! are deterministic given their seed, so replaying the log rebuilds the
//! copy exactly: [`VecEnv::snapshot`] and [`VecEnv::restore`] are how a
//! vector environment is copied and pickled. The log grows until the copy
//! is reset with a seed.
use serde::{Deserialize, Serialize};
use swirl_core::Env;

use crate::config::DomainConfig;
use crate::error::{EnvError, Result};

/// An unseeded reset in a copy's log.
const RESET: u32 = u32::MAX;

/// `N` copies of one domain, stepped together (see the module docs).
pub struct VecEnv {
    envs: Vec<Box<dyn Env>>,
    /// Episode step limit (truncation), at most the domain's own.
    limit: usize,
    /// Copies whose episode ended at the last step (reset at the next).
    pending: Vec<bool>,
    /// Steps of every copy's current episode.
    t: Vec<usize>,
    started: bool,
    seeds: Vec<Option<u64>>,
    logs: Vec<Vec<u32>>,
    obs_dim: usize,
    n_actions: usize,
}

/// The output buffers of one [`VecEnv::step`], each of length `N` (`obs`:
/// `N × obs_dim`, copy after copy).
pub struct VecOut<'a> {
    /// Observations.
    pub obs: &'a mut [f64],
    /// Rewards (0 for a copy reset by this step).
    pub reward: &'a mut [f64],
    /// Episode ended in a terminal state.
    pub terminated: &'a mut [bool],
    /// Episode ended at the step limit.
    pub truncated: &'a mut [bool],
    /// The domain's success signal after the step.
    pub success: &'a mut [bool],
}

/// Owned output buffers of a [`VecEnv`] step, sized for `N` copies.
#[derive(Debug, Clone, PartialEq)]
pub struct VecBuffers {
    /// Observations, `N × obs_dim`, copy after copy.
    pub obs: Vec<f64>,
    /// Rewards.
    pub reward: Vec<f64>,
    /// Episode ended in a terminal state.
    pub terminated: Vec<bool>,
    /// Episode ended at the step limit.
    pub truncated: Vec<bool>,
    /// The domain's success signal.
    pub success: Vec<bool>,
}

impl VecBuffers {
    /// Zeroed buffers for `v`'s copies.
    pub fn for_env(v: &VecEnv) -> VecBuffers {
        let n = v.num_envs();
        VecBuffers {
            obs: vec![0.0; n * v.obs_dim()],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            success: vec![false; n],
        }
    }
    /// The buffers as a step's output.
    pub fn out(&mut self) -> VecOut<'_> {
        VecOut {
            obs: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            success: &mut self.success,
        }
    }
}

/// What rebuilds a [`VecEnv`] of the same domain: per copy the last reset
/// seed, the log since, whether a reset is pending and the episode's steps.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct VecSnapshot {
    /// Every copy's last seeded reset.
    pub seeds: Vec<Option<u64>>,
    /// Every copy's log since: `u32::MAX` an unseeded reset, else an action.
    pub logs: Vec<Vec<u32>>,
    /// Copies to be reset at the next step.
    pub pending: Vec<bool>,
    /// Steps of every copy's current episode.
    pub t: Vec<usize>,
    /// Whether [`VecEnv::reset`] was ever called.
    pub started: bool,
}

impl VecEnv {
    /// `num` copies of `config`'s domain; `limit` caps the episode length
    /// below the domain's own (`None`: the domain's).
    pub fn new(config: &DomainConfig, num: usize, limit: Option<usize>) -> Result<VecEnv> {
        if num == 0 {
            return Err(EnvError::param("num_envs", "must be positive"));
        }
        if limit == Some(0) {
            return Err(EnvError::param("max_episode_steps", "must be positive"));
        }
        let envs = (0..num)
            .map(|_| config.build_env())
            .collect::<Result<Vec<_>>>()?;
        let obs_dim = envs[0].obs_dim();
        let n_actions = envs[0].n_actions();
        let limit = limit.unwrap_or(usize::MAX).min(envs[0].max_steps());
        Ok(VecEnv {
            envs,
            limit,
            pending: vec![false; num],
            t: vec![0; num],
            started: false,
            seeds: vec![None; num],
            logs: vec![Vec::new(); num],
            obs_dim,
            n_actions,
        })
    }

    /// Number of copies.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }
    /// Observation dimension of one copy.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Number of discrete actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// The episode step limit.
    pub fn limit(&self) -> usize {
        self.limit
    }

    fn check_len(&self, what: &str, len: usize) -> Result<()> {
        if len != self.envs.len() {
            return Err(EnvError::param(
                what,
                format!("{len} given for {} environments", self.envs.len()),
            ));
        }
        Ok(())
    }

    fn check_obs(&self, len: usize) -> Result<()> {
        let (n, d) = (self.envs.len(), self.obs_dim);
        if len != n * d {
            return Err(EnvError::param(
                "obs",
                format!("{len} values for {n} copies × {d}"),
            ));
        }
        Ok(())
    }

    /// Reset every copy, copy `i` with `seeds[i]` (`None`: continue its
    /// stream), writing the observations into `obs` (`N × obs_dim`).
    pub fn reset(&mut self, seeds: &[Option<u64>], obs: &mut [f64]) -> Result<()> {
        self.check_len("seed", seeds.len())?;
        self.check_obs(obs.len())?;
        let d = self.obs_dim;
        for (i, e) in self.envs.iter_mut().enumerate() {
            obs[i * d..(i + 1) * d].copy_from_slice(e.reset(seeds[i]));
            match seeds[i] {
                Some(s) => {
                    self.seeds[i] = Some(s);
                    self.logs[i].clear();
                }
                None => self.logs[i].push(RESET),
            }
            self.pending[i] = false;
            self.t[i] = 0;
        }
        self.started = true;
        Ok(())
    }

    /// One step of every copy with `actions[i]`, into `out`. A copy whose
    /// episode ended at the last step is reset instead (next-step autoreset).
    pub fn step(&mut self, actions: &[usize], out: VecOut<'_>) -> Result<()> {
        if !self.started {
            return Err(EnvError::State(
                "step() before reset(): call reset() to start the episodes".into(),
            ));
        }
        self.check_len("actions", actions.len())?;
        for (what, len) in [
            ("reward", out.reward.len()),
            ("terminated", out.terminated.len()),
            ("truncated", out.truncated.len()),
            ("success", out.success.len()),
        ] {
            self.check_len(what, len)?;
        }
        self.check_obs(out.obs.len())?;
        if let Some(i) = actions.iter().position(|&a| a >= self.n_actions) {
            return Err(EnvError::param(
                format!("actions[{i}]"),
                format!(
                    "{} out of range: the domain has {} actions",
                    actions[i], self.n_actions
                ),
            ));
        }
        let d = self.obs_dim;
        for (i, e) in self.envs.iter_mut().enumerate() {
            let obs = &mut out.obs[i * d..(i + 1) * d];
            if self.pending[i] {
                obs.copy_from_slice(e.reset(None));
                self.logs[i].push(RESET);
                self.pending[i] = false;
                self.t[i] = 0;
                out.reward[i] = 0.0;
                out.terminated[i] = false;
                out.truncated[i] = false;
                out.success[i] = false;
                continue;
            }
            self.logs[i].push(actions[i] as u32);
            let mut o = e.step(actions[i]);
            self.t[i] += 1;
            if !o.terminated && self.t[i] >= self.limit {
                o.truncated = true;
            }
            obs.copy_from_slice(e.observation());
            out.reward[i] = o.reward;
            out.terminated[i] = o.terminated;
            out.truncated[i] = o.truncated;
            out.success[i] = e.success();
            self.pending[i] = o.terminated || o.truncated;
        }
        Ok(())
    }

    /// What [`VecEnv::restore`] needs to rebuild this vector environment.
    pub fn snapshot(&self) -> VecSnapshot {
        VecSnapshot {
            seeds: self.seeds.clone(),
            logs: self.logs.clone(),
            pending: self.pending.clone(),
            t: self.t.clone(),
            started: self.started,
        }
    }

    /// The vector environment `snapshot` was taken of, given the same
    /// domain, number of copies and limit: every copy replayed.
    pub fn restore(
        config: &DomainConfig,
        num: usize,
        limit: Option<usize>,
        snapshot: VecSnapshot,
    ) -> Result<VecEnv> {
        let mut v = VecEnv::new(config, num, limit)?;
        let s = snapshot;
        if [s.seeds.len(), s.logs.len(), s.pending.len(), s.t.len()] != [num; 4] {
            return Err(EnvError::State(format!(
                "a vector environment snapshot of {num} copies holds {} seeds, {} logs, {} flags and {} counters",
                s.seeds.len(),
                s.logs.len(),
                s.pending.len(),
                s.t.len()
            )));
        }
        let n_actions = v.n_actions;
        for (i, e) in v.envs.iter_mut().enumerate() {
            if let Some(seed) = s.seeds[i] {
                e.reset(Some(seed));
            }
            for &a in &s.logs[i] {
                if a == RESET {
                    e.reset(None);
                } else if (a as usize) < n_actions {
                    e.step(a as usize);
                } else {
                    return Err(EnvError::State(format!(
                        "a vector environment snapshot: copy {i} logs action {a}, but the domain has {n_actions} actions"
                    )));
                }
            }
            if s.t[i] > v.limit {
                return Err(EnvError::State(format!(
                    "a vector environment snapshot: copy {i} is {} steps into an episode limited to {}",
                    s.t[i], v.limit
                )));
            }
        }
        v.seeds = s.seeds;
        v.logs = s.logs;
        v.pending = s.pending;
        v.t = s.t;
        v.started = s.started;
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vector environment against `N` single environments driven by
    /// hand with the same seeds, actions and next-step autoreset.
    #[test]
    fn matches_single_environments_with_next_step_autoreset() {
        for name in crate::names() {
            let config = DomainConfig::from_name(name).unwrap();
            let n = 3;
            let limit = 9;
            let mut v = VecEnv::new(&config, n, Some(limit)).unwrap();
            let d = v.obs_dim();
            let mut singles: Vec<Box<dyn Env>> =
                (0..n).map(|_| config.build_env().unwrap()).collect();
            let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(40 + i)).collect();
            let mut b = VecBuffers::for_env(&v);
            v.reset(&seeds, &mut b.obs).unwrap();
            for (i, e) in singles.iter_mut().enumerate() {
                assert_eq!(&b.obs[i * d..(i + 1) * d], e.reset(seeds[i]), "{name}");
            }
            let mut pending = vec![false; n];
            let mut t = vec![0; n];
            let mut ends = 0;
            for k in 0..30 {
                let acts: Vec<usize> = (0..n).map(|i| (k * 7 + i * 3) % v.n_actions()).collect();
                v.step(&acts, b.out()).unwrap();
                for (i, e) in singles.iter_mut().enumerate() {
                    let obs = &b.obs[i * d..(i + 1) * d];
                    if pending[i] {
                        assert_eq!(obs, e.reset(None), "{name}");
                        assert!(
                            b.reward[i] == 0.0 && !b.terminated[i] && !b.truncated[i],
                            "{name}"
                        );
                        pending[i] = false;
                        t[i] = 0;
                        continue;
                    }
                    let o = e.step(acts[i]);
                    t[i] += 1;
                    let tr = o.truncated || (!o.terminated && t[i] >= limit);
                    assert_eq!(obs, e.observation(), "{name}");
                    assert_eq!(
                        (b.reward[i], b.terminated[i], b.truncated[i], b.success[i]),
                        (o.reward, o.terminated, tr, e.success()),
                        "{name}"
                    );
                    pending[i] = o.terminated || tr;
                    ends += usize::from(pending[i]);
                }
            }
            assert!(ends >= n, "{name}: autoreset not exercised");
        }
    }

    #[test]
    fn restored_snapshot_continues_identically() {
        let config = DomainConfig::from_name("pp-po").unwrap();
        let n = 2;
        let mut a = VecEnv::new(&config, n, Some(6)).unwrap();
        let mut buf = VecBuffers::for_env(&a);
        a.reset(&[Some(1), Some(2)], &mut buf.obs).unwrap();
        let mut step = |v: &mut VecEnv, k: usize| {
            let acts: Vec<usize> = (0..n).map(|i| (k + 2 * i) % v.n_actions()).collect();
            v.step(&acts, buf.out()).unwrap();
            buf.clone()
        };
        for k in 0..13 {
            step(&mut a, k);
        }
        let mut b = VecEnv::restore(&config, n, Some(6), a.snapshot()).unwrap();
        assert_eq!(a.snapshot(), b.snapshot());
        for k in 13..40 {
            assert_eq!(step(&mut a, k), step(&mut b, k));
        }
    }

    #[test]
    fn bad_calls_are_errors_naming_the_argument() {
        let config = DomainConfig::from_name("gridworld").unwrap();
        let e = VecEnv::new(&config, 0, None).err().unwrap().to_string();
        assert!(e.contains("num_envs"), "{e}");
        let mut v = VecEnv::new(&config, 2, None).unwrap();
        let mut buf = VecBuffers::for_env(&v);
        let mut go =
            |v: &mut VecEnv, acts: &[usize]| v.step(acts, buf.out()).map_err(|e| e.to_string());
        assert!(go(&mut v, &[0, 0]).unwrap_err().contains("before reset"));
        v.reset(&[Some(0), None], &mut vec![0.0; 2 * v.obs_dim()])
            .unwrap();
        assert!(go(&mut v, &[0]).unwrap_err().contains("`actions`"));
        assert!(go(&mut v, &[0, 99]).unwrap_err().contains("`actions[1]`"));
        let mut s = v.snapshot();
        s.logs[0].push(7_000);
        let e = VecEnv::restore(&config, 2, None, s)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("copy 0 logs action 7000"), "{e}");
    }
}
