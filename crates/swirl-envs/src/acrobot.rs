//! Acrobot: Gymnasium's Acrobot-v1 ("book" dynamics, RK4 over Δt = 0.2),
//! with the paper's delayed 0/1 reward, torque noise and a second-link
//! length parameter.
//!
//! With `noise = 0` and `link2_length = 1` a step reproduces Gymnasium's
//! `AcrobotEnv.step` operation for operation in float64 (the same
//! expression order in `_dsdt`, the same single-interval `rk4`, the same
//! `wrap` and `bound`); `fixtures/acrobot/` holds transitions produced by
//! Gymnasium and the tests compare against them.
//!
//! - State and observation `(θ1, θ2, θ̇1, θ̇2)`: angles wrapped to
//!   `[−π, π]`, `|θ̇1| ≤ 4π`, `|θ̇2| ≤ 9π` (Gymnasium observes
//!   `(cos θ1, sin θ1, cos θ2, sin θ2, θ̇1, θ̇2)`; the raw angles are used here
//!   so that regions and rewards live in the state the segmentation sees).
//! - Actions: torque `{−1, 0, +1}` on the second joint; with `noise > 0`
//!   the torque gets `U(−noise, noise)` (Gymnasium's `torque_noise_max`).
//! - Start: every component `U(−0.1, 0.1)` rounded to float32 (as Gymnasium).
//! - Success: tip height `−l1 cos θ1 − l2 cos(θ1 + θ2) > 1`: reward 1 and the
//!   episode terminates (the paper's delayed reward; Gymnasium gives −1 per
//!   step instead). Otherwise reward 0; truncated after 1000 steps.
//! - `link2_length` `l2` (default 1): the second link's centre of mass is at
//!   `l2/2` and its moment of inertia scales as `l2²` (both equal
//!   Gymnasium's constants at `l2 = 1`); its mass stays 1.
use rand::RngExt;
use serde::{Deserialize, Serialize};
use swirl_core::{Env, Model, StepOutcome, seed};

use crate::error::{EnvError, Result};

use std::f64::consts::PI;

/// Time step (s).
pub const DT: f64 = 0.2;
/// Length of link 1 (m).
pub const LINK_LENGTH_1: f64 = 1.0;
/// Mass of link 1 (kg).
pub const LINK_MASS_1: f64 = 1.0;
/// Mass of link 2 (kg).
pub const LINK_MASS_2: f64 = 1.0;
/// Centre of mass of link 1 (m).
pub const LINK_COM_POS_1: f64 = 0.5;
/// Moment of inertia of each link at the default length.
pub const LINK_MOI: f64 = 1.0;
/// Velocity limit of joint 1.
pub const MAX_VEL_1: f64 = 4.0 * PI;
/// Velocity limit of joint 2.
pub const MAX_VEL_2: f64 = 9.0 * PI;
/// Torques of the three actions.
pub const AVAIL_TORQUE: [f64; 3] = [-1.0, 0.0, 1.0];
/// Gravity (m/s²).
pub const GRAVITY: f64 = 9.8;

/// Parameters of the Acrobot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AcrobotParams {
    /// Half-width of the uniform torque noise (N·m) added to every torque (default 0.1).
    pub noise: f64,
    /// Length of the second link (m) (default 1).
    pub link2_length: f64,
    /// Episode step limit (default 1000).
    pub max_steps: usize,
}

impl Default for AcrobotParams {
    fn default() -> Self {
        AcrobotParams {
            noise: 0.1,
            link2_length: 1.0,
            max_steps: 1000,
        }
    }
}

impl AcrobotParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.noise.is_finite() && self.noise >= 0.0 && self.noise <= 1.0) {
            return Err(EnvError::param("noise", "must be in [0, 1] N·m"));
        }
        if !(self.link2_length.is_finite() && self.link2_length >= 0.1 && self.link2_length <= 10.0)
        {
            return Err(EnvError::param("link2_length", "must be in [0.1, 10] m"));
        }
        if self.max_steps == 0 {
            return Err(EnvError::param("max_steps", "must be positive"));
        }
        Ok(())
    }
}

/// The physical constants derived from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AcrobotDynamics {
    /// Length of link 2.
    pub l2: f64,
    /// Centre of mass of link 2.
    pub lc2: f64,
    /// Moment of inertia of link 2.
    pub i2: f64,
    /// Torque noise half-width.
    pub noise: f64,
    /// Step limit.
    pub max_steps: usize,
}

impl AcrobotDynamics {
    /// Check the parameters and derive the constants.
    pub fn new(p: &AcrobotParams) -> Result<Self> {
        p.validate()?;
        Ok(AcrobotDynamics {
            l2: p.link2_length,
            lc2: 0.5 * p.link2_length,
            i2: LINK_MOI * p.link2_length * p.link2_length,
            noise: p.noise,
            max_steps: p.max_steps,
        })
    }

    /// Gymnasium's `_dsdt` ("book" variant) on the state augmented with the torque.
    #[inline]
    fn dsdt(&self, s: &[f64; 5]) -> [f64; 5] {
        let m1 = LINK_MASS_1;
        let m2 = LINK_MASS_2;
        let l1 = LINK_LENGTH_1;
        let lc1 = LINK_COM_POS_1;
        let lc2 = self.lc2;
        let i1 = LINK_MOI;
        let i2 = self.i2;
        let g = GRAVITY;
        let a = s[4];
        let (theta1, theta2, dtheta1, dtheta2) = (s[0], s[1], s[2], s[3]);
        let cos2 = theta2.cos();
        let sin2 = theta2.sin();
        let d1 = m1 * (lc1 * lc1) + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * cos2) + i1 + i2;
        let d2 = m2 * (lc2 * lc2 + l1 * lc2 * cos2) + i2;
        let phi2 = m2 * lc2 * g * (theta1 + theta2 - PI / 2.0).cos();
        let phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * sin2
            - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin2
            + (m1 * lc1 + m2 * l1) * g * (theta1 - PI / 2.0).cos()
            + phi2;
        let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * sin2 - phi2)
            / (m2 * (lc2 * lc2) + i2 - (d2 * d2) / d1);
        let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        [dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0]
    }

    /// One step with the given (noisy) torque: RK4 over `[0, DT]`, then
    /// wrap the angles and bound the velocities.
    #[inline]
    pub fn step(&self, s: &[f64; 4], torque: f64) -> [f64; 4] {
        let y0 = [s[0], s[1], s[2], s[3], torque];
        let dt = DT - 0.0;
        let dt2 = dt / 2.0;
        let k1 = self.dsdt(&y0);
        let k2 = self.dsdt(&axpy(&y0, dt2, &k1));
        let k3 = self.dsdt(&axpy(&y0, dt2, &k2));
        let k4 = self.dsdt(&axpy(&y0, dt, &k3));
        let c = dt / 6.0;
        let mut ns = [0.0; 4];
        for i in 0..4 {
            ns[i] = y0[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        ns[0] = wrap(ns[0], -PI, PI);
        ns[1] = wrap(ns[1], -PI, PI);
        ns[2] = bound(ns[2], -MAX_VEL_1, MAX_VEL_1);
        ns[3] = bound(ns[3], -MAX_VEL_2, MAX_VEL_2);
        ns
    }

    /// The success test: the tip above height 1.
    #[inline]
    pub fn is_up(&self, s: &[f64]) -> bool {
        -LINK_LENGTH_1 * s[0].cos() - self.l2 * (s[1] + s[0]).cos() > 1.0
    }
}

#[inline]
fn axpy(y: &[f64; 5], h: f64, k: &[f64; 5]) -> [f64; 5] {
    [
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
        y[4] + h * k[4],
    ]
}

/// Gymnasium's `wrap`.
#[inline]
pub fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    while x > big_m {
        x -= diff;
    }
    while x < m {
        x += diff;
    }
    x
}

/// Gymnasium's `bound`.
#[inline]
pub fn bound(x: f64, m: f64, big_m: f64) -> f64 {
    x.max(m).min(big_m)
}

/// The Acrobot environment.
#[derive(Clone, Debug)]
pub struct Acrobot {
    dynamics: AcrobotDynamics,
    state: [f64; 4],
    t: usize,
    success: bool,
    rng: seed::Rng,
}

impl Acrobot {
    /// Build with checked parameters.
    pub fn new(params: &AcrobotParams) -> Result<Acrobot> {
        let mut a = Acrobot {
            dynamics: AcrobotDynamics::new(params)?,
            state: [0.0; 4],
            t: 0,
            success: false,
            rng: seed::rng(0),
        };
        a.reset(Some(0));
        Ok(a)
    }

    /// The derived dynamics.
    pub fn dynamics(&self) -> &AcrobotDynamics {
        &self.dynamics
    }

    /// The dynamics model.
    pub fn model(&self) -> AcrobotModel {
        AcrobotModel {
            dynamics: self.dynamics,
        }
    }
}

/// Bounds of the Acrobot state.
pub fn state_bounds() -> Vec<(f64, f64)> {
    vec![
        (-PI, PI),
        (-PI, PI),
        (-MAX_VEL_1, MAX_VEL_1),
        (-MAX_VEL_2, MAX_VEL_2),
    ]
}

impl Env for Acrobot {
    fn name(&self) -> &str {
        "acrobot"
    }
    fn obs_dim(&self) -> usize {
        4
    }
    fn n_actions(&self) -> usize {
        3
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        state_bounds()
    }
    fn obs_names(&self) -> Vec<String> {
        self.state_names()
    }
    fn state_names(&self) -> Vec<String> {
        ["theta1", "theta2", "dtheta1", "dtheta2"]
            .map(String::from)
            .to_vec()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Some(s) = seed {
            self.rng = seed::rng(s);
        }
        // Gymnasium draws U(-0.1, 0.1) and stores it as float32.
        for v in &mut self.state {
            *v = self.rng.random_range(-0.1..0.1f64) as f32 as f64;
        }
        self.t = 0;
        self.success = false;
        &self.state
    }
    #[inline]
    fn step(&mut self, action: usize) -> StepOutcome {
        assert!(action < 3, "acrobot action {action} out of range 0..3");
        let mut torque = AVAIL_TORQUE[action];
        let n = self.dynamics.noise;
        if n > 0.0 {
            torque += -n + 2.0 * n * self.rng.random::<f64>();
        }
        self.state = self.dynamics.step(&self.state, torque);
        self.t += 1;
        let up = self.dynamics.is_up(&self.state);
        self.success = up;
        StepOutcome {
            reward: if up { 1.0 } else { 0.0 },
            terminated: up,
            truncated: !up && self.t >= self.dynamics.max_steps,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.state
    }
    fn state(&self) -> &[f64] {
        &self.state
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        if state.len() != 4 || state.iter().any(|v| !v.is_finite()) {
            return Err(EnvError::State(format!(
                "an acrobot state is 4 finite numbers (theta1, theta2, dtheta1, dtheta2): got {state:?}"
            ))
            .into());
        }
        self.state = [state[0], state[1], state[2], state[3]];
        self.success = false;
        Ok(())
    }
    fn success(&self) -> bool {
        self.success
    }
    fn max_steps(&self) -> usize {
        self.dynamics.max_steps
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// The Acrobot dynamics as a [`Model`]. Without noise `outcomes()` is the
/// single deterministic successor; with torque noise `U(−n, n)` it is the
/// three-point Gauss–Legendre quadrature of the noise (torque offsets `0`,
/// `±n·√(3/5)` with probabilities 8/18, 5/18, 5/18), which matches the
/// noise's moments up to the fifth.
#[derive(Clone, Copy, Debug)]
pub struct AcrobotModel {
    dynamics: AcrobotDynamics,
}

impl AcrobotModel {
    /// The model for `params`.
    pub fn new(params: &AcrobotParams) -> Result<Self> {
        Ok(AcrobotModel {
            dynamics: AcrobotDynamics::new(params)?,
        })
    }
}

impl Model for AcrobotModel {
    fn state_dim(&self) -> usize {
        4
    }
    fn n_actions(&self) -> usize {
        3
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        state_bounds()
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        obs.clear();
        obs.extend_from_slice(&state[..4]);
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        out.clear();
        let s = [state[0], state[1], state[2], state[3]];
        let torque = AVAIL_TORQUE[action];
        let n = self.dynamics.noise;
        if n > 0.0 {
            let off = n * (0.6f64).sqrt();
            for (e, p) in [(0.0, 8.0 / 18.0), (off, 5.0 / 18.0), (-off, 5.0 / 18.0)] {
                out.push((self.dynamics.step(&s, torque + e).to_vec(), p));
            }
        } else {
            out.push((self.dynamics.step(&s, torque).to_vec(), 1.0));
        }
    }
    fn is_terminal(&self, state: &[f64]) -> bool {
        self.dynamics.is_up(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet() -> Acrobot {
        Acrobot::new(&AcrobotParams {
            noise: 0.0,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn wrap_and_bound_follow_gymnasium() {
        assert_eq!(wrap(3.5, -PI, PI), 3.5 - 2.0 * PI);
        assert_eq!(wrap(-7.0, -PI, PI), -7.0 + 2.0 * PI);
        assert_eq!(wrap(-10.0, -PI, PI), -10.0 + 2.0 * PI + 2.0 * PI);
        assert_eq!(wrap(PI, -PI, PI), PI);
        assert_eq!(bound(20.0, -MAX_VEL_1, MAX_VEL_1), MAX_VEL_1);
        assert_eq!(bound(-30.0, -MAX_VEL_2, MAX_VEL_2), -MAX_VEL_2);
    }

    #[test]
    fn hanging_at_rest_stays_at_rest() {
        let mut a = quiet();
        a.set_state(&[0.0, 0.0, 0.0, 0.0]).unwrap();
        let o = a.step(1);
        // cos(0 - π/2) is 6e-17, not 0, in float64 (as in Gymnasium).
        assert!(a.state().iter().all(|v| v.abs() < 1e-15), "{:?}", a.state());
        assert!(!o.terminated && o.reward == 0.0);
    }

    #[test]
    fn energy_is_conserved_without_torque() {
        // With zero torque the dynamics are conservative: RK4 over 50 small
        // swings keeps the mechanical energy within a small drift.
        let d = quiet().dynamics;
        let energy = |s: &[f64; 4]| {
            let (t1, t2, w1, w2) = (s[0], s[1], s[2], s[3]);
            let (l1, lc1, lc2) = (LINK_LENGTH_1, LINK_COM_POS_1, d.lc2);
            let kin = 0.5 * (LINK_MASS_1 * lc1 * lc1 + LINK_MOI) * w1 * w1
                + 0.5
                    * LINK_MASS_2
                    * (l1 * l1 * w1 * w1
                        + lc2 * lc2 * (w1 + w2) * (w1 + w2)
                        + 2.0 * l1 * lc2 * w1 * (w1 + w2) * t2.cos())
                + 0.5 * d.i2 * (w1 + w2) * (w1 + w2);
            let pot = -LINK_MASS_1 * GRAVITY * lc1 * t1.cos()
                - LINK_MASS_2 * GRAVITY * (l1 * t1.cos() + lc2 * (t1 + t2).cos());
            kin + pot
        };
        let mut s = [0.3, -0.2, 0.0, 0.0];
        let e0 = energy(&s);
        for _ in 0..50 {
            s = d.step(&s, 0.0);
        }
        assert!(
            (energy(&s) - e0).abs() < 0.05 * e0.abs(),
            "{} vs {e0}",
            energy(&s)
        );
    }

    #[test]
    fn success_terminates_with_reward_one() {
        let mut a = quiet();
        // Nearly upright and rising: the first step ends the episode.
        a.set_state(&[PI - 0.3, 0.0, 0.0, 0.0]).unwrap();
        let o = a.step(1);
        assert!(o.terminated && o.reward == 1.0 && a.success());
    }

    #[test]
    fn truncation_at_1000() {
        let mut a = quiet();
        a.reset(Some(1));
        for t in 0..1000 {
            let o = a.step(1);
            assert!(!o.terminated);
            assert_eq!(o.truncated, t == 999);
        }
    }

    #[test]
    fn noise_moves_the_state_and_model_quadrature_is_normalised() {
        let mut a = Acrobot::new(&AcrobotParams::default()).unwrap();
        a.reset(Some(3));
        let s0 = [0.5, 0.1, 0.0, 0.0];
        a.set_state(&s0).unwrap();
        a.step(2);
        let noisy = a.state().to_vec();
        let exact = quiet().dynamics.step(&s0, 1.0);
        assert!(noisy.iter().zip(&exact).any(|(x, y)| x != y));
        let mut out = Vec::new();
        a.model().outcomes(&s0, 2, &mut out);
        assert_eq!(out.len(), 3);
        assert!((out.iter().map(|o| o.1).sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(out[0].0, exact.to_vec());
    }

    #[test]
    fn longer_second_link_changes_dynamics_and_success() {
        let long = AcrobotDynamics::new(&AcrobotParams {
            noise: 0.0,
            link2_length: 1.5,
            ..Default::default()
        })
        .unwrap();
        let short = quiet().dynamics;
        let s = [0.4, 0.3, 0.0, 0.0];
        assert_ne!(long.step(&s, 1.0), short.step(&s, 1.0));
        // Tip height 1.5·cos(0.5) = 1.32 with l2 = 1.5, 0.88 with l2 = 1.
        let st = [PI / 2.0, 0.0, 0.0, 0.0];
        assert!(!short.is_up(&st) && !long.is_up(&st));
        let st = [PI / 2.0, PI / 2.0 - 0.5, 0.0, 0.0];
        assert!(long.is_up(&st) && !short.is_up(&st));
    }
}
