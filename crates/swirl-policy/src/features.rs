//! Value representations: sparse state features of the augmented state
//! `(s, v)`, shared by every action.
//!
//! A representation maps an observation, the environment's discrete state
//! index (tabular domains) and the stage `j = |v|` to a sparse feature
//! vector `φ(s, v)`; the learner keeps one weight per (feature, action), so
//! `Q(s, v, a) = Σᵢ φᵢ(s, v)·w[i, a]`. Tabular values are the special case
//! of one-hot features.
use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::error::{PolicyError, Result};
use crate::params::{RbfParams, StageEncoding};

/// A sparse feature vector: parallel arrays of feature indices and values.
/// Reused across steps so the learning loop does not allocate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseFeatures {
    /// Indices of the non-zero features.
    pub idx: Vec<u32>,
    /// Their values.
    pub val: Vec<f64>,
}

impl SparseFeatures {
    /// Empty, with room for `n` non-zeros.
    pub fn with_capacity(n: usize) -> Self {
        SparseFeatures {
            idx: Vec::with_capacity(n),
            val: Vec::with_capacity(n),
        }
    }
    /// Remove every entry (keeps the capacity).
    #[inline]
    pub fn clear(&mut self) {
        self.idx.clear();
        self.val.clear();
    }
    /// Append one non-zero.
    #[inline]
    pub fn push(&mut self, i: u32, v: f64) {
        self.idx.push(i);
        self.val.push(v);
    }
    /// Number of non-zeros.
    #[inline]
    pub fn len(&self) -> usize {
        self.idx.len()
    }
    /// Whether there are no non-zeros.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }
    /// L1 norm.
    #[inline]
    pub fn l1(&self) -> f64 {
        self.val.iter().map(|v| v.abs()).sum()
    }
    /// Dense copy of length `n`.
    pub fn to_dense(&self, n: usize) -> Vec<f64> {
        let mut d = vec![0.0; n];
        for (&i, &v) in self.idx.iter().zip(&self.val) {
            d[i as usize] += v;
        }
        d
    }
}

/// A value representation: features of the augmented state `(s, v)`.
pub trait ValueRep: Send + Sync {
    /// Whether [`ValueRep::features`] needs the environment's discrete state.
    const NEEDS_DISCRETE: bool;
    /// Number of state features (the learner keeps `n_features × n_actions` weights).
    fn n_features(&self) -> usize;
    /// Write `φ(obs, stage)` into `out` (cleared first). `discrete` is
    /// `Env::discrete_state()` for representations that need it.
    fn features(
        &self,
        obs: &[f64],
        discrete: Option<usize>,
        stage: usize,
        out: &mut SparseFeatures,
    ) -> Result<()>;
}

/// A table over (discrete state, stage): feature `stage·n_states + s` is 1.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TabularRep {
    /// Number of discrete states of the environment.
    pub n_states: usize,
    /// Number of stages (`k + 1` for `k` segments; 1 without segments).
    pub n_stages: usize,
}

impl TabularRep {
    /// A table for `n_states` states and `n_stages` stages.
    pub fn new(n_states: usize, n_stages: usize) -> Result<Self> {
        if n_states == 0 || n_stages == 0 {
            return Err(PolicyError::Invalid(
                "a tabular representation needs at least one state and one stage".into(),
            ));
        }
        if n_states
            .checked_mul(n_stages)
            .is_none_or(|n| n > u32::MAX as usize)
        {
            return Err(PolicyError::Invalid(format!(
                "{n_states} states × {n_stages} stages is too large for a table"
            )));
        }
        Ok(TabularRep { n_states, n_stages })
    }
}

impl ValueRep for TabularRep {
    const NEEDS_DISCRETE: bool = true;
    fn n_features(&self) -> usize {
        self.n_states * self.n_stages
    }
    #[inline]
    fn features(
        &self,
        _obs: &[f64],
        discrete: Option<usize>,
        stage: usize,
        out: &mut SparseFeatures,
    ) -> Result<()> {
        out.clear();
        let s = discrete.ok_or_else(|| {
            PolicyError::Invalid(
                "the tabular representation needs an environment with discrete states".into(),
            )
        })?;
        if s >= self.n_states || stage >= self.n_stages {
            return Err(PolicyError::Invalid(format!(
                "discrete state {s} (stage {stage}) is outside the table of {} states × {} stages",
                self.n_states, self.n_stages
            )));
        }
        out.push((stage * self.n_states + s) as u32, 1.0);
        Ok(())
    }
}

/// Largest observation dimension indexed by the grid; above it the
/// features are computed by a scan over every centre.
const MAX_GRID_DIM: usize = 8;
/// Largest number of grid cells.
const MAX_GRID_CELLS: usize = 1 << 22;

/// Centres of one stage, bucketed by grid cell.
#[derive(Clone, Debug, PartialEq)]
struct StageIndex {
    /// Per centre: squared scaled distance of its stage coordinates to this
    /// stage's indicator vector (0 under `Blocks`).
    vpart: Vec<f64>,
    /// CSR offsets into `entries`, one per cell plus one.
    cell_start: Vec<u32>,
    /// Centre ids, grouped by cell (only centres whose `vpart ≤ cutoff²`).
    entries: Vec<u32>,
    /// Scaled state coordinates of `entries`, row-major.
    coords: Vec<f64>,
    /// `vpart` of `entries`.
    evpart: Vec<f64>,
}

/// Gaussian RBF features over the joint `(s, v)`.
///
/// Centre `i` has state coordinates `μᵢ` uniform in the observation bounds
/// and, under [`StageEncoding::Concatenate`], `k` stage coordinates uniform
/// in `[0, 1]`. Its feature is `exp(−½‖(z − μᵢ)/σ‖²)` with `z = (s, v)` and
/// `σ_d = range_d / width_divisor` (the stage width on the stage
/// dimensions), divided by the sum of all features when `normalize`.
///
/// Locality: a centre contributes only within `cutoff` widths. The centres
/// of every stage are bucketed in a uniform grid over the scaled state with
/// cells `cutoff` wide, so a query visits the `3^D` cells around it; the
/// stage coordinates of a query are exact indicator values, so their part
/// of the distance is precomputed per (centre, stage) and centres farther
/// than the cutoff in `v` alone are left out of that stage's grid. When no
/// centre lies within the cutoff, the nearest centre (scan) gets feature 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RbfRecord", into = "RbfRecord")]
pub struct RbfRep {
    params: RbfParams,
    bounds: Vec<(f64, f64)>,
    k: usize,
    /// Raw centre coordinates, `n_centres × (D + kv)`.
    centres: Vec<f64>,
    // Derived.
    d: usize,
    kv: usize,
    lo: Vec<f64>,
    inv_w: Vec<f64>,
    /// Scaled state coordinates of every centre, `n_centres × D`.
    scaled: Vec<f64>,
    cells: Vec<usize>,
    use_grid: bool,
    stages: Vec<StageIndex>,
    cutoff2: f64,
}

/// Serialized shape of an [`RbfRep`]: enough to rebuild it exactly.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfRecord {
    /// Parameters.
    pub params: RbfParams,
    /// Observation bounds the centres were drawn in.
    pub bounds: Vec<(f64, f64)>,
    /// Number of segments `k`.
    pub segments: usize,
    /// Centre coordinates (state, then stage coordinates under `Concatenate`).
    pub centres: Vec<Vec<f64>>,
}

impl TryFrom<RbfRecord> for RbfRep {
    type Error = PolicyError;
    fn try_from(r: RbfRecord) -> Result<Self> {
        let flat: Vec<f64> = r.centres.into_iter().flatten().collect();
        RbfRep::from_centres(r.params, r.bounds, r.segments, flat)
    }
}

impl From<RbfRep> for RbfRecord {
    fn from(r: RbfRep) -> Self {
        let w = r.d + r.kv;
        RbfRecord {
            centres: r.centres.chunks_exact(w).map(|c| c.to_vec()).collect(),
            params: r.params,
            bounds: r.bounds,
            segments: r.k,
        }
    }
}

impl RbfRep {
    /// Draw `params.n_centres` centres uniformly in `bounds` (and `[0,1]ᵏ`
    /// on the stage dimensions under `Concatenate`) for a task with `k`
    /// segments.
    pub fn new(
        params: RbfParams,
        bounds: Vec<(f64, f64)>,
        k: usize,
        rng: &mut impl rand::Rng,
    ) -> Result<Self> {
        params.validate()?;
        check_bounds(&bounds)?;
        let kv = if params.encoding == StageEncoding::Concatenate {
            k
        } else {
            0
        };
        let mut centres = Vec::with_capacity(params.n_centres * (bounds.len() + kv));
        for _ in 0..params.n_centres {
            for &(lo, hi) in &bounds {
                let u: f64 = rng.random();
                centres.push(lo + u * (hi - lo));
            }
            for _ in 0..kv {
                centres.push(rng.random::<f64>());
            }
        }
        RbfRep::from_centres(params, bounds, k, centres)
    }

    /// Build from given centres (row-major, `D + kv` coordinates each).
    pub fn from_centres(
        params: RbfParams,
        bounds: Vec<(f64, f64)>,
        k: usize,
        centres: Vec<f64>,
    ) -> Result<Self> {
        params.validate()?;
        check_bounds(&bounds)?;
        let d = bounds.len();
        let kv = if params.encoding == StageEncoding::Concatenate {
            k
        } else {
            0
        };
        let w = d + kv;
        let m = params.n_centres;
        if centres.len() != m * w {
            return Err(PolicyError::Invalid(format!(
                "{} centre coordinates given, expected {m} centres × {w}",
                centres.len()
            )));
        }
        if centres.iter().any(|c| !c.is_finite()) {
            return Err(PolicyError::Invalid(
                "a centre coordinate is not finite".into(),
            ));
        }
        if params.encoding == StageEncoding::Blocks
            && m.checked_mul(k + 1).is_none_or(|n| n > u32::MAX as usize)
        {
            return Err(PolicyError::Invalid("too many RBF features".into()));
        }
        let lo: Vec<f64> = bounds.iter().map(|b| b.0).collect();
        let sw = params.stage_width.unwrap_or(1.0 / params.width_divisor);
        let mut inv_w: Vec<f64> = bounds
            .iter()
            .map(|&(l, h)| {
                if h > l {
                    params.width_divisor / (h - l)
                } else {
                    0.0
                }
            })
            .collect();
        inv_w.extend(std::iter::repeat_n(1.0 / sw, kv));
        let mut scaled = Vec::with_capacity(m * d);
        for i in 0..m {
            for j in 0..d {
                scaled.push((centres[i * w + j] - lo[j]) * inv_w[j]);
            }
        }
        let cutoff = params.cutoff;
        let cells: Vec<usize> = (0..d)
            .map(|j| {
                let range = (bounds[j].1 - bounds[j].0) * inv_w[j];
                ((range / cutoff).ceil() as usize).max(1)
            })
            .collect();
        let n_cells = cells
            .iter()
            .try_fold(1usize, |acc, &c| acc.checked_mul(c))
            .unwrap_or(usize::MAX);
        let use_grid = (1..=MAX_GRID_DIM).contains(&d) && n_cells <= MAX_GRID_CELLS;
        let n_stage_idx = if kv > 0 { k + 1 } else { 1 };
        let cutoff2 = cutoff * cutoff;
        let mut stages = Vec::with_capacity(n_stage_idx);
        for j in 0..n_stage_idx {
            let vpart: Vec<f64> = (0..m)
                .map(|i| {
                    (0..kv)
                        .map(|l| {
                            let v = if l < j { 1.0 } else { 0.0 };
                            let z = (v - centres[i * w + d + l]) * inv_w[d + l];
                            z * z
                        })
                        .sum()
                })
                .collect();
            let cell_of = |i: usize| -> usize {
                let mut c = 0usize;
                for a in 0..d {
                    let ca =
                        ((scaled[i * d + a] / cutoff).floor().max(0.0) as usize).min(cells[a] - 1);
                    c = c * cells[a] + ca;
                }
                c
            };
            let mut ids: Vec<u32> = (0..m as u32)
                .filter(|&i| vpart[i as usize] <= cutoff2)
                .collect();
            let (cell_start, entries) = if use_grid {
                ids.sort_by_key(|&i| (cell_of(i as usize), i));
                let mut start = vec![0u32; n_cells + 1];
                for &i in &ids {
                    start[cell_of(i as usize) + 1] += 1;
                }
                for c in 0..n_cells {
                    start[c + 1] += start[c];
                }
                (start, ids)
            } else {
                (vec![0, ids.len() as u32], ids)
            };
            let mut coords = Vec::with_capacity(entries.len() * d);
            for &i in &entries {
                coords.extend_from_slice(&scaled[i as usize * d..(i as usize + 1) * d]);
            }
            let evpart = entries.iter().map(|&i| vpart[i as usize]).collect();
            stages.push(StageIndex {
                vpart,
                cell_start,
                entries,
                coords,
                evpart,
            });
        }
        Ok(RbfRep {
            params,
            bounds,
            k,
            centres,
            d,
            kv,
            lo,
            inv_w,
            scaled,
            cells,
            use_grid,
            stages,
            cutoff2,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RbfParams {
        &self.params
    }
    /// Number of segments `k` the representation was built for.
    pub fn segments(&self) -> usize {
        self.k
    }
    /// Observation dimension.
    pub fn obs_dim(&self) -> usize {
        self.d
    }
    /// Raw centre coordinates, row-major (`D` state coordinates, then the
    /// stage coordinates under `Concatenate`).
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }
    /// Whether queries use the grid index (false: a scan over all centres).
    pub fn uses_grid(&self) -> bool {
        self.use_grid
    }

    /// The untruncated features (every centre, no cutoff), for checking
    /// the truncation error. Allocates; not for the learning loop.
    pub fn features_exact(&self, obs: &[f64], stage: usize) -> Vec<f64> {
        let m = self.params.n_centres;
        let si = self.stage_slot(stage);
        let mut u = [0.0f64; 64];
        let mut uv = vec![0.0; self.d];
        let uq: &mut [f64] = if self.d <= 64 {
            &mut u[..self.d]
        } else {
            &mut uv
        };
        for a in 0..self.d {
            uq[a] = (obs[a] - self.lo[a]) * self.inv_w[a];
        }
        let mut f: Vec<f64> = (0..m)
            .map(|i| {
                let mut d2 = self.stages[si].vpart[i];
                for a in 0..self.d {
                    let z = uq[a] - self.scaled[i * self.d + a];
                    d2 += z * z;
                }
                (-0.5 * d2).exp()
            })
            .collect();
        if self.params.normalize {
            let s: f64 = f.iter().sum();
            if s > 0.0 {
                f.iter_mut().for_each(|x| *x /= s);
            }
        }
        let mut out = vec![0.0; self.n_features()];
        let off = self.block_offset(stage);
        out[off..off + m].copy_from_slice(&f);
        out
    }

    #[inline]
    fn stage_slot(&self, stage: usize) -> usize {
        if self.kv > 0 { stage.min(self.k) } else { 0 }
    }
    #[inline]
    fn block_offset(&self, stage: usize) -> usize {
        if self.params.encoding == StageEncoding::Blocks {
            stage.min(self.k) * self.params.n_centres
        } else {
            0
        }
    }
}

fn check_bounds(bounds: &[(f64, f64)]) -> Result<()> {
    if bounds.is_empty() {
        return Err(PolicyError::Invalid(
            "RBF features need at least one observation dimension".into(),
        ));
    }
    for (i, &(lo, hi)) in bounds.iter().enumerate() {
        if !lo.is_finite() || !hi.is_finite() || hi < lo {
            return Err(PolicyError::Invalid(format!(
                "RBF features need finite observation bounds; dimension {i} has [{lo}, {hi}]"
            )));
        }
    }
    Ok(())
}

impl ValueRep for RbfRep {
    const NEEDS_DISCRETE: bool = false;
    fn n_features(&self) -> usize {
        match self.params.encoding {
            StageEncoding::Concatenate | StageEncoding::Shared => self.params.n_centres,
            StageEncoding::Blocks => self.params.n_centres * (self.k + 1),
        }
    }

    fn features(
        &self,
        obs: &[f64],
        _discrete: Option<usize>,
        stage: usize,
        out: &mut SparseFeatures,
    ) -> Result<()> {
        out.clear();
        let d = self.d;
        if obs.len() != d {
            return Err(PolicyError::Invalid(format!(
                "observation has {} components, the RBF features expect {d}",
                obs.len()
            )));
        }
        let st = &self.stages[self.stage_slot(stage)];
        let off = self.block_offset(stage) as u32;
        let mut uq = [0.0f64; MAX_GRID_DIM];
        let cut2 = self.cutoff2;
        if self.use_grid {
            let cutoff = self.params.cutoff;
            let mut lo_c = [0usize; MAX_GRID_DIM];
            let mut hi_c = [0usize; MAX_GRID_DIM];
            for a in 0..d {
                let u = (obs[a] - self.lo[a]) * self.inv_w[a];
                if !u.is_finite() {
                    return Err(PolicyError::Numeric(format!(
                        "observation component {a} is not finite ({})",
                        obs[a]
                    )));
                }
                uq[a] = u;
                let c = ((u / cutoff).floor().max(0.0) as usize).min(self.cells[a] - 1);
                lo_c[a] = c.saturating_sub(1);
                hi_c[a] = (c + 1).min(self.cells[a] - 1);
            }
            // Odometer over the first d-1 dimensions; the last one is a
            // contiguous run of cells.
            let mut cur = lo_c;
            let last = d - 1;
            loop {
                let mut base = 0usize;
                for a in 0..last {
                    base = base * self.cells[a] + cur[a];
                }
                base *= self.cells[last];
                let s = st.cell_start[base + lo_c[last]] as usize;
                let e = st.cell_start[base + hi_c[last] + 1] as usize;
                for p in s..e {
                    let c = &st.coords[p * d..p * d + d];
                    let mut d2 = st.evpart[p];
                    for a in 0..d {
                        let z = uq[a] - c[a];
                        d2 += z * z;
                    }
                    if d2 <= cut2 {
                        out.push(off + st.entries[p], (-0.5 * d2).exp());
                    }
                }
                // Advance the odometer over the outer dimensions.
                let mut a = last;
                let mut done = true;
                while a > 0 {
                    a -= 1;
                    if cur[a] < hi_c[a] {
                        cur[a] += 1;
                        done = false;
                        break;
                    }
                    cur[a] = lo_c[a];
                }
                if done {
                    break;
                }
            }
        } else {
            let mut ub = Vec::new();
            let u: &mut [f64] = if d <= MAX_GRID_DIM {
                &mut uq[..d]
            } else {
                ub.resize(d, 0.0);
                &mut ub
            };
            for a in 0..d {
                u[a] = (obs[a] - self.lo[a]) * self.inv_w[a];
            }
            for (p, &id) in st.entries.iter().enumerate() {
                let c = &st.coords[p * d..p * d + d];
                let mut d2 = st.evpart[p];
                for a in 0..d {
                    let z = u[a] - c[a];
                    d2 += z * z;
                }
                if d2 <= cut2 {
                    out.push(off + id, (-0.5 * d2).exp());
                }
            }
            if out.is_empty() {
                self.nearest(u, st, off, out);
                return Ok(());
            }
        }
        if out.is_empty() {
            self.nearest(&uq[..d], st, off, out);
            return Ok(());
        }
        if self.params.normalize {
            let s: f64 = out.val.iter().sum();
            let inv = 1.0 / s;
            out.val.iter_mut().for_each(|v| *v *= inv);
        }
        Ok(())
    }
}

impl RbfRep {
    /// Fallback when no centre lies within the cutoff: the nearest centre
    /// in the joint metric gets feature 1 (ties: lowest id).
    #[cold]
    fn nearest(&self, u: &[f64], st: &StageIndex, off: u32, out: &mut SparseFeatures) {
        let d = self.d;
        let mut best = (f64::INFINITY, 0u32);
        for i in 0..self.params.n_centres {
            let mut d2 = st.vpart[i];
            for a in 0..d {
                let z = u[a] - self.scaled[i * d + a];
                d2 += z * z;
            }
            if d2 < best.0 {
                best = (d2, i as u32);
            }
        }
        let v = if self.params.normalize {
            1.0
        } else {
            (-0.5 * best.0).exp()
        };
        out.push(off + best.1, v);
    }
}
