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
use swirl_core::{Demonstration, Model, TabularMdp, seed};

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
    /// `None` (the default) = the model's whole state box, or the box fitted
    /// to the demonstrations (`fit`). Successors outside it fall in the
    /// nearest boundary cell.
    pub bounds: Option<Vec<(f64, f64)>>,
    /// Fit the grid to the demonstrations ([`GridFit`]) when neither
    /// `resolution` nor `bounds` is given and demonstrations are; `None` =
    /// `cells` per dimension over the model's box.
    pub fit: Option<GridFit>,
    /// A cell is terminal (absorbing) when more than this share of its
    /// sample points is terminal; `None` = when its centre is.
    pub terminal_share: Option<f64>,
}

/// How the grid is fitted to the demonstrations (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridFit {
    /// Margin added on each side of the demonstrations' range, as a share
    /// of that range (then clipped to the model's box).
    pub margin: f64,
    /// Cell width = this × the median |step| of the demonstrations along
    /// the dimension.
    pub step_cells: f64,
    /// Fewest cells along a dimension.
    pub min_cells: usize,
    /// Most cells in all; widths grow by one common factor until the grid
    /// fits (at most `max_cells` too).
    pub max_cells: usize,
}

impl Default for GridFit {
    fn default() -> Self {
        GridFit {
            margin: 0.1,
            step_cells: 1.0,
            min_cells: 3,
            max_cells: 8000,
        }
    }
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
            fit: Some(GridFit::default()),
            terminal_share: Some(0.5),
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
        if let Some(t) = self.terminal_share
            && !(0.0..1.0).contains(&t)
        {
            return Err(RewardError::param(
                "grid.terminal_share",
                "must be in [0, 1)",
            ));
        }
        if let Some(f) = &self.fit {
            if !(f.margin >= 0.0) || !f.margin.is_finite() {
                return Err(RewardError::param(
                    "grid.fit.margin",
                    "must be finite and ≥ 0",
                ));
            }
            if !(f.step_cells > 0.0) || !f.step_cells.is_finite() {
                return Err(RewardError::param(
                    "grid.fit.step_cells",
                    "must be finite and positive",
                ));
            }
            if f.min_cells == 0 || f.max_cells == 0 {
                return Err(RewardError::param(
                    "grid.fit",
                    "min_cells and max_cells must be positive",
                ));
            }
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

/// For every state dimension, the observation component that copies it
/// (`observe(x)[j] = x[j]`, checked at three interior points of the box
/// where every component differs), if any. A data-free reading of which
/// state components the demonstrations (observations) show.
pub fn copied_dims(model: &dyn Model) -> Vec<Option<usize>> {
    let bounds = model.state_bounds();
    let d = bounds.len();
    let mut obs = Vec::new();
    let mut copied = vec![true; d];
    for probe in 0..3 {
        let x: Vec<f64> = bounds
            .iter()
            .enumerate()
            .map(|(j, &(lo, hi))| {
                let f = 0.2 + 0.6 * ((j + 1) as f64 / (d + 1) as f64 + 0.13 * probe as f64).fract();
                lo + f * (hi - lo)
            })
            .collect();
        model.observe(&x, &mut obs);
        for j in 0..d {
            copied[j] &= obs.get(j) == Some(&x[j]);
        }
    }
    (0..d).map(|j| copied[j].then_some(j)).collect()
}

/// The state dimensions that are angles: those whose model bounds are
/// `(−π, π)` (to 1e-9). A data-free reading of the model's box.
pub fn angle_dims(model: &dyn Model) -> Vec<bool> {
    use std::f64::consts::PI;
    model
        .state_bounds()
        .iter()
        .map(|&(lo, hi)| (lo + PI).abs() < 1e-9 && (hi - PI).abs() < 1e-9)
        .collect()
}

/// The median of the non-zero values (`None` when there is none).
fn median_nonzero(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| *x > 1e-12 && x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// A fitted grid: bounds and cells per state dimension.
pub type FittedGrid = (Vec<(f64, f64)>, Vec<usize>);

/// The grid fitted to the demonstrations (see the module docs): bounds and
/// resolution, or `None` when `params` give a grid (`resolution` or
/// `bounds`), `fit` is off, or there is no demonstration. Demonstration
/// columns are observations; the state dimensions they copy
/// ([`copied_dims`]) get the demonstrations' range plus the margin
/// (clipped to the model's box) and cells `step_cells ×` the median
/// non-zero |step| wide (wrapped for [`angle_dims`]); the other state
/// dimensions keep the model's box and `cells` cells.
pub fn fitted_grid(
    model: &dyn Model,
    params: &GridParams,
    demos: &[&dyn Demonstration],
) -> Result<Option<FittedGrid>> {
    params.validate()?;
    let Some(fit) = params.fit else {
        return Ok(None);
    };
    if !params.resolution.is_empty() || params.bounds.is_some() || demos.is_empty() {
        return Ok(None);
    }
    let boxb = model.state_bounds();
    let d = boxb.len();
    let copied = copied_dims(model);
    let angles = angle_dims(model);
    let mut bounds = boxb.clone();
    let mut res = vec![params.cells.max(1); d];
    for j in 0..d {
        let Some(k) = copied[j] else { continue };
        let (blo, bhi) = boxb[j];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut steps = Vec::new();
        for demo in demos {
            if demo.dim() <= k {
                return Err(RewardError::Invalid(format!(
                    "the demonstrations have {} columns; the model observes at least {}",
                    demo.dim(),
                    k + 1
                )));
            }
            for t in 0..demo.len() {
                let v = demo.state(t)[k];
                if !v.is_finite() {
                    return Err(RewardError::Invalid(format!(
                        "{}: a non-finite value at step {t}",
                        demo.source()
                    )));
                }
                lo = lo.min(v);
                hi = hi.max(v);
                if t > 0 {
                    let mut dv = v - demo.state(t - 1)[k];
                    if angles[j] {
                        dv = wrap_angle(dv);
                    }
                    steps.push(dv.abs());
                }
            }
        }
        let span = hi - lo;
        let (mut lo, mut hi) = (lo - fit.margin * span, hi + fit.margin * span);
        let pad = 0.05 * (bhi - blo);
        if hi - lo < 1e-9 * (bhi - blo) {
            lo -= pad;
            hi += pad;
        }
        lo = lo.max(blo);
        hi = hi.min(bhi);
        if !(hi > lo) {
            (lo, hi) = (blo, bhi);
        }
        bounds[j] = (lo, hi);
        res[j] = match median_nonzero(steps) {
            // Round-off in the steps must not add a cell.
            Some(m) => ((hi - lo) / (fit.step_cells * m) * (1.0 - 1e-9))
                .ceil()
                .min(1e6) as usize,
            None => 1,
        }
        .max(fit.min_cells);
    }
    let cap = fit.max_cells.min(params.max_cells);
    loop {
        let total = res.iter().map(|&n| n as f64).product::<f64>();
        if total <= cap as f64 {
            break;
        }
        let free: Vec<usize> = (0..d).filter(|&j| res[j] > fit.min_cells).collect();
        if free.is_empty() {
            return Err(RewardError::param(
                "grid.fit.max_cells",
                format!("{cap} cells cannot hold {} per dimension", fit.min_cells),
            ));
        }
        let c = (cap as f64 / total).powf(1.0 / free.len() as f64);
        for j in free {
            let n = ((res[j] as f64 * c).floor() as usize).max(fit.min_cells);
            res[j] = if n < res[j] { n } else { res[j] - 1 };
        }
    }
    Ok(Some((bounds, res)))
}

fn wrap_angle(x: f64) -> f64 {
    use std::f64::consts::PI;
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y.is_finite() { y } else { x }
}

/// Build a tabular MDP from `model` on the grid of `params` (see the module
/// docs), without demonstrations: `resolution`/`cells` over `bounds` or the
/// model's box.
pub fn discretize(model: &dyn Model, params: &GridParams) -> Result<Discretized> {
    discretize_for(model, params, &[])
}

/// [`discretize`] on the grid fitted to `demos` ([`fitted_grid`]) when
/// `params` ask for one.
pub fn discretize_for(
    model: &dyn Model,
    params: &GridParams,
    demos: &[&dyn Demonstration],
) -> Result<Discretized> {
    use rand::RngExt;
    params.validate()?;
    let d = model.state_dim();
    let na = model.n_actions();
    if d == 0 || na == 0 {
        return Err(RewardError::Invalid(
            "the model has no state dimension or no action".into(),
        ));
    }
    let (bounds, resolution) = match fitted_grid(model, params, demos)? {
        Some(g) => g,
        None => (
            params
                .bounds
                .clone()
                .unwrap_or_else(|| model.state_bounds()),
            params.resolution_for(d)?,
        ),
    };
    if bounds.len() != d {
        return Err(RewardError::Invalid(format!(
            "{} state bounds (grid.bounds or the model's) for {d} state dimensions",
            bounds.len()
        )));
    }
    let grid = Grid::new(bounds, resolution)?;
    let n = grid.n_cells();
    let mut transitions = Vec::with_capacity(n * na);
    let mut terminal = Vec::with_capacity(n);
    let mut observations = Vec::new();
    let mut obs = Vec::new();
    let mut out = Vec::new();
    let mut obs_dim = None;
    let mut acc: Vec<Vec<(usize, f64)>> = vec![Vec::new(); na];
    let mut points: Vec<Vec<f64>> = Vec::with_capacity(params.samples_per_cell);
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
        let (lo, w) = grid.corner(cell);
        let mut rng = seed::rng(seed::derive(params.seed, cell as u64));
        let m = params.samples_per_cell;
        points.clear();
        points.push(centre.clone());
        for _ in 1..m {
            points.push((0..d).map(|j| lo[j] + w[j] * rng.random::<f64>()).collect());
        }
        let term: Vec<bool> = points.iter().map(|p| model.is_terminal(p)).collect();
        let share = term.iter().filter(|&&t| t).count() as f64 / m as f64;
        let is_term = match params.terminal_share {
            Some(t) => share > t,
            None => term[0],
        };
        terminal.push(is_term);
        if is_term {
            for _ in 0..na {
                transitions.push(vec![(cell, 1.0)]);
            }
            continue;
        }
        acc.iter_mut().for_each(|a| a.clear());
        for (point, &point_terminal) in points.iter().zip(&term) {
            let point = point.as_slice();
            if point_terminal {
                let c = grid.cell_of(point);
                for a in acc.iter_mut() {
                    add(a, c, 1.0 / m as f64);
                }
                continue;
            }
            for (a, row) in acc.iter_mut().enumerate() {
                model.outcomes(point, a, &mut out);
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
