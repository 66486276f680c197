//! Helpers shared by the integration tests: random tiny MDPs and a gridworld.
#![allow(dead_code)]
use rand::RngExt;
use swirl_core::{TabularMdp, seed};

/// A random MDP with `ns` states and `na` actions; each row has between 1
/// and `max_succ` successors (1 = deterministic).
pub fn random_mdp(ns: usize, na: usize, max_succ: usize, s: u64) -> TabularMdp {
    let mut rng = seed::rng(s);
    let mut transitions = Vec::new();
    for _ in 0..ns * na {
        let m = rng.random_range(1..=max_succ.min(ns));
        let mut row: Vec<(usize, f64)> = Vec::new();
        while row.len() < m {
            let n = rng.random_range(0..ns);
            if !row.iter().any(|e| e.0 == n) {
                row.push((n, rng.random_range(0.1..1.0)));
            }
        }
        let z: f64 = row.iter().map(|e| e.1).sum();
        row.iter_mut().for_each(|e| e.1 /= z);
        // make the row sum to exactly 1 in floating point
        let rest: f64 = row[1..].iter().map(|e| e.1).sum();
        row[0].1 = 1.0 - rest;
        transitions.push(row);
    }
    TabularMdp {
        n_states: ns,
        n_actions: na,
        transitions,
        obs_dim: 1,
        observations: (0..ns).map(|i| i as f64).collect(),
        terminal: vec![false; ns],
    }
}

pub fn random_vec(n: usize, lo: f64, hi: f64, s: u64) -> Vec<f64> {
    let mut rng = seed::rng(s);
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

/// An open `rows × cols` gridworld, actions N, S, E, W; moving into the
/// border stays; with probability `slip` the action is replaced by a
/// uniformly random one. Observation = (row, col).
pub fn gridworld(rows: usize, cols: usize, slip: f64) -> TabularMdp {
    let ns = rows * cols;
    let moves: [(i64, i64); 4] = [(-1, 0), (1, 0), (0, 1), (0, -1)];
    let dest = |s: usize, m: usize| -> usize {
        let (r, c) = ((s / cols) as i64, (s % cols) as i64);
        let (nr, nc) = (r + moves[m].0, c + moves[m].1);
        if nr < 0 || nc < 0 || nr >= rows as i64 || nc >= cols as i64 {
            s
        } else {
            (nr as usize) * cols + nc as usize
        }
    };
    let mut transitions = Vec::new();
    for s in 0..ns {
        for a in 0..4 {
            let mut row: Vec<(usize, f64)> = Vec::new();
            for m in 0..4 {
                let p = slip / 4.0 + if m == a { 1.0 - slip } else { 0.0 };
                let n = dest(s, m);
                match row.iter_mut().find(|e| e.0 == n) {
                    Some(e) => e.1 += p,
                    None => row.push((n, p)),
                }
            }
            transitions.push(row);
        }
    }
    let mut observations = Vec::new();
    for s in 0..ns {
        observations.push((s / cols) as f64);
        observations.push((s % cols) as f64);
    }
    TabularMdp {
        n_states: ns,
        n_actions: 4,
        transitions,
        obs_dim: 2,
        observations,
        terminal: vec![false; ns],
    }
}

/// Discounted hard value iteration; returns Q (row s·|A|+a).
pub fn hard_q(mdp: &TabularMdp, reward_s: &[f64], gamma: f64, iters: usize) -> Vec<f64> {
    let (ns, na) = (mdp.n_states, mdp.n_actions);
    let mut v = vec![0.0; ns];
    let mut q = vec![0.0; ns * na];
    for _ in 0..iters {
        for s in 0..ns {
            for a in 0..na {
                q[s * na + a] = reward_s[s]
                    + gamma
                        * mdp.transitions[s * na + a]
                            .iter()
                            .map(|&(n, p)| p * v[n])
                            .sum::<f64>();
            }
        }
        for s in 0..ns {
            v[s] = q[s * na..(s + 1) * na]
                .iter()
                .cloned()
                .fold(f64::NEG_INFINITY, f64::max);
        }
    }
    q
}
