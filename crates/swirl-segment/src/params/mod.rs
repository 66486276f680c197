//! Parameters of Phase I, with their defaults and validation.
use serde::{Deserialize, Serialize};

use crate::dpgmm::CovarianceType;
use crate::error::{Result, SegmentError};

mod enums;
pub use enums::*;
mod wire;
pub use wire::*;
mod methods;

/// Parameters of [`TscSegmenter`](crate::TscSegmenter).
///
/// `Default` is the measured pipeline of `docs/SEGMENTATION.md`: the paper's
/// window (`w = 2`), linear kernel and DP-GMM with the improvements over the
/// plain pipeline switched on. [`SegmentParams::plain`] is the paper's plain
/// pipeline as the authors ran it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default, remote = "Self")]
pub struct SegmentParams {
    /// Window length `w` (states per window).
    pub window: usize,
    /// Where the window of `t` sits.
    pub anchor: WindowAnchor,
    /// Stacked states or state plus differences.
    pub representation: Representation,
    /// Standardize every kept column (pooled mean and standard deviation).
    pub standardize: bool,
    /// Leave out columns that are a linear function of the others at `t`
    /// and `t − 1` (finite-difference velocities).
    pub drop_velocity_columns: bool,
    /// `R²` at or above which a column counts as such a function.
    pub velocity_r2: f64,
    /// Leave out temporally white columns (pure noise).
    pub drop_white_columns: bool,
    /// Lag-1 autocorrelation below which a column counts as white.
    pub white_autocorrelation: f64,
    /// Kernel.
    pub kernel: Kernel,
    /// Kernel PCA components; `None` means the window feature dimension `p·w`.
    pub kpca_components: Option<usize>,
    /// Largest pooled window count for the exact kernel eigenproblem.
    pub kpca_exact_max: usize,
    /// Nyström landmarks beyond `kpca_exact_max`.
    pub kpca_landmarks: usize,
    /// DP-GMM truncation (maximum number of window clusters).
    pub truncation: usize,
    /// Initial DP concentration `α` (re-estimated when `estimate_concentration`).
    pub concentration: f64,
    /// Re-estimate `α` under a Gamma(`concentration_shape`, `concentration_rate`) prior.
    pub estimate_concentration: bool,
    /// Shape of the Gamma hyperprior on `α`.
    pub concentration_shape: f64,
    /// Rate of the Gamma hyperprior on `α`.
    pub concentration_rate: f64,
    /// Prior degrees of freedom of the window DP-GMM.
    pub dof: Dof,
    /// Keep only the largest window clusters holding this share of the
    /// weight and reassign the rest (the authors used 0.9; 1 keeps all).
    pub weight_mass: f64,
    /// DP-GMM convergence threshold (ELBO gain per point).
    pub tol: f64,
    /// DP-GMM sweep limit.
    pub max_iter: usize,
    /// Run the whole pipeline at this many seeds (the user's `seed`, then
    /// seeds derived from it) and keep the number of regions most of them
    /// find (on a tie, the one nearest the first run's, then the smaller);
    /// the first run that finds it is returned, with
    /// `diagnostics.seed_ensemble`. The first `n/2 + 1` runs go first and
    /// the others only when those do not all agree (then no later run
    /// could change the result). 1: one run.
    pub seed_ensemble: usize,
    /// Apply `seed_ensemble` to lattice states too (every kept column
    /// integer-valued, as in a grid world), where the merge snowballs and
    /// the number of regions is not stable from seed to seed.
    pub seed_ensemble_lattice: bool,
    /// Smooth single-step label flips `a, b, a → a, a, a`.
    pub smooth_single_flips: bool,
    /// Merge adjacent window clusters whose local linear laws agree.
    pub merge: bool,
    /// Disagreement (in units of the laws' residual variance) below which
    /// two adjacent clusters merge.
    pub merge_threshold: f64,
    /// Normalize the disagreement by the laws' predictive variance at each
    /// meeting state (`σ²(1 + h_a + h_b)`, `h` the leverages), so poorly
    /// determined laws of small clusters are not mistaken for different laws.
    pub merge_leverage: bool,
    /// Also require one affine law to explain both clusters: merge only when
    /// the union's residual sum of squares exceeds the two separate fits'
    /// by at most this fraction (`None`: no such test).
    pub merge_union: Option<f64>,
    /// The union test also per demonstration, on the kept columns before
    /// any smoothing: over the demonstrations with at least `2(q + 1)` steps
    /// in each of the two clusters, each fits its own law to each cluster
    /// and one to their union; the summed excess `X = (S_union − S_sep) /
    /// σ̂²` (`σ̂²` the separate fits' residual variance) is about `χ²(ν)`,
    /// `ν = m q (q + 1)`, when one law per demonstration explains both. With
    /// `z`, the pair is kept apart when `X` exceeds the χ²(ν) quantile at
    /// the normal deviate `z` (the fixed-point merge is unaffected). Pooled
    /// over demonstrations, their own gains and rotations hide two laws
    /// that meet smoothly (an S-curve). `None`: off.
    pub merge_union_each: Option<f64>,
    /// Apply `merge_union_each` only when the demonstrations are noisy by
    /// `denoise_ratio`'s condition (the smoothing is on).
    pub merge_union_each_noisy: bool,
    /// With `Some(r)` and `merge_union_each_noisy`, apply `merge_union_each`
    /// also when the noise ratio of the kept columns (the statistic
    /// `denoise_ratio` is compared with) exceeds `r`, though the smoothing
    /// is off. `None`: only when the smoothing is on. Default `Some(0.56)`
    /// (`docs/SEGMENTATION.md`: 0.7 from the thirty-ninth round, 0.56 with
    /// the two-law time from the forty-ninth).
    pub merge_union_each_ratio: Option<f64>,
    /// The noise scale of the merge test (`docs/SEGMENTATION.md`).
    pub merge_variance: MergeVariance,
    /// Steps on each side of a boundary on which the two laws are compared.
    pub merge_context: usize,
    /// The order of the merge's laws: 1, `z_e − z_{e−1} = A z_{e−1} + b`;
    /// 2, `z_e − z_{e−1} = A₁ z_{e−2} + A₂ z_{e−1} + b` (a reach from rest to
    /// rest, whose step is a bell-shaped function of the position, follows
    /// one such law; a first-order law is the case `A₁ = 0`).
    pub merge_order: usize,
    /// A pause before a start from rest, for every region but the last:
    /// when the pause test leaves a time where it was, the ramp walk
    /// (`timing::ramp::ramp_start`: factor `f`, at least two steps of descent) gives the
    /// state the demonstration started from, and the pause test is run
    /// again there; the time moves only when that test finds a pause.
    /// `None`: off.
    pub pause_after_ramp: Option<f64>,
    /// With `pause_after_ramp`: the ramp walk's stop and climb conditions
    /// `(ρ, γ)`: the slowest step at most `ρ` of the largest before it, the
    /// step at the time at least `γ` of that largest (a start
    /// from rest nearly stops and climbs back to a real speed; noise at
    /// the end of an approach does neither). `None`: no such conditions.
    pub pause_after_ramp_start: Option<(f64, f64)>,
    /// When the demonstrations are noisy by `denoise_ratio`'s condition
    /// (judged before any dwell is left out), the end arrival of each
    /// demonstration that dwells at its end sees the centred moving average
    /// of this many states, the hold's deviation measured on them too.
    /// `None`: the states.
    pub end_arrival_smooth: Option<usize>,
    /// With `end_arrival_smooth`: the smoothed end arrival replaces the last
    /// region's time only (when after the previous one); the kept span the
    /// clustering sees stays as it is.
    pub end_arrival_smooth_time_only: bool,
    /// Merge two adjacent clusters (before the disagreement and union
    /// tests) when, at two thirds or more of the places where one follows
    /// the other, the demonstration neither turns (the cosine between its
    /// net displacements over the `merge_context` steps before and after is
    /// at least `c`) nor slows down (the smallest step within one step of
    /// the boundary is at least `s` of the largest over the 30 steps
    /// before): `Some((c, s))`. `None`: off.
    pub merge_smooth_pass: Option<(f64, f64)>,
    /// With `merge_smooth_pass`: the test applies only when two or more
    /// columns are kept, and a pair whose laws turn in opposite senses
    /// (the antisymmetric parts of their Jacobians at a cosine below −0.5,
    /// each at least this share of its Jacobian) is not merged by it.
    /// `None`: neither condition.
    pub merge_smooth_pass_turns: Option<f64>,
    /// With `merge_smooth_pass`: the fewest places where one cluster follows
    /// the other for the test to count (one place is one observation).
    pub merge_smooth_pass_places: usize,
    /// Also merge two adjacent window clusters whose affine laws lead to one
    /// point: both fixed points exist, both laws' predicted steps at the
    /// meeting states point towards them (mean cosine at least 0.5), and
    /// the distance between them is at most this share of the meeting
    /// states' distance to the nearer one (a change of speed on the way to
    /// a sub-goal is not a new sub-goal). `None`: no such merge.
    pub merge_fixed_point: Option<f64>,
    /// With `Some((λ, always))`, a law whose matrix is (nearly) singular,
    /// or every law when `always`, gets the damped fixed point around its
    /// cluster's mean state (ridge `λ` relative to the law's largest
    /// entry, squared) for the `merge_fixed_point` test: the states of a
    /// straight reach span one direction only, and the exact fixed point
    /// is then undetermined. `None`: off.
    pub merge_fixed_point_damping: Option<(f64, bool)>,
    /// When the smoothing of `denoise_ratio` is on, window-cluster runs
    /// shorter than this after the merge go to the run before them: at high
    /// noise such runs are noise. `None`: off.
    pub denoise_min_segment: Option<usize>,
    /// Smooth the standardized kept columns (a centred moving average of
    /// `denoise_width` steps) for the window features and the merge's laws
    /// when the demonstrations' noise ratio `√q σ̂ / median ‖Δz‖` exceeds
    /// this (`σ̂²` the robust step-noise variance from second differences;
    /// 1.2–1.5 for pure noise, near 0 without noise). Lattice states (every
    /// kept column integer-valued, as in a grid world) are never smoothed. Every test of states,
    /// dwells, pauses, regions and times keeps the states themselves.
    /// `None`: never.
    pub denoise_ratio: Option<f64>,
    /// The moving average's width for `denoise_ratio` (odd, at least 3).
    pub denoise_width: usize,
    /// A wider average for the noisiest demonstrations: `(ρ₁, m₁)`, width
    /// `m₁` instead of `denoise_width` when the noise ratio exceeds `ρ₁`.
    /// `None`: one width.
    pub denoise_wide: Option<(f64, usize)>,
    /// When the demonstrations are noisy by `denoise_ratio`'s condition
    /// (judged before any dwell is left out), the end-dwell test's spread
    /// bound becomes `max(dwell_max_spread, c σ̂) √q`, `σ̂` the step-noise
    /// deviation: a hold's own noise scatters wider than the fixed bound.
    /// `None`: the fixed bound.
    pub denoise_dwell: Option<f64>,
    /// The merge's laws see the smoothed series too (`denoise_ratio`);
    /// otherwise only the window features do.
    pub denoise_merge: bool,
    /// The window features see the smoothed series too (`denoise_ratio`);
    /// otherwise only the merge's laws do.
    pub denoise_features: bool,
    /// The time between two laws (`Some(m)`, forty-fifth round): at an
    /// intermediate region, a demonstration's time `t` that no pause or
    /// ramp test moved moves to the step `u` within `m` steps of it, between
    /// its previous and next times, where one affine law fitted to the
    /// demonstration's own steps from its previous time to `u` and another
    /// from `u` to its next time leave the smallest summed squared
    /// residuals (ties: the step nearest `t`). Each piece needs at least
    /// `2 (q + 1)` steps for `q` kept columns. Not on lattice states.
    /// `None`: off. Default `Some(10)`, with `two_law_quiet`,
    /// `two_law_guard` and `two_law_still` (forty-ninth round).
    pub two_law_time: Option<usize>,
    /// `two_law_time` not when the smoothing of high noise is on
    /// (`denoise_ratio`). Default on.
    pub two_law_quiet: bool,
    /// With `two_law_time` (forty-sixth round): a time moves only when it
    /// is itself a candidate (room for both pieces on its two sides), and
    /// the moved time goes through the pause test at an intermediate
    /// sub-goal (`pause_min_steps`, `arrival_radius`) as any time does.
    /// Default on.
    pub two_law_guard: bool,
    /// With `two_law_time` and `arrival_radius` (forty-seventh round): the
    /// first region's first piece starts where the demonstration has left
    /// its first state (its last step within `arrival_radius` of it), and
    /// a time does not move later when the demonstration stays within
    /// `arrival_radius` of its state there for the next 3 steps (it held).
    /// Default on.
    pub two_law_still: bool,
    /// With `two_law_time` (forty-eighth round, `Some(p)`): a time `t`
    /// moves to the split `u` only when the two laws split at `u` leave
    /// less summed squared residuals than split at `t` by at least the `p`
    /// quantile of a chi-square with `q` degrees of freedom (`q` kept
    /// columns), in units of the residual variance at `u` (its sum over
    /// its degrees of freedom): a split the noise alone prefers does not
    /// move the time. `None`: any smaller sum moves it.
    pub two_law_margin: Option<f64>,
    /// Count the last step of every demonstration as a transition.
    pub end_transitions: bool,
    /// Covariance shape of the transition-state clusters.
    pub transition_covariance: CovarianceType,
    /// Prior standard deviation of a transition-state cluster, in
    /// standardized units (the scale at which transition states count as
    /// one sub-goal).
    pub transition_prior_sd: f64,
    /// Prior mean precision `β₀` of the transition-state DP-GMM (small: the
    /// sub-goals may lie anywhere).
    pub transition_mean_precision: f64,
    /// Initialize the transition-state DP-GMM by leader clustering at this
    /// multiple of `transition_prior_sd` (`None`: k-means++ with `T` centres).
    pub transition_leader_init: Option<f64>,
    /// `transition_prior_sd` when the clustering keeps a single column:
    /// the sub-goals of a one-dimensional path lie on one line, closer
    /// together in standardized units than those of a path in the plane.
    /// `None`: `transition_prior_sd`.
    pub transition_prior_sd_1d: Option<f64>,
    /// Time split of state clusters.
    pub time_split: TimeSplit,
    /// Pruning fraction ρ: keep a cluster holding transitions of at least
    /// this share of the demonstrations. `None`: chosen from the number of
    /// demonstrations `n` as `clamp(1 − 1/n, 0.5, 0.8)`, with at least
    /// `min(2, n)` demonstrations.
    pub prune: Option<f64>,
    /// Split a state cluster by the transitions' times as a share of their
    /// demonstration's length (×100), not in steps: demonstrations of
    /// different speeds reach one sub-goal at different steps.
    pub time_split_normalized: bool,
    /// `time_split_normalized` when the clustering keeps a single column
    /// (one-dimensional positions revisit values, and the split by steps
    /// then cuts a region's transitions into groups by speed).
    pub time_split_normalized_1d: bool,
    /// One representative transition per demonstration per region (the one
    /// closest to the region's centre); otherwise all transitions shape the region.
    pub representative: bool,
    /// In a cluster that holds a demonstration's last step (the end
    /// transition), that step is the demonstration's representative: every
    /// demonstration ends at the task's goal, and a one-dimensional position
    /// that passes the goal's value on the way puts earlier transitions in
    /// the goal's cluster.
    pub end_representative: bool,
    /// `end_representative` when the clustering keeps a single column.
    pub end_representative_1d: bool,
    /// When the clustering keeps a single column, each demonstration's
    /// representative in a cluster is its member where it moves slowest
    /// against its own recent speed (the slowdown test's step share; ties
    /// to the member nearer the centre), not the member nearest the centre:
    /// a one-dimensional position passes a sub-goal's value on the way to
    /// others.
    pub slow_representative_1d: bool,
    /// In one dimension (a single kept column), a region other than the
    /// last is left out when, at its representatives' times, the median step
    /// length is more than this share of the largest step over the
    /// `ARRIVAL_PEAK_STEPS` steps before: the demonstrations do not slow
    /// down there (a speed change inside a segment, not an arrival).
    /// `None`: off.
    pub arrival_slowdown_1d: Option<f64>,
    /// `arrival_slowdown_1d` when the clustering keeps two or more columns,
    /// with the step's Euclidean length on the kept columns. `None`: off.
    pub arrival_slowdown_nd: Option<f64>,
    /// Steps either side of a region's time over which the slowdown tests
    /// (`arrival_slowdown_1d`, `arrival_slowdown_nd`) take the smallest
    /// step: a reported time may be a few steps off the arrival, or the
    /// departure of a pause.
    pub arrival_slowdown_near: usize,
    /// Report a demonstration's own detected transition for a region, else its
    /// first entry into the region; otherwise always the first entry.
    pub own_transitions: bool,
    /// Test a demonstration's entry into a region (and its closest approach)
    /// on the columns the clustering kept, not on every column: a dropped
    /// column (constant, pure noise, velocity) says nothing about where a
    /// sub-goal is.
    pub entry_kept_columns: bool,
    /// Choose each demonstration's representatives in task order: one
    /// transition per region with increasing times, closest to the regions'
    /// centres in total, instead of the closest one per region on its own.
    pub ordered_representatives: bool,
    /// Ridge added to region covariances, relative to each column's pooled variance.
    pub region_ridge: f64,
    /// Membership probability of a region (its chi-square threshold).
    pub region_probability: f64,
    /// Leave out the dwell at the start and at the end of every
    /// demonstration (a run of at least `dwell_min_steps` states within
    /// `dwell_radius` noise deviations of the held state) before clustering,
    /// so that holding still neither adds a region nor moves a time; the
    /// arrival at the last sub-goal is then the last step before the dwell.
    /// Exact repeats of the first and last state are always left out.
    pub trim_dwell: bool,
    /// Radius of a dwell in units of the deviation `√Σσ_j²` of the held
    /// states around their centre.
    pub dwell_radius: f64,
    /// Number of states at an end that must hold still for a dwell.
    pub dwell_min_steps: usize,
    /// Largest drift of those states, the distance between the means of
    /// their first and last thirds in units of their deviation, for them to
    /// count as holding still (a steady drift gives about 2.3).
    pub dwell_max_trend: f64,
    /// The same bound for each demonstration once the median of all of
    /// them is below `dwell_max_trend` (default 100: no bound in effect,
    /// the median test alone decides; measured in `docs/SEGMENTATION.md`).
    pub dwell_max_trend_each: f64,
    /// The last `dwell_min_steps` states of a demonstration also count as
    /// holding still, for both drift tests, when their absolute drift (the
    /// distance between the means of their first and last thirds,
    /// standardized kept columns) is at most this share of
    /// `arrival_radius`: at a very low noise a hold's own settling towards
    /// the sub-goal is larger than the noise, yet small beside the ball the
    /// arrival is found in. `None`: the drift in deviations alone.
    pub dwell_max_drift: Option<f64>,
    /// Leave out the dwell at the start too (with `trim_dwell`).
    pub dwell_start: bool,
    /// Largest radius of a dwell (`dwell_radius` × the held states'
    /// deviation), as a share of the spread `√q` of the `q` standardized kept
    /// columns: slow motion over a larger area is not a dwell.
    pub dwell_max_spread: f64,
    /// The spread bound at the end applies to the median deviation of all
    /// demonstrations' end states (as the drift test does), and to each
    /// one's deviation divided by this factor: a hold noisier than the
    /// others is still a hold, a wide motion is not. `None`: to each one's
    /// own deviation.
    pub dwell_spread_each: Option<f64>,
    /// The arrival at the last sub-goal, when the demonstrations dwell at
    /// the end: the first step within this distance (standardized kept
    /// columns) of the dwell's centre, instead of the first step of the
    /// still run. `None`: the still run's first step.
    pub arrival_radius: Option<f64>,
    /// A demonstration pauses at an intermediate sub-goal when at least this
    /// many states up to its time there stay within `arrival_radius / 2` of
    /// their centre; its time is then the arrival, the first step within
    /// `arrival_radius` of that centre. `None`: no such test.
    pub pause_min_steps: Option<usize>,
    /// Widen the end arrival radius to this many deviations `s` of the
    /// demonstration's end dwell (`max(arrival_radius, f · s)`): a noisy
    /// hold is reached when the state comes within its spread. `None`: the
    /// fixed `arrival_radius`.
    pub arrival_noise: Option<f64>,
    /// Decide the dwell at the start for each demonstration on its own
    /// (leaving a still start has no arrival to misplace); otherwise as at the end.
    pub dwell_start_each: bool,
    /// Number of states at the start that must hold still for a dwell there.
    pub dwell_start_steps: usize,
    /// Seed of every random choice.
    pub seed: u64,
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams {
            window: 2,
            anchor: WindowAnchor::End,
            representation: Representation::Differences,
            standardize: true,
            drop_velocity_columns: true,
            velocity_r2: 0.9999,
            drop_white_columns: true,
            white_autocorrelation: 0.5,
            kernel: Kernel::Linear,
            kpca_components: None,
            kpca_exact_max: 600,
            kpca_landmarks: 300,
            truncation: 20,
            concentration: 1.0,
            estimate_concentration: true,
            concentration_shape: 1.0,
            concentration_rate: 1.0,
            dof: Dof::DPlus2,
            weight_mass: 1.0,
            tol: 1e-3,
            max_iter: 300,
            seed_ensemble: 3,
            seed_ensemble_lattice: false,
            smooth_single_flips: true,
            merge: true,
            merge_threshold: 4.0,
            merge_leverage: true,
            merge_union: Some(0.5),
            merge_union_each: Some(8.0),
            merge_union_each_noisy: true,
            merge_union_each_ratio: Some(0.56),
            merge_variance: MergeVariance::Pair,
            merge_context: 3,
            merge_order: 1,
            pause_after_ramp: Some(3.0),
            pause_after_ramp_start: Some((0.25, 0.3)),
            end_arrival_smooth: None,
            end_arrival_smooth_time_only: false,
            merge_smooth_pass: Some((0.9, 0.4)),
            merge_smooth_pass_turns: Some(0.5),
            merge_smooth_pass_places: 2,
            merge_fixed_point: Some(0.7),
            merge_fixed_point_damping: Some((0.03, false)),
            two_law_time: Some(10),
            two_law_quiet: true,
            two_law_guard: true,
            two_law_still: true,
            two_law_margin: None,
            denoise_ratio: Some(0.8),
            denoise_width: 3,
            denoise_wide: Some((1.0, 7)),
            denoise_min_segment: Some(5),
            denoise_dwell: Some(6.0),
            denoise_merge: true,
            denoise_features: true,
            end_transitions: true,
            transition_covariance: CovarianceType::Spherical,
            transition_prior_sd: 0.5,
            transition_mean_precision: 1e-3,
            transition_leader_init: Some(1.0),
            transition_prior_sd_1d: Some(0.3),
            time_split: TimeSplit::Revisit,
            prune: None,
            time_split_normalized: false,
            time_split_normalized_1d: true,
            representative: true,
            end_representative: false,
            end_representative_1d: true,
            slow_representative_1d: true,
            arrival_slowdown_1d: Some(0.2),
            arrival_slowdown_nd: None,
            arrival_slowdown_near: 2,
            own_transitions: true,
            entry_kept_columns: false,
            ordered_representatives: false,
            region_ridge: 0.01,
            region_probability: 0.95,
            trim_dwell: true,
            dwell_radius: 3.0,
            dwell_min_steps: 8,
            dwell_max_trend: 1.8,
            dwell_max_trend_each: 100.0,
            dwell_max_drift: Some(0.25),
            dwell_start: true,
            dwell_max_spread: 0.2,
            dwell_spread_each: Some(1.5),
            arrival_radius: Some(0.12),
            pause_min_steps: Some(10),
            arrival_noise: Some(1.5),
            dwell_start_each: true,
            dwell_start_steps: 8,
            seed: 0,
        }
    }
}

#[cfg(test)]
mod tests;
