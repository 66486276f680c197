//! Seeded synthetic demonstrations with known switch times.
//!
//! A point in the plane (or in `position_dims` dimensions) visits `subgoals`
//! waypoints in order. Two families:
//!
//! - [`Dynamics::Linear`]: in segment `i` the point follows its own linear
//!   feedback law `x_{t+1} = x_t + K_i (g_i − x_t) + σ ε_t`, with
//!   `K_i = k_i [[1, c_i], [−c_i, 1]]` (a gain and a rotation, different per
//!   segment), so it slows down as it approaches each waypoint.
//! - [`Dynamics::Arc`]: in segment `i` the point moves at constant angular
//!   speed along a circular arc from where it is to `g_i` (centre on the
//!   perpendicular bisector), with a radial correction toward the circle:
//!   a nonlinear law, no slow-down at the waypoints. Consecutive arcs bend
//!   opposite ways (an S-curve at every waypoint): two arcs of nearly one
//!   circle would leave no trace of the switch in the dynamics, so no
//!   segmentation could recover it.
//!
//! The segment switches at the first step `τ_i` where the point is within
//! `radius` of `g_i` (linear) or has swept the arc (arc); `τ_i` is the true
//! switch time, the last one is the arrival at the final waypoint, after
//! which the demonstration holds for `hold` steps and ends.
//!
//! - [`Dynamics::MinJerk`]: in segment `i` the point follows a planned
//!   minimum-jerk reach `a + (g_i − a)(10s³ − 15s⁴ + 6s⁵)` from where it is
//!   to `g_i`, the path bowed sideways by `b_i sin²(πs)` in the plane of the
//!   first two dimensions, a bell-shaped speed that is zero at both ends;
//!   the state is the plan plus a tracking error `e_t = 0.6 e_{t−1} + σ ε_t`
//!   (correlated, unlike the other families' process noise). The switch is
//!   the first step within `radius` of `g_i`, as for linear feedback. This
//!   family is not in the development suites; [`minjerk_suite`] uses it.
//!
//! Options add awkward columns: pure-noise columns (i.i.d. normal), constant
//! columns, velocity columns (finite differences of the positions divided by
//! `dt`), and a time warp (each demonstration runs at its own speed factor).
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use swirl_core::Trajectory;

use crate::error::{Result, SegmentError};

/// Family of segment dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// Linear feedback toward each waypoint.
    Linear,
    /// Constant-speed circular arcs between waypoints.
    Arc,
    /// Minimum-jerk reaches between waypoints: from rest to rest along a
    /// bowed path, with a correlated tracking error (`MinJerk` below).
    MinJerk,
}

impl Dynamics {
    /// The short name a suite case's tag gives it (`lin`, `arc`, `mj`).
    pub fn short_name(self) -> &'static str {
        match self {
            Dynamics::Arc => "arc",
            Dynamics::Linear => "lin",
            Dynamics::MinJerk => "mj",
        }
    }
}

/// The optional parts of a spec, in the order of a suite case's tag: the
/// tag's letters and what each stands for ([`SyntheticSpec::parts`]).
pub const SPEC_PARTS: [(&str, &str); 10] = [
    ("n", "pure-noise columns"),
    ("c", "constant columns"),
    ("v", "velocity columns"),
    ("w", "time warp"),
    ("ds", "start dwell"),
    ("de", "end dwell"),
    ("p", "pauses"),
    ("sc", "speed changes"),
    ("g", "gains"),
    ("r", "rotations"),
];

/// What to generate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SyntheticSpec {
    /// Number of demonstrations.
    pub demos: usize,
    /// Number of waypoints (sub-goals).
    pub subgoals: usize,
    /// Position dimensions (≥ 2).
    pub position_dims: usize,
    /// Segment dynamics.
    pub dynamics: Dynamics,
    /// Process noise standard deviation per step.
    pub noise: f64,
    /// Number of pure-noise columns.
    pub noise_columns: usize,
    /// Number of constant columns.
    pub constant_columns: usize,
    /// Add a velocity column per position dimension.
    pub velocity_columns: bool,
    /// Time warp: each demonstration's speed factor is drawn from `[1 − w, 1 + w]`.
    pub time_warp: f64,
    /// Explicit speed factors per demonstration (overrides `time_warp`).
    pub speeds: Option<Vec<f64>>,
    /// Base gain (linear) of a segment; the per-segment gain is drawn in `[0.8, 1.25] ×` this.
    pub gain: f64,
    /// Switch radius around a waypoint (linear dynamics).
    pub radius: f64,
    /// Per-demonstration jitter of the waypoints and the start.
    pub jitter: f64,
    /// Steps held at the last waypoint.
    pub hold: usize,
    /// Extra steps held at the last waypoint, drawn per demonstration in `0..=hold_spread`.
    pub hold_spread: usize,
    /// Gain of the hold toward the reached waypoint (`x ← x + h (g − x) + σε`;
    /// 1 is a still point with noise).
    pub hold_gain: f64,
    /// Steps held still at the start, drawn per demonstration in
    /// `start_hold ..= start_hold + start_hold_spread`.
    pub start_hold: usize,
    /// See `start_hold`.
    pub start_hold_spread: usize,
    /// Probability that a demonstration pauses at an intermediate waypoint.
    pub pause_probability: f64,
    /// Longest such pause (steps, drawn in `1..=pause_max`).
    pub pause_max: usize,
    /// Speed change inside a segment: at a random point of every segment
    /// (its own per demonstration) the speed is multiplied by a factor drawn
    /// in `[1/(1+a), 1+a]` (0: none).
    pub speed_change: f64,
    /// Per-demonstration gain factor drawn in `[1 − a, 1 + a]` (on top of the time warp).
    pub demo_gain_spread: f64,
    /// Per-demonstration rotation offset drawn in `[−a, a]` (linear dynamics).
    pub demo_rotation_spread: f64,
    /// Time step used for velocity columns.
    pub dt: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for SyntheticSpec {
    fn default() -> Self {
        SyntheticSpec {
            demos: 5,
            subgoals: 3,
            position_dims: 2,
            dynamics: Dynamics::Linear,
            noise: 0.005,
            noise_columns: 0,
            constant_columns: 0,
            velocity_columns: false,
            time_warp: 0.0,
            speeds: None,
            gain: 0.12,
            radius: 0.06,
            jitter: 0.02,
            hold: 0,
            hold_spread: 0,
            hold_gain: 0.3,
            start_hold: 0,
            start_hold_spread: 0,
            pause_probability: 0.0,
            pause_max: 0,
            speed_change: 0.0,
            demo_gain_spread: 0.0,
            demo_rotation_spread: 0.0,
            dt: 0.1,
            seed: 0,
        }
    }
}

/// Generated demonstrations and their ground truth.
#[derive(Clone, Debug)]
pub struct SyntheticCase {
    /// The demonstrations (column names `x0.., n0.., c0.., v0..`).
    pub demos: Vec<Trajectory>,
    /// Per demonstration, the true switch times (one per sub-goal).
    pub switches: Vec<Vec<usize>>,
    /// The nominal waypoints, row-major `subgoals × position_dims`.
    pub waypoints: Vec<f64>,
}

/// Ground truth as written next to fixture demonstrations (`truth.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Truth {
    /// Number of sub-goals.
    pub subgoals: usize,
    /// Per demonstration file (in name order), the true switch times.
    pub switches: Vec<Vec<usize>>,
    /// Whether the case is meant for the RBF kernel (nonlinear dynamics).
    #[serde(default)]
    pub nonlinear: bool,
    /// The spec that generated the case.
    #[serde(default)]
    pub spec: Option<SyntheticSpec>,
}

impl SyntheticSpec {
    /// The optional parts this spec generates, as entries of
    /// [`SPEC_PARTS`] in its order.
    pub fn parts(&self) -> Vec<(&'static str, &'static str)> {
        let on = [
            self.noise_columns > 0,
            self.constant_columns > 0,
            self.velocity_columns,
            self.time_warp > 0.0,
            self.start_hold_spread > 0,
            self.hold + self.hold_spread > 0,
            self.pause_probability > 0.0,
            self.speed_change > 0.0,
            self.demo_gain_spread > 0.0,
            self.demo_rotation_spread > 0.0,
        ];
        SPEC_PARTS
            .into_iter()
            .zip(on)
            .filter_map(|(p, on)| on.then_some(p))
            .collect()
    }

    /// Check the spec.
    pub fn validate(&self) -> Result<()> {
        if self.demos == 0 {
            return Err(SegmentError::param("demos", "must be at least 1"));
        }
        if self.subgoals == 0 {
            return Err(SegmentError::param("subgoals", "must be at least 1"));
        }
        if self.position_dims < 1 {
            return Err(SegmentError::param("position_dims", "must be at least 1"));
        }
        if self.position_dims < 2 && self.dynamics == Dynamics::Arc {
            return Err(SegmentError::param(
                "position_dims",
                "arcs need at least 2 position dimensions",
            ));
        }
        if !(self.hold_gain > 0.0 && self.hold_gain <= 1.0) {
            return Err(SegmentError::param("hold_gain", "must be in (0, 1]"));
        }
        if !(0.0..=1.0).contains(&self.pause_probability) {
            return Err(SegmentError::param(
                "pause_probability",
                "must be in [0, 1]",
            ));
        }
        for (name, v) in [
            ("speed_change", self.speed_change),
            ("demo_rotation_spread", self.demo_rotation_spread),
        ] {
            if !(0.0..=2.0).contains(&v) {
                return Err(SegmentError::param(name, "must be in [0, 2]"));
            }
        }
        if !(self.demo_gain_spread >= 0.0 && self.demo_gain_spread < 0.9) {
            return Err(SegmentError::param(
                "demo_gain_spread",
                "must be in [0, 0.9)",
            ));
        }
        for (name, v) in [
            ("noise", self.noise),
            ("time_warp", self.time_warp),
            ("jitter", self.jitter),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(SegmentError::param(name, "must be >= 0 and finite"));
            }
        }
        if !(self.time_warp < 0.9) {
            return Err(SegmentError::param("time_warp", "must be below 0.9"));
        }
        for (name, v) in [
            ("gain", self.gain),
            ("radius", self.radius),
            ("dt", self.dt),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SegmentError::param(name, "must be positive and finite"));
            }
        }
        if self.gain >= 0.5 {
            return Err(SegmentError::param("gain", "must be below 0.5"));
        }
        if let Some(s) = &self.speeds
            && (s.len() != self.demos || s.iter().any(|v| !(*v > 0.1 && *v < 5.0)))
        {
            return Err(SegmentError::param(
                "speeds",
                "one factor in (0.1, 5) per demonstration",
            ));
        }
        Ok(())
    }
}

fn normal(rng: &mut swirl_core::seed::Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Generate a case.
pub fn generate(spec: &SyntheticSpec) -> Result<SyntheticCase> {
    spec.validate()?;
    let p = spec.position_dims;
    let k = spec.subgoals;
    let mut rng = swirl_core::seed::rng(spec.seed);
    // Waypoints: well separated from each other and from the start.
    let start: Vec<f64> = vec![-1.0; p];
    let mut way: Vec<f64> = Vec::with_capacity(k * p);
    let min_sep = 0.7;
    for i in 0..k {
        let mut best: Option<(f64, Vec<f64>)> = None;
        for _ in 0..200 {
            let g: Vec<f64> = (0..p).map(|_| rng.random::<f64>() * 2.4 - 1.2).collect();
            let mut sep = f64::INFINITY;
            let prev: Vec<&[f64]> = std::iter::once(&start[..]).chain(way.chunks(p)).collect();
            for q in &prev {
                let dd = g
                    .iter()
                    .zip(q.iter())
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                sep = sep.min(dd);
            }
            if sep >= min_sep {
                best = Some((sep, g));
                break;
            }
            if best.as_ref().is_none_or(|(s, _)| sep > *s) {
                best = Some((sep, g));
            }
        }
        let _ = i;
        way.extend(best.unwrap().1);
    }
    // Per-segment laws.
    let gains: Vec<f64> = (0..k)
        .map(|_| spec.gain * (0.8 + 0.45 * rng.random::<f64>()))
        .collect();
    let rots: Vec<f64> = (0..k).map(|_| 0.5 * (rng.random::<f64>() - 0.5)).collect();
    // Consecutive arcs bend opposite ways, so every waypoint is a visible
    // change of the dynamics (two arcs of one circle would be one segment).
    let first_sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let bulges: Vec<f64> = (0..k)
        .map(|i| {
            let s = if i % 2 == 0 { first_sign } else { -first_sign };
            s * (0.35 + 0.4 * rng.random::<f64>())
        })
        .collect();
    let noise_scales: Vec<f64> = (0..spec.noise_columns)
        .map(|_| 0.2 + rng.random::<f64>())
        .collect();
    let constants: Vec<f64> = (0..spec.constant_columns).map(|i| 1.5 + i as f64).collect();
    let mut demos = Vec::with_capacity(spec.demos);
    let mut switches = Vec::with_capacity(spec.demos);
    for d in 0..spec.demos {
        let speed = match &spec.speeds {
            Some(s) => s[d],
            None => 1.0 + spec.time_warp * (2.0 * rng.random::<f64>() - 1.0),
        };
        let jit = |rng: &mut swirl_core::seed::Rng| -> Vec<f64> {
            (0..p).map(|_| spec.jitter * normal(rng)).collect()
        };
        let mut x: Vec<f64> = start
            .iter()
            .zip(jit(&mut rng))
            .map(|(a, b)| a + b)
            .collect();
        let goals: Vec<Vec<f64>> = (0..k)
            .map(|i| {
                way[i * p..(i + 1) * p]
                    .iter()
                    .zip(jit(&mut rng))
                    .map(|(a, b)| a + b)
                    .collect()
            })
            .collect();
        // Per-demonstration gain and rotation (drawn only when asked for, so
        // specs without them generate what they always did).
        let demo_gain = if spec.demo_gain_spread > 0.0 {
            1.0 + spec.demo_gain_spread * (2.0 * rng.random::<f64>() - 1.0)
        } else {
            1.0
        };
        let demo_rot = if spec.demo_rotation_spread > 0.0 {
            spec.demo_rotation_spread * (2.0 * rng.random::<f64>() - 1.0)
        } else {
            0.0
        };
        let mut states: Vec<Vec<f64>> = vec![x.clone()];
        let hold_at = |x: &mut Vec<f64>,
                       g: &[f64],
                       n: usize,
                       states: &mut Vec<Vec<f64>>,
                       rng: &mut swirl_core::seed::Rng| {
            for _ in 0..n {
                let nx: Vec<f64> = (0..p)
                    .map(|j| x[j] + spec.hold_gain * (g[j] - x[j]) + spec.noise * normal(rng))
                    .collect();
                *x = nx;
                states.push(x.clone());
            }
        };
        if spec.start_hold + spec.start_hold_spread > 0 {
            let n = spec.start_hold + rng.random_range(0..=spec.start_hold_spread);
            let s0 = x.clone();
            hold_at(&mut x, &s0, n, &mut states, &mut rng);
        }
        let mut sw = Vec::with_capacity(k);
        let cap = 4000;
        for i in 0..k {
            let g = &goals[i];
            // Speed change inside the segment: factor and the point where it applies.
            let (change, at) = if spec.speed_change > 0.0 {
                let f = (1.0 + spec.speed_change).powf(2.0 * rng.random::<f64>() - 1.0);
                (f, 0.3 + 0.4 * rng.random::<f64>())
            } else {
                (1.0, 0.0)
            };
            match spec.dynamics {
                Dynamics::Linear => {
                    let kk0 = (gains[i] * speed * demo_gain).min(0.6);
                    let c = rots[i] + demo_rot;
                    let d0 = (0..p).map(|j| (g[j] - x[j]).powi(2)).sum::<f64>().sqrt();
                    loop {
                        let e: Vec<f64> = (0..p).map(|j| g[j] - x[j]).collect();
                        let dist = e.iter().map(|v| v * v).sum::<f64>().sqrt();
                        if dist < spec.radius || states.len() > cap {
                            break;
                        }
                        let kk = if dist < at * d0 {
                            (kk0 * change).min(0.6)
                        } else {
                            kk0
                        };
                        let mut nx = x.clone();
                        for j in 0..p {
                            // Rotation couples dimensions pairwise (0,1), (2,3), ...
                            let partner = if j % 2 == 0 { j + 1 } else { j - 1 };
                            let sgn = if j % 2 == 0 { 1.0 } else { -1.0 };
                            let coup = if partner < p {
                                sgn * c * e[partner]
                            } else {
                                0.0
                            };
                            nx[j] = x[j] + kk * (e[j] + coup) + spec.noise * normal(&mut rng);
                        }
                        x = nx;
                        states.push(x.clone());
                    }
                }
                Dynamics::Arc => {
                    // Arc in the plane of dims (0, 1); other dims move linearly.
                    let a = [x[0], x[1]];
                    let b = [g[0], g[1]];
                    let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
                    let chord = [b[0] - a[0], b[1] - a[1]];
                    let len = (chord[0].powi(2) + chord[1].powi(2)).sqrt().max(1e-9);
                    let perp = [-chord[1] / len, chord[0] / len];
                    let h = bulges[i] * len;
                    let centre = [mid[0] + h * perp[0], mid[1] + h * perp[1]];
                    let r0 = ((a[0] - centre[0]).powi(2) + (a[1] - centre[1]).powi(2)).sqrt();
                    let th_a = (a[1] - centre[1]).atan2(a[0] - centre[0]);
                    let th_b = (b[1] - centre[1]).atan2(b[0] - centre[0]);
                    // The short arc (the side away from the centre).
                    let sweep = (th_b - th_a).sin().atan2((th_b - th_a).cos());
                    let arc_len = sweep.abs() * r0;
                    let step =
                        spec.gain * 0.35 * speed * demo_gain * (0.8 + 0.4 * gains[i] / spec.gain);
                    // Steps before and after the speed change (the angle swept
                    // per step changes by `change` at the fraction `1 − at`).
                    let (n1, n2) = if change != 1.0 {
                        let f1 = 1.0 - at;
                        let a1 = ((f1 * arc_len / step).ceil() as usize).max(2);
                        let a2 = (((1.0 - f1) * arc_len / (step * change)).ceil() as usize).max(2);
                        (a1, a2)
                    } else {
                        ((arc_len / step).ceil().max(3.0) as usize, 0)
                    };
                    let nsteps = n1 + n2;
                    let (om1, om2) = if n2 > 0 {
                        let f1 = 1.0 - at;
                        (sweep * f1 / n1 as f64, sweep * (1.0 - f1) / n2 as f64)
                    } else {
                        (sweep / n1 as f64, 0.0)
                    };
                    let others: Vec<f64> = (2..p).map(|j| (g[j] - x[j]) / nsteps as f64).collect();
                    for s_i in 0..nsteps {
                        let omega = if s_i < n1 { om1 } else { om2 };
                        let rx = x[0] - centre[0];
                        let ry = x[1] - centre[1];
                        let r = (rx * rx + ry * ry).sqrt().max(1e-9);
                        let th = ry.atan2(rx) + omega;
                        let nr = r + 0.3 * (r0 - r);
                        let mut nx = x.clone();
                        nx[0] = centre[0] + nr * th.cos() + spec.noise * normal(&mut rng);
                        nx[1] = centre[1] + nr * th.sin() + spec.noise * normal(&mut rng);
                        for j in 2..p {
                            nx[j] = x[j] + others[j - 2] + spec.noise * normal(&mut rng);
                        }
                        x = nx;
                        states.push(x.clone());
                    }
                }
                Dynamics::MinJerk => {
                    let a = x.clone();
                    let len = (0..p)
                        .map(|j| (g[j] - a[j]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                        .max(1e-9);
                    // The mean speed of an arc's step; the plan's duration.
                    let mean =
                        spec.gain * 0.35 * speed * demo_gain * (0.8 + 0.4 * gains[i] / spec.gain);
                    let n0 = (len / mean).ceil().max(4.0);
                    // The bow: sideways in the plane of dims (0, 1).
                    let bow = if p >= 2 { 0.3 * bulges[i] * len } else { 0.0 };
                    let perp = if p >= 2 {
                        let l2 = ((g[0] - a[0]).powi(2) + (g[1] - a[1]).powi(2))
                            .sqrt()
                            .max(1e-9);
                        [-(g[1] - a[1]) / l2, (g[0] - a[0]) / l2]
                    } else {
                        [0.0, 0.0]
                    };
                    let mut err: Vec<f64> = vec![0.0; p];
                    let mut phase = 0.0f64;
                    let mut extra = 0;
                    loop {
                        let dist = (0..p).map(|j| (g[j] - x[j]).powi(2)).sum::<f64>().sqrt();
                        if dist < spec.radius || states.len() > cap || extra > 200 {
                            break;
                        }
                        // The speed change applies from the fraction `1 − at` of the plan.
                        let rate = if phase < 1.0 - at { 1.0 } else { change };
                        if phase >= 1.0 {
                            extra += 1;
                        }
                        phase = (phase + rate / n0).min(1.0);
                        let sp = phase;
                        let m = sp * sp * sp * (10.0 - 15.0 * sp + 6.0 * sp * sp);
                        let side = bow * (std::f64::consts::PI * sp).sin().powi(2);
                        for j in 0..p {
                            err[j] = 0.6 * err[j] + spec.noise * normal(&mut rng);
                            let lateral = if j < 2 { side * perp[j] } else { 0.0 };
                            x[j] = a[j] + (g[j] - a[j]) * m + lateral + err[j];
                        }
                        states.push(x.clone());
                    }
                }
            }
            sw.push(states.len() - 1);
            if i + 1 < k
                && spec.pause_probability > 0.0
                && spec.pause_max > 0
                && rng.random::<f64>() < spec.pause_probability
            {
                let n = rng.random_range(1..=spec.pause_max);
                hold_at(&mut x, g, n, &mut states, &mut rng);
            }
        }
        let hold = if spec.hold_spread > 0 {
            spec.hold + rng.random_range(0..=spec.hold_spread)
        } else {
            spec.hold
        };
        hold_at(&mut x, &goals[k - 1], hold, &mut states, &mut rng);
        // Assemble columns.
        let mut columns: Vec<String> = (0..p).map(|j| format!("x{j}")).collect();
        columns.extend((0..spec.noise_columns).map(|j| format!("n{j}")));
        columns.extend((0..spec.constant_columns).map(|j| format!("c{j}")));
        if spec.velocity_columns {
            columns.extend((0..p).map(|j| format!("v{j}")));
        }
        let mut data = Vec::with_capacity(states.len() * columns.len());
        for (t, s) in states.iter().enumerate() {
            data.extend_from_slice(s);
            for sc in &noise_scales {
                data.push(sc * normal(&mut rng));
            }
            data.extend_from_slice(&constants);
            if spec.velocity_columns {
                for j in 0..p {
                    let v = if t == 0 {
                        0.0
                    } else {
                        (s[j] - states[t - 1][j]) / spec.dt
                    };
                    data.push(v);
                }
            }
        }
        let traj = Trajectory::new(columns, data, None)
            .map_err(|e| SegmentError::Numeric(e.to_string()))?
            .with_source(format!("synthetic demo {d}"));
        demos.push(traj);
        switches.push(sw);
    }
    Ok(SyntheticCase {
        demos,
        switches,
        waypoints: way,
    })
}

/// Fixed-size demonstrations for benchmarks: `demos` runs of exactly
/// `steps` states in `dims` dimensions, following 4 waypoints under linear
/// feedback, switching at equal fractions of the run.
pub fn bench_demos(demos: usize, steps: usize, dims: usize, seed: u64) -> Vec<Trajectory> {
    let mut rng = swirl_core::seed::rng(seed);
    let k = 4;
    let goals: Vec<f64> = (0..k * dims)
        .map(|_| rng.random::<f64>() * 2.0 - 1.0)
        .collect();
    (0..demos)
        .map(|_| {
            let mut x: Vec<f64> = (0..dims).map(|_| -1.0 + 0.02 * normal(&mut rng)).collect();
            let mut data = Vec::with_capacity(steps * dims);
            for t in 0..steps {
                data.extend_from_slice(&x);
                let i = (t * k / steps).min(k - 1);
                for j in 0..dims {
                    x[j] += 0.08 * (goals[i * dims + j] - x[j]) + 0.005 * normal(&mut rng);
                }
            }
            Trajectory::from_rows(dims, data, None).expect("finite")
        })
        .collect()
}

/// A named case of the committed fixture suite.
#[derive(Clone, Debug)]
pub struct NamedSpec {
    /// Folder name under `fixtures/synthetic/`.
    pub name: &'static str,
    /// The spec.
    pub spec: SyntheticSpec,
}

/// The committed fixture suite (`fixtures/synthetic/`): 3–20 demonstrations,
/// 2–5 sub-goals, low and high noise, 2–6 columns including pure-noise,
/// constant and velocity columns, time warps, linear and arc dynamics.
pub fn fixture_specs() -> Vec<NamedSpec> {
    let base = SyntheticSpec::default();
    let c = |name, spec: SyntheticSpec| NamedSpec { name, spec };
    vec![
        c(
            "lin-3x2",
            SyntheticSpec {
                demos: 3,
                subgoals: 2,
                seed: 101,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                seed: 102,
                ..base.clone()
            },
        ),
        c(
            "lin-5x4-noisy",
            SyntheticSpec {
                demos: 5,
                subgoals: 4,
                noise: 0.015,
                seed: 103,
                ..base.clone()
            },
        ),
        c(
            "lin-20x3",
            SyntheticSpec {
                demos: 20,
                subgoals: 3,
                seed: 104,
                ..base.clone()
            },
        ),
        c(
            "lin-8x5",
            SyntheticSpec {
                demos: 8,
                subgoals: 5,
                seed: 105,
                ..base.clone()
            },
        ),
        c(
            "lin-10x2-noisy",
            SyntheticSpec {
                demos: 10,
                subgoals: 2,
                noise: 0.02,
                seed: 106,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3-noisecol",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                noise_columns: 1,
                seed: 107,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3-const",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                constant_columns: 1,
                noise_columns: 1,
                seed: 108,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3-vel",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                velocity_columns: true,
                seed: 109,
                ..base.clone()
            },
        ),
        c(
            "lin-6x4-warp",
            SyntheticSpec {
                demos: 6,
                subgoals: 4,
                time_warp: 0.35,
                seed: 110,
                ..base.clone()
            },
        ),
        c(
            "lin-4x3-all",
            SyntheticSpec {
                demos: 4,
                subgoals: 3,
                noise: 0.012,
                noise_columns: 1,
                constant_columns: 1,
                velocity_columns: true,
                time_warp: 0.3,
                seed: 111,
                ..base.clone()
            },
        ),
        c(
            "lin3d-5x3",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                position_dims: 3,
                seed: 112,
                ..base.clone()
            },
        ),
        c(
            "arc-5x3",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                dynamics: Dynamics::Arc,
                seed: 113,
                ..base.clone()
            },
        ),
        c(
            "arc-6x4-warp",
            SyntheticSpec {
                demos: 6,
                subgoals: 4,
                dynamics: Dynamics::Arc,
                time_warp: 0.3,
                noise_columns: 1,
                seed: 114,
                ..base.clone()
            },
        ),
        c(
            "arc-4x2-noisy",
            SyntheticSpec {
                demos: 4,
                subgoals: 2,
                dynamics: Dynamics::Arc,
                noise: 0.012,
                seed: 115,
                ..base
            },
        ),
    ]
}

/// A seeded random suite of `n` cases for measuring the pipeline (distinct
/// seeds from the fixtures): the same ranges as the fixtures.
pub fn random_suite(n: usize, seed: u64) -> Vec<SyntheticSpec> {
    let mut rng = swirl_core::seed::rng(seed);
    (0..n)
        .map(|i| {
            let arc = rng.random::<f64>() < 0.3;
            SyntheticSpec {
                demos: [3, 4, 5, 6, 8, 10, 15, 20][rng.random_range(0..8)],
                subgoals: rng.random_range(2..=5),
                position_dims: if rng.random::<f64>() < 0.2 { 3 } else { 2 },
                dynamics: if arc { Dynamics::Arc } else { Dynamics::Linear },
                noise: if rng.random::<bool>() { 0.005 } else { 0.015 },
                noise_columns: (rng.random::<f64>() < 0.3) as usize,
                constant_columns: (rng.random::<f64>() < 0.3) as usize,
                velocity_columns: rng.random::<f64>() < 0.3,
                time_warp: if rng.random::<bool>() { 0.3 } else { 0.0 },
                seed: swirl_core::seed::derive(seed, i as u64),
                ..Default::default()
            }
        })
        .collect()
}

/// Seed of the development suite ([`development_suite`]).
pub const DEVELOPMENT_SUITE_SEED: u64 = 20_261_216;

/// A case of the development suite.
#[derive(Clone, Debug)]
pub struct SuiteCase {
    /// Index in the suite.
    pub index: usize,
    /// Held out: never used to choose a default (the odd indices).
    pub held_out: bool,
    /// The spec.
    pub spec: SyntheticSpec,
}

impl SuiteCase {
    /// A short tag: dynamics, demos × sub-goals, position dimensions, noise
    /// and the options that are on.
    pub fn tag(&self) -> String {
        let s = &self.spec;
        let mut t = format!(
            "{}{:03}-{}{}x{}-{}d-s{:.3}",
            if self.held_out { "h" } else { "d" },
            self.index,
            s.dynamics.short_name(),
            s.demos,
            s.subgoals,
            s.position_dims,
            s.noise
        );
        for (letter, _) in s.parts() {
            t.push('-');
            t.push_str(letter);
        }
        t
    }
}

/// The development suite: `n` seeded random cases (at least 100 are meant),
/// split by index into a development half (even indices, on which defaults
/// are chosen) and a held-out half (odd indices, only reported).
///
/// Each case draws independently: 3–20 demonstrations, 2–5 sub-goals, 1–4
/// position dimensions, linear feedback or (from 2 dimensions, 30%) S-curve
/// arcs, noise log-uniform in `[0.002, 0.025]` (at 0.025 the noise of a step
/// is several times the last steps of an approach), pure-noise (0–2),
/// constant and velocity columns alone or mixed, time warps, per-demonstration
/// gains and rotations, speed changes inside segments, dwell of 0–20 steps at
/// the start, 10–30 steps at the end (still or converging), pauses at
/// intermediate sub-goals, waypoint jitter.
pub fn development_suite(n: usize, seed: u64) -> Vec<SuiteCase> {
    suite(n, seed, 0.002, 12.5, None)
}

/// The seed of a second draw of [`development_suite`] (`eval_synthetic
/// --suite-b`): the same generator, 60 more development cases and a
/// held-out half no default was chosen on.
pub const SECOND_SUITE_SEED: u64 = 20_261_224;

/// The seed of [`noisy_suite`].
pub const NOISY_SUITE_SEED: u64 = 20_261_221;

/// A second development suite at high noise: every case drawn exactly as in
/// [`development_suite`], except the noise, log-uniform in `[0.025, 0.06]`
/// (at 0.06 a step's noise is about twice a noiseless step, and a switch is
/// still plain over 10–20 steps). Even indices are its development half,
/// odd indices its held-out half.
pub fn noisy_suite(n: usize, seed: u64) -> Vec<SuiteCase> {
    suite(n, seed, 0.025, 2.4, None)
}

/// The seed of [`minjerk_suite`].
pub const MINJERK_SUITE_SEED: u64 = 20_261_222;

/// A third suite, of a family no default was chosen on: every case drawn
/// as in [`development_suite`] (the same options, 3–20 demonstrations, 2–5
/// sub-goals, 1–4 position dimensions), but every segment a minimum-jerk
/// reach with a correlated tracking error ([`Dynamics::MinJerk`]), and the
/// noise log-uniform in `[0.002, 0.03]`. Even indices are its development
/// half, odd indices its held-out half.
pub fn minjerk_suite(n: usize, seed: u64) -> Vec<SuiteCase> {
    suite(n, seed, 0.002, 15.0, Some(Dynamics::MinJerk))
}

/// The suites' generator, with the noise log-uniform in `[lo, lo · ratio]`;
/// `family` replaces the draw between linear feedback and arcs (which is
/// still made, so the other draws do not move).
fn suite(n: usize, seed: u64, lo: f64, ratio: f64, family: Option<Dynamics>) -> Vec<SuiteCase> {
    let mut rng = swirl_core::seed::rng(seed);
    (0..n)
        .map(|i| {
            let u = rng.random::<f64>();
            let position_dims = if u < 0.15 {
                1
            } else if u < 0.7 {
                2
            } else if u < 0.9 {
                3
            } else {
                4
            };
            let arc = position_dims >= 2 && rng.random::<f64>() < 0.3;
            let noise = lo * ratio.powf(rng.random::<f64>());
            let noise_columns = if rng.random::<f64>() < 0.35 {
                rng.random_range(1..=2)
            } else {
                0
            };
            let constant_columns = (rng.random::<f64>() < 0.3) as usize;
            let velocity_columns = rng.random::<f64>() < 0.3;
            let time_warp = if rng.random::<bool>() {
                0.1 + 0.3 * rng.random::<f64>()
            } else {
                0.0
            };
            let demo_gain_spread = if rng.random::<bool>() { 0.2 } else { 0.0 };
            let demo_rotation_spread = if rng.random::<bool>() { 0.3 } else { 0.0 };
            let speed_change = if rng.random::<f64>() < 0.4 { 0.5 } else { 0.0 };
            let start_hold_spread = if rng.random::<bool>() { 20 } else { 0 };
            let end_dwell = rng.random::<f64>() < 0.7;
            let hold_gain = if rng.random::<bool>() { 0.3 } else { 1.0 };
            let pause = rng.random::<f64>() < 0.3;
            let jitter = 0.01 + 0.04 * rng.random::<f64>();
            let spec = SyntheticSpec {
                demos: [3, 4, 5, 6, 8, 10, 12, 15, 20][rng.random_range(0..9)],
                subgoals: rng.random_range(2..=5),
                position_dims,
                dynamics: family.unwrap_or(if arc { Dynamics::Arc } else { Dynamics::Linear }),
                noise,
                noise_columns,
                constant_columns,
                velocity_columns,
                time_warp,
                demo_gain_spread,
                demo_rotation_spread,
                speed_change,
                start_hold: 0,
                start_hold_spread,
                hold: if end_dwell { 10 } else { 0 },
                hold_spread: if end_dwell { 20 } else { 0 },
                hold_gain,
                pause_probability: if pause { 0.5 } else { 0.0 },
                pause_max: if pause { 15 } else { 0 },
                jitter,
                seed: swirl_core::seed::derive(seed, i as u64),
                ..Default::default()
            };
            SuiteCase {
                index: i,
                held_out: i % 2 == 1,
                spec,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use swirl_core::Demonstration;

    #[test]
    fn same_seed_same_case_and_switches_inside() {
        for dynamics in [Dynamics::Linear, Dynamics::Arc, Dynamics::MinJerk] {
            let spec = SyntheticSpec {
                dynamics,
                noise_columns: 1,
                constant_columns: 1,
                velocity_columns: true,
                time_warp: 0.3,
                seed: 4,
                ..Default::default()
            };
            let a = generate(&spec).unwrap();
            let b = generate(&spec).unwrap();
            assert_eq!(a.demos, b.demos);
            for (d, sw) in a.demos.iter().zip(&a.switches) {
                assert_eq!(sw.len(), 3);
                assert!(sw.windows(2).all(|w| w[0] < w[1]));
                assert_eq!(*sw.last().unwrap(), d.len() - 1);
                assert_eq!(d.dim(), 2 + 1 + 1 + 2);
                // Constant column is constant; velocity column is the difference.
                assert!((0..d.len()).all(|t| d.state(t)[3] == 1.5));
                let t = 5;
                let v = (d.state(t)[0] - d.state(t - 1)[0]) / spec.dt;
                assert!((d.state(t)[4] - v).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn linear_and_minimum_jerk_switches_are_where_the_waypoint_is_reached() {
        for dynamics in [Dynamics::Linear, Dynamics::MinJerk] {
            let spec = SyntheticSpec {
                dynamics,
                jitter: 0.0,
                ..Default::default()
            };
            switches_at_the_waypoints(&spec);
        }
    }

    #[test]
    fn a_minimum_jerk_reach_starts_and_ends_slow() {
        let spec = SyntheticSpec {
            dynamics: Dynamics::MinJerk,
            noise: 0.0,
            jitter: 0.0,
            ..Default::default()
        };
        let c = generate(&spec).unwrap();
        let d = &c.demos[0];
        let step = |t: usize| {
            let (a, b) = (d.state(t - 1), d.state(t));
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        };
        // The first segment: slow at its start, fastest in its middle.
        let sw = c.switches[0][0];
        let peak = (1..=sw).map(step).fold(0.0, f64::max);
        assert!(step(1) < 0.1 * peak, "{} vs {peak}", step(1));
        assert!(step(sw / 2) > 0.8 * peak);
        // The next segment starts from rest too.
        assert!(step(sw + 1) < 0.1 * peak);
    }

    fn switches_at_the_waypoints(spec: &SyntheticSpec) {
        let c = generate(spec).unwrap();
        for (d, sw) in c.demos.iter().zip(&c.switches) {
            for (i, &t) in sw.iter().enumerate() {
                let g = &c.waypoints[i * 2..i * 2 + 2];
                let s = d.state(t);
                let dist = ((s[0] - g[0]).powi(2) + (s[1] - g[1]).powi(2)).sqrt();
                assert!(dist < spec.radius, "demo switch {i} at {t}: {dist}");
                let s = d.state(t - 1);
                let dist = ((s[0] - g[0]).powi(2) + (s[1] - g[1]).powi(2)).sqrt();
                assert!(dist >= spec.radius);
            }
        }
    }

    #[test]
    fn the_minimum_jerk_suite_is_seeded_and_split() {
        let a = minjerk_suite(10, MINJERK_SUITE_SEED);
        assert_eq!(a.len(), 10);
        assert!(a.iter().all(|c| c.spec.dynamics == Dynamics::MinJerk));
        assert!(a.iter().all(|c| c.held_out == (c.index % 2 == 1)));
        assert!(a.iter().all(|c| (0.002..=0.03).contains(&c.spec.noise)));
        let b = minjerk_suite(10, MINJERK_SUITE_SEED);
        assert_eq!(a[3].spec, b[3].spec);
        // The same draws as the development suite apart from the family
        // and the noise.
        let d = development_suite(10, MINJERK_SUITE_SEED);
        assert_eq!(a[3].spec.demos, d[3].spec.demos);
        assert_eq!(a[3].spec.subgoals, d[3].spec.subgoals);
        for c in &a {
            let g = generate(&c.spec).unwrap();
            assert_eq!(g.switches.len(), c.spec.demos);
        }
    }

    #[test]
    fn the_second_draw_is_the_same_generator_with_other_cases() {
        let a = development_suite(20, DEVELOPMENT_SUITE_SEED);
        let b = development_suite(20, SECOND_SUITE_SEED);
        assert!(b.iter().all(|c| c.held_out == (c.index % 2 == 1)));
        assert!(b.iter().all(|c| (0.002..=0.025).contains(&c.spec.noise)));
        // No case of the second draw is a case of the first.
        assert!(b.iter().all(|c| a.iter().all(|d| d.spec != c.spec)));
        assert_eq!(b[5].spec, development_suite(20, SECOND_SUITE_SEED)[5].spec);
    }
}
