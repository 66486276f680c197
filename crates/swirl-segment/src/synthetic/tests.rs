//! Tests of the generator and the suites.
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
