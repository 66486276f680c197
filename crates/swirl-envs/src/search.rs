//! A weighted A* search for parking plans on the noise-free dynamics.
//!
//! The project's reference planner: it gives the time-optimal plan (within
//! the weight and the state grid below) from a start, against which the RRT
//! demonstrations are measured, and it decides whether a layout admits a
//! *forward-only* park (one in which the car never moves backward), which
//! the calibration of the parking domain excludes (docs/DOMAINS.md).
//!
//! States are merged on a 2 cm × 2 cm × 3° × one-speed-step grid (plus the
//! direction of the last motion); the heuristic is the distance from the
//! car's body centre to the centres of a car lying straight in the slot,
//! over the farthest a body centre moves in one step, or the braking steps,
//! whichever is larger. With `weight` 1 and an exhausted queue the search
//! is exhaustive on that grid.
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use crate::parking::{CAR_LENGTH, CAR_WIDTH, DT, ParkingDynamics, STEER, wrap_angle};

/// Which plans count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// The car never moves backward.
    ForwardOnly,
    /// The last motion before parking is backward (the paper's manoeuvre;
    /// a state parked after a forward motion ends the episode, so it is a
    /// dead end).
    EndsBackward,
    /// Any plan.
    Any,
}

/// What a search found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SearchOutcome {
    /// A plan (its actions); its last state is parked.
    Found(Vec<usize>),
    /// Every reachable grid cell within the step limit was expanded: there
    /// is no such plan on the search grid.
    Exhausted,
    /// The expansion budget ran out first.
    Budget,
}

#[derive(Clone)]
struct Node {
    s: [f64; 4],
    parent: u32,
    action: u8,
    g: u16,
    backward: bool,
}

/// Lower bound on the steps from `s` to parked (see the module docs).
fn steps_bound(d: &ParkingDynamics, s: &[f64; 4]) -> f64 {
    let g = &d.geometry;
    let slot = g.parked_zone();
    let (hl, hw) = (0.5 * CAR_LENGTH, 0.5 * CAR_WIDTH);
    let (bx, by) = g.body_centre(s[0], s[1], s[2]);
    let dx = (slot[0] + hl - bx).max(bx - (slot[1] - hl)).max(0.0);
    let dy = (slot[2] + hw - by).max(by - (slot[3] - hw)).max(0.0);
    let turn = (STEER + d.bias.abs()).tan() / CAR_LENGTH;
    let per_step = g.max_speed * DT * (1.0 + g.axle_offset * turn);
    ((dx * dx + dy * dy).sqrt() / per_step).max((s[3] / g.speed_step()).abs().round() - 1.0)
}

/// Search a plan from `start` on the noise-free dynamics `d` (its noise is
/// ignored), at most `max_steps` long, expanding at most `max_expansions`
/// nodes. `weight` ≥ 1 inflates the heuristic (1.5 is fast and within a few
/// steps of optimal on parking).
pub fn search(
    d: &ParkingDynamics,
    start: [f64; 4],
    motion: Motion,
    weight: f64,
    max_steps: usize,
    max_expansions: usize,
) -> SearchOutcome {
    let geometry = d.geometry;
    if geometry.is_parked(&start) {
        return SearchOutcome::Found(vec![]);
    }
    let cell = |s: &[f64; 4], backward: bool| {
        (
            (s[0] / 0.02).round() as i32,
            (s[1] / 0.02).round() as i32,
            (wrap_angle(s[2]) / 3f64.to_radians()).round() as i32,
            (s[3] / geometry.speed_step()).round() as i32,
            backward,
        )
    };
    let mut nodes = vec![Node {
        s: start,
        parent: u32::MAX,
        action: 0,
        g: 0,
        backward: false,
    }];
    let mut best: HashMap<(i32, i32, i32, i32, bool), u16> = HashMap::new();
    let mut open = BinaryHeap::new();
    open.push(Reverse((
        (steps_bound(d, &start) * weight * 1e3) as u64,
        0u64,
        0u32,
    )));
    let (mut pushed, mut expanded) = (0u64, 0usize);
    while let Some(Reverse((_, _, id))) = open.pop() {
        expanded += 1;
        if expanded > max_expansions {
            return SearchOutcome::Budget;
        }
        let n = nodes[id as usize].clone();
        if n.g as usize >= max_steps {
            continue;
        }
        for a in 0..9usize {
            let (s, hit) = d.advance_branch(&n.s, a, 0);
            if hit || (motion == Motion::ForwardOnly && s[3] < 0.0) {
                continue;
            }
            let backward = if s[3] != 0.0 {
                s[3] < 0.0
            } else {
                n.backward || n.s[3] < 0.0
            };
            let g = n.g + 1;
            if geometry.is_parked(&s) {
                if motion == Motion::EndsBackward && !backward {
                    continue;
                }
                let mut plan = vec![a];
                let mut c = id;
                while nodes[c as usize].parent != u32::MAX {
                    plan.push(nodes[c as usize].action as usize);
                    c = nodes[c as usize].parent;
                }
                plan.reverse();
                return SearchOutcome::Found(plan);
            }
            let key = cell(&s, backward);
            if best.get(&key).is_some_and(|&b| b <= g) {
                continue;
            }
            best.insert(key, g);
            let nid = nodes.len() as u32;
            nodes.push(Node {
                s,
                parent: id,
                action: a as u8,
                g,
                backward,
            });
            pushed += 1;
            let f = g as f64 + weight * steps_bound(d, &s);
            open.push(Reverse(((f * 1e3) as u64, pushed, nid)));
        }
    }
    SearchOutcome::Exhausted
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parking::{Layout, ParkingGeometry, ParkingParams, ParkingVariant};

    fn dynamics(layout: Layout) -> ParkingDynamics {
        let p = ParkingParams {
            noise: 0.0,
            layout,
            ..ParkingParams::default()
        };
        ParkingDynamics::new(ParkingVariant::FullObs, &p).unwrap()
    }

    /// Replays a plan and checks it parks at its last step without a collision.
    fn parks(d: &ParkingDynamics, start: [f64; 4], plan: &[usize]) -> bool {
        let mut s = start;
        for (t, &a) in plan.iter().enumerate() {
            let (n, hit) = d.advance_branch(&s, a, 0);
            if hit || (t + 1 < plan.len() && d.geometry.is_parked(&n)) {
                return false;
            }
            s = n;
        }
        d.geometry.is_parked(&s)
    }

    #[test]
    fn found_plans_park_and_respect_the_motion() {
        let d = dynamics(Layout::Calibrated);
        let start = [0.55, -0.62, 0.0, 0.12];
        let SearchOutcome::Found(plan) =
            search(&d, start, Motion::EndsBackward, 1.5, 190, 2_000_000)
        else {
            panic!("the calibrated layout admits a reverse park");
        };
        assert!(parks(&d, start, &plan));
        // From beside the gap (not ahead of it), the lane layout's 0.25 m
        // tolerance, which accepts a car stopped in the lane, admits a
        // forward park.
        let d = dynamics(Layout::Lane);
        let start = [-0.25, -0.62, 0.0, 0.0];
        let SearchOutcome::Found(fwd) = search(&d, start, Motion::ForwardOnly, 1.5, 190, 2_000_000)
        else {
            panic!("a forward park from beside the gap");
        };
        assert!(parks(&d, start, &fwd));
        // Replay: the speed never goes negative.
        let mut s = start;
        for &a in &fwd {
            s = d.advance_branch(&s, a, 0).0;
            assert!(s[3] >= 0.0);
        }
    }

    #[test]
    fn a_slot_shorter_than_the_car_is_exhausted() {
        // A 0.32 m gap for a 0.3 m car with a 0.52 m turning radius: no
        // forward entry fits; the forward-only search must run out of cells.
        let g = ParkingGeometry {
            slot_length: 0.32,
            axle_offset: 0.1,
            ..ParkingGeometry::strict()
        };
        let d = dynamics(Layout::Custom(g));
        let out = search(
            &d,
            [-0.3, -0.45, 0.0, 0.0],
            Motion::ForwardOnly,
            1.0,
            20,
            20_000_000,
        );
        assert_eq!(out, SearchOutcome::Exhausted);
    }
}
