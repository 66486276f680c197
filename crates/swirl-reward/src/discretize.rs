//! A tabular model of a continuous domain, and the map from observations
//! to its states.
//!
//! # The grid
//! The model's full state box (`Model::state_bounds`) is cut into a regular
//! grid: `resolution[j]` equal cells along state dimension `j`; cells are
//! numbered with the first dimension varying fastest. Every cell is a state
//! of the [`TabularMdp`]:
//! - its **observation** is `Model::observe` of the cell centre, so features
//!   are computed from observations exactly as on the real domain (when the
//!   observation hides part of the state, as PP-PO hides the speed, the cells
//!   differing only in the hidden part share one observation);
//! - its **transitions** for action `a` average, over `samples_per_cell`
//!   points of the cell (the centre, then points drawn uniformly in the
//!   cell from a seed derived from `seed` and the cell index), the
//!   successor distribution `Model::outcomes`, each successor mapped to the
//!   cell holding it (clamped into the box). Several points per cell give
//!   fractional probabilities of leaving a cell, so slow dynamics on a
//!   coarse grid do not freeze in place;
//! - a cell whose centre is terminal (`Model::is_terminal`) is
//!   **absorbing**: every action loops on it. A sample point that is itself
//!   terminal stays in its own cell.
//!
//! A model whose outcomes for some state and action do not sum to 1 (within
//! 1e-6) is rejected with the state and action named.
//!
//! # From observations to states
//! [`StateLocator`] maps an observation to the MDP states whose observation
//! is nearest in the metric scaled by each observation dimension's spread
//! over the states; when several states tie (hidden state components) the
//! observation stands for each of them with equal weight.
use serde::{Deserialize, Serialize};
use swirl_core::{Model, TabularMdp, seed};

use crate::error::{Result, RewardError};

/// Parameters of the grid discretization.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridParams {
    /// Cells per state dimension; empty means `cells` along every dimension.
    pub resolution: Vec<usize>,
    /// Cells along each dimension when `resolution` is empty.
    pub cells: usize,
    /// Points per cell whose successors are averaged (the first is the centre).
    pub samples_per_cell: usize,
    /// Seed of the sample points.
    pub seed: u64,
    /// Largest number of cells accepted.
    pub max_cells: usize,
    /// The box the grid spans, one `(low, high)` per state dimension;
    /// `None` (the default) = the model's whole state box. A smaller box puts
    /// the cells where the demonstrations are; successors outside it fall in
    /// the nearest boundary cell.
    pub bounds: Option<Vec<(f64, f64)>>,
}

impl Default for GridParams {
    fn default() -> Self {
        GridParams {
            resolution: Vec::new(),
            cells: 5,
            samples_per_cell: 8,
            seed: 0,
            max_cells: 20_000,
            bounds: None,
        }
    }
}

impl GridParams {
    /// The resolution for a state of dimension `d`.
    pub fn resolution_for(&self, d: usize) -> Result<Vec<usize>> {
        let res = if self.resolution.is_empty() {
            vec![self.cells; d]
        } else if self.resolution.len() == d {
            self.resolution.clone()
        } else {
            return Err(RewardError::param(
                "grid.resolution",
                format!(
                    "has {} entries but the model's state has {d} dimensions",
                    self.resolution.len()
                ),
            ));
        };
        if res.contains(&0) {
            return Err(RewardError::param(
                "grid.resolution",
                "every dimension needs at least one cell",
            ));
        }
        let total = res.iter().try_fold(1usize, |acc, &n| acc.checked_mul(n));
        match total {
            Some(t) if t <= self.max_cells => Ok(res),
            _ => Err(RewardError::param(
                "grid.resolution",
                format!(
                    "{res:?} gives more than max_cells = {} cells",
                    self.max_cells
                ),
            )),
        }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        if self.cells == 0 {
            return Err(RewardError::param("grid.cells", "must be positive"));
        }
        if self.samples_per_cell == 0 {
            return Err(RewardError::param(
                "grid.samples_per_cell",
                "must be positive",
            ));
        }
        if let Some(b) = &self.bounds
            && b.iter()
                .any(|&(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo < hi))
        {
            return Err(RewardError::param(
                "grid.bounds",
                "every (low, high) must be finite with low < high",
            ));
        }
        if self.max_cells == 0 {
            return Err(RewardError::param("grid.max_cells", "must be positive"));
        }
        Ok(())
    }
}

/// A regular grid over a box.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    bounds: Vec<(f64, f64)>,
    resolution: Vec<usize>,
}

impl Grid {
    /// A grid of `resolution[j]` cells along `bounds[j]`.
    pub fn new(bounds: Vec<(f64, f64)>, resolution: Vec<usize>) -> Result<Self> {
        if bounds.is_empty() || bounds.len() != resolution.len() {
            return Err(RewardError::Invalid(
                "grid bounds and resolution must be non-empty and of equal length".into(),
            ));
        }
        for (j, &(lo, hi)) in bounds.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() || !(hi > lo) {
                return Err(RewardError::Invalid(format!(
                    "state dimension {j} has bounds [{lo}, {hi}]: a grid needs a finite, non-empty box"
                )));
            }
        }
        if resolution.contains(&0) {
            return Err(RewardError::Invalid("a grid dimension has no cell".into()));
        }
        Ok(Grid { bounds, resolution })
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.resolution.iter().product()
    }
    /// Dimension.
    pub fn dim(&self) -> usize {
        self.bounds.len()
    }
    /// Cells per dimension.
    pub fn resolution(&self) -> &[usize] {
        &self.resolution
    }
    /// The box.
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// The cell holding `x` (clamped into the box; NaN goes to the low edge).
    pub fn cell_of(&self, x: &[f64]) -> usize {
        let mut idx = 0;
        let mut stride = 1;
        for (j, (&(lo, hi), &n)) in self.bounds.iter().zip(&self.resolution).enumerate() {
            let u = (x[j] - lo) / (hi - lo) * n as f64;
            let i = if u >= 1.0 { (u as usize).min(n - 1) } else { 0 };
            idx += i * stride;
            stride *= n;
        }
        idx
    }

    /// Lower corner and width of `cell` along every dimension.
    fn corner(&self, cell: usize) -> (Vec<f64>, Vec<f64>) {
        let mut c = cell;
        let mut lo = Vec::with_capacity(self.dim());
        let mut w = Vec::with_capacity(self.dim());
        for (&(a, b), &n) in self.bounds.iter().zip(&self.resolution) {
            let i = c % n;
            c /= n;
            let width = (b - a) / n as f64;
            lo.push(a + i as f64 * width);
            w.push(width);
        }
        (lo, w)
    }

    /// The centre of `cell`.
    pub fn center(&self, cell: usize) -> Vec<f64> {
        let (lo, w) = self.corner(cell);
        lo.iter().zip(&w).map(|(l, w)| l + 0.5 * w).collect()
    }
}

/// A discretized model: the tabular MDP and the grid it lives on.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretized {
    /// The tabular MDP (one state per cell).
    pub mdp: TabularMdp,
    /// The grid.
    pub grid: Grid,
}

/// Build a tabular MDP from `model` on the grid of `params` (see the module docs).
pub fn discretize(model: &dyn Model, params: &GridParams) -> Result<Discretized> {
    use rand::RngExt;
    params.validate()?;
    let d = model.state_dim();
    let na = model.n_actions();
    if d == 0 || na == 0 {
        return Err(RewardError::Invalid(
            "the model has no state dimension or no action".into(),
        ));
    }
    let bounds = params
        .bounds
        .clone()
        .unwrap_or_else(|| model.state_bounds());
    if bounds.len() != d {
        return Err(RewardError::Invalid(format!(
            "{} state bounds (grid.bounds or the model's) for {d} state dimensions",
            bounds.len()
        )));
    }
    let grid = Grid::new(bounds, params.resolution_for(d)?)?;
    let n = grid.n_cells();
    let mut transitions = Vec::with_capacity(n * na);
    let mut terminal = Vec::with_capacity(n);
    let mut observations = Vec::new();
    let mut obs = Vec::new();
    let mut out = Vec::new();
    let mut obs_dim = None;
    let mut acc: Vec<Vec<(usize, f64)>> = vec![Vec::new(); na];
    for cell in 0..n {
        let centre = grid.center(cell);
        model.observe(&centre, &mut obs);
        match obs_dim {
            None => obs_dim = Some(obs.len()),
            Some(k) if k != obs.len() => {
                return Err(RewardError::Invalid(
                    "the model's observations change dimension".into(),
                ));
            }
            _ => {}
        }
        if obs.iter().any(|v| !v.is_finite()) {
            return Err(RewardError::Invalid(format!(
                "the model's observation of state {centre:?} is not finite"
            )));
        }
        observations.extend_from_slice(&obs);
        let is_term = model.is_terminal(&centre);
        terminal.push(is_term);
        if is_term {
            for _ in 0..na {
                transitions.push(vec![(cell, 1.0)]);
            }
            continue;
        }
        let (lo, w) = grid.corner(cell);
        let mut rng = seed::rng(seed::derive(params.seed, cell as u64));
        acc.iter_mut().for_each(|a| a.clear());
        let m = params.samples_per_cell;
        let mut point = centre.clone();
        for k in 0..m {
            if k > 0 {
                for j in 0..d {
                    point[j] = lo[j] + w[j] * rng.random::<f64>();
                }
            }
            if model.is_terminal(&point) {
                let c = grid.cell_of(&point);
                for a in acc.iter_mut() {
                    add(a, c, 1.0 / m as f64);
                }
                continue;
            }
            for (a, row) in acc.iter_mut().enumerate() {
                model.outcomes(&point, a, &mut out);
                let mut total = 0.0;
                for (next, p) in &out {
                    if next.len() != d || next.iter().any(|v| !v.is_finite()) || !(*p >= 0.0) {
                        return Err(RewardError::Invalid(format!(
                            "the model's successor of state {point:?} under action {a} is invalid"
                        )));
                    }
                    total += p;
                }
                if (total - 1.0).abs() > 1e-6 {
                    return Err(RewardError::Invalid(format!(
                        "the model's successor probabilities of state {point:?} under action {a} sum to {total}, not 1"
                    )));
                }
                for (next, p) in &out {
                    add(row, grid.cell_of(next), p / (total * m as f64));
                }
            }
        }
        for row in acc.iter_mut() {
            row.sort_by_key(|e| e.0);
            let s: f64 = row.iter().map(|e| e.1).sum();
            transitions.push(row.iter().map(|&(c, p)| (c, p / s)).collect());
        }
    }
    let mdp = TabularMdp {
        n_states: n,
        n_actions: na,
        transitions,
        obs_dim: obs_dim.unwrap_or(0),
        observations,
        terminal,
    };
    mdp.validate()?;
    Ok(Discretized { mdp, grid })
}

fn add(row: &mut Vec<(usize, f64)>, cell: usize, p: f64) {
    match row.iter_mut().find(|e| e.0 == cell) {
        Some(e) => e.1 += p,
        None => row.push((cell, p)),
    }
}

/// Maps observations to the states of a tabular MDP with the nearest
/// observation (see the module docs).
#[derive(Clone, Debug)]
pub struct StateLocator {
    obs_dim: usize,
    observations: Vec<f64>,
    inv_scale: Vec<f64>,
}

impl StateLocator {
    /// A locator over the states of `mdp`.
    pub fn new(mdp: &TabularMdp) -> Result<Self> {
        let d = mdp.obs_dim;
        if d == 0 || mdp.n_states == 0 || mdp.observations.len() != d * mdp.n_states {
            return Err(RewardError::Invalid(
                "the model has no observations to map demonstrations onto".into(),
            ));
        }
        let cov = swirl_core::stats::covariance(&mdp.observations, d);
        let inv_scale = (0..d)
            .map(|j| {
                let s = cov[j * d + j].sqrt();
                if s > 0.0 && s.is_finite() {
                    1.0 / s
                } else {
                    1.0
                }
            })
            .collect();
        Ok(StateLocator {
            obs_dim: d,
            observations: mdp.observations.clone(),
            inv_scale,
        })
    }

    /// Observation dimension.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The states nearest to observation `x`, each with weight `1/ties`.
    pub fn locate(&self, x: &[f64]) -> Vec<(usize, f64)> {
        let d = self.obs_dim;
        let mut best = f64::INFINITY;
        let mut dist = Vec::with_capacity(self.observations.len() / d);
        for row in self.observations.chunks_exact(d) {
            let mut s = 0.0;
            for j in 0..d {
                let z = (row[j] - x[j]) * self.inv_scale[j];
                s += z * z;
            }
            dist.push(s);
            if s < best {
                best = s;
            }
        }
        let tol = best + 1e-12 * (1.0 + best);
        let ties: Vec<usize> = (0..dist.len()).filter(|&i| dist[i] <= tol).collect();
        let w = 1.0 / ties.len() as f64;
        ties.into_iter().map(|i| (i, w)).collect()
    }
}
