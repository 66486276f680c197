//! Line following for the cutting task of Table 2.
//!
//! A planar end-effector must move from a random start to the beginning of
//! a marked line and then follow the line to its end. Units are cm.
//!
//! - State `(x, y)`; observation `(x, y, d)` with `d` the distance from the
//!   end-effector to the line (the paper's visual feature, a pixel distance,
//!   here already converted to cm).
//! - Actions: unit steps 0 `+x`, 1 `−x`, 2 `+y`, 3 `−y` of `step` cm
//!   (default 0.25 cm); each move gets independent Gaussian errors of
//!   standard deviation `noise` cm (default 0.02) on both axes. The
//!   end-effector stays in the workspace `[−5, 7] × [−5, 7]`.
//! - The line starts at the origin with direction `angle` (default 0°) and
//!   has length `length` (default 5 cm): straight when `radius = 0` (the
//!   training lines), otherwise an arc of that radius curving to the left
//!   (the test lines of Table 2: 4.0, 3.5, 3.0, 2.5, 2.0, 1.5 cm).
//! - Start: `(x, y) ~ U([−3, −1]²)`, i.e. 1.4–4.2 cm from the line start.
//! - Rule: the cut starts the first time the end-effector is within
//!   `tolerance` (1 cm) of the line start; from then on it must stay within
//!   `tolerance` of the line (else the episode terminates, reward 0) and
//!   succeeds (reward 1, terminates) once within `end_tolerance` (0.3 cm)
//!   of the line's end. Reward 0 otherwise; truncated after 200 steps.
use rand::RngExt;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use swirl_core::{Demonstration, Env, StepOutcome, Trajectory, seed};

use crate::error::{EnvError, Result};

/// Workspace bounds (cm), both axes.
pub const WORKSPACE: (f64, f64) = (-5.0, 7.0);
/// Start distribution (cm), both axes.
pub const START_BOX: (f64, f64) = (-3.0, -1.0);
/// The test radii of Table 2 (cm).
pub const TEST_RADII: [f64; 6] = [4.0, 3.5, 3.0, 2.5, 2.0, 1.5];

/// Parameters of the cutting domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CuttingParams {
    /// Arc radius of the line in cm; 0 = straight (default 0).
    pub radius: f64,
    /// Direction of the line at its start, degrees (default 0).
    pub angle: f64,
    /// Length of the line in cm (default 5).
    pub length: f64,
    /// Size of a unit step in cm (default 0.25).
    pub step: f64,
    /// Standard deviation of the execution error of a step, cm per axis (default 0.02).
    pub noise: f64,
    /// Positioning and tracking tolerance in cm (default 1).
    pub tolerance: f64,
    /// Distance to the line's end that completes the cut, cm (default 0.3).
    pub end_tolerance: f64,
    /// Episode step limit (default 200).
    pub max_steps: usize,
}

impl Default for CuttingParams {
    fn default() -> Self {
        CuttingParams {
            radius: 0.0,
            angle: 0.0,
            length: 5.0,
            step: 0.25,
            noise: 0.02,
            tolerance: 1.0,
            end_tolerance: 0.3,
            max_steps: 200,
        }
    }
}

impl CuttingParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        let pos = |n: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(EnvError::param(n, "must be positive"))
            }
        };
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(EnvError::param(
                "radius",
                "must be 0 (straight) or a positive radius in cm",
            ));
        }
        if self.radius > 0.0 && self.length >= 1.9 * std::f64::consts::PI * self.radius {
            return Err(EnvError::param(
                "length",
                "must be shorter than 95% of the arc's full circle",
            ));
        }
        if !self.angle.is_finite() {
            return Err(EnvError::param("angle", "must be finite"));
        }
        pos("length", self.length)?;
        pos("step", self.step)?;
        pos("tolerance", self.tolerance)?;
        pos("end_tolerance", self.end_tolerance)?;
        if self.end_tolerance < 0.75 * self.step {
            return Err(EnvError::param(
                "end_tolerance",
                "must be at least 0.75·step so the lattice of steps can reach the line's end",
            ));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return Err(EnvError::param("noise", "must be >= 0"));
        }
        if self.max_steps == 0 {
            return Err(EnvError::param("max_steps", "must be positive"));
        }
        Ok(())
    }

    /// The line these parameters describe.
    pub fn line(&self) -> CutLine {
        CutLine::new(self.radius, self.angle.to_radians(), self.length)
    }
}

/// A marked line starting at the origin: straight or a left-curving arc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CutLine {
    /// Radius (0 = straight).
    pub radius: f64,
    /// Initial direction (rad).
    pub angle: f64,
    /// Length (cm).
    pub length: f64,
}

impl CutLine {
    /// A line of radius `radius` (0 = straight), initial direction `angle` (rad), length `length`.
    pub fn new(radius: f64, angle: f64, length: f64) -> Self {
        CutLine {
            radius,
            angle,
            length,
        }
    }
    /// The start point (the origin).
    pub fn start(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
    /// The point at arc length `s` (clamped to the line).
    pub fn point(&self, s: f64) -> [f64; 2] {
        let s = s.clamp(0.0, self.length);
        let (sa, ca) = self.angle.sin_cos();
        if self.radius == 0.0 {
            [s * ca, s * sa]
        } else {
            let r = self.radius;
            let (cx, cy) = (-sa * r, ca * r);
            let phi = s / r;
            // Start vector from the centre is -n = (sa, -ca) * r, rotated by phi.
            let (sp, cp) = phi.sin_cos();
            let (vx, vy) = (sa * r, -ca * r);
            [cx + vx * cp - vy * sp, cy + vx * sp + vy * cp]
        }
    }
    /// The end point.
    pub fn end(&self) -> [f64; 2] {
        self.point(self.length)
    }
    /// Distance from `p` to the line and the arc length of its closest point.
    #[inline]
    pub fn project(&self, p: [f64; 2]) -> (f64, f64) {
        let (sa, ca) = self.angle.sin_cos();
        if self.radius == 0.0 {
            let s = (p[0] * ca + p[1] * sa).clamp(0.0, self.length);
            let (dx, dy) = (p[0] - s * ca, p[1] - s * sa);
            ((dx * dx + dy * dy).sqrt(), s)
        } else {
            let r = self.radius;
            let (qx, qy) = (p[0] + sa * r, p[1] - ca * r);
            // Angle of q from the start direction (sa, -ca), counter-clockwise.
            let (ux, uy) = (sa, -ca);
            let mut phi = (ux * qy - uy * qx).atan2(ux * qx + uy * qy);
            if phi < 0.0 {
                phi += std::f64::consts::TAU;
            }
            let span = self.length / r;
            if phi <= span {
                (((qx * qx + qy * qy).sqrt() - r).abs(), phi * r)
            } else {
                let e = self.end();
                let de = ((p[0] - e[0]).powi(2) + (p[1] - e[1]).powi(2)).sqrt();
                let ds = (p[0] * p[0] + p[1] * p[1]).sqrt();
                if ds <= de {
                    (ds, 0.0)
                } else {
                    (de, self.length)
                }
            }
        }
    }
    /// Distance from `p` to the line.
    #[inline]
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        self.project(p).0
    }
}

#[inline]
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Action deltas (unit steps): +x, −x, +y, −y.
pub const MOVES: [[f64; 2]; 4] = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];

/// The cutting environment.
#[derive(Clone, Debug)]
pub struct Cutting {
    params: CuttingParams,
    line: CutLine,
    end: [f64; 2],
    normal: Normal<f64>,
    state: [f64; 2],
    obs: [f64; 3],
    cutting: bool,
    t: usize,
    success: bool,
    rng: seed::Rng,
}

impl Cutting {
    /// Build with checked parameters.
    pub fn new(params: &CuttingParams) -> Result<Cutting> {
        params.validate()?;
        let line = params.line();
        let mut c = Cutting {
            params: params.clone(),
            line,
            end: line.end(),
            normal: Normal::new(0.0, params.noise.max(0.0))
                .map_err(|e| EnvError::param("noise", e.to_string()))?,
            state: [0.0; 2],
            obs: [0.0; 3],
            cutting: false,
            t: 0,
            success: false,
            rng: seed::rng(0),
        };
        c.reset(Some(0));
        Ok(c)
    }

    /// The line.
    pub fn line(&self) -> &CutLine {
        &self.line
    }

    /// Whether the cut has started.
    pub fn cutting(&self) -> bool {
        self.cutting
    }

    fn refresh(&mut self) {
        let d = self.line.distance(self.state);
        self.obs = [self.state[0], self.state[1], d];
    }
}

impl Env for Cutting {
    fn name(&self) -> &str {
        "cutting"
    }
    fn obs_dim(&self) -> usize {
        3
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        let diag = (WORKSPACE.1 - WORKSPACE.0) * std::f64::consts::SQRT_2;
        vec![WORKSPACE, WORKSPACE, (0.0, diag)]
    }
    fn obs_names(&self) -> Vec<String> {
        ["x", "y", "d"].map(String::from).to_vec()
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y"].map(String::from).to_vec()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Some(s) = seed {
            self.rng = seed::rng(s);
        }
        self.state = [
            self.rng.random_range(START_BOX.0..START_BOX.1),
            self.rng.random_range(START_BOX.0..START_BOX.1),
        ];
        self.cutting = false;
        self.t = 0;
        self.success = false;
        self.refresh();
        &self.obs
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        assert!(action < 4, "cutting action {action} out of range 0..4");
        let m = MOVES[action];
        let mut p = [
            self.state[0] + m[0] * self.params.step,
            self.state[1] + m[1] * self.params.step,
        ];
        if self.params.noise > 0.0 {
            p[0] += self.normal.sample(&mut self.rng);
            p[1] += self.normal.sample(&mut self.rng);
        }
        p[0] = p[0].clamp(WORKSPACE.0, WORKSPACE.1);
        p[1] = p[1].clamp(WORKSPACE.0, WORKSPACE.1);
        self.state = p;
        self.t += 1;
        self.refresh();
        let tol = self.params.tolerance;
        if !self.cutting && dist(p, self.line.start()) <= tol {
            self.cutting = true;
        }
        let (mut reward, mut terminated) = (0.0, false);
        if self.cutting {
            if self.obs[2] > tol {
                terminated = true;
            } else if dist(p, self.end) <= self.params.end_tolerance {
                reward = 1.0;
                terminated = true;
                self.success = true;
            }
        }
        StepOutcome {
            reward,
            terminated,
            truncated: !terminated && self.t >= self.params.max_steps,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.state
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        if state.len() != 2
            || state
                .iter()
                .any(|v| !v.is_finite() || *v < WORKSPACE.0 || *v > WORKSPACE.1)
        {
            return Err(EnvError::State(format!(
                "a cutting state is (x, y) in cm inside [-5, 7]²: got {state:?}"
            ))
            .into());
        }
        self.state = [state[0], state[1]];
        self.cutting = false;
        self.success = false;
        self.refresh();
        Ok(())
    }
    fn success(&self) -> bool {
        self.success
    }
    fn max_steps(&self) -> usize {
        self.params.max_steps
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// Position and tracking errors of a rollout (Table 2), in cm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CuttingErrors {
    /// Distance from the line start at the closest approach to it.
    pub position: f64,
    /// Mean distance to the line over the steps after that closest approach.
    pub tracking: f64,
    /// Largest distance to the line over those steps.
    pub max_tracking: f64,
}

/// Position and tracking errors of a trajectory whose first two columns
/// are `(x, y)` in cm, for `line`. The positioning phase ends at the step
/// closest to the line start (the first such step on ties); the cut is
/// every later step.
pub fn cutting_errors(line: &CutLine, demo: &dyn Demonstration) -> CuttingErrors {
    let start = line.start();
    let mut t0 = 0;
    let mut best = f64::INFINITY;
    for t in 0..demo.len() {
        let s = demo.state(t);
        let d = dist([s[0], s[1]], start);
        if d < best {
            best = d;
            t0 = t;
        }
    }
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for t in t0 + 1..demo.len() {
        let s = demo.state(t);
        let d = line.distance([s[0], s[1]]);
        sum += d;
        max = max.max(d);
        n += 1;
    }
    CuttingErrors {
        position: best,
        tracking: if n > 0 { sum / n as f64 } else { 0.0 },
        max_tracking: max,
    }
}

/// Whether a cutting demonstration (columns `x, y, d`) satisfies the task:
/// it comes within `tolerance` of the line start (the origin), its `d`
/// column never exceeds `tolerance` from then on, and it ends within
/// `end_tolerance` of the end of a line of length `length` (for a
/// straight line: at distance `length` from the origin, whatever its direction).
pub fn cutting_demo_ok(params: &CuttingParams, demo: &dyn Demonstration) -> bool {
    if demo.dim() < 3 || demo.is_empty() {
        return false;
    }
    let Some(t0) = (0..demo.len()).find(|&t| {
        let s = demo.state(t);
        dist([s[0], s[1]], [0.0, 0.0]) <= params.tolerance
    }) else {
        return false;
    };
    if (t0..demo.len()).any(|t| demo.state(t)[2] > params.tolerance) {
        return false;
    }
    let last = demo.state(demo.len() - 1);
    if params.radius == 0.0 {
        let r = dist([last[0], last[1]], [0.0, 0.0]);
        (r - params.length).abs() <= params.end_tolerance
    } else {
        dist([last[0], last[1]], params.line().end()) <= params.end_tolerance
    }
}

/// Parameters of the cutting demonstrator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CuttingDemoParams {
    /// Each demonstration's line direction is `angle + U(−spread, spread)` degrees (default 20).
    pub angle_spread: f64,
    /// Pursuit look-ahead along the line, cm (default 0.5).
    pub lookahead: f64,
}

impl Default for CuttingDemoParams {
    fn default() -> Self {
        CuttingDemoParams {
            angle_spread: 20.0,
            lookahead: 0.5,
        }
    }
}

/// `n` line-following demonstrations, executed without noise: demonstration
/// `i` (seed `derive(seed, i)`) draws its start from the start distribution
/// and its line direction from `angle ± angle_spread` (the paper's "various
/// marked straight lines"), steps greedily (larger axis error first) to the
/// lattice point nearest the line start, then follows the line by choosing
/// the unit step closest to the point `lookahead` cm ahead of its
/// projection, until the cut completes. Columns `x, y, d`; the final state
/// repeats the last action.
pub fn cutting_demos(
    params: &CuttingParams,
    n: usize,
    seed_value: u64,
    demo: &CuttingDemoParams,
) -> Result<Vec<Trajectory>> {
    if !(demo.angle_spread.is_finite() && demo.angle_spread >= 0.0 && demo.lookahead > 0.0) {
        return Err(EnvError::param(
            "angle_spread/lookahead",
            "must be >= 0 and > 0",
        ));
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut rng = seed::rng(seed::derive(seed_value, i as u64));
        let angle = params.angle
            + if demo.angle_spread > 0.0 {
                rng.random_range(-demo.angle_spread..demo.angle_spread)
            } else {
                0.0
            };
        let p = CuttingParams {
            angle,
            noise: 0.0,
            ..params.clone()
        };
        let mut env = Cutting::new(&p)?;
        env.reset(Some(rng.random()));
        let line = *env.line();
        let mut data = env.observation().to_vec();
        let mut actions = Vec::new();
        let h = p.step;
        let mut positioning = true;
        while actions.len() < p.max_steps {
            let s = [env.state()[0], env.state()[1]];
            let a = if positioning {
                let (ex, ey) = (-s[0], -s[1]);
                if ex.abs() <= 0.5 * h && ey.abs() <= 0.5 * h {
                    positioning = false;
                    continue;
                }
                if ex.abs() >= ey.abs() {
                    if ex > 0.0 { 0 } else { 1 }
                } else if ey > 0.0 {
                    2
                } else {
                    3
                }
            } else {
                let (_, along) = line.project(s);
                let target = line.point(along + demo.lookahead);
                (0..4)
                    .min_by(|&a, &b| {
                        let pa = [s[0] + MOVES[a][0] * h, s[1] + MOVES[a][1] * h];
                        let pb = [s[0] + MOVES[b][0] * h, s[1] + MOVES[b][1] * h];
                        dist(pa, target).total_cmp(&dist(pb, target))
                    })
                    .unwrap()
            };
            let o = env.step(a);
            actions.push(a);
            data.extend_from_slice(env.observation());
            if o.terminated || o.truncated {
                break;
            }
        }
        if !env.success() {
            return Err(EnvError::Demo(format!(
                "cutting demonstration {i} (line at {angle:.1}°) did not complete the cut"
            )));
        }
        let last = *actions.last().unwrap_or(&0);
        actions.push(last);
        out.push(
            Trajectory::new(env.obs_names(), data, Some(actions))
                .map_err(|e| EnvError::Demo(e.to_string()))?,
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_geometry_closed_forms() {
        let l = CutLine::new(0.0, 0.0, 5.0);
        assert_eq!(l.distance([2.0, 1.0]), 1.0);
        assert_eq!(l.distance([-3.0, 4.0]), 5.0);
        assert_eq!(l.distance([8.0, 4.0]), 5.0);
        let a = CutLine::new(2.0, 0.0, std::f64::consts::PI * 2.0); // a half circle
        let e = a.end();
        assert!((e[0]).abs() < 1e-12 && (e[1] - 4.0).abs() < 1e-12, "{e:?}");
        let (d, s) = a.project([3.0, 2.0]);
        assert!((d - 1.0).abs() < 1e-12 && (s - std::f64::consts::PI).abs() < 1e-12);
        assert!((a.distance([0.0, 2.0]) - 2.0).abs() < 1e-12); // the centre
        // Beyond the ends: distance to the nearest end.
        assert!((a.distance([-1.0, 0.0]) - 1.0).abs() < 1e-12);
        // Rotated arcs: points on the arc are at distance 0.
        let r = CutLine::new(1.5, 0.7, 4.0);
        for k in 0..=20 {
            let p = r.point(4.0 * k as f64 / 20.0);
            let (d, s) = r.project(p);
            assert!(
                d < 1e-12 && (s - 4.0 * k as f64 / 20.0).abs() < 1e-9,
                "{k} {d} {s}"
            );
        }
    }

    fn quiet(p: CuttingParams) -> Cutting {
        Cutting::new(&CuttingParams { noise: 0.0, ..p }).unwrap()
    }

    #[test]
    fn following_the_line_succeeds() {
        let mut c = quiet(CuttingParams::default());
        c.set_state(&[-0.75, 0.0]).unwrap();
        let mut last = None;
        for _ in 0..40 {
            let o = c.step(0);
            last = Some(o);
            if o.terminated {
                break;
            }
        }
        let o = last.unwrap();
        assert!(o.terminated && o.reward == 1.0 && c.success());
        assert!((c.state()[0] - 4.75).abs() < 1e-9);
    }

    #[test]
    fn leaving_the_line_after_the_start_fails() {
        let mut c = quiet(CuttingParams::default());
        c.set_state(&[0.0, 0.0]).unwrap();
        c.step(0);
        assert!(c.cutting());
        let mut ended = None;
        for _ in 0..10 {
            let o = c.step(2);
            if o.terminated {
                ended = Some(o);
                break;
            }
        }
        let o = ended.unwrap();
        assert_eq!(o.reward, 0.0);
        assert!(!c.success() && c.observation()[2] > 1.0);
        // Before the cut starts, being far from the line is fine.
        let mut c = quiet(CuttingParams::default());
        c.set_state(&[-3.0, -3.0]).unwrap();
        assert!(!c.step(3).terminated);
    }

    #[test]
    fn truncation_and_workspace() {
        let mut c = quiet(CuttingParams::default());
        c.set_state(&[-4.9, -4.9]).unwrap();
        for t in 0..200 {
            let o = c.step(1);
            assert_eq!(c.state()[0], f64::max(-5.0, -4.9 - 0.25 * (t + 1) as f64));
            assert_eq!(o.truncated, t == 199);
        }
        assert!(c.set_state(&[9.0, 0.0]).is_err());
    }

    #[test]
    fn demos_start_at_the_line_and_stay_on_it() {
        let p = CuttingParams::default();
        let demos = cutting_demos(&p, 5, 4, &CuttingDemoParams::default()).unwrap();
        for d in &demos {
            assert!(cutting_demo_ok(&p, d));
            let e = cutting_errors(&CutLine::new(0.0, 0.0, 5.0), d);
            assert!(e.position <= 1.0);
        }
        // And on the test arcs (zero spread).
        for r in TEST_RADII {
            let p = CuttingParams {
                radius: r,
                ..Default::default()
            };
            let demo = CuttingDemoParams {
                angle_spread: 0.0,
                ..Default::default()
            };
            let d = cutting_demos(&p, 2, 9, &demo).unwrap();
            for d in &d {
                assert!(cutting_demo_ok(&p, d), "radius {r}");
                let e = cutting_errors(&p.line(), d);
                assert!(e.position < 0.2 && e.max_tracking < 0.5, "{r} {e:?}");
            }
        }
    }

    #[test]
    fn errors_of_a_known_path() {
        // Approach to 0.5 cm of the start, then run parallel 0.2 cm off the line.
        let line = CutLine::new(0.0, 0.0, 5.0);
        let data = vec![-2.0, 0.0, 0.0, -0.5, 0.0, 0.0, 1.0, 0.2, 0.0, 2.0, 0.2, 0.0];
        let t = Trajectory::from_rows(3, data, None).unwrap();
        let e = cutting_errors(&line, &t);
        assert!((e.position - 0.5).abs() < 1e-12);
        assert!((e.tracking - 0.2).abs() < 1e-12 && (e.max_tracking - 0.2).abs() < 1e-12);
    }
}
