//! The generator: demonstrations with known switch times.
use super::*;

pub(super) fn normal(rng: &mut swirl_core::seed::Rng) -> f64 {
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
