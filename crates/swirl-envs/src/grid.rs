//! Grid worlds: the paper's GridWorld (Figure 1), GridWorld-2 and Two-Bridges.
//!
//! A map is a text file (the built-in ones are in the crate's `maps/`): one line per row, one character
//! per cell — `.` empty, `#` wall, `S` start, `X` pit (terminal, reward
//! `pit_reward`), `0`..`9` goals to visit in that order. Lines starting
//! with `//` and blank lines are skipped.
//!
//! State and observation: `(row, col)` as `f64`, counted from 0 at the top
//! left. Actions: 0 up, 1 down, 2 left, 3 right; a move into a wall or off
//! the grid leaves the agent in place. With probability `noise` the action
//! is replaced by one drawn uniformly from the four (RLPy's convention, so
//! the intended action keeps probability `1 − noise + noise/4`).
//!
//! Reward (RLPy's convention: the event reward replaces the step reward):
//! `goal_reward` on entering the next goal in order, `pit_reward` on
//! entering a pit (terminal), otherwise `step_reward`. Entering a goal out
//! of order gives the step reward. The episode terminates with success when
//! the last goal is reached, and is truncated after `max_steps` steps
//! (default `2·rows·cols`).
//!
//! The goal stage (how many goals have been reached) is internal state of
//! the environment: it is not part of `state()` or the observation, since
//! SWIRL's point is that the learner must infer it. The [`GridModel`] is
//! over cells only.
use std::sync::Arc;

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use swirl_core::{Env, Model, StepOutcome, TabularMdp, seed};

use crate::error::{EnvError, Result};

/// The built-in map of the paper's GridWorld (Figure 1).
pub const GRIDWORLD_MAP: &str = include_str!("../maps/gridworld.txt");
/// The built-in map of GridWorld-2 (calibrated on plain Q-learning, docs/DOMAINS.md).
pub const GRIDWORLD2_MAP: &str = include_str!("../maps/gridworld2.txt");
/// The first GridWorld-2 map, kept as the experiment `gridworld2-strict`.
pub const GRIDWORLD2_STRICT_MAP: &str = include_str!("../maps/gridworld2-strict.txt");
/// The built-in map of Two-Bridges.
pub const TWO_BRIDGES_MAP: &str = include_str!("../maps/two-bridges.txt");

/// Action deltas `(drow, dcol)`: up, down, left, right.
pub const ACTIONS: [(i32, i32); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];
/// Names of the actions, in order.
pub const ACTION_NAMES: [&str; 4] = ["up", "down", "left", "right"];

/// The kind of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Free cell (start and goals are free cells).
    Empty,
    /// Impassable.
    Wall,
    /// Terminal failure.
    Pit,
}

/// A parsed map.
#[derive(Clone, Debug, PartialEq)]
pub struct GridMap {
    /// Where the map came from.
    pub source: String,
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Row-major cells.
    pub cells: Vec<Cell>,
    /// Start cell `(row, col)`.
    pub start: (usize, usize),
    /// Goal cells in visiting order.
    pub goals: Vec<(usize, usize)>,
}

impl GridMap {
    /// Parse map text; errors are `source:line: message`.
    pub fn parse(text: &str, source: &str) -> Result<GridMap> {
        let map_err = |line: usize, message: String| EnvError::Map {
            file: source.to_string(),
            line,
            message,
        };
        let mut cells = Vec::new();
        let mut rows = 0usize;
        let mut cols = 0usize;
        let mut start: Option<((usize, usize), usize)> = None;
        let mut goals: Vec<Option<((usize, usize), usize)>> = vec![None; 10];
        for (i, raw) in text.lines().enumerate() {
            let ln = i + 1;
            let line = raw.trim_end();
            let trimmed = line.trim_start();
            if trimmed.is_empty() || trimmed.starts_with("//") {
                continue;
            }
            if line.len() != trimmed.len() {
                return Err(map_err(ln, "map rows must not be indented".into()));
            }
            let chars: Vec<char> = line.chars().collect();
            if rows == 0 {
                cols = chars.len();
            } else if chars.len() != cols {
                return Err(map_err(
                    ln,
                    format!("row has {} cells but the first row has {cols}", chars.len()),
                ));
            }
            for (c, ch) in chars.iter().enumerate() {
                let cell = match ch {
                    '.' => Cell::Empty,
                    '#' => Cell::Wall,
                    'X' => Cell::Pit,
                    'S' => {
                        if let Some((_, first)) = start {
                            return Err(map_err(
                                ln,
                                format!("second start cell `S` (the first is on line {first})"),
                            ));
                        }
                        start = Some(((rows, c), ln));
                        Cell::Empty
                    }
                    d @ '0'..='9' => {
                        let k = d.to_digit(10).unwrap() as usize;
                        if let Some((_, first)) = goals[k] {
                            return Err(map_err(
                                ln,
                                format!("goal `{k}` appears twice (also on line {first})"),
                            ));
                        }
                        goals[k] = Some(((rows, c), ln));
                        Cell::Empty
                    }
                    other => {
                        return Err(map_err(
                            ln,
                            format!(
                                "unknown cell `{other}` in column {} (expected `.` empty, `#` wall, `S` start, `X` pit or a goal digit 0-9)",
                                c + 1
                            ),
                        ));
                    }
                };
                cells.push(cell);
            }
            rows += 1;
        }
        let file_err = |message: &str| EnvError::MapFile {
            file: source.to_string(),
            message: message.to_string(),
        };
        if rows == 0 || cols == 0 {
            return Err(file_err("the map has no rows"));
        }
        let start = start
            .ok_or_else(|| file_err("the map has no start cell `S`"))?
            .0;
        let n_goals = goals.iter().take_while(|g| g.is_some()).count();
        if n_goals == 0 {
            return Err(file_err("the map has no goal `0`"));
        }
        if let Some((k, g)) = goals
            .iter()
            .enumerate()
            .skip(n_goals)
            .find(|(_, g)| g.is_some())
        {
            return Err(map_err(
                g.unwrap().1,
                format!(
                    "goal `{k}` given but goal `{}` is missing (goals are numbered 0, 1, 2, ... in visiting order)",
                    n_goals
                ),
            ));
        }
        Ok(GridMap {
            source: source.to_string(),
            rows,
            cols,
            cells,
            start,
            goals: goals[..n_goals].iter().map(|g| g.unwrap().0).collect(),
        })
    }

    /// Read and parse a map file.
    pub fn from_file(path: &std::path::Path) -> Result<GridMap> {
        let text = std::fs::read_to_string(path).map_err(|e| EnvError::MapFile {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        GridMap::parse(&text, &path.display().to_string())
    }

    /// The cell at `(row, col)`.
    #[inline]
    pub fn cell(&self, r: usize, c: usize) -> Cell {
        self.cells[r * self.cols + c]
    }

    /// The cell reached by `action` from `(r, c)` without noise (walls and
    /// the border block the move).
    #[inline]
    pub fn next(&self, r: usize, c: usize, action: usize) -> (usize, usize) {
        let (dr, dc) = ACTIONS[action];
        let nr = r as i32 + dr;
        let nc = c as i32 + dc;
        if nr < 0 || nc < 0 || nr >= self.rows as i32 || nc >= self.cols as i32 {
            return (r, c);
        }
        let (nr, nc) = (nr as usize, nc as usize);
        if self.cell(nr, nc) == Cell::Wall {
            (r, c)
        } else {
            (nr, nc)
        }
    }

    /// Whether a free cell has a pit among its four neighbours.
    pub fn next_to_pit(&self, r: usize, c: usize) -> bool {
        (0..4).any(|a| {
            let (nr, nc) = self.next(r, c, a);
            self.cell(nr, nc) == Cell::Pit
        })
    }

    /// Cost-to-go to `target` (Dijkstra) where entering a cell costs 1, plus
    /// `pit_penalty` if the cell is next to a pit; walls and pits are
    /// impassable. `u64::MAX` where unreachable. Row-major.
    pub fn safe_costs_to(&self, target: (usize, usize), pit_penalty: u64) -> Vec<u64> {
        use std::cmp::Reverse;
        let n = self.rows * self.cols;
        let enter = |r: usize, c: usize| {
            1 + if self.next_to_pit(r, c) {
                pit_penalty
            } else {
                0
            }
        };
        let mut dist = vec![u64::MAX; n];
        let mut heap = std::collections::BinaryHeap::new();
        dist[target.0 * self.cols + target.1] = 0;
        heap.push(Reverse((0u64, target.0, target.1)));
        while let Some(Reverse((d, r, c))) = heap.pop() {
            if d > dist[r * self.cols + c] {
                continue;
            }
            // A move u -> (r, c) costs enter(r, c); predecessors are the neighbours.
            let step = enter(r, c);
            for a in 0..4 {
                let (pr, pc) = self.next(r, c, a);
                let i = pr * self.cols + pc;
                if self.cell(pr, pc) == Cell::Empty && d + step < dist[i] {
                    dist[i] = d + step;
                    heap.push(Reverse((d + step, pr, pc)));
                }
            }
        }
        dist
    }

    /// Breadth-first distances (in moves) to `target` avoiding walls and
    /// pits; `usize::MAX` where unreachable. Row-major.
    pub fn distances_to(&self, target: (usize, usize)) -> Vec<usize> {
        let n = self.rows * self.cols;
        let mut dist = vec![usize::MAX; n];
        let mut queue = std::collections::VecDeque::new();
        dist[target.0 * self.cols + target.1] = 0;
        queue.push_back(target);
        while let Some((r, c)) = queue.pop_front() {
            let d = dist[r * self.cols + c];
            // Moves are symmetric on a grid: predecessors are the neighbours.
            for a in 0..4 {
                let (pr, pc) = self.next(r, c, a);
                let i = pr * self.cols + pc;
                if self.cell(pr, pc) == Cell::Empty && dist[i] == usize::MAX {
                    dist[i] = d + 1;
                    queue.push_back((pr, pc));
                }
            }
        }
        dist
    }
}

/// Parameters of a grid domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridParams {
    /// A map file replacing the domain's built-in map (default: none);
    /// `builtin:NAME` names a map built into the crate (`gridworld`,
    /// `gridworld2`, `gridworld2-strict`, `two-bridges`).
    pub map: Option<String>,
    /// Probability that the action is replaced by a uniformly random one (default 0.1).
    pub noise: f64,
    /// Reward of an ordinary step (default −0.001).
    pub step_reward: f64,
    /// Reward on reaching the next goal in order (default 1).
    pub goal_reward: f64,
    /// Reward on falling into a pit, which ends the episode (default −1).
    pub pit_reward: f64,
    /// Episode step limit; 0 means `2·rows·cols` (default 0).
    pub max_steps: usize,
}

impl Default for GridParams {
    fn default() -> Self {
        GridParams {
            map: None,
            noise: 0.1,
            step_reward: -0.001,
            goal_reward: 1.0,
            pit_reward: -1.0,
            max_steps: 0,
        }
    }
}

impl GridParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.noise) {
            return Err(EnvError::param("noise", "must be a probability in [0, 1]"));
        }
        for (n, v) in [
            ("step_reward", self.step_reward),
            ("goal_reward", self.goal_reward),
            ("pit_reward", self.pit_reward),
        ] {
            if !v.is_finite() {
                return Err(EnvError::param(n, "must be finite"));
            }
        }
        Ok(())
    }
}

/// A grid-world environment.
#[derive(Clone, Debug)]
pub struct GridWorld {
    name: String,
    map: Arc<GridMap>,
    params: GridParams,
    max_steps: usize,
    r: usize,
    c: usize,
    stage: usize,
    t: usize,
    obs: [f64; 2],
    done: bool,
    success: bool,
    rng: seed::Rng,
    /// `next[(r·cols + c)·4 + a]` = the cell `(r, c)` moves to under `a`.
    next: Arc<Vec<[u16; 2]>>,
    /// Noise as a threshold on a uniform `u64`.
    noise_threshold: u64,
}

impl GridWorld {
    /// Build from a parsed map and checked parameters.
    pub fn new(name: &str, map: GridMap, params: GridParams) -> Result<GridWorld> {
        params.validate()?;
        let max_steps = if params.max_steps == 0 {
            2 * map.rows * map.cols
        } else {
            params.max_steps
        };
        if map.rows > u16::MAX as usize || map.cols > u16::MAX as usize {
            return Err(EnvError::MapFile {
                file: map.source.clone(),
                message: "maps are limited to 65535 rows and columns".into(),
            });
        }
        let (r, c) = map.start;
        let mut next = Vec::with_capacity(map.rows * map.cols * 4);
        for r in 0..map.rows {
            for c in 0..map.cols {
                for a in 0..4 {
                    let (nr, nc) = map.next(r, c, a);
                    next.push([nr as u16, nc as u16]);
                }
            }
        }
        let noise_threshold = if params.noise >= 1.0 {
            u64::MAX
        } else {
            (params.noise * 18_446_744_073_709_551_616.0) as u64
        };
        Ok(GridWorld {
            next: Arc::new(next),
            noise_threshold,
            name: name.to_string(),
            map: Arc::new(map),
            params,
            max_steps,
            r,
            c,
            stage: 0,
            t: 0,
            obs: [r as f64, c as f64],
            done: false,
            success: false,
            rng: seed::rng(0),
        })
    }

    /// The map.
    pub fn map(&self) -> &GridMap {
        &self.map
    }

    /// Number of goals reached so far, in order (the hidden stage).
    pub fn goals_reached(&self) -> usize {
        self.stage
    }

    /// The dynamics model of this world (cells only).
    pub fn model(&self) -> GridModel {
        GridModel {
            map: self.map.clone(),
            noise: self.params.noise,
        }
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.t
    }
}

impl Env for GridWorld {
    fn name(&self) -> &str {
        &self.name
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        vec![
            (0.0, (self.map.rows - 1) as f64),
            (0.0, (self.map.cols - 1) as f64),
        ]
    }
    fn obs_names(&self) -> Vec<String> {
        vec!["row".into(), "col".into()]
    }
    fn state_names(&self) -> Vec<String> {
        self.obs_names()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Some(s) = seed {
            self.rng = seed::rng(s);
        }
        (self.r, self.c) = self.map.start;
        self.stage = 0;
        self.t = 0;
        self.done = false;
        self.success = false;
        self.obs = [self.r as f64, self.c as f64];
        &self.obs
    }
    #[inline]
    fn step(&mut self, action: usize) -> StepOutcome {
        assert!(action < 4, "grid action {action} out of range 0..4");
        let mut a = action;
        if self.noise_threshold > 0 {
            // One draw: below the threshold (probability `noise`) the action
            // is replaced by the draw's two low bits, uniform over the four.
            let x = self.rng.next_u64();
            if x < self.noise_threshold {
                a = (x & 3) as usize;
            }
        }
        let [r, c] = self.next[(self.r * self.map.cols + self.c) * 4 + a];
        let (r, c) = (r as usize, c as usize);
        self.r = r;
        self.c = c;
        self.t += 1;
        self.obs = [r as f64, c as f64];
        let mut reward = self.params.step_reward;
        let mut terminated = false;
        if self.map.cell(r, c) == Cell::Pit {
            reward = self.params.pit_reward;
            terminated = true;
        } else if self.stage < self.map.goals.len() && self.map.goals[self.stage] == (r, c) {
            reward = self.params.goal_reward;
            self.stage += 1;
            if self.stage == self.map.goals.len() {
                terminated = true;
                self.success = true;
            }
        }
        let truncated = !terminated && self.t >= self.max_steps;
        self.done = terminated || truncated;
        StepOutcome {
            reward,
            terminated,
            truncated,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.obs
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        let (r, c) = cell_of(&self.map, state)?;
        self.r = r;
        self.c = c;
        self.obs = [r as f64, c as f64];
        self.stage = 0;
        self.success = false;
        Ok(())
    }
    fn success(&self) -> bool {
        self.success
    }
    fn max_steps(&self) -> usize {
        self.max_steps
    }
    fn discrete_state(&self) -> Option<usize> {
        Some(self.r * self.map.cols + self.c)
    }
    fn n_discrete_states(&self) -> Option<usize> {
        Some(self.map.rows * self.map.cols)
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

fn cell_of(map: &GridMap, state: &[f64]) -> swirl_core::Result<(usize, usize)> {
    if state.len() != 2 {
        return Err(EnvError::State(format!(
            "a grid state is (row, col): got {} values",
            state.len()
        ))
        .into());
    }
    let (r, c) = (state[0], state[1]);
    let ok = |v: f64, n: usize| v.fract() == 0.0 && v >= 0.0 && v < n as f64;
    if !ok(r, map.rows) || !ok(c, map.cols) {
        return Err(EnvError::State(format!(
            "cell ({r}, {c}) is not a cell of the {}x{} grid",
            map.rows, map.cols
        ))
        .into());
    }
    let (r, c) = (r as usize, c as usize);
    if map.cell(r, c) == Cell::Wall {
        return Err(EnvError::State(format!("cell ({r}, {c}) is a wall")).into());
    }
    Ok((r, c))
}

/// The exact dynamics of a grid world over cells (the goal stage is not
/// part of the model's state). Pits are the only terminal cells; wall cells
/// are kept in the state space as unreachable self-loops so the state index
/// is always `row·cols + col`.
#[derive(Clone, Debug)]
pub struct GridModel {
    map: Arc<GridMap>,
    noise: f64,
}

impl GridModel {
    fn distribution(
        &self,
        r: usize,
        c: usize,
        action: usize,
        out: &mut Vec<((usize, usize), f64)>,
    ) {
        out.clear();
        let cell = self.map.cell(r, c);
        if cell != Cell::Empty {
            out.push(((r, c), 1.0));
            return;
        }
        for a in 0..4 {
            let p = if a == action { 1.0 - self.noise } else { 0.0 } + self.noise / 4.0;
            if p <= 0.0 {
                continue;
            }
            let n = self.map.next(r, c, a);
            if let Some(e) = out.iter_mut().find(|(m, _)| *m == n) {
                e.1 += p;
            } else {
                out.push((n, p));
            }
        }
    }
}

impl Model for GridModel {
    fn state_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        vec![
            (0.0, (self.map.rows - 1) as f64),
            (0.0, (self.map.cols - 1) as f64),
        ]
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        obs.clear();
        obs.extend_from_slice(&state[..2]);
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        out.clear();
        let r = (state[0].round().max(0.0) as usize).min(self.map.rows - 1);
        let c = (state[1].round().max(0.0) as usize).min(self.map.cols - 1);
        let mut d = Vec::with_capacity(4);
        self.distribution(r, c, action, &mut d);
        out.extend(
            d.into_iter()
                .map(|((r, c), p)| (vec![r as f64, c as f64], p)),
        );
    }
    fn is_terminal(&self, state: &[f64]) -> bool {
        let r = (state[0].round().max(0.0) as usize).min(self.map.rows - 1);
        let c = (state[1].round().max(0.0) as usize).min(self.map.cols - 1);
        self.map.cell(r, c) == Cell::Pit
    }
    fn tabular(&self) -> Option<TabularMdp> {
        let (rows, cols) = (self.map.rows, self.map.cols);
        let n = rows * cols;
        let mut transitions = Vec::with_capacity(n * 4);
        let mut observations = Vec::with_capacity(n * 2);
        let mut terminal = Vec::with_capacity(n);
        let mut d = Vec::with_capacity(4);
        for r in 0..rows {
            for c in 0..cols {
                observations.push(r as f64);
                observations.push(c as f64);
                terminal.push(self.map.cell(r, c) == Cell::Pit);
                for a in 0..4 {
                    self.distribution(r, c, a, &mut d);
                    transitions.push(d.iter().map(|&((nr, nc), p)| (nr * cols + nc, p)).collect());
                }
            }
        }
        Some(TabularMdp {
            n_states: n,
            n_actions: 4,
            transitions,
            obs_dim: 2,
            observations,
            terminal,
        })
    }
}

/// Parameters of the grid demonstrator ("manually traced" shortest paths).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridDemoParams {
    /// Probability, at each step, of a detour: one random safe move (not
    /// into a wall, a pit, a goal or a cell next to a pit) instead of a
    /// shortest-path move (default 0.1).
    pub detour_prob: f64,
    /// At most this many detours per demonstration (default 3).
    pub max_detours: usize,
    /// Extra path cost of entering a cell next to a pit: the demonstrator
    /// keeps clear of pits as a careful human would (default 5).
    pub pit_penalty: u64,
}

impl Default for GridDemoParams {
    fn default() -> Self {
        GridDemoParams {
            detour_prob: 0.1,
            max_detours: 3,
            pit_penalty: 5,
        }
    }
}

/// Shortest paths through the goals in order, with small random detours,
/// executed without noise. "Shortest" is measured with
/// [`GridMap::safe_costs_to`]: a cell next to a pit costs `1 + pit_penalty`,
/// so the paths keep clear of pits (on Two-Bridges they take the long safe
/// bridge). Ties between equally good moves are broken at random. Each
/// demonstration is the observation sequence from the start to the last
/// goal (inclusive) and the action taken at each state; the final state
/// repeats the last action (there is no "stay" action).
pub fn grid_demos(
    map: &GridMap,
    n: usize,
    seed_value: u64,
    params: &GridDemoParams,
) -> Result<Vec<swirl_core::Trajectory>> {
    if !(0.0..=1.0).contains(&params.detour_prob) {
        return Err(EnvError::param(
            "detour_prob",
            "must be a probability in [0, 1]",
        ));
    }
    let costs: Vec<Vec<u64>> = map
        .goals
        .iter()
        .map(|&g| map.safe_costs_to(g, params.pit_penalty))
        .collect();
    let idx = |r: usize, c: usize| r * map.cols + c;
    let enter = |r: usize, c: usize| {
        1 + if map.next_to_pit(r, c) {
            params.pit_penalty
        } else {
            0
        }
    };
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut rng = seed::rng(seed::derive(seed_value, i as u64));
        let (mut r, mut c) = map.start;
        let mut stage = 0;
        let mut data = vec![r as f64, c as f64];
        let mut actions = Vec::new();
        let mut detours = 0;
        let cap = 4 * map.rows * map.cols;
        while stage < map.goals.len() {
            let cost = &costs[stage];
            let here = cost[idx(r, c)];
            if here == u64::MAX {
                return Err(EnvError::Demo(format!(
                    "{}: goal `{stage}` cannot be reached from ({r}, {c}) without crossing a pit",
                    map.source
                )));
            }
            if actions.len() >= cap {
                return Err(EnvError::Demo(format!(
                    "{}: demonstration did not finish",
                    map.source
                )));
            }
            let mut a = None;
            if detours < params.max_detours && here > 1 && rng.random::<f64>() < params.detour_prob
            {
                let safe: Vec<usize> = (0..4)
                    .filter(|&a| {
                        let (nr, nc) = map.next(r, c, a);
                        (nr, nc) != (r, c)
                            && map.cell(nr, nc) == Cell::Empty
                            && !map.next_to_pit(nr, nc)
                            && !map.goals.contains(&(nr, nc))
                    })
                    .collect();
                if !safe.is_empty() {
                    a = Some(safe[rng.random_range(0..safe.len())]);
                    detours += 1;
                }
            }
            let a = match a {
                Some(a) => a,
                None => {
                    let best: Vec<usize> = (0..4)
                        .filter(|&a| {
                            let (nr, nc) = map.next(r, c, a);
                            (nr, nc) != (r, c)
                                && cost[idx(nr, nc)] != u64::MAX
                                && cost[idx(nr, nc)] + enter(nr, nc) == here
                        })
                        .collect();
                    best[rng.random_range(0..best.len())]
                }
            };
            let (nr, nc) = map.next(r, c, a);
            r = nr;
            c = nc;
            actions.push(a);
            data.push(r as f64);
            data.push(c as f64);
            if map.goals[stage] == (r, c) {
                stage += 1;
            }
        }
        let last = *actions.last().unwrap_or(&0);
        actions.push(last);
        out.push(
            swirl_core::Trajectory::new(vec!["row".into(), "col".into()], data, Some(actions))
                .map_err(|e| EnvError::Demo(e.to_string()))?,
        );
    }
    Ok(out)
}

/// Whether a grid demonstration reaches the goals in order (replaying its
/// states), never enters a pit, and moves one legal step at a time.
pub fn grid_demo_ok(map: &GridMap, demo: &dyn swirl_core::Demonstration) -> bool {
    let mut stage = 0;
    for t in 0..demo.len() {
        let s = demo.state(t);
        let Ok((r, c)) = cell_of(map, s) else {
            return false;
        };
        if map.cell(r, c) == Cell::Pit {
            return false;
        }
        if t > 0 {
            let p = demo.state(t - 1);
            let (pr, pc) = (p[0] as usize, p[1] as usize);
            match demo.action(t - 1) {
                Some(a) if a < 4 && map.next(pr, pc, a) == (r, c) => {}
                _ => return false,
            }
        }
        if stage < map.goals.len() && map.goals[stage] == (r, c) {
            stage += 1;
        }
    }
    stage == map.goals.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use swirl_core::Demonstration;

    fn paper() -> GridWorld {
        GridWorld::new(
            "gridworld",
            GridMap::parse(GRIDWORLD_MAP, "gridworld.txt").unwrap(),
            GridParams::default(),
        )
        .unwrap()
    }

    #[test]
    fn paper_map_matches_the_reference() {
        let m = GridMap::parse(GRIDWORLD_MAP, "gridworld.txt").unwrap();
        assert_eq!((m.rows, m.cols), (10, 7));
        assert_eq!(m.start, (0, 0));
        assert_eq!(m.goals, vec![(7, 5), (1, 2)]);
        assert_eq!(m.cell(2, 0), Cell::Pit);
        assert_eq!(m.cell(6, 2), Cell::Pit);
        assert_eq!(m.cell(0, 3), Cell::Wall);
        assert_eq!(m.cell(9, 5), Cell::Wall);
        assert_eq!(m.cell(8, 6), Cell::Empty);
        let walls = m.cells.iter().filter(|c| **c == Cell::Wall).count();
        assert_eq!(walls, 6 * 4 + 2 + 3);
    }

    #[test]
    fn all_builtin_maps_parse_and_goals_are_reachable() {
        for (src, rows, cols) in [
            (GRIDWORLD_MAP, 10, 7),
            (GRIDWORLD2_MAP, 11, 10),
            (GRIDWORLD2_STRICT_MAP, 11, 10),
            (TWO_BRIDGES_MAP, 9, 11),
        ] {
            let m = GridMap::parse(src, "m").unwrap();
            assert_eq!((m.rows, m.cols), (rows, cols));
            assert_eq!(m.goals.len(), 2);
            let mut from = m.start;
            for &g in &m.goals {
                let d = m.distances_to(g);
                assert!(d[from.0 * m.cols + from.1] < usize::MAX);
                from = g;
            }
        }
        let pits = |src: &str| {
            let m = GridMap::parse(src, "m").unwrap();
            m.cells.iter().filter(|c| **c == Cell::Pit).count()
        };
        assert!(pits(GRIDWORLD2_STRICT_MAP) >= 10);
        assert!(pits(GRIDWORLD2_MAP) > pits(GRIDWORLD_MAP));
    }

    /// The demonstrator's path (safe costs, first best move in action order).
    fn safe_path(m: &GridMap, from: (usize, usize), to: (usize, usize)) -> Vec<(usize, usize)> {
        let pen = GridDemoParams::default().pit_penalty;
        let cost = m.safe_costs_to(to, pen);
        let enter = |r: usize, c: usize| 1 + if m.next_to_pit(r, c) { pen } else { 0 };
        let (mut r, mut c) = from;
        let mut path = vec![(r, c)];
        while (r, c) != to {
            let here = cost[r * m.cols + c];
            let a = (0..4)
                .find(|&a| {
                    let (nr, nc) = m.next(r, c, a);
                    (nr, nc) != (r, c)
                        && cost[nr * m.cols + nc] != u64::MAX
                        && cost[nr * m.cols + nc] + enter(nr, nc) == here
                })
                .unwrap();
            (r, c) = m.next(r, c, a);
            path.push((r, c));
            assert!(path.len() <= m.rows * m.cols);
        }
        path
    }

    #[test]
    fn gridworld_maps_need_a_non_stationary_decision() {
        // As on GridWorld, the way back from goal "0" to goal "1" retraces
        // cells of the way out, where it needs another action: the
        // calibration protocol's validity test (docs/DOMAINS.md).
        for (src, min_shared) in [(GRIDWORLD_MAP, 3), (GRIDWORLD2_MAP, 3)] {
            let m = GridMap::parse(src, "m").unwrap();
            let out = safe_path(&m, m.start, m.goals[0]);
            let back = safe_path(&m, m.goals[0], m.goals[1]);
            let shared = back[1..back.len() - 1]
                .iter()
                .filter(|p| out.contains(p))
                .count();
            assert!(shared >= min_shared, "{shared}");
        }
        // GridWorld-2's second goal is near the start (Manhattan 2-4), pits
        // near it (within 2) and along the route.
        let m = GridMap::parse(GRIDWORLD2_MAP, "m").unwrap();
        let (s, g1) = (m.start, m.goals[1]);
        assert!((2..=4).contains(&(s.0.abs_diff(g1.0) + s.1.abs_diff(g1.1))));
        let near = (0..m.rows)
            .flat_map(|r| (0..m.cols).map(move |c| (r, c)))
            .filter(|&(r, c)| m.cell(r, c) == Cell::Pit && r.abs_diff(g1.0) + c.abs_diff(g1.1) <= 2)
            .count();
        assert!(near >= 2, "{near}");
    }

    #[test]
    fn bad_maps_get_located_errors() {
        let e = GridMap::parse("// c\nS.0\n.Z.\n", "m.txt")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.txt:3: unknown cell `Z` in column 2"),
            "{e}"
        );
        let e = GridMap::parse("S.0\n..\n", "m.txt")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "m.txt:2: row has 2 cells but the first row has 3");
        let e = GridMap::parse("S.0\nS..\n", "m.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.txt:2: second start cell"), "{e}");
        let e = GridMap::parse("..0\n...\n", "m.txt")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "m.txt: the map has no start cell `S`");
        let e = GridMap::parse("S..\n...\n", "m.txt")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "m.txt: the map has no goal `0`");
        let e = GridMap::parse("S.0\n..2\n", "m.txt")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.txt:2: goal `2` given but goal `1` is missing"),
            "{e}"
        );
        let e = GridMap::parse("S00\n", "m.txt").unwrap_err().to_string();
        assert!(e.starts_with("m.txt:1: goal `0` appears twice"), "{e}");
        let e = GridMap::parse("", "m.txt").unwrap_err().to_string();
        assert_eq!(e, "m.txt: the map has no rows");
    }

    fn quiet() -> GridWorld {
        let p = GridParams {
            noise: 0.0,
            ..GridParams::default()
        };
        GridWorld::new("g", GridMap::parse(GRIDWORLD_MAP, "g").unwrap(), p).unwrap()
    }

    #[test]
    fn walls_and_borders_block() {
        let mut g = quiet();
        g.reset(Some(1));
        let o = g.step(0); // up off the grid
        assert_eq!(g.observation(), &[0.0, 0.0]);
        assert_eq!(o.reward, -0.001);
        g.set_state(&[0.0, 2.0]).unwrap();
        g.step(3); // right into the wall at (0,3)
        assert_eq!(g.observation(), &[0.0, 2.0]);
        assert!(g.set_state(&[0.0, 3.0]).is_err());
        assert!(g.set_state(&[0.5, 1.0]).is_err());
        assert!(g.set_state(&[10.0, 1.0]).is_err());
    }

    #[test]
    fn pit_is_terminal_with_pit_reward() {
        let mut g = quiet();
        g.reset(Some(1));
        g.step(1);
        let o = g.step(1); // (2,0) is a pit
        assert!(o.terminated && !o.truncated);
        assert_eq!(o.reward, -1.0);
        assert!(!g.success());
    }

    fn walk(g: &mut GridWorld, moves: &[(usize, usize)]) -> (f64, StepOutcome) {
        let mut ret = 0.0;
        let mut last = None;
        for &(a, k) in moves {
            for _ in 0..k {
                let o = g.step(a);
                ret += o.reward;
                last = Some(o);
            }
        }
        (ret, last.unwrap())
    }

    #[test]
    fn goals_count_only_in_order() {
        let mut g = quiet();
        g.reset(Some(1));
        // Visit goal "1" at (1,2) first: no reward.
        let (ret, o) = walk(&mut g, &[(1, 1), (3, 2)]);
        assert_eq!(g.observation(), &[1.0, 2.0]);
        assert!((ret + 0.003).abs() < 1e-12 && !o.terminated);
        assert_eq!(g.goals_reached(), 0);
        // Down to row 7 avoiding the pit at (6,2): go down column 1.
        let (ret, o) = walk(&mut g, &[(2, 1), (1, 6), (3, 4)]);
        assert_eq!(g.observation(), &[7.0, 5.0]);
        assert_eq!(o.reward, 1.0);
        assert!((ret - (1.0 - 0.001 * 10.0)).abs() < 1e-12);
        assert_eq!(g.goals_reached(), 1);
        assert!(!o.terminated);
        // Back to (1,2): now it pays and ends the episode.
        let (_, o) = walk(&mut g, &[(2, 4), (0, 6), (3, 1)]);
        assert_eq!(g.observation(), &[1.0, 2.0]);
        assert_eq!(o.reward, 1.0);
        assert!(o.terminated && g.success());
    }

    #[test]
    fn truncation_at_two_rows_cols() {
        let mut g = quiet();
        g.reset(Some(1));
        assert_eq!(g.max_steps(), 140);
        for t in 0..140 {
            let o = g.step(0);
            assert_eq!(o.truncated, t == 139);
            assert!(!o.terminated);
        }
    }

    #[test]
    fn noise_frequency_matches_the_model() {
        let mut g = paper();
        g.reset(Some(7));
        let n = 40_000;
        let mut moved_down = 0;
        for _ in 0..n {
            g.set_state(&[4.0, 1.0]).unwrap();
            g.step(1);
            if g.observation() == [5.0, 1.0] {
                moved_down += 1;
            }
        }
        let p = moved_down as f64 / n as f64;
        // 1 - 0.1 + 0.1/4 = 0.925; 5 standard errors.
        assert!(
            (p - 0.925).abs() < 5.0 * (0.925f64 * 0.075 / n as f64).sqrt(),
            "{p}"
        );
    }

    #[test]
    fn tabular_model_is_exact_and_valid() {
        let g = paper();
        let mdp = g.model().tabular().unwrap();
        mdp.validate().unwrap();
        assert_eq!(mdp.n_states, 70);
        // From (4,1) action down: down w.p. 0.925, up/left/right 0.025 each.
        let s = 4 * 7 + 1;
        let row = &mdp.transitions[s * 4 + 1];
        let p = |t: usize| row.iter().find(|e| e.0 == t).map_or(0.0, |e| e.1);
        assert!((p(5 * 7 + 1) - 0.925).abs() < 1e-12);
        assert!((p(3 * 7 + 1) - 0.025).abs() < 1e-12);
        assert!((p(4 * 7) - 0.025).abs() < 1e-12);
        // Corner (0,0) action up: blocked up and left merge into staying.
        let row = &mdp.transitions[1 - 1];
        let stay = row.iter().find(|e| e.0 == 0).unwrap().1;
        assert!((stay - (0.925 + 0.025)).abs() < 1e-12);
        assert!(mdp.terminal[2 * 7]);
        assert_eq!(mdp.observation(s), &[4.0, 1.0]);
        // outcomes() agrees with the table.
        let mut out = Vec::new();
        g.model().outcomes(&[4.0, 1.0], 1, &mut out);
        assert_eq!(out.len(), 4);
        assert!((out.iter().map(|o| o.1).sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn demos_reach_goals_in_order() {
        for (src, name) in [
            (GRIDWORLD_MAP, "gridworld"),
            (GRIDWORLD2_MAP, "gridworld2"),
            (GRIDWORLD2_STRICT_MAP, "gridworld2"),
            (TWO_BRIDGES_MAP, "two-bridges"),
        ] {
            let m = GridMap::parse(src, name).unwrap();
            let demos = grid_demos(&m, 5, 3, &GridDemoParams::default()).unwrap();
            assert_eq!(demos.len(), 5);
            for d in &demos {
                assert!(grid_demo_ok(&m, d), "{name}");
                // Replaying the actions in the noise-free env succeeds.
                let p = GridParams {
                    noise: 0.0,
                    ..GridParams::default()
                };
                let mut g = GridWorld::new(name, m.clone(), p).unwrap();
                g.reset(Some(0));
                for t in 0..d.len() - 1 {
                    g.step(d.action(t).unwrap());
                    assert_eq!(g.observation(), d.state(t + 1));
                }
                assert!(g.success(), "{name}");
            }
            let again = grid_demos(&m, 5, 3, &GridDemoParams::default()).unwrap();
            assert_eq!(demos, again);
        }
    }

    #[test]
    fn two_bridges_demos_take_the_safe_bridge() {
        let m = GridMap::parse(TWO_BRIDGES_MAP, "tb").unwrap();
        for d in grid_demos(&m, 5, 11, &GridDemoParams::default()).unwrap() {
            // Never on the short bridge between the pits (row 4, cols 3..=7).
            for t in 0..d.len() {
                let s = d.state(t);
                assert!(!(s[0] == 4.0 && (3.0..=7.0).contains(&s[1])), "{s:?}");
            }
        }
    }
}
