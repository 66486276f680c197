//! The output of Phase II: a sequence of local rewards with their regions,
//! and the stage tracker of the augmented state.
use crate::region::TransitionRegion;

/// The ordered local rewards `R₁..Rₖ`, each with the sub-goal region that
/// ends its segment.
///
/// `reward(j, x, a)` is the reward of segment `j` (0-based) at feature
/// vector `x` and action `a`; `region(j)` is ρⱼ, whose arrival hands over to
/// segment `j+1`. Rewards are defined on the same features as the
/// demonstrations and the environment's observations.
pub trait RewardSeq: Send + Sync {
    /// Number of segments `k`.
    fn len(&self) -> usize;
    /// The region ρⱼ ending segment `j`.
    fn region(&self, segment: usize) -> &dyn TransitionRegion;
    /// Local reward `Rⱼ(x, a)`.
    fn reward(&self, segment: usize, x: &[f64], action: usize) -> f64;
    /// Whether there are no segments.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The affine scale `(m, s)` of segment `j`'s local reward over its own
    /// demonstration states (mean and standard deviation), when it is known:
    /// potential-based shaping reads `(R − m)/s`, which makes the potential
    /// independent of the reward's arbitrary scale. `None` (the default):
    /// the reward is used as it is.
    fn potential_scale(&self, segment: usize) -> Option<(f64, f64)> {
        let _ = segment;
        None
    }
    /// Whether reaching the regions advances the task's stage (SWIRL's
    /// augmented state `(s, v)`). `false` for one stationary reward with no
    /// hierarchical structure (the MaxEnt-IRL baseline, [`Stationary`]):
    /// the stage stays at 0, the value function has no per-stage blocks
    /// and the shaping potential no stage term. Default `true`.
    fn staged(&self) -> bool {
        true
    }
    /// The number of stages `k` of the augmented state: [`len`](Self::len)
    /// when [`staged`](Self::staged), else 0.
    fn n_stages(&self) -> usize {
        if self.staged() { self.len() } else { 0 }
    }
}

impl<T: RewardSeq + ?Sized> RewardSeq for &T {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        (**self).region(segment)
    }
    fn reward(&self, segment: usize, x: &[f64], action: usize) -> f64 {
        (**self).reward(segment, x, action)
    }
    fn potential_scale(&self, segment: usize) -> Option<(f64, f64)> {
        (**self).potential_scale(segment)
    }
    fn staged(&self) -> bool {
        (**self).staged()
    }
}

impl<T: RewardSeq + ?Sized> RewardSeq for std::sync::Arc<T> {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        (**self).region(segment)
    }
    fn reward(&self, segment: usize, x: &[f64], action: usize) -> f64 {
        (**self).reward(segment, x, action)
    }
    fn potential_scale(&self, segment: usize) -> Option<(f64, f64)> {
        (**self).potential_scale(segment)
    }
    fn staged(&self) -> bool {
        (**self).staged()
    }
}

impl<T: RewardSeq + ?Sized> RewardSeq for Box<T> {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        (**self).region(segment)
    }
    fn reward(&self, segment: usize, x: &[f64], action: usize) -> f64 {
        (**self).reward(segment, x, action)
    }
    fn potential_scale(&self, segment: usize) -> Option<(f64, f64)> {
        (**self).potential_scale(segment)
    }
    fn staged(&self) -> bool {
        (**self).staged()
    }
}

/// One stationary reward: the first local reward of `R`, with no stage
/// (`staged() == false`). The MaxEnt-IRL baseline of the paper ("no
/// hierarchical structure") is MaxEnt-IRL over the whole demonstrations
/// wrapped in it: Phase III then learns on the plain state, as plain
/// Q-learning does, with the learned reward in place of nothing else.
#[derive(Clone, Debug)]
pub struct Stationary<R>(pub R);

impl<R: RewardSeq> RewardSeq for Stationary<R> {
    fn len(&self) -> usize {
        self.0.len().min(1)
    }
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        let _ = segment;
        self.0.region(0)
    }
    fn reward(&self, _segment: usize, x: &[f64], action: usize) -> f64 {
        self.0.reward(0, x, action)
    }
    fn potential_scale(&self, _segment: usize) -> Option<(f64, f64)> {
        self.0.potential_scale(0)
    }
    fn staged(&self) -> bool {
        false
    }
}

/// The stage `j` of the augmented state `(s, v)`: `v` is the binary vector
/// of sub-goals reached in order, which is exactly `v = [1; j] ++ [0; k−j]`,
/// so the stage index carries it whole.
///
/// Invariant: the stage never skips a region and never goes back; it
/// advances by one when the observed state lies in the current stage's
/// region, and stays at `k` once every region has been reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stage {
    reached: usize,
}

impl Stage {
    /// The start of an episode: no sub-goal reached.
    pub fn new() -> Self {
        Stage { reached: 0 }
    }
    /// Number of sub-goals reached so far.
    pub fn reached(&self) -> usize {
        self.reached
    }
    /// The segment whose reward applies: the current one, or the last once all are reached.
    pub fn segment(&self, k: usize) -> usize {
        self.reached.min(k.saturating_sub(1))
    }
    /// Observe the state `x`; advance if it lies in the current region.
    /// Returns whether the stage advanced.
    /// A reward sequence that is not [`staged`](RewardSeq::staged) never
    /// advances.
    pub fn observe(&mut self, rewards: &dyn RewardSeq, x: &[f64]) -> bool {
        if self.reached < rewards.n_stages() && rewards.region(self.reached).contains(x) {
            self.reached += 1;
            true
        } else {
            false
        }
    }
    /// The indicator vector `v ∈ {0,1}ᵏ`.
    pub fn indicator(&self, k: usize) -> Vec<f64> {
        (0..k)
            .map(|i| if i < self.reached { 1.0 } else { 0.0 })
            .collect()
    }
}
