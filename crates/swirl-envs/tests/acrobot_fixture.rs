//! Acrobot against Gymnasium's Acrobot-v1: transitions produced by
//! `tools/make_acrobot_fixture.py` (committed under `fixtures/acrobot/`).
use swirl_core::Env;
use swirl_envs::acrobot::{Acrobot, AcrobotParams};

/// Largest allowed difference of one step from Gymnasium's.
const STEP_TOL: f64 = 1e-9;
/// Largest allowed difference along a 100-step trajectory.
const TRAJ_TOL: f64 = 1e-6;

fn rows(name: &str) -> Vec<Vec<String>> {
    let path = format!(
        "{}/../../fixtures/acrobot/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|c| c.trim().to_string()).collect())
        .collect()
}

fn quiet() -> Acrobot {
    Acrobot::new(&AcrobotParams {
        noise: 0.0,
        ..Default::default()
    })
    .unwrap()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap()
}

#[test]
fn single_steps_match_gymnasium() {
    let rows = rows("transitions.csv");
    assert!(rows.len() >= 1000, "{} transitions", rows.len());
    let mut env = quiet();
    let mut worst = 0.0f64;
    let (mut at_limit, mut terminals) = (0, 0);
    let mut actions = [0usize; 3];
    for r in &rows {
        let s: Vec<f64> = r[0..4].iter().map(|c| num(c)).collect();
        let a: usize = r[4].parse().unwrap();
        let expect: Vec<f64> = r[5..9].iter().map(|c| num(c)).collect();
        let term = r[9] == "1";
        env.set_state(&s).unwrap();
        let o = env.step(a);
        for (x, y) in env.state().iter().zip(&expect) {
            worst = worst.max((x - y).abs());
        }
        assert_eq!(o.terminated, term, "termination differs from {s:?}");
        at_limit += (s[2].abs() == 4.0 * std::f64::consts::PI
            || s[3].abs() == 9.0 * std::f64::consts::PI) as usize;
        terminals += term as usize;
        actions[a] += 1;
    }
    eprintln!(
        "worst single-step difference from Gymnasium: {worst:e} over {} transitions",
        rows.len()
    );
    assert!(worst <= STEP_TOL, "worst single-step difference {worst:e}");
    assert!(at_limit >= 100 && terminals >= 50, "{at_limit} {terminals}");
    assert!(actions.iter().all(|&n| n >= 200), "{actions:?}");
}

#[test]
fn trajectories_match_gymnasium() {
    let rows = rows("trajectories.csv");
    let mut env = quiet();
    let mut worst = 0.0f64;
    let mut n_traj = 0;
    let mut i = 0;
    while i < rows.len() {
        let k = &rows[i][0];
        let traj: Vec<&Vec<String>> = rows[i..].iter().take_while(|r| &r[0] == k).collect();
        i += traj.len();
        assert_eq!(traj.len(), 101);
        n_traj += 1;
        let s0: Vec<f64> = traj[0][2..6].iter().map(|c| num(c)).collect();
        env.set_state(&s0).unwrap();
        for t in 0..100 {
            let a: usize = traj[t][6].parse().unwrap();
            let o = env.step(a);
            let expect: Vec<f64> = traj[t + 1][2..6].iter().map(|c| num(c)).collect();
            for (x, y) in env.state().iter().zip(&expect) {
                worst = worst.max((x - y).abs());
            }
            assert_eq!(o.terminated, traj[t + 1][7] == "1");
        }
    }
    assert!(n_traj >= 4);
    eprintln!("worst difference along {n_traj} 100-step trajectories: {worst:e}");
    assert!(worst <= TRAJ_TOL, "worst trajectory difference {worst:e}");
}
