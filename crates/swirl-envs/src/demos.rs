//! Demonstrators: planned parking demonstrations and policy rollouts.
//!
//! The grid demonstrator is [`crate::grid::grid_demos`] and the cutting one
//! [`crate::cutting::cutting_demos`]; this module holds the parking
//! demonstrator (the RRT of [`crate::rrt`] run from start states drawn
//! from the start distribution) and the generic [`rollout_demos`] used for
//! Acrobot, where the paper sampled a converged Q-learning policy.
use swirl_core::{Demonstration, Env, Policy, Trajectory, seed};

use crate::error::{EnvError, Result};
use crate::parking::{Parking, ParkingDynamics, ParkingParams, ParkingVariant};
use crate::rrt::{self, RrtParams};

/// `n` parking demonstrations: demonstration `i` starts from a state drawn
/// with the seed `derive(seed, i)` from the start distribution and follows
/// an RRT plan on the noise-free dynamics of `variant` (the steering bias
/// of the transfer variant included); when the planner gives up it is run
/// again (at most twice) with the streams `derive(derive(seed, i), k)`. The plan is replayed in the
/// noise-free environment, which must report success; each demonstration
/// holds the observations from the start to the parked state and the
/// action at each step (the parked state repeats the last action).
pub fn parking_demos(
    variant: ParkingVariant,
    params: &ParkingParams,
    n: usize,
    seed_value: u64,
    rrt_params: &RrtParams,
) -> Result<Vec<Trajectory>> {
    let quiet = ParkingParams {
        noise: 0.0,
        ..params.clone()
    };
    let mut env = Parking::new(variant, &quiet)?;
    let dynamics = *env.dynamics();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut rng = seed::rng(seed::derive(seed_value, i as u64));
        let start = env.sample_start(&mut rng);
        // Up to three planner runs, each with its own derived stream.
        let mut plan = rrt::plan(&dynamics, start, rrt_params, &mut rng);
        for attempt in 1..3u64 {
            if plan.is_ok() {
                break;
            }
            let mut retry = seed::rng(seed::derive(seed::derive(seed_value, i as u64), attempt));
            plan = rrt::plan(&dynamics, start, rrt_params, &mut retry);
        }
        let actions = plan?;
        let actions = if rrt_params.smooth_ratio > 0.0 {
            rrt::smooth(
                &dynamics,
                start,
                &actions,
                rrt_params.smooth_ratio,
                rrt_params.reverse_in,
            )
            .0
        } else {
            actions
        };
        out.push(
            replay_parking_plan(&mut env, start, &actions)
                .map_err(|e| EnvError::Demo(format!("parking demonstration {i}: {e}")))?,
        );
    }
    Ok(out)
}

/// Replay a parking plan (an action sequence from `start`) in `env`, which
/// should be noise-free, and record it as a demonstration: the observations
/// from the start to the parked state and the action at each step (the
/// parked state repeats the last action). The plan must park at its last
/// step, not before, within the step limit.
pub fn replay_parking_plan(
    env: &mut Parking,
    start: [f64; 4],
    actions: &[usize],
) -> Result<Trajectory> {
    env.reset(Some(0));
    env.set_state(&start)
        .map_err(|e| EnvError::Demo(e.to_string()))?;
    let mut data = env.observation().to_vec();
    for (t, &a) in actions.iter().enumerate() {
        let o = env.step(a);
        data.extend_from_slice(env.observation());
        if o.terminated && t + 1 != actions.len() {
            return Err(EnvError::Demo(format!("the plan ended early at step {t}")));
        }
    }
    if !env.success() || actions.len() > env.max_steps() {
        return Err(EnvError::Demo("the replayed plan does not park".into()));
    }
    let mut acts = actions.to_vec();
    acts.push(*actions.last().unwrap_or(&4));
    Trajectory::new(env.obs_names(), data, Some(acts)).map_err(|e| EnvError::Demo(e.to_string()))
}

/// Check a parking demonstration against the deterministic dynamics: from
/// its first state, replaying its actions reproduces its states (within
/// 1e-9), never collides, and ends parked, within the step limit. When the
/// speed is not observed, some start speed among the multiples of the
/// acceleration increment (the start distribution's speeds) must do so.
pub fn parking_demo_ok(dynamics: &ParkingDynamics, demo: &dyn Demonstration) -> bool {
    if demo.is_empty() || demo.len() > dynamics.max_steps + 1 {
        return false;
    }
    let first = demo.state(0);
    if let Some(&v) = first.get(3) {
        return replays(dynamics, demo, v);
    }
    let step = dynamics.geometry.speed_step();
    let n = (dynamics.geometry.max_speed / step + 1e-9).floor() as i64;
    (-n..=n).any(|k| replays(dynamics, demo, k as f64 * step))
}

fn replays(dynamics: &ParkingDynamics, demo: &dyn Demonstration, v0: f64) -> bool {
    let first = demo.state(0);
    let mut s = [first[0], first[1], first[2], v0];
    for t in 0..demo.len() - 1 {
        let Some(a) = demo.action(t) else {
            return false;
        };
        if a >= 9 || dynamics.geometry.is_parked(&s) {
            return false;
        }
        let (n, hit) = dynamics.advance_branch(&s, a, 0);
        if hit {
            return false;
        }
        s = n;
        let obs = demo.state(t + 1);
        if obs.iter().zip(&s).any(|(a, b)| (a - b).abs() > 1e-9) {
            return false;
        }
    }
    dynamics.geometry.is_parked(&s)
}

/// Roll out `policy` on `env` and keep the successful episodes until `n`
/// are collected. Episode `k` is reset with the seed `derive(seed, k)`;
/// at most `50·n` episodes are tried. Each demonstration holds the
/// observations from the reset to the final state and the action at each
/// step (the final state repeats the last action). Unsuccessful episodes
/// are discarded, so the demonstrations show the task being completed, as
/// the paper's sampled Acrobot demonstrations do.
pub fn rollout_demos(
    env: &mut dyn Env,
    policy: &mut dyn Policy,
    n: usize,
    seed_value: u64,
) -> Result<Vec<Trajectory>> {
    let mut out = Vec::with_capacity(n);
    let max_episodes = 50 * n.max(1);
    let names = env.obs_names();
    for k in 0..max_episodes {
        if out.len() == n {
            break;
        }
        env.reset(Some(seed::derive(seed_value, k as u64)));
        policy.reset();
        let mut data = env.observation().to_vec();
        let mut actions = Vec::new();
        loop {
            let a = policy.act(env.observation());
            if a >= env.n_actions() {
                return Err(EnvError::Demo(format!(
                    "the policy chose action {a}, but {} has {} actions",
                    env.name(),
                    env.n_actions()
                )));
            }
            let o = env.step(a);
            actions.push(a);
            data.extend_from_slice(env.observation());
            if o.terminated || o.truncated {
                break;
            }
        }
        if env.success() {
            let last = *actions.last().unwrap_or(&0);
            actions.push(last);
            out.push(
                Trajectory::new(names.clone(), data, Some(actions))
                    .map_err(|e| EnvError::Demo(e.to_string()))?,
            );
        }
    }
    if out.len() < n {
        return Err(EnvError::Demo(format!(
            "only {} of {n} rollouts of the policy on {} succeeded in {max_episodes} episodes",
            out.len(),
            env.name()
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rrt_demos_park_without_collision() {
        let params = ParkingParams::default();
        // The raw RRT plans (smoothing has its own test in `rrt`).
        let raw = RrtParams {
            smooth_ratio: 0.0,
            ..RrtParams::default()
        };
        let demos = parking_demos(ParkingVariant::FullObs, &params, 2, 3, &raw).unwrap();
        let quiet = ParkingParams {
            noise: 0.0,
            ..params
        };
        let d = ParkingDynamics::new(ParkingVariant::FullObs, &quiet).unwrap();
        for demo in &demos {
            assert!(parking_demo_ok(&d, demo));
            assert!(demo.len() <= 201);
        }
        // A corrupted demonstration is caught.
        let mut acts = demos[0].actions().unwrap().to_vec();
        acts[0] = (acts[0] + 3) % 9;
        let bad = Trajectory::new(
            demos[0].column_names().to_vec(),
            demos[0].data().to_vec(),
            Some(acts),
        )
        .unwrap();
        assert!(!parking_demo_ok(&d, &bad));
    }
}
