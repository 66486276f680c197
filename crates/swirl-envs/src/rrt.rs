//! A goal-biased kinodynamic RRT for Parallel Parking, as the paper used to
//! generate its demonstrations (on the deterministic dynamics).
//!
//! The tree grows in the full state `(x, y, heading, speed)`. Each
//! iteration samples a target (the slot with probability `goal_bias`,
//! at a small backward speed when `reverse_in`,
//! else uniformly over the state bounds), finds the nearest node in the
//! weighted metric `dx² + dy² + (0.3·dθ)² + dv²` (heading difference
//! wrapped), and extends it by the best of the 9 actions held for a random
//! number of steps in `1..=max_hold`, simulated with the noise-free
//! dynamics and checked for collision at every step (swept: the midpoint
//! and the end of each step, as the environment checks). After each
//! extension that ends near the slot, a *goal connection* tries to stop the
//! car in place (braking straight ahead until the speed is exactly zero)
//! and accepts the plan when the stopped state is parked. With
//! `reverse_in` (the default) only plans whose last motion is backward
//! are accepted: the car positions itself, then reverses into the slot, as
//! in the paper's demonstrations ("orienting the car correctly before
//! reversing"); without it the planner also finds forward entries. Plans longer
//! than `max_steps` are never extended.
use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result};
use crate::parking::{ParkingDynamics, ROOM_X, ROOM_Y, wrap_angle};
use swirl_core::seed;

/// Parameters of the planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RrtParams {
    /// Maximum tree extensions before giving up (default 40000).
    pub max_iters: usize,
    /// Probability of sampling the goal (default 0.2).
    pub goal_bias: f64,
    /// Longest time an action is held in one extension, in steps (default 4).
    pub max_hold: usize,
    /// Longest plan, in steps (default 190, under the 200-step episode limit).
    pub max_steps: usize,
    /// Accept only plans that end by reversing into the slot, as a driver
    /// parallel-parks (default true).
    pub reverse_in: bool,
    /// Shortcut-smooth each plan ([`smooth`]) until it is at most this many
    /// times the A* plan's length from its start (default 1.25; 0 keeps
    /// the raw RRT plan).
    pub smooth_ratio: f64,
}

impl Default for RrtParams {
    fn default() -> Self {
        RrtParams {
            max_iters: 40_000,
            goal_bias: 0.2,
            max_hold: 4,
            max_steps: 190,
            reverse_in: true,
            smooth_ratio: 1.25,
        }
    }
}

impl RrtParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return Err(EnvError::param(
                "goal_bias",
                "must be a probability in [0, 1]",
            ));
        }
        if !(self.smooth_ratio == 0.0
            || (self.smooth_ratio >= 1.0 && self.smooth_ratio.is_finite()))
        {
            return Err(EnvError::param(
                "smooth_ratio",
                "must be 0 (no smoothing) or at least 1",
            ));
        }
        if self.max_hold == 0 || self.max_steps == 0 || self.max_iters == 0 {
            return Err(EnvError::param(
                "max_hold/max_steps/max_iters",
                "must be positive",
            ));
        }
        Ok(())
    }
}

struct Node {
    state: [f64; 4],
    parent: usize,
    action: usize,
    hold: usize,
    depth: usize,
}

const W_HEADING: f64 = 0.3;

#[inline]
fn dist2(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    let dh = W_HEADING * wrap_angle(a[2] - b[2]);
    let dv = a[3] - b[3];
    dx * dx + dy * dy + dh * dh + dv * dv
}

/// What holding an action does.
enum Hold {
    /// Collided on the way.
    Hit,
    /// Parked after this many steps (the episode would end there).
    Parked(usize),
    /// Ended in this state.
    Free([f64; 4]),
}

/// Simulate holding `action` for `hold` steps without noise.
fn hold_action(
    d: &ParkingDynamics,
    s: &[f64; 4],
    action: usize,
    hold: usize,
    reverse_in: bool,
) -> Hold {
    let mut s = *s;
    for k in 0..hold {
        let (n, hit) = d.advance_branch(&s, action, 0);
        if hit {
            return Hold::Hit;
        }
        if d.geometry.is_parked(&n) {
            // Parked from a backward motion, or from any motion when allowed.
            return if !reverse_in || s[3] < 0.0 {
                Hold::Parked(k + 1)
            } else {
                Hold::Hit
            };
        }
        s = n;
    }
    Hold::Free(s)
}

fn path_to(nodes: &[Node], mut k: usize) -> Vec<usize> {
    let mut actions = Vec::with_capacity(nodes[k].depth);
    while k != 0 {
        let n = &nodes[k];
        for _ in 0..n.hold {
            actions.push(n.action);
        }
        k = n.parent;
    }
    actions.reverse();
    actions
}

/// Brake straight ahead until the car stops; the actions and whether it
/// is then parked (`None` on a collision).
fn stop(d: &ParkingDynamics, s: &[f64; 4]) -> Option<(Vec<usize>, bool)> {
    let mut s = *s;
    let mut acts = Vec::new();
    while s[3] != 0.0 {
        // Action 1: accel −1, steer 0; action 7: accel +1, steer 0.
        let a = if s[3] > 0.0 { 1 } else { 7 };
        let (n, hit) = d.advance_branch(&s, a, 0);
        if hit || acts.len() > 12 {
            return None;
        }
        acts.push(a);
        s = n;
        if d.geometry.is_parked(&s) {
            return Some((acts, true));
        }
    }
    Some((acts, false))
}

/// Plan a collision-free action sequence from `start` to a parked state on
/// the deterministic dynamics `d`. Returns the actions; the last state they
/// reach satisfies [`is_parked`].
pub fn plan(
    d: &ParkingDynamics,
    start: [f64; 4],
    params: &RrtParams,
    rng: &mut seed::Rng,
) -> Result<Vec<usize>> {
    params.validate()?;
    if d.geometry.is_parked(&start) {
        return Ok(vec![]);
    }
    let mut nodes = vec![Node {
        state: start,
        parent: usize::MAX,
        action: 0,
        hold: 0,
        depth: 0,
    }];
    let g = d.geometry;
    let slot = g.slot();
    // The reference point of a car lying straight in the middle of the gap.
    let (goal_x, goal_y) = (
        0.5 * (slot[0] + slot[1]) - g.axle_offset,
        -ROOM_Y + 0.5 * g.slot_depth,
    );
    for _ in 0..params.max_iters {
        let target = if rng.random::<f64>() < params.goal_bias {
            [
                goal_x + rng.random_range(-0.1..0.1),
                goal_y + rng.random_range(-0.025..0.025),
                rng.random_range(-0.1..0.1),
                if params.reverse_in {
                    rng.random_range(-0.1..0.0)
                } else {
                    0.0
                },
            ]
        } else {
            [
                rng.random_range(-ROOM_X..ROOM_X),
                rng.random_range(-ROOM_Y..ROOM_Y),
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                rng.random_range(-g.max_speed..g.max_speed),
            ]
        };
        let (near, _) = nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.depth + params.max_hold + 12 <= params.max_steps)
            .map(|(i, n)| (i, dist2(&n.state, &target)))
            .fold((usize::MAX, f64::MAX), |b, c| if c.1 < b.1 { c } else { b });
        if near == usize::MAX {
            continue;
        }
        let hold = rng.random_range(1..=params.max_hold);
        let from = nodes[near].state;
        let mut best: Option<(usize, [f64; 4], f64)> = None;
        for a in 0..9 {
            match hold_action(d, &from, a, hold, params.reverse_in) {
                Hold::Hit => {}
                Hold::Parked(k) => {
                    let mut actions = path_to(&nodes, near);
                    actions.extend(std::iter::repeat_n(a, k));
                    return Ok(actions);
                }
                Hold::Free(s) => {
                    let e = dist2(&s, &target);
                    if best.is_none_or(|b| e < b.2) {
                        best = Some((a, s, e));
                    }
                }
            }
        }
        let Some((a, s, _)) = best else { continue };
        let depth = nodes[near].depth + hold;
        nodes.push(Node {
            state: s,
            parent: near,
            action: a,
            hold,
            depth,
        });
        let id = nodes.len() - 1;
        // Goal connection near the slot.
        let (bx, by) = g.body_centre(s[0], s[1], s[2]);
        if by < slot[3] + 0.05
            && bx > slot[0]
            && bx < slot[1]
            && s[3].abs() <= 0.12
            && (!params.reverse_in || s[3] < 0.0)
            && let Some((brake, true)) = stop(d, &s)
            && depth + brake.len() <= params.max_steps
        {
            let mut actions = path_to(&nodes, id);
            actions.extend(brake);
            return Ok(actions);
        }
    }
    Err(EnvError::Demo(format!(
        "the RRT found no parking plan from ({:.3}, {:.3}, {:.3}, {:.3}) in {} iterations",
        start[0], start[1], start[2], start[3], params.max_iters
    )))
}

/// Shortcut-smooth and re-time a parking plan, so that it is locally
/// optimal as SWIRL assumes of demonstrations: walking back from the end of
/// the plan, the tail from each visited state is replaced by the project's
/// A* plan from that state (`crate::search`, weight 1.5, same motion
/// constraint) whenever that is shorter, until the plan is at most `ratio`
/// times the A* plan from the start (or the start is reached). The RRT's
/// positioning is kept where it is already efficient; its wandering and its
/// held actions are replaced by a direct, re-timed completion; if no
/// shortcut gets within `ratio`, the A* plan replaces the whole. Returns the
/// new plan and the A* plan's length from the start (`None` if the search
/// found none within its budget).
pub fn smooth(
    d: &ParkingDynamics,
    start: [f64; 4],
    plan: &[usize],
    ratio: f64,
    reverse_in: bool,
) -> (Vec<usize>, Option<usize>) {
    use crate::search::{Motion, SearchOutcome, search};
    const BUDGET: usize = 100_000;
    let motion = if reverse_in {
        Motion::EndsBackward
    } else {
        Motion::Any
    };
    let states = |plan: &[usize]| {
        let mut s = start;
        let mut out = vec![s];
        for &a in plan {
            s = d.advance_branch(&s, a, 0).0;
            out.push(s);
        }
        out
    };
    let optimal = match search(d, start, motion, 1.5, plan.len(), 16 * BUDGET) {
        SearchOutcome::Found(p) => Some(p),
        _ => None,
    };
    let target = optimal.as_ref().map(|o| ratio * o.len() as f64);
    let mut plan = plan.to_vec();
    let mut i = plan.len().saturating_sub(2);
    loop {
        if target.is_some_and(|t| plan.len() as f64 <= t) {
            break;
        }
        let s = states(&plan)[i];
        let rest = plan.len() - i;
        if let SearchOutcome::Found(p) = search(d, s, motion, 1.5, rest - 1, BUDGET)
            && p.len() < rest
        {
            plan.truncate(i);
            plan.extend(p);
        }
        if i == 0 {
            break;
        }
        i -= 1;
    }
    // Where no shortcut got within the ratio, the A* plan itself.
    if let Some(o) = &optimal
        && target.is_some_and(|t| plan.len() as f64 > t)
    {
        plan = o.clone();
    }
    (plan, optimal.map(|o| o.len()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parking::{ParkingParams, ParkingVariant};

    #[test]
    fn smoothing_shortens_keeps_parking_and_meets_its_ratio() {
        let quiet = ParkingParams {
            noise: 0.0,
            ..ParkingParams::default()
        };
        let d = ParkingDynamics::new(ParkingVariant::FullObs, &quiet).unwrap();
        let start = [0.6, -0.62, 0.02, 0.21];
        let raw_params = RrtParams {
            smooth_ratio: 0.0,
            ..RrtParams::default()
        };
        let raw = plan(&d, start, &raw_params, &mut seed::rng(11)).unwrap();
        let (smooth_plan, optimal) = smooth(&d, start, &raw, 1.25, true);
        assert!(smooth_plan.len() <= raw.len());
        let optimal = optimal.expect("the calibrated layout has a reverse park");
        assert!(smooth_plan.len() as f64 <= 1.25 * optimal as f64);
        // The smoothed plan parks at its last step, backward, without a collision.
        let (mut s, mut last_motion) = (start, 0.0);
        for (t, &a) in smooth_plan.iter().enumerate() {
            let (n, hit) = d.advance_branch(&s, a, 0);
            assert!(!hit);
            assert_eq!(d.geometry.is_parked(&n), t + 1 == smooth_plan.len());
            if n[3] != 0.0 {
                last_motion = n[3];
            } else if s[3] != 0.0 {
                last_motion = s[3];
            }
            s = n;
        }
        assert!(last_motion < 0.0, "the plan must end by reversing");
    }
}
