//! GridWorld-2's map, chosen by the protocol of docs/DOMAINS.md
//! ("GridWorld-2 calibration protocol"). A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example gridworld2_calibrate [-- OUT_MAP]
//! ```
//!
//! Draws 30 candidate 11×10 maps from a seeded generator, measures plain
//! Q-learning (the shared grid settings and the experiments' budget, the
//! seeds `swirl experiment` gives its `q-learning` units) and a uniformly
//! random policy on each, prints the table of candidates, and keeps the
//! map whose Q-learning Max (mean over 10 seeds) is nearest the paper's
//! 0.861. The chosen map is printed and, with `OUT_MAP`, written there
//! (through a temporary file). Only Q-learning's and the random policy's
//! numbers are measured: nothing of SWIRL's enters the choice.
use rand::RngExt;
use rayon::prelude::*;
use swirl_core::{Env, PolicyLearner, PolicyTask, TrainBudget, seed};
use swirl_envs::grid::Cell;
use swirl_envs::{GridDemoParams, GridMap, GridParams, GridWorld};
use swirl_policy::{QLearner, QParams, Representation, RewardMode};

const ROWS: usize = 11;
const COLS: usize = 10;
const GENERATOR_SEED: u64 = 14;
/// Round 1 drew candidates 0..30; round 2 (docs/DOMAINS.md) 30..330.
const CANDIDATES: u64 = 330;
const TARGET: f64 = 0.861;
const SEEDS: usize = 10;
const STEPS: u64 = 150_000;
/// The experiment files' base seed (selection seeds) and the held-out one.
const BASE_SEED: u64 = 2017;
const HELD_OUT_SEED: u64 = 1;
const RANDOM_EPISODES: u64 = 100;

/// The seed `swirl experiment` gives a unit (`swirl_lab::engine::unit_seed`).
fn unit_seed(base: u64, method: &str, seed_index: usize, point: usize) -> u64 {
    seed::derive(
        seed::derive(seed::derive_str(base, method), seed_index as u64),
        point as u64,
    )
}

/// A candidate map as map text.
struct Candidate {
    k: u64,
    text: String,
    pits: usize,
    overlap: usize,
    /// Generator draws it took (rejected draws + 1).
    draws: usize,
}

/// The demonstrator's path from `from` to `to` (safe costs, first best move).
fn safe_path(m: &GridMap, from: (usize, usize), to: (usize, usize)) -> Option<Vec<(usize, usize)>> {
    let pen = GridDemoParams::default().pit_penalty;
    let cost = m.safe_costs_to(to, pen);
    let idx = |r: usize, c: usize| r * m.cols + c;
    let enter = |r: usize, c: usize| 1 + if m.next_to_pit(r, c) { pen } else { 0 };
    let (mut r, mut c) = from;
    if cost[idx(r, c)] == u64::MAX {
        return None;
    }
    let mut path = vec![(r, c)];
    while (r, c) != to {
        let here = cost[idx(r, c)];
        let a = (0..4).find(|&a| {
            let (nr, nc) = m.next(r, c, a);
            (nr, nc) != (r, c)
                && cost[idx(nr, nc)] != u64::MAX
                && cost[idx(nr, nc)] + enter(nr, nc) == here
        })?;
        (r, c) = m.next(r, c, a);
        path.push((r, c));
    }
    Some(path)
}

/// Shortest path ignoring pit penalties (breadth first, first move order).
fn bfs_path(m: &GridMap, from: (usize, usize), to: (usize, usize)) -> Option<Vec<(usize, usize)>> {
    let d = m.distances_to(to);
    let idx = |r: usize, c: usize| r * m.cols + c;
    let (mut r, mut c) = from;
    if d[idx(r, c)] == usize::MAX {
        return None;
    }
    let mut path = vec![(r, c)];
    while (r, c) != to {
        let here = d[idx(r, c)];
        let a = (0..4).find(|&a| {
            let (nr, nc) = m.next(r, c, a);
            d[idx(nr, nc)] != usize::MAX && d[idx(nr, nc)] + 1 == here
        })?;
        (r, c) = m.next(r, c, a);
        path.push((r, c));
    }
    Some(path)
}

fn render(grid: &[Vec<char>]) -> String {
    grid.iter()
        .map(|row| row.iter().collect::<String>() + "\n")
        .collect()
}

/// A cell that may take a pit: empty, and not the start or next to it (the start is (0, 0)).
fn free(g: &[Vec<char>], (r, c): (usize, usize)) -> bool {
    g[r][c] == '.' && r + c > 1
}

/// Put `n` pits on cells of `pool` drawn at random; false when it runs out.
fn place(
    g: &mut [Vec<char>],
    pool: &mut Vec<(usize, usize)>,
    n: usize,
    rng: &mut swirl_core::seed::Rng,
) -> bool {
    for _ in 0..n {
        pool.retain(|&p| free(g, p));
        if pool.is_empty() {
            return false;
        }
        let (r, c) = pool.swap_remove(rng.random_range(0..pool.len()));
        g[r][c] = 'X';
    }
    true
}

/// One draw of the generator; `None` when the draw is not valid.
fn draw(rng: &mut swirl_core::seed::Rng) -> Option<(String, usize, usize)> {
    let mut g = vec![vec!['.'; COLS]; ROWS];
    let start = (0usize, 0usize);
    let h = rng.random_range(4..=7usize);
    let c0 = rng.random_range(3..=5usize);
    for row in g.iter_mut().take(h) {
        for cell in row.iter_mut().skip(c0) {
            *cell = '#';
        }
    }
    if rng.random::<f64>() < 0.5 {
        let r = rng.random_range(7..=9usize);
        let len = rng.random_range(2..=3usize);
        let c = rng.random_range(0..=COLS - len);
        for cell in g[r].iter_mut().skip(c).take(len) {
            *cell = '#';
        }
    }
    // Goal "1" (second) in the corridor, Manhattan distance 2-4 from the start.
    let corridor: Vec<(usize, usize)> = (1..=3)
        .flat_map(|r| (0..c0).map(move |c| (r, c)))
        .filter(|&(r, c)| (2..=4).contains(&(r + c)) && g[r][c] == '.')
        .collect();
    let g1 = corridor[rng.random_range(0..corridor.len())];
    let bottom: Vec<(usize, usize)> = (7..=10)
        .flat_map(|r| (5..=9).map(move |c| (r, c)))
        .filter(|&(r, c)| g[r][c] == '.')
        .collect();
    let g0 = bottom[rng.random_range(0..bottom.len())];
    g[start.0][start.1] = 'S';
    g[g0.0][g0.1] = '0';
    g[g1.0][g1.1] = '1';
    let parse = |g: &Vec<Vec<char>>| GridMap::parse(&render(g), "candidate").ok();
    let m = parse(&g)?;
    let route = bfs_path(&m, start, g0)?;
    // Pits along the route: next to the path, not on it.
    let mut beside: Vec<(usize, usize)> = vec![];
    for &(r, c) in &route {
        for a in 0..4 {
            let (nr, nc) = m.next(r, c, a);
            if !route.contains(&(nr, nc)) && free(&g, (nr, nc)) && !beside.contains(&(nr, nc)) {
                beside.push((nr, nc));
            }
        }
    }
    let n_route = rng.random_range(3..=5usize);
    if !place(&mut g, &mut beside, n_route, rng) {
        return None;
    }
    let mut near: Vec<(usize, usize)> = (0..ROWS)
        .flat_map(|r| (0..COLS).map(move |c| (r, c)))
        .filter(|&(r, c)| r.abs_diff(g1.0) + c.abs_diff(g1.1) <= 2)
        .collect();
    let n_near = rng.random_range(2..=3usize);
    if !place(&mut g, &mut near, n_near, rng) {
        return None;
    }
    let mut anywhere: Vec<(usize, usize)> = (0..ROWS)
        .flat_map(|r| (0..COLS).map(move |c| (r, c)))
        .collect();
    let n_else = rng.random_range(1..=3usize);
    if !place(&mut g, &mut anywhere, n_else, rng) {
        return None;
    }
    let m = parse(&g)?;
    let out = safe_path(&m, start, g0)?;
    let back = safe_path(&m, g0, g1)?;
    let overlap = back[1..back.len() - 1]
        .iter()
        .filter(|p| out.contains(p))
        .count();
    if overlap < 3 {
        return None;
    }
    let pits = m.cells.iter().filter(|c| **c == Cell::Pit).count();
    Some((render(&g), pits, overlap))
}

fn candidate(k: u64) -> Candidate {
    let mut rng = seed::rng(seed::derive(GENERATOR_SEED, k));
    for draws in 1.. {
        if let Some((text, pits, overlap)) = draw(&mut rng) {
            return Candidate {
                k,
                text,
                pits,
                overlap,
                draws,
            };
        }
    }
    unreachable!()
}

fn env_of(text: &str) -> GridWorld {
    let map = GridMap::parse(text, "candidate").expect("a generated map parses");
    GridWorld::new("gridworld2", map, GridParams::default()).expect("default parameters")
}

/// Plain Q-learning with the shared grid settings: (Max, AUC, final success) per seed.
fn q_learning(text: &str, base: u64) -> Vec<(f64, f64, f64)> {
    (0..SEEDS)
        .into_par_iter()
        .map(|i| {
            let mut env = env_of(text);
            let params = QParams {
                representation: Representation::Tabular,
                reward_mode: RewardMode::Shaping,
                ..QParams::grid()
            };
            let task = PolicyTask {
                demos: &[],
                rewards: None,
                budget: TrainBudget {
                    steps: STEPS,
                    eval_every: STEPS / 20,
                    eval_episodes: 10,
                },
                seed: unit_seed(base, "q-learning", i, 0),
            };
            let t = QLearner::new(params)
                .learn(&mut env, &task)
                .expect("Q-learning runs");
            (t.curve.max(), t.curve.auc(), t.curve.final_success())
        })
        .collect()
}

/// A uniformly random policy: (mean return, goal "0" rate, success rate, pit rate).
fn random_policy(text: &str) -> (f64, f64, f64, f64) {
    let (mut ret, mut first, mut both, mut pit) = (0.0, 0.0, 0.0, 0.0);
    let mut n = 0.0;
    for s in 0..SEEDS as u64 {
        let mut env = env_of(text);
        let mut rng = seed::rng(seed::derive_str(s, "random policy"));
        for e in 0..RANDOM_EPISODES {
            env.reset(Some(seed::derive(seed::derive_str(s, "episodes"), e)));
            loop {
                let o = env.step(rng.random_range(0..4));
                ret += o.reward;
                if o.terminated || o.truncated {
                    break;
                }
            }
            first += (env.goals_reached() >= 1) as u8 as f64;
            both += env.success() as u8 as f64;
            let (r, c) = (env.state()[0] as usize, env.state()[1] as usize);
            pit += (env.map().cell(r, c) == Cell::Pit) as u8 as f64;
            n += 1.0;
        }
    }
    (ret / n, first / n, both / n, pit / n)
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

fn main() {
    let out = std::env::args().nth(1);
    let cands: Vec<Candidate> = (0..CANDIDATES).map(candidate).collect();
    println!(
        "| k | pits | shared cells | Q-learning Max | Q-learning AUC | Q final success | random return | random reaches \"0\" | random both | random pit | draws |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, text) in [
        ("GridWorld", swirl_envs::grid::GRIDWORLD_MAP),
        (
            "GridWorld-2 strict",
            include_str!("../../swirl-envs/maps/gridworld2-strict.txt"),
        ),
    ] {
        let q = q_learning(text, BASE_SEED);
        let r = random_policy(text);
        println!(
            "| {name} | {} | - | {:.3} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | - |",
            GridMap::parse(text, name)
                .expect("a built-in map")
                .cells
                .iter()
                .filter(|c| **c == Cell::Pit)
                .count(),
            mean(q.iter().map(|x| x.0)),
            mean(q.iter().map(|x| x.1)),
            mean(q.iter().map(|x| x.2)),
            r.0,
            r.1,
            r.2,
            r.3
        );
    }
    let mut best: Option<(f64, usize)> = None;
    for (i, c) in cands.iter().enumerate() {
        let q = q_learning(&c.text, BASE_SEED);
        let qmax = mean(q.iter().map(|x| x.0));
        let r = random_policy(&c.text);
        println!(
            "| {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
            c.k,
            c.pits,
            c.overlap,
            qmax,
            mean(q.iter().map(|x| x.1)),
            mean(q.iter().map(|x| x.2)),
            r.0,
            r.1,
            r.2,
            r.3,
            c.draws
        );
        let d = (qmax - TARGET).abs();
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, i));
        }
    }
    let (_, i) = best.expect("at least one candidate");
    let c = &cands[i];
    let held = q_learning(&c.text, HELD_OUT_SEED);
    println!(
        "\nchosen: k = {} (held out, base seed {HELD_OUT_SEED}: Q-learning Max {:.3}, AUC {:.2}, final success {:.2})\n",
        c.k,
        mean(held.iter().map(|x| x.0)),
        mean(held.iter().map(|x| x.1)),
        mean(held.iter().map(|x| x.2)),
    );
    print!("{}", c.text);
    if let Some(path) = out {
        let text = format!(
            "// GridWorld-2: an 11x10 grid with pits, candidate {} of the seeded generator\n\
             // of docs/DOMAINS.md (GridWorld-2 calibration protocol), chosen because plain\n\
             // Q-learning's Max on it is nearest the paper's 0.861\n\
             // (crates/swirl-cli/examples/gridworld2_calibrate.rs).\n\
             // Legend: . empty   # wall   S start   X pit (terminal)   0-9 goals in order.\n{}",
            c.k, c.text
        );
        let tmp = format!("{path}.tmp");
        std::fs::write(&tmp, text).expect("write the map");
        std::fs::rename(&tmp, &path).expect("rename the map");
        eprintln!("wrote {path}");
    }
}
