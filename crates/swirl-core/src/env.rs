//! Environments (Gymnasium-shaped) and dynamics models.
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// What one step of an environment returns besides the new observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// The task's true (delayed) reward for this step.
    pub reward: f64,
    /// The episode ended inside the task (goal, pit, collision).
    pub terminated: bool,
    /// The episode was cut by the step limit.
    pub truncated: bool,
}

/// A task environment with discrete actions, shaped like Gymnasium's `Env`.
///
/// The environment owns its random number generator: `reset(Some(seed))`
/// reseeds it, `reset(None)` continues the stream. `observation()` is the
/// feature vector the learners see (PP-PO hides the speed); `state()` is the
/// full simulator state.
pub trait Env: Send {
    /// Domain name.
    fn name(&self) -> &str;
    /// Observation dimension.
    fn obs_dim(&self) -> usize;
    /// Number of discrete actions.
    fn n_actions(&self) -> usize;
    /// Bounds `(lo, hi)` of every observation component.
    fn obs_bounds(&self) -> Vec<(f64, f64)>;
    /// Names of the observation components.
    fn obs_names(&self) -> Vec<String>;
    /// Names of the full state components.
    fn state_names(&self) -> Vec<String>;
    /// Start an episode; returns the first observation.
    fn reset(&mut self, seed: Option<u64>) -> &[f64];
    /// Apply `action` (`< n_actions()`).
    fn step(&mut self, action: usize) -> StepOutcome;
    /// The current observation.
    fn observation(&self) -> &[f64];
    /// The full simulator state.
    fn state(&self) -> &[f64];
    /// Put the simulator in `state` (the documented state order).
    fn set_state(&mut self, state: &[f64]) -> Result<()>;
    /// Whether the task has been completed in this episode.
    fn success(&self) -> bool;
    /// The episode step limit.
    fn max_steps(&self) -> usize;
    /// For tabular domains: the index of the current discrete state.
    fn discrete_state(&self) -> Option<usize> {
        None
    }
    /// For tabular domains: the number of discrete states.
    fn n_discrete_states(&self) -> Option<usize> {
        None
    }
    /// A boxed copy (same parameters and state).
    fn clone_box(&self) -> Box<dyn Env>;
}

/// Known dynamics of a domain, used by MaxEnt-IRL and by planners.
pub trait Model: Send + Sync {
    /// Full state dimension.
    fn state_dim(&self) -> usize;
    /// Number of discrete actions.
    fn n_actions(&self) -> usize;
    /// Bounds of every state component.
    fn state_bounds(&self) -> Vec<(f64, f64)>;
    /// The observation (features) of a state.
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>);
    /// The successor distribution of `(state, action)`: pushes
    /// `(next_state, probability)` pairs summing to 1 onto `out` (cleared first).
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>);
    /// Whether a state ends the episode.
    fn is_terminal(&self, state: &[f64]) -> bool;
    /// The exact tabular MDP, for domains whose state space is finite.
    fn tabular(&self) -> Option<TabularMdp> {
        None
    }
}

/// A finite MDP: sparse transitions, and the observation of every state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TabularMdp {
    /// Number of states.
    pub n_states: usize,
    /// Number of actions.
    pub n_actions: usize,
    /// `transitions[s * n_actions + a]` = `(next, probability)` pairs.
    pub transitions: Vec<Vec<(usize, f64)>>,
    /// Observation dimension.
    pub obs_dim: usize,
    /// Row-major `n_states × obs_dim` observations.
    pub observations: Vec<f64>,
    /// Terminal (absorbing) states.
    pub terminal: Vec<bool>,
}

impl TabularMdp {
    /// Check shapes, indices and that every transition row sums to 1 (tolerance 1e-9).
    pub fn validate(&self) -> Result<()> {
        let (s, a) = (self.n_states, self.n_actions);
        if self.transitions.len() != s * a {
            return Err(Error::Invalid(format!(
                "model has {} transition rows, expected {}",
                self.transitions.len(),
                s * a
            )));
        }
        if self.observations.len() != s * self.obs_dim || self.terminal.len() != s {
            return Err(Error::Invalid(
                "model observations or terminal flags have the wrong size".into(),
            ));
        }
        for (i, row) in self.transitions.iter().enumerate() {
            let mut sum = 0.0;
            for &(n, p) in row {
                if n >= s || !(p >= 0.0) || !p.is_finite() {
                    return Err(Error::Invalid(format!(
                        "model row (state {}, action {}) has an invalid entry ({n}, {p})",
                        i / a,
                        i % a
                    )));
                }
                sum += p;
            }
            if (sum - 1.0).abs() > 1e-9 {
                return Err(Error::Invalid(format!(
                    "model row (state {}, action {}) sums to {sum}, not 1",
                    i / a,
                    i % a
                )));
            }
        }
        Ok(())
    }

    /// The observation of state `s`.
    pub fn observation(&self, s: usize) -> &[f64] {
        &self.observations[s * self.obs_dim..(s + 1) * self.obs_dim]
    }
}

impl<T: Model + ?Sized> Model for &T {
    fn state_dim(&self) -> usize {
        (**self).state_dim()
    }
    fn n_actions(&self) -> usize {
        (**self).n_actions()
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        (**self).state_bounds()
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        (**self).observe(state, obs)
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        (**self).outcomes(state, action, out)
    }
    fn is_terminal(&self, state: &[f64]) -> bool {
        (**self).is_terminal(state)
    }
    fn tabular(&self) -> Option<TabularMdp> {
        (**self).tabular()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn validate_rejects_rows_not_summing_to_one() {
        let mut m = TabularMdp {
            n_states: 2,
            n_actions: 1,
            transitions: vec![vec![(1, 1.0)], vec![(1, 1.0)]],
            obs_dim: 1,
            observations: vec![0.0, 1.0],
            terminal: vec![false, true],
        };
        m.validate().unwrap();
        m.transitions[0] = vec![(0, 0.5), (1, 0.4)];
        let e = m.validate().unwrap_err().to_string();
        assert!(e.contains("sums to 0.9"), "{e}");
        m.transitions[0] = vec![(5, 1.0)];
        assert!(m.validate().is_err());
    }
}
