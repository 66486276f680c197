//! Maximum-entropy inverse reinforcement learning on a finite MDP.
//!
//! The reward is linear in known features, `r(s, a) = θᵀ f(s, a)`, where
//! `f` is either a per-state feature matrix (the usual case) or a
//! per-state-action one. A trajectory of horizon `T` is
//! `s₀, a₀, s₁, a₁, …, s_{T−1}, a_{T−1}` (every one of its `T` states takes
//! an action, as in the `imitation` library's tabular MCE-IRL), and its
//! return is `Σ_t r(s_t, a_t)`.
//!
//! # Algorithm
//! This is the causal form of Ziebart's maximum-entropy IRL, which equals
//! the 2008 algorithm exactly when the dynamics are deterministic
//! (the trajectory distribution is then `exp(return) / Z(s₀)`; with
//! stochastic dynamics the causal form is the one whose soft value is
//! bounded by the hard value plus `T·ln|A|`).
//!
//! - **Backward pass** ([`soft_backward`]), indexed by the number of steps
//!   to go `k = 1..=T`: `Q_k(s,a) = r(s,a) + Σ_{s'} P(s'|s,a) V_{k−1}(s')`
//!   with `V₀ = 0`, and `V_k(s) = ln Σ_a exp Q_k(s,a)`, a log-sum-exp that
//!   subtracts the maximum first (never a hard max). The stochastic policy
//!   is `π_k(a|s) = exp(Q_k(s,a) − V_k(s))`, obtained from the same
//!   exponentials, so it sums to 1 by construction.
//! - **Forward pass** ([`occupancy`]): a demonstration of length `L` is at
//!   `L − t` steps to go at time `t`, so it follows `π_{L−t}`. Demonstrations
//!   of different lengths are handled in a single sweep over steps to go:
//!   the start mass of a length-`L` demonstration is injected when the sweep
//!   reaches `k = L`, then propagated `D_{k−1}(s') += D_k(s) π_k(a|s) P(s'|s,a)`.
//!   Visitation is summed over time (never normalised per step), so the
//!   state occupancy of one demonstration sums to its length.
//! - **Objective**: the dual of the maximum causal entropy problem,
//!   `L(θ) = θᵀ f̄ − Σ_i w_i Σ_s p_i(s) V_{L_i}(s) − (λ T̄/2)‖θ‖²`, with `f̄`
//!   the mean empirical feature counts, `p_i` the start distribution of
//!   demonstration `i` (weight `w_i = 1/N`) and `T̄` the mean demonstration
//!   length (so λ is in per-step feature units, whatever the horizon). It is
//!   concave; its gradient is `f̄ − E_θ[f] − λT̄θ`, empirical minus expected
//!   feature counts (minus the penalty).
//! - **Optimizer** ([`Optimizer`]): L-BFGS (default, memory 10) with an
//!   Armijo backtracking line search on `L`, or plain gradient ascent with a
//!   fixed step (what most public implementations do; kept for comparison
//!   and benchmarks).
//! - **Stopping rule**: stop when the per-step feature mismatch
//!   `‖(f̄ − E_θ[f])/T̄ − λθ‖_∞ ≤ tolerance` (`T̄` the mean demonstration
//!   length), or after `max_iters` iterations (then `converged = false`).
//!
//! # Layout and speed
//! [`Dynamics`] keeps the transitions in compressed sparse rows and their
//! transpose and, for grid-like models (at most 9 actions, each state's
//! actions sharing their successors), as one dense `|A| × m_s` block per state
//! ([`Dynamics::uses_blocks`]). For 1–9 actions both passes are compiled for
//! the action count and run through `pulp`'s safe run-time dispatch on the
//! widest instruction set available; every variant does the same
//! floating-point operations in the same order, so the results are
//! bit-identical on every machine.
use std::collections::VecDeque;

use serde::{Deserialize, Serialize};
use swirl_core::TabularMdp;
use swirl_core::stats::{exp_nonpositive, ln_at_least_one};

use crate::error::{Result, RewardError};

/// The transitions of a [`TabularMdp`] in compressed sparse rows, the form
/// both passes iterate over.
#[derive(Clone, Debug)]
pub struct Dynamics {
    n_states: usize,
    n_actions: usize,
    row_ptr: Vec<usize>,
    next: Vec<u32>,
    prob: Vec<f64>,
    // The transpose: for each successor state, the (state·|A| + action) rows
    // leading to it, so the forward pass gathers instead of scattering.
    in_ptr: Vec<usize>,
    in_sa: Vec<u32>,
    in_prob: Vec<f64>,
    // The same transitions as one small dense block per state, when that
    // costs little padding and |A| has a compiled kernel (see `Blocks`).
    blocks: Option<Blocks>,
}

/// Largest action count with a specialised per-state block kernel.
const MAX_BLOCK_ACTIONS: usize = 9;
/// The block form is used when its entries (successors × actions, zeros
/// included) number at most this many times the non-zero transitions.
const MAX_BLOCK_FILL: usize = 2;

/// Calls `$f::<NA>(args)` for the model's action count (1..=9).
macro_rules! with_actions {
    ($na:expr, $f:ident($($arg:expr),*)) => {
        match $na {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            _ => unreachable!("blocks are built for at most {MAX_BLOCK_ACTIONS} actions"),
        }
    };
}

/// The transitions of each state as a dense `|A| × m_s` block over `m_s`
/// successors, the union of its actions' successors.
///
/// Grid-like models (every action of a state reaching the same few
/// neighbours with different probabilities) then cost one gathered value
/// per successor and one `|A|`-wide multiply-add in the backward pass, and
/// one `|A|`-wide multiply-add per predecessor state in the forward pass,
/// instead of one scalar gather per stored transition.
#[derive(Clone, Debug)]
struct Blocks {
    // Successors of state s: succ[ptr[s]..ptr[s+1]], in the order they first
    // appear in the rows of actions 0, 1, …, so each row's sum keeps its CSR
    // order whenever the rows list shared successors in the same order.
    ptr: Vec<usize>,
    succ: Vec<u32>,
    // cols[j·|A| + a] = P(succ[j] | s, a) (zero when the row lacks it).
    cols: Vec<f64>,
    // Transpose by successor s': predecessor states u (ascending) with the
    // |A| probabilities P(s' | u, ·) in in_cols[e·|A|..(e+1)·|A|].
    in_ptr: Vec<usize>,
    in_src: Vec<u32>,
    in_cols: Vec<f64>,
}

impl Blocks {
    fn new(ns: usize, na: usize, row_ptr: &[usize], next: &[u32], prob: &[f64]) -> Option<Self> {
        if na == 0 || na > MAX_BLOCK_ACTIONS {
            return None;
        }
        let mut ptr = Vec::with_capacity(ns + 1);
        let mut succ: Vec<u32> = Vec::new();
        ptr.push(0);
        for s in 0..ns {
            let start = succ.len();
            for i in row_ptr[s * na]..row_ptr[(s + 1) * na] {
                if !succ[start..].contains(&next[i]) {
                    succ.push(next[i]);
                }
            }
            ptr.push(succ.len());
        }
        if succ.len() * na > MAX_BLOCK_FILL * next.len() {
            return None;
        }
        let mut cols = vec![0.0; succ.len() * na];
        for s in 0..ns {
            let set = &succ[ptr[s]..ptr[s + 1]];
            for a in 0..na {
                let sa = s * na + a;
                for i in row_ptr[sa]..row_ptr[sa + 1] {
                    let j = ptr[s] + set.iter().position(|&n| n == next[i])?;
                    // A row has each successor once (TabularMdp rows may
                    // repeat one: add them, as the CSR sums do).
                    cols[j * na + a] += prob[i];
                }
            }
        }
        let mut in_ptr = vec![0usize; ns + 1];
        for &n in &succ {
            in_ptr[n as usize + 1] += 1;
        }
        for i in 0..ns {
            in_ptr[i + 1] += in_ptr[i];
        }
        let mut fill = in_ptr.clone();
        let mut in_src = vec![0u32; succ.len()];
        let mut in_cols = vec![0.0; succ.len() * na];
        for s in 0..ns {
            for j in ptr[s]..ptr[s + 1] {
                let n = succ[j] as usize;
                let e = fill[n];
                in_src[e] = s as u32;
                in_cols[e * na..(e + 1) * na].copy_from_slice(&cols[j * na..(j + 1) * na]);
                fill[n] += 1;
            }
        }
        Some(Blocks {
            ptr,
            succ,
            cols,
            in_ptr,
            in_src,
            in_cols,
        })
    }
}

/// The arguments of [`backward_fixed`], run by [`pulp::Arch::dispatch`] so
/// the loops are compiled for (and vectorized with) the widest instruction
/// set the CPU has. Every variant performs the same floating-point operations
/// in the same order (no fused multiply-add, no reassociation), so results
/// are bit-identical on every machine.
struct Backward<'a> {
    dynamics: &'a Dynamics,
    reward_sa: &'a [f64],
    horizon: usize,
    values: &'a mut [f64],
    policy: &'a mut [f64],
    zs: &'a mut [f64],
}

impl pulp::WithSimd for Backward<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Backward {
            dynamics,
            reward_sa,
            horizon,
            values,
            policy,
            zs,
        } = self;
        with_actions!(
            dynamics.n_actions,
            backward_fixed(dynamics, reward_sa, horizon, values, policy, zs)
        )
    }
}

/// [`backward_steps`] for a model with `NA` actions: the same operations in
/// the same order, with each state's `NA` action values held in registers.
#[inline(always)]
fn backward_fixed<const NA: usize>(
    dynamics: &Dynamics,
    reward_sa: &[f64],
    horizon: usize,
    values: &mut [f64],
    policy: &mut [f64],
    zs: &mut [f64],
) {
    let ns = dynamics.n_states;
    for k in 1..=horizon {
        let (done, rest) = values.split_at_mut((k - 1) * ns);
        let cur = &mut rest[..ns];
        let pol = &mut policy[(k - 1) * ns * NA..k * ns * NA];
        if k == 1 {
            soft_step::<NA, _>(&Immediate, reward_sa, cur, pol, zs);
            continue;
        }
        // Q_k(s, a) = r(s, a) + E[V_{k-1}(s')].
        let prev = &done[(k - 2) * ns..];
        match &dynamics.blocks {
            Some(b) => soft_step::<NA, _>(&FromBlocks { b, prev }, reward_sa, cur, pol, zs),
            None => soft_step::<NA, _>(&FromRows { d: dynamics, prev }, reward_sa, cur, pol, zs),
        }
    }
}

/// How one backward step gets `Q(s, ·)` from `r(s, ·)`.
trait ActionValues<const NA: usize> {
    /// Write `Q(s, a)` for every action `a` into `q`.
    fn fill(&self, s: usize, r: &[f64; NA], q: &mut [f64; NA]);
}

/// `Q = r` (one step to go).
struct Immediate;

impl<const NA: usize> ActionValues<NA> for Immediate {
    #[inline(always)]
    fn fill(&self, _s: usize, r: &[f64; NA], q: &mut [f64; NA]) {
        *q = *r;
    }
}

/// `Q = r + Σ_j P(succ_j | s, ·) V(succ_j)`, one `NA`-wide multiply-add per
/// successor of the state's block.
struct FromBlocks<'a> {
    b: &'a Blocks,
    prev: &'a [f64],
}

impl<const NA: usize> ActionValues<NA> for FromBlocks<'_> {
    #[inline(always)]
    fn fill(&self, s: usize, r: &[f64; NA], q: &mut [f64; NA]) {
        let b = self.b;
        let (lo, hi) = (b.ptr[s], b.ptr[s + 1]);
        let mut acc = [0.0f64; NA];
        for (&n, c) in b.succ[lo..hi]
            .iter()
            .zip(b.cols[lo * NA..hi * NA].chunks_exact(NA))
        {
            let v = self.prev[n as usize];
            for a in 0..NA {
                acc[a] += c[a] * v;
            }
        }
        for a in 0..NA {
            q[a] = r[a] + acc[a];
        }
    }
}

/// `Q = r + Σ_{s'} P(s' | s, a) V(s')` over the sparse rows.
struct FromRows<'a> {
    d: &'a Dynamics,
    prev: &'a [f64],
}

impl<const NA: usize> ActionValues<NA> for FromRows<'_> {
    #[inline(always)]
    fn fill(&self, s: usize, r: &[f64; NA], q: &mut [f64; NA]) {
        let (next, prob, rows) = (&self.d.next[..], &self.d.prob[..], &self.d.row_ptr);
        for a in 0..NA {
            let (lo, hi) = (rows[s * NA + a], rows[s * NA + a + 1]);
            let mut ev = 0.0;
            for (&n, &p) in next[lo..hi].iter().zip(&prob[lo..hi]) {
                ev += p * self.prev[n as usize];
            }
            q[a] = r[a] + ev;
        }
    }
}

/// One backward step for `NA` actions: `q` gives the action values of each
/// state, then the guarded log-sum-exp gives
/// `V(s) = max Q + ln Σ_a exp(Q − max Q)` into `cur` and the policy into
/// `pol`; `zs` is scratch. The work is split into flat passes (each state
/// independent of the others) so the exponentials, logarithms and divisions
/// of many states overlap.
#[inline(always)]
fn soft_step<const NA: usize, Q: ActionValues<NA>>(
    q_of: &Q,
    reward_sa: &[f64],
    cur: &mut [f64],
    pol: &mut [f64],
    zs: &mut [f64],
) {
    for (s, ((p, r), v)) in pol
        .chunks_exact_mut(NA)
        .zip(reward_sa.chunks_exact(NA))
        .zip(cur.iter_mut())
        .enumerate()
    {
        let r: &[f64; NA] = r.try_into().expect("chunks of NA");
        let mut q = [0.0f64; NA];
        q_of.fill(s, r, &mut q);
        let m = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if m.is_finite() {
            for x in q.iter_mut() {
                *x -= m;
            }
            *v = m;
        } else {
            // All actions at −∞, or +∞ / NaN rewards: keep the policy a
            // distribution and let the value carry the problem.
            *v = if q.iter().any(|x| x.is_nan()) {
                f64::NAN
            } else {
                m
            };
            q = [0.0; NA];
        }
        p.copy_from_slice(&q);
    }
    for x in pol.iter_mut() {
        *x = exp_nonpositive(*x);
    }
    for (p, z) in pol.chunks_exact(NA).zip(zs.iter_mut()) {
        *z = p.iter().sum();
    }
    // z ∈ [1, |A|]: V = max + ln z, on finite maxima only; then z ← 1/z.
    for (v, z) in cur.iter_mut().zip(zs.iter_mut()) {
        *v += ln_at_least_one(*z);
        *z = 1.0 / *z;
    }
    for (p, &inv) in pol.chunks_exact_mut(NA).zip(zs.iter()) {
        for x in p.iter_mut() {
            *x *= inv;
        }
    }
}

/// `D'(s') = Σ_u Σ_a P(s' | u, a) w(u, a)` for every state, one `NA`-wide
/// multiply-add per predecessor state.
#[inline(always)]
fn propagate_blocks<const NA: usize>(b: &Blocks, w: &[f64], nxt: &mut [f64]) {
    for (v, r) in nxt.iter_mut().zip(b.in_ptr.windows(2)) {
        let mut acc = [0.0f64; NA];
        for (&u, c) in b.in_src[r[0]..r[1]]
            .iter()
            .zip(b.in_cols[r[0] * NA..r[1] * NA].chunks_exact(NA))
        {
            let u = u as usize * NA;
            let wu = &w[u..u + NA];
            for a in 0..NA {
                acc[a] += c[a] * wu[a];
            }
        }
        *v = acc.iter().sum();
    }
}

impl Dynamics {
    /// Validate `mdp` (shapes, indices, rows summing to 1) and compress it.
    pub fn new(mdp: &TabularMdp) -> Result<Self> {
        mdp.validate()?;
        if mdp.n_states == 0 || mdp.n_actions == 0 {
            return Err(RewardError::Invalid(
                "the model has no states or no actions".into(),
            ));
        }
        if mdp.n_states > u32::MAX as usize {
            return Err(RewardError::Invalid("the model has too many states".into()));
        }
        let mut row_ptr = Vec::with_capacity(mdp.transitions.len() + 1);
        let mut next = Vec::new();
        let mut prob = Vec::new();
        row_ptr.push(0);
        for row in &mdp.transitions {
            for &(n, p) in row {
                if p > 0.0 {
                    next.push(n as u32);
                    prob.push(p);
                }
            }
            row_ptr.push(next.len());
        }
        if mdp.transitions.len() > u32::MAX as usize {
            return Err(RewardError::Invalid(
                "the model has too many state-action pairs".into(),
            ));
        }
        let ns = mdp.n_states;
        let mut in_ptr = vec![0usize; ns + 1];
        for &n in &next {
            in_ptr[n as usize + 1] += 1;
        }
        for i in 0..ns {
            in_ptr[i + 1] += in_ptr[i];
        }
        let mut fill = in_ptr.clone();
        let mut in_sa = vec![0u32; next.len()];
        let mut in_prob = vec![0.0; next.len()];
        for sa in 0..mdp.transitions.len() {
            for i in row_ptr[sa]..row_ptr[sa + 1] {
                let n = next[i] as usize;
                in_sa[fill[n]] = sa as u32;
                in_prob[fill[n]] = prob[i];
                fill[n] += 1;
            }
        }
        let blocks = Blocks::new(ns, mdp.n_actions, &row_ptr, &next, &prob);
        Ok(Dynamics {
            n_states: mdp.n_states,
            n_actions: mdp.n_actions,
            row_ptr,
            next,
            prob,
            in_ptr,
            in_sa,
            in_prob,
            blocks,
        })
    }

    /// [`Dynamics::new`] without the per-state block form, so both passes
    /// take the general compressed-sparse-row path (for comparisons).
    pub fn new_sparse_only(mdp: &TabularMdp) -> Result<Self> {
        let mut d = Self::new(mdp)?;
        d.blocks = None;
        Ok(d)
    }

    /// Whether the passes use the per-state dense blocks (grid-like models
    /// with at most 9 actions whose states' actions share their successors)
    /// rather than the general sparse rows. Both give the same results up to
    /// rounding.
    pub fn uses_blocks(&self) -> bool {
        self.blocks.is_some()
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }
    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// Number of stored (non-zero) transitions.
    pub fn nnz(&self) -> usize {
        self.next.len()
    }

    #[inline]
    fn row(&self, sa: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.row_ptr[sa], self.row_ptr[sa + 1]);
        (&self.next[a..b], &self.prob[a..b])
    }
}

/// Whether features depend on the state only or on the state and action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FeatureLayout {
    /// One row per state: `f(s)`.
    State,
    /// One row per state-action pair, row `s·|A| + a`: `f(s, a)`.
    StateAction,
}

/// A dense feature matrix over the states (or state-action pairs) of an MDP.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureMatrix {
    layout: FeatureLayout,
    n_states: usize,
    n_actions: usize,
    k: usize,
    data: Vec<f64>,
}

impl FeatureMatrix {
    /// Per-state features: `data` is row-major `n_states × k`.
    pub fn state(n_states: usize, n_actions: usize, k: usize, data: Vec<f64>) -> Result<Self> {
        Self::build(FeatureLayout::State, n_states, n_actions, k, data)
    }
    /// Per-state-action features: `data` is row-major `(n_states·n_actions) × k`.
    pub fn state_action(
        n_states: usize,
        n_actions: usize,
        k: usize,
        data: Vec<f64>,
    ) -> Result<Self> {
        Self::build(FeatureLayout::StateAction, n_states, n_actions, k, data)
    }

    fn build(
        layout: FeatureLayout,
        n_states: usize,
        n_actions: usize,
        k: usize,
        data: Vec<f64>,
    ) -> Result<Self> {
        let rows = match layout {
            FeatureLayout::State => n_states,
            FeatureLayout::StateAction => n_states * n_actions,
        };
        if k == 0 {
            return Err(RewardError::Invalid(
                "a reward needs at least one feature".into(),
            ));
        }
        if data.len() != rows * k {
            return Err(RewardError::Invalid(format!(
                "feature matrix has {} entries, expected {rows} × {k}",
                data.len()
            )));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(RewardError::Invalid(
                "feature matrix has a non-finite entry".into(),
            ));
        }
        Ok(FeatureMatrix {
            layout,
            n_states,
            n_actions,
            k,
            data,
        })
    }

    /// Number of features `k`.
    pub fn n_features(&self) -> usize {
        self.k
    }
    /// The layout.
    pub fn layout(&self) -> FeatureLayout {
        self.layout
    }
    /// The feature row of a state (layout `State`) or state-action index.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.k..(i + 1) * self.k]
    }

    /// The reward `r(s, a) = θᵀ f` of every state-action pair (row `s·|A| + a`).
    pub fn reward(&self, theta: &[f64], out: &mut Vec<f64>) {
        let na = self.n_actions;
        out.clear();
        out.resize(self.n_states * na, 0.0);
        match self.layout {
            FeatureLayout::State => {
                for s in 0..self.n_states {
                    let r = dot(self.row(s), theta);
                    out[s * na..(s + 1) * na].iter_mut().for_each(|v| *v = r);
                }
            }
            FeatureLayout::StateAction => {
                for (i, v) in out.iter_mut().enumerate() {
                    *v = dot(self.row(i), theta);
                }
            }
        }
    }

    /// Feature counts `Σ occupancy · f` for an [`Occupancy`].
    pub fn counts(&self, occ: &Occupancy) -> Vec<f64> {
        let mut c = vec![0.0; self.k];
        let weights = match self.layout {
            FeatureLayout::State => &occ.states,
            FeatureLayout::StateAction => &occ.state_actions,
        };
        for (i, &w) in weights.iter().enumerate() {
            if w != 0.0 {
                for (ci, fi) in c.iter_mut().zip(self.row(i)) {
                    *ci += w * fi;
                }
            }
        }
        c
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The soft values and the stochastic (maximum-entropy) policy of every
/// number of steps to go `k = 1..=horizon`.
#[derive(Clone, Debug, Default)]
pub struct SoftPolicy {
    horizon: usize,
    n_states: usize,
    n_actions: usize,
    values: Vec<f64>,
    policy: Vec<f64>,
    // Scratch: the partition sums of one step.
    zs: Vec<f64>,
}

impl SoftPolicy {
    /// The horizon `T` (largest number of steps to go).
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// `V_k(s)`, the soft value with `k ∈ 1..=T` steps (states) to go.
    pub fn value(&self, to_go: usize, s: usize) -> f64 {
        self.values[(to_go - 1) * self.n_states + s]
    }
    /// `π_k(·|s)`, the action distribution with `k ∈ 1..=T` steps to go.
    pub fn probs(&self, to_go: usize, s: usize) -> &[f64] {
        let i = ((to_go - 1) * self.n_states + s) * self.n_actions;
        &self.policy[i..i + self.n_actions]
    }
}

/// Soft (log-sum-exp) value iteration over `horizon` steps for the reward
/// `reward_sa[s·|A| + a]`.
pub fn soft_backward(dynamics: &Dynamics, reward_sa: &[f64], horizon: usize) -> SoftPolicy {
    let mut out = SoftPolicy::default();
    soft_backward_into(dynamics, reward_sa, horizon, &mut out);
    out
}

/// [`soft_backward`] reusing the buffers of `out`.
pub fn soft_backward_into(
    dynamics: &Dynamics,
    reward_sa: &[f64],
    horizon: usize,
    out: &mut SoftPolicy,
) {
    soft_backward_arch(dynamics, reward_sa, horizon, out, pulp::Arch::new());
}

/// [`soft_backward_into`] on the instruction set `arch`.
fn soft_backward_arch(
    dynamics: &Dynamics,
    reward_sa: &[f64],
    horizon: usize,
    out: &mut SoftPolicy,
    arch: pulp::Arch,
) {
    let (ns, na) = (dynamics.n_states, dynamics.n_actions);
    assert_eq!(reward_sa.len(), ns * na, "reward has the wrong size");
    out.horizon = horizon;
    out.n_states = ns;
    out.n_actions = na;
    out.values.resize(horizon * ns, 0.0);
    out.policy.resize(horizon * ns * na, 0.0);
    out.zs.resize(ns, 0.0);
    let (values, policy, zs) = (&mut out.values[..], &mut out.policy[..], &mut out.zs[..]);
    backward_steps(dynamics, reward_sa, horizon, values, policy, zs, arch);
}

/// The backward sweep over `k = 1..=horizon` steps to go, into `values`
/// (`horizon × |S|`) and `policy` (`horizon × |S| × |A|`); `zs` is scratch.
fn backward_steps(
    dynamics: &Dynamics,
    reward_sa: &[f64],
    horizon: usize,
    values: &mut [f64],
    policy: &mut [f64],
    zs: &mut [f64],
    arch: pulp::Arch,
) {
    let (ns, na) = (dynamics.n_states, dynamics.n_actions);
    if (1..=MAX_BLOCK_ACTIONS).contains(&na) {
        arch.dispatch(Backward {
            dynamics,
            reward_sa,
            horizon,
            values,
            policy,
            zs,
        });
        return;
    }
    for k in 1..=horizon {
        let (done, rest) = values.split_at_mut((k - 1) * ns);
        let prev: &[f64] = if k == 1 { &[] } else { &done[(k - 2) * ns..] };
        let cur = &mut rest[..ns];
        let pol = &mut policy[(k - 1) * ns * na..k * ns * na];
        // Q_k(s, a) = r(s, a) + E[V_{k-1}(s')], written into the policy slice.
        if k == 1 {
            pol.copy_from_slice(reward_sa);
        } else {
            let (next, prob) = (&dynamics.next[..], &dynamics.prob[..]);
            for ((q, w), &r) in pol
                .iter_mut()
                .zip(dynamics.row_ptr.windows(2))
                .zip(reward_sa)
            {
                let mut ev = 0.0;
                for (&n, &p) in next[w[0]..w[1]].iter().zip(&prob[w[0]..w[1]]) {
                    ev += p * prev[n as usize];
                }
                *q = r + ev;
            }
        }
        // Guarded log-sum-exp over actions: subtract the maximum, exponentiate
        // (one flat, vectorizable loop), normalise.
        for s in 0..ns {
            let q = &mut pol[s * na..(s + 1) * na];
            let m = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            if m.is_finite() {
                q.iter_mut().for_each(|v| *v -= m);
                cur[s] = m;
            } else {
                // All actions at −∞, or +∞ / NaN rewards: keep the policy a
                // distribution and let the value carry the problem.
                cur[s] = if q.iter().any(|x| x.is_nan()) {
                    f64::NAN
                } else {
                    m
                };
                q.iter_mut().for_each(|v| *v = 0.0);
            }
        }
        pol.iter_mut().for_each(|v| *v = exp_nonpositive(*v));
        for (p, z) in pol.chunks_exact_mut(na).zip(zs.iter_mut()) {
            let sum: f64 = p.iter().sum();
            let inv = 1.0 / sum;
            p.iter_mut().for_each(|x| *x *= inv);
            *z = sum;
        }
        // z ∈ [1, |A|]: V = max + ln z, on finite maxima only.
        for (v, &z) in cur.iter_mut().zip(zs.iter()) {
            *v += ln_at_least_one(z);
        }
    }
}

/// The start of one group of demonstrations: their length and the start
/// distribution over states, weighted (the weights of all groups of a
/// problem sum to 1).
#[derive(Clone, Debug, PartialEq)]
pub struct StartMass {
    /// Demonstration length (number of states), `≥ 1`.
    pub length: usize,
    /// `(state, weight)` pairs.
    pub mass: Vec<(usize, f64)>,
}

/// Expected visitation counts, summed over time and over the start groups.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Occupancy {
    /// `Σ_t D_t(s)`.
    pub states: Vec<f64>,
    /// `Σ_t D_t(s) π(a|s)`, row `s·|A| + a` (empty unless requested).
    pub state_actions: Vec<f64>,
}

/// The forward pass: expected visitation of every state (and, when
/// `state_actions` is true, of every state-action pair) for demonstrations
/// starting from `starts` and following `policy`.
pub fn occupancy(
    dynamics: &Dynamics,
    policy: &SoftPolicy,
    starts: &[StartMass],
    state_actions: bool,
) -> Occupancy {
    occupancy_arch(dynamics, policy, starts, state_actions, pulp::Arch::new())
}

/// [`occupancy`] on the instruction set `arch`.
fn occupancy_arch(
    dynamics: &Dynamics,
    policy: &SoftPolicy,
    starts: &[StartMass],
    state_actions: bool,
    arch: pulp::Arch,
) -> Occupancy {
    let (ns, na) = (dynamics.n_states, dynamics.n_actions);
    let horizon = starts.iter().map(|s| s.length).max().unwrap_or(0);
    assert!(horizon <= policy.horizon, "policy horizon too short");
    let mut occ = Occupancy {
        states: vec![0.0; ns],
        state_actions: if state_actions {
            vec![0.0; ns * na]
        } else {
            Vec::new()
        },
    };
    if (1..=MAX_BLOCK_ACTIONS).contains(&na) {
        arch.dispatch(Forward {
            dynamics,
            policy,
            starts,
            horizon,
            occ: &mut occ,
            state_actions,
        });
        return occ;
    }
    let mut cur = vec![0.0; ns];
    let mut nxt = vec![0.0; ns];
    let mut w = vec![0.0; ns * na];
    for k in (1..=horizon).rev() {
        for st in starts.iter().filter(|s| s.length == k) {
            for &(s, w) in &st.mass {
                cur[s] += w;
            }
        }
        let pol = &policy.policy[(k - 1) * ns * na..k * ns * na];
        for (o, &m) in occ.states.iter_mut().zip(&cur) {
            *o += m;
        }
        // Mass on every state-action pair: D_k(s) π_k(a|s).
        for (s, &m) in cur.iter().enumerate() {
            for a in 0..na {
                w[s * na + a] = m * pol[s * na + a];
            }
        }
        if state_actions {
            for (o, &x) in occ.state_actions.iter_mut().zip(&w) {
                *o += x;
            }
        }
        if k > 1 {
            propagate_sparse(dynamics, &w, &mut nxt);
        }
        std::mem::swap(&mut cur, &mut nxt);
    }
    occ
}

/// `D'(s') = Σ_{(s,a) → s'} P(s' | s, a) w(s, a)` over the transposed sparse rows.
#[inline(always)]
fn propagate_sparse(dynamics: &Dynamics, w: &[f64], nxt: &mut [f64]) {
    let (src, prob) = (&dynamics.in_sa[..], &dynamics.in_prob[..]);
    for (v, r) in nxt.iter_mut().zip(dynamics.in_ptr.windows(2)) {
        let mut acc = 0.0;
        for (&sa, &q) in src[r[0]..r[1]].iter().zip(&prob[r[0]..r[1]]) {
            acc += q * w[sa as usize];
        }
        *v = acc;
    }
}

/// The arguments of [`forward_fixed`], dispatched like [`Backward`].
struct Forward<'a> {
    dynamics: &'a Dynamics,
    policy: &'a SoftPolicy,
    starts: &'a [StartMass],
    horizon: usize,
    occ: &'a mut Occupancy,
    state_actions: bool,
}

impl pulp::WithSimd for Forward<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Forward {
            dynamics,
            policy,
            starts,
            horizon,
            occ,
            state_actions,
        } = self;
        with_actions!(
            dynamics.n_actions,
            forward_fixed(dynamics, policy, starts, horizon, occ, state_actions)
        )
    }
}

/// The forward sweep of [`occupancy`] for a model with `NA` actions.
#[inline(always)]
fn forward_fixed<const NA: usize>(
    dynamics: &Dynamics,
    policy: &SoftPolicy,
    starts: &[StartMass],
    horizon: usize,
    occ: &mut Occupancy,
    state_actions: bool,
) {
    let ns = dynamics.n_states;
    let mut cur = vec![0.0; ns];
    let mut nxt = vec![0.0; ns];
    let mut w = vec![0.0; ns * NA];
    for k in (1..=horizon).rev() {
        for st in starts.iter().filter(|s| s.length == k) {
            for &(s, w) in &st.mass {
                cur[s] += w;
            }
        }
        let pol = &policy.policy[(k - 1) * ns * NA..k * ns * NA];
        for (o, &m) in occ.states.iter_mut().zip(&cur) {
            *o += m;
        }
        // Mass on every state-action pair: D_k(s) π_k(a|s).
        for ((wc, pc), &m) in w.chunks_exact_mut(NA).zip(pol.chunks_exact(NA)).zip(&cur) {
            for a in 0..NA {
                wc[a] = m * pc[a];
            }
        }
        if state_actions {
            for (o, &x) in occ.state_actions.iter_mut().zip(&w) {
                *o += x;
            }
        }
        if k > 1 {
            match &dynamics.blocks {
                Some(b) => propagate_blocks::<NA>(b, &w, &mut nxt),
                None => propagate_sparse(dynamics, &w, &mut nxt),
            }
        }
        std::mem::swap(&mut cur, &mut nxt);
    }
}

/// Per-time state visitation `D_t(s)`, `t = 0..horizon`, row-major
/// `horizon × n_states`, from the start distribution `start` (length
/// `n_states`) following `policy` with `horizon − t` steps to go at time `t`.
pub fn visitation(
    dynamics: &Dynamics,
    policy: &SoftPolicy,
    start: &[f64],
    horizon: usize,
) -> Vec<f64> {
    let (ns, na) = (dynamics.n_states, dynamics.n_actions);
    assert!(horizon <= policy.horizon && start.len() == ns);
    let mut d = vec![0.0; horizon * ns];
    if horizon == 0 {
        return d;
    }
    d[..ns].copy_from_slice(start);
    for t in 0..horizon - 1 {
        let k = horizon - t;
        let (a_part, b_part) = d.split_at_mut((t + 1) * ns);
        let cur = &a_part[t * ns..];
        let nxt = &mut b_part[..ns];
        for s in 0..ns {
            if cur[s] == 0.0 {
                continue;
            }
            let p = policy.probs(k, s);
            for a in 0..na {
                let w = cur[s] * p[a];
                let (next, prob) = dynamics.row(s * na + a);
                for (&n, &q) in next.iter().zip(prob) {
                    nxt[n as usize] += w * q;
                }
            }
        }
    }
    d
}

/// The optimizer of the MaxEnt-IRL objective.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Optimizer {
    /// Limited-memory BFGS with `memory` correction pairs and an Armijo
    /// backtracking line search (sufficient-increase constant 1e-4, step
    /// halved up to 50 times, first step `min(1, 1/‖g‖₂)`).
    Lbfgs {
        /// Number of stored correction pairs.
        memory: usize,
    },
    /// Fixed-step gradient ascent `θ ← θ + step · g`.
    GradientAscent {
        /// Step size.
        step: f64,
    },
}

impl Default for Optimizer {
    fn default() -> Self {
        Optimizer::Lbfgs { memory: 10 }
    }
}

/// Options of [`MaxEntProblem::fit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// The optimizer.
    pub optimizer: Optimizer,
    /// Stopping tolerance on the per-step feature mismatch.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iters: usize,
    /// L2 penalty λ on θ, per step: the objective subtracts `λ T̄ ‖θ‖²/2`.
    pub l2: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            optimizer: Optimizer::default(),
            tolerance: 1e-4,
            max_iters: 500,
            l2: 1e-2,
        }
    }
}

impl FitOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<()> {
        if !(self.tolerance >= 0.0) || !self.tolerance.is_finite() {
            return Err(RewardError::param("tolerance", "must be finite and ≥ 0"));
        }
        if self.max_iters == 0 {
            return Err(RewardError::param("max_iters", "must be positive"));
        }
        if !(self.l2 >= 0.0) || !self.l2.is_finite() {
            return Err(RewardError::param("l2", "must be finite and ≥ 0"));
        }
        match self.optimizer {
            Optimizer::Lbfgs { memory: 0 } => {
                Err(RewardError::param("optimizer.memory", "must be positive"))
            }
            Optimizer::GradientAscent { step } if !(step > 0.0) || !step.is_finite() => Err(
                RewardError::param("optimizer.step", "must be finite and positive"),
            ),
            _ => Ok(()),
        }
    }
}

/// The result of a MaxEnt-IRL fit.
#[derive(Clone, Debug, PartialEq)]
pub struct MaxEntFit {
    /// Learned weights θ.
    pub theta: Vec<f64>,
    /// Optimizer iterations done.
    pub iterations: usize,
    /// Whether the stopping tolerance was reached.
    pub converged: bool,
    /// Final per-step mismatch `‖(f̄ − E_θ[f])/T̄ − λθ‖_∞`.
    pub gap: f64,
    /// Final objective `L(θ)`.
    pub objective: f64,
    /// Mean empirical feature counts `f̄`.
    pub empirical: Vec<f64>,
    /// Expected feature counts under the learned reward.
    pub expected: Vec<f64>,
}

/// A demonstration given as exact MDP states (and actions, needed for
/// state-action features).
#[derive(Clone, Debug, PartialEq)]
pub struct StatePath {
    /// Visited states.
    pub states: Vec<usize>,
    /// Actions taken (one per state), when known.
    pub actions: Option<Vec<usize>>,
}

/// A MaxEnt-IRL problem: dynamics, features, mean empirical feature counts
/// and the demonstrations' starts.
#[derive(Clone, Debug)]
pub struct MaxEntProblem<'a> {
    dynamics: &'a Dynamics,
    features: &'a FeatureMatrix,
    empirical: Vec<f64>,
    starts: Vec<StartMass>,
    horizon: usize,
    mean_length: f64,
}

impl<'a> MaxEntProblem<'a> {
    /// A problem from mean empirical feature counts and weighted starts
    /// (weights summing to 1 over all groups).
    pub fn new(
        dynamics: &'a Dynamics,
        features: &'a FeatureMatrix,
        empirical: Vec<f64>,
        starts: Vec<StartMass>,
    ) -> Result<Self> {
        if features.n_states != dynamics.n_states || features.n_actions != dynamics.n_actions {
            return Err(RewardError::Invalid(
                "feature matrix does not match the model's states and actions".into(),
            ));
        }
        if empirical.len() != features.k || empirical.iter().any(|v| !v.is_finite()) {
            return Err(RewardError::Invalid(
                "empirical feature counts have the wrong size or are not finite".into(),
            ));
        }
        if starts.is_empty() {
            return Err(RewardError::Invalid("no demonstration".into()));
        }
        let mut total = 0.0;
        let mut mean_length = 0.0;
        for st in &starts {
            if st.length == 0 {
                return Err(RewardError::Invalid("a demonstration has no states".into()));
            }
            for &(s, w) in &st.mass {
                if s >= dynamics.n_states || !(w >= 0.0) || !w.is_finite() {
                    return Err(RewardError::Invalid(format!(
                        "invalid start entry ({s}, {w})"
                    )));
                }
                total += w;
                mean_length += w * st.length as f64;
            }
        }
        if (total - 1.0).abs() > 1e-9 {
            return Err(RewardError::Invalid(format!(
                "start weights sum to {total}, not 1"
            )));
        }
        let horizon = starts.iter().map(|s| s.length).max().unwrap_or(1);
        Ok(MaxEntProblem {
            dynamics,
            features,
            empirical,
            starts,
            horizon,
            mean_length,
        })
    }

    /// A problem from demonstrations given as exact state paths, each of
    /// weight `1/N`.
    pub fn from_paths(
        dynamics: &'a Dynamics,
        features: &'a FeatureMatrix,
        paths: &[StatePath],
    ) -> Result<Self> {
        if paths.is_empty() {
            return Err(RewardError::Invalid("no demonstration".into()));
        }
        let n = paths.len() as f64;
        let na = dynamics.n_actions;
        let mut emp = vec![0.0; features.k];
        let mut starts = Vec::with_capacity(paths.len());
        for (i, p) in paths.iter().enumerate() {
            if p.states.is_empty() {
                return Err(RewardError::Invalid(format!("demonstration {i} is empty")));
            }
            if p.states.iter().any(|&s| s >= dynamics.n_states) {
                return Err(RewardError::Invalid(format!(
                    "demonstration {i} has a state outside the model"
                )));
            }
            for (t, &s) in p.states.iter().enumerate() {
                let row = match features.layout {
                    FeatureLayout::State => features.row(s),
                    FeatureLayout::StateAction => {
                        let a = p
                            .actions
                            .as_ref()
                            .and_then(|a| a.get(t).copied())
                            .ok_or_else(|| {
                                RewardError::Invalid(format!(
                                    "demonstration {i} has no action at step {t}, needed by state-action features"
                                ))
                            })?;
                        if a >= na {
                            return Err(RewardError::Invalid(format!(
                                "demonstration {i} has action {a} at step {t}, the model has {na}"
                            )));
                        }
                        features.row(s * na + a)
                    }
                };
                for (e, f) in emp.iter_mut().zip(row) {
                    *e += f / n;
                }
            }
            starts.push(StartMass {
                length: p.states.len(),
                mass: vec![(p.states[0], 1.0 / n)],
            });
        }
        Self::new(dynamics, features, emp, starts)
    }

    /// The horizon (longest demonstration).
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// Mean empirical feature counts.
    pub fn empirical(&self) -> &[f64] {
        &self.empirical
    }
    /// The starts.
    pub fn starts(&self) -> &[StartMass] {
        &self.starts
    }

    /// The soft policy of weights `theta` (horizon of the problem).
    pub fn policy(&self, theta: &[f64]) -> SoftPolicy {
        let mut r = Vec::new();
        self.features.reward(theta, &mut r);
        soft_backward(self.dynamics, &r, self.horizon)
    }

    /// Expected feature counts (mean over the demonstrations' starts and
    /// lengths) under the soft policy of `theta`.
    pub fn expected_counts(&self, theta: &[f64]) -> Vec<f64> {
        let pol = self.policy(theta);
        self.expected_with(&pol)
    }

    fn expected_with(&self, pol: &SoftPolicy) -> Vec<f64> {
        let sa = self.features.layout == FeatureLayout::StateAction;
        let occ = occupancy(self.dynamics, pol, &self.starts, sa);
        self.features.counts(&occ)
    }

    /// Backward pass at `theta` into `pol`; returns the objective `L(θ)`.
    fn objective_into(
        &self,
        theta: &[f64],
        l2: f64,
        rbuf: &mut Vec<f64>,
        pol: &mut SoftPolicy,
    ) -> f64 {
        self.features.reward(theta, rbuf);
        soft_backward_into(self.dynamics, rbuf, self.horizon, pol);
        let mut v = dot(theta, &self.empirical) - 0.5 * l2 * self.mean_length * dot(theta, theta);
        for st in &self.starts {
            for &(s, w) in &st.mass {
                if w != 0.0 {
                    v -= w * pol.value(st.length, s);
                }
            }
        }
        v
    }

    /// The objective `L(θ)` (log-likelihood dual, with the per-step L2 penalty `l2`).
    pub fn objective(&self, theta: &[f64], l2: f64) -> f64 {
        let mut r = Vec::new();
        let mut pol = SoftPolicy::default();
        self.objective_into(theta, l2, &mut r, &mut pol)
    }

    /// Gradient of the objective: `f̄ − E_θ[f] − l2·T̄·θ`.
    pub fn gradient(&self, theta: &[f64], l2: f64) -> Vec<f64> {
        let e = self.expected_counts(theta);
        let l2 = l2 * self.mean_length;
        (0..theta.len())
            .map(|i| self.empirical[i] - e[i] - l2 * theta[i])
            .collect()
    }

    /// Mean demonstration length `T̄`.
    pub fn mean_length(&self) -> f64 {
        self.mean_length
    }

    /// Fit θ from `theta0` (zeros when `None`).
    pub fn fit(&self, options: &FitOptions, theta0: Option<&[f64]>) -> Result<MaxEntFit> {
        options.validate()?;
        let k = self.features.k;
        let mut x = match theta0 {
            Some(t) if t.len() == k => t.to_vec(),
            Some(t) => {
                return Err(RewardError::Invalid(format!(
                    "initial θ has {} entries, expected {k}",
                    t.len()
                )));
            }
            None => vec![0.0; k],
        };
        let l2 = options.l2;
        let scale = self.mean_length.max(1.0);
        let l2_counts = l2 * self.mean_length;
        let mut rbuf = Vec::new();
        let mut pol = SoftPolicy::default();
        let mut trial = SoftPolicy::default();
        let mut obj = self.objective_into(&x, l2, &mut rbuf, &mut pol);
        let mut expected = self.expected_with(&pol);
        let grad = |x: &[f64], e: &[f64]| -> Vec<f64> {
            (0..k)
                .map(|i| self.empirical[i] - e[i] - l2_counts * x[i])
                .collect::<Vec<f64>>()
        };
        let mut g = grad(&x, &expected);
        let mut iterations = 0;
        let mut converged = false;
        let mut hist: VecDeque<(Vec<f64>, Vec<f64>, f64)> = VecDeque::new();
        while iterations < options.max_iters {
            if !obj.is_finite() || g.iter().any(|v| !v.is_finite()) {
                return Err(RewardError::Numeric(
                    "MaxEnt-IRL objective became non-finite".into(),
                ));
            }
            if inf_norm(&g) / scale <= options.tolerance {
                converged = true;
                break;
            }
            iterations += 1;
            match options.optimizer {
                Optimizer::GradientAscent { step } => {
                    for (xi, gi) in x.iter_mut().zip(&g) {
                        *xi += step * gi;
                    }
                    obj = self.objective_into(&x, l2, &mut rbuf, &mut pol);
                    expected = self.expected_with(&pol);
                    g = grad(&x, &expected);
                }
                Optimizer::Lbfgs { memory } => {
                    // Ascent direction d ≈ H g by the two-loop recursion.
                    let mut d = g.clone();
                    let mut alpha = Vec::with_capacity(hist.len());
                    for (s, y, rho) in hist.iter().rev() {
                        let a = rho * dot(s, &d);
                        for (di, yi) in d.iter_mut().zip(y) {
                            *di -= a * yi;
                        }
                        alpha.push(a);
                    }
                    if let Some((s, y, _)) = hist.back() {
                        // y = g_old − g_new for ascent, so sᵀy > 0 on a concave objective.
                        let gamma = dot(s, y) / dot(y, y);
                        d.iter_mut().for_each(|v| *v *= gamma);
                    }
                    for ((s, y, rho), a) in hist.iter().zip(alpha.iter().rev()) {
                        let b = rho * dot(y, &d);
                        for (di, si) in d.iter_mut().zip(s) {
                            *di += (a - b) * si;
                        }
                    }
                    let mut slope = dot(&d, &g);
                    if !(slope > 0.0) || !slope.is_finite() {
                        hist.clear();
                        d = g.clone();
                        slope = dot(&g, &g);
                    }
                    let mut step = if hist.is_empty() {
                        (1.0 / dot(&g, &g).sqrt()).min(1.0)
                    } else {
                        1.0
                    };
                    let mut accepted = None;
                    for _ in 0..50 {
                        let xn: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + step * b).collect();
                        let on = self.objective_into(&xn, l2, &mut rbuf, &mut trial);
                        if on.is_finite() && on >= obj + 1e-4 * step * slope {
                            accepted = Some((xn, on));
                            break;
                        }
                        step *= 0.5;
                    }
                    let Some((xn, on)) = accepted else {
                        // No increase is possible at machine precision: stop here.
                        break;
                    };
                    std::mem::swap(&mut pol, &mut trial);
                    let en = self.expected_with(&pol);
                    let gn = grad(&xn, &en);
                    let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
                    let y: Vec<f64> = g.iter().zip(&gn).map(|(a, b)| a - b).collect();
                    let sy = dot(&s, &y);
                    if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() && sy > 0.0 {
                        if hist.len() == memory {
                            hist.pop_front();
                        }
                        hist.push_back((s, y, 1.0 / sy));
                    }
                    x = xn;
                    obj = on;
                    expected = en;
                    g = gn;
                }
            }
        }
        let gap = inf_norm(&g) / scale;
        if !converged && gap <= options.tolerance {
            converged = true;
        }
        if !obj.is_finite() || x.iter().any(|v| !v.is_finite()) {
            return Err(RewardError::Numeric(
                "MaxEnt-IRL weights became non-finite".into(),
            ));
        }
        Ok(MaxEntFit {
            theta: x,
            iterations,
            converged,
            gap,
            objective: obj,
            empirical: self.empirical.clone(),
            expected,
        })
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::RngExt;

    /// Relative agreement required between the block and sparse passes
    /// (they sum the same products in a different order).
    const PATH_TOL: f64 = 1e-12;

    /// A random MDP whose rows have `1..=max_succ` successors; with
    /// `shared`, every action of a state reaches the same successors (a
    /// grid-like model), otherwise each row draws its own.
    fn random_mdp(ns: usize, na: usize, max_succ: usize, shared: bool, seed: u64) -> TabularMdp {
        let mut rng = swirl_core::seed::rng(seed);
        let mut transitions = Vec::new();
        for _ in 0..ns {
            let mut set: Vec<usize> = Vec::new();
            for a in 0..na {
                if a == 0 || !shared {
                    set.clear();
                    let m = rng.random_range(1..=max_succ.min(ns));
                    while set.len() < m {
                        let n = rng.random_range(0..ns);
                        if !set.contains(&n) {
                            set.push(n);
                        }
                    }
                }
                let mut row: Vec<(usize, f64)> = set
                    .iter()
                    .map(|&n| (n, rng.random_range(0.1..1.0)))
                    .collect();
                let z: f64 = row.iter().map(|e| e.1).sum();
                row.iter_mut().for_each(|e| e.1 /= z);
                let rest: f64 = row[1..].iter().map(|e| e.1).sum();
                row[0].1 = 1.0 - rest;
                transitions.push(row);
            }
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

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs())))
    }

    fn random_starts(ns: usize, horizon: usize, seed: u64) -> Vec<StartMass> {
        let mut rng = swirl_core::seed::rng(seed);
        let lengths = [horizon, 1 + horizon / 2, 1];
        lengths
            .iter()
            .map(|&length| StartMass {
                length,
                mass: vec![(rng.random_range(0..ns), 1.0 / 3.0)],
            })
            .collect()
    }

    #[test]
    fn grid_like_models_use_blocks_and_scattered_ones_do_not() {
        assert!(
            Dynamics::new(&random_mdp(20, 4, 4, true, 1))
                .unwrap()
                .uses_blocks()
        );
        // Each action to its own distant successors: the blocks would be
        // mostly zeros, the sparse rows are used.
        assert!(
            !Dynamics::new(&random_mdp(40, 4, 1, false, 2))
                .unwrap()
                .uses_blocks()
        );
        assert!(
            !Dynamics::new(&random_mdp(20, 12, 3, true, 3))
                .unwrap()
                .uses_blocks()
        );
        assert!(
            !Dynamics::new_sparse_only(&random_mdp(20, 4, 4, true, 1))
                .unwrap()
                .uses_blocks()
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// The block passes equal the sparse ones (to rounding), for every
        /// action count with a block kernel and both kinds of model.
        #[test]
        fn block_and_sparse_passes_agree(ns in 2usize..24, na in 1usize..10,
                                         succ in 1usize..6, shared in any::<bool>(),
                                         horizon in 1usize..12, seed in 0u64..1000) {
            let mdp = random_mdp(ns, na, succ, shared, seed);
            let dense = Dynamics::new(&mdp).unwrap();
            let sparse = Dynamics::new_sparse_only(&mdp).unwrap();
            let mut rng = swirl_core::seed::rng(seed + 7);
            let r: Vec<f64> = (0..ns * na).map(|_| rng.random_range(-3.0..3.0)).collect();
            let (pd, ps) = (soft_backward(&dense, &r, horizon), soft_backward(&sparse, &r, horizon));
            prop_assert!(close(&pd.values, &ps.values, PATH_TOL));
            prop_assert!(close(&pd.policy, &ps.policy, PATH_TOL));
            let starts = random_starts(ns, horizon, seed);
            let (od, os) = (occupancy(&dense, &pd, &starts, true), occupancy(&sparse, &ps, &starts, true));
            prop_assert!(close(&od.states, &os.states, PATH_TOL));
            prop_assert!(close(&od.state_actions, &os.state_actions, PATH_TOL));
        }

        /// The vectorized variants give the same bits as the scalar one.
        #[test]
        fn every_instruction_set_gives_the_same_bits(ns in 2usize..24, na in 1usize..10,
                                                     succ in 1usize..6, shared in any::<bool>(),
                                                     seed in 0u64..1000) {
            let mdp = random_mdp(ns, na, succ, shared, seed);
            let d = Dynamics::new(&mdp).unwrap();
            let mut rng = swirl_core::seed::rng(seed + 11);
            let r: Vec<f64> = (0..ns * na).map(|_| rng.random_range(-30.0..30.0)).collect();
            let horizon = 9;
            let (mut a, mut b) = (SoftPolicy::default(), SoftPolicy::default());
            soft_backward_arch(&d, &r, horizon, &mut a, pulp::Arch::new());
            soft_backward_arch(&d, &r, horizon, &mut b, pulp::Arch::Scalar);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
            prop_assert_eq!(bits(&a.values), bits(&b.values));
            prop_assert_eq!(bits(&a.policy), bits(&b.policy));
            let starts = random_starts(ns, horizon, seed);
            let oa = occupancy_arch(&d, &a, &starts, true, pulp::Arch::new());
            let ob = occupancy_arch(&d, &a, &starts, true, pulp::Arch::Scalar);
            prop_assert_eq!(bits(&oa.states), bits(&ob.states));
            prop_assert_eq!(bits(&oa.state_actions), bits(&ob.state_actions));
        }
    }
}
