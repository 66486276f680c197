//! The committed fixtures' specifications and the development suites.
use super::*;

/// A named case of the committed fixture suite.
#[derive(Clone, Debug)]
pub struct NamedSpec {
    /// Folder name under `fixtures/synthetic/`.
    pub name: &'static str,
    /// The spec.
    pub spec: SyntheticSpec,
}

/// The committed fixture suite (`fixtures/synthetic/`): 3–20 demonstrations,
/// 2–5 sub-goals, low and high noise, 2–6 columns including pure-noise,
/// constant and velocity columns, time warps, linear and arc dynamics.
pub fn fixture_specs() -> Vec<NamedSpec> {
    let base = SyntheticSpec::default();
    let c = |name, spec: SyntheticSpec| NamedSpec { name, spec };
    vec![
        c(
            "lin-3x2",
            SyntheticSpec {
                demos: 3,
                subgoals: 2,
                seed: 101,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                seed: 102,
                ..base.clone()
            },
        ),
        c(
            "lin-5x4-noisy",
            SyntheticSpec {
                demos: 5,
                subgoals: 4,
                noise: 0.015,
                seed: 103,
                ..base.clone()
            },
        ),
        c(
            "lin-20x3",
            SyntheticSpec {
                demos: 20,
                subgoals: 3,
                seed: 104,
                ..base.clone()
            },
        ),
        c(
            "lin-8x5",
            SyntheticSpec {
                demos: 8,
                subgoals: 5,
                seed: 105,
                ..base.clone()
            },
        ),
        c(
            "lin-10x2-noisy",
            SyntheticSpec {
                demos: 10,
                subgoals: 2,
                noise: 0.02,
                seed: 106,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3-noisecol",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                noise_columns: 1,
                seed: 107,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3-const",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                constant_columns: 1,
                noise_columns: 1,
                seed: 108,
                ..base.clone()
            },
        ),
        c(
            "lin-5x3-vel",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                velocity_columns: true,
                seed: 109,
                ..base.clone()
            },
        ),
        c(
            "lin-6x4-warp",
            SyntheticSpec {
                demos: 6,
                subgoals: 4,
                time_warp: 0.35,
                seed: 110,
                ..base.clone()
            },
        ),
        c(
            "lin-4x3-all",
            SyntheticSpec {
                demos: 4,
                subgoals: 3,
                noise: 0.012,
                noise_columns: 1,
                constant_columns: 1,
                velocity_columns: true,
                time_warp: 0.3,
                seed: 111,
                ..base.clone()
            },
        ),
        c(
            "lin3d-5x3",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                position_dims: 3,
                seed: 112,
                ..base.clone()
            },
        ),
        c(
            "arc-5x3",
            SyntheticSpec {
                demos: 5,
                subgoals: 3,
                dynamics: Dynamics::Arc,
                seed: 113,
                ..base.clone()
            },
        ),
        c(
            "arc-6x4-warp",
            SyntheticSpec {
                demos: 6,
                subgoals: 4,
                dynamics: Dynamics::Arc,
                time_warp: 0.3,
                noise_columns: 1,
                seed: 114,
                ..base.clone()
            },
        ),
        c(
            "arc-4x2-noisy",
            SyntheticSpec {
                demos: 4,
                subgoals: 2,
                dynamics: Dynamics::Arc,
                noise: 0.012,
                seed: 115,
                ..base
            },
        ),
    ]
}

/// A seeded random suite of `n` cases for measuring the pipeline (distinct
/// seeds from the fixtures): the same ranges as the fixtures.
pub fn random_suite(n: usize, seed: u64) -> Vec<SyntheticSpec> {
    let mut rng = swirl_core::seed::rng(seed);
    (0..n)
        .map(|i| {
            let arc = rng.random::<f64>() < 0.3;
            SyntheticSpec {
                demos: [3, 4, 5, 6, 8, 10, 15, 20][rng.random_range(0..8)],
                subgoals: rng.random_range(2..=5),
                position_dims: if rng.random::<f64>() < 0.2 { 3 } else { 2 },
                dynamics: if arc { Dynamics::Arc } else { Dynamics::Linear },
                noise: if rng.random::<bool>() { 0.005 } else { 0.015 },
                noise_columns: (rng.random::<f64>() < 0.3) as usize,
                constant_columns: (rng.random::<f64>() < 0.3) as usize,
                velocity_columns: rng.random::<f64>() < 0.3,
                time_warp: if rng.random::<bool>() { 0.3 } else { 0.0 },
                seed: swirl_core::seed::derive(seed, i as u64),
                ..Default::default()
            }
        })
        .collect()
}

/// Seed of the development suite ([`development_suite`]).
pub const DEVELOPMENT_SUITE_SEED: u64 = 20_261_216;

/// A case of the development suite.
#[derive(Clone, Debug)]
pub struct SuiteCase {
    /// Index in the suite.
    pub index: usize,
    /// Held out: never used to choose a default (the odd indices).
    pub held_out: bool,
    /// The spec.
    pub spec: SyntheticSpec,
}

impl SuiteCase {
    /// A short tag: dynamics, demos × sub-goals, position dimensions, noise
    /// and the options that are on.
    pub fn tag(&self) -> String {
        let s = &self.spec;
        let mut t = format!(
            "{}{:03}-{}{}x{}-{}d-s{:.3}",
            if self.held_out { "h" } else { "d" },
            self.index,
            s.dynamics.short_name(),
            s.demos,
            s.subgoals,
            s.position_dims,
            s.noise
        );
        for (letter, _) in s.parts() {
            t.push('-');
            t.push_str(letter);
        }
        t
    }
}

/// The development suite: `n` seeded random cases (at least 100 are meant),
/// split by index into a development half (even indices, on which defaults
/// are chosen) and a held-out half (odd indices, only reported).
///
/// Each case draws independently: 3–20 demonstrations, 2–5 sub-goals, 1–4
/// position dimensions, linear feedback or (from 2 dimensions, 30%) S-curve
/// arcs, noise log-uniform in `[0.002, 0.025]` (at 0.025 the noise of a step
/// is several times the last steps of an approach), pure-noise (0–2),
/// constant and velocity columns alone or mixed, time warps, per-demonstration
/// gains and rotations, speed changes inside segments, dwell of 0–20 steps at
/// the start, 10–30 steps at the end (still or converging), pauses at
/// intermediate sub-goals, waypoint jitter.
pub fn development_suite(n: usize, seed: u64) -> Vec<SuiteCase> {
    suite(n, seed, 0.002, 12.5, None)
}

/// The seed of a second draw of [`development_suite`] (`eval_synthetic
/// --suite-b`): the same generator, 60 more development cases and a
/// held-out half no default was chosen on.
pub const SECOND_SUITE_SEED: u64 = 20_261_224;

/// The seed of [`noisy_suite`].
pub const NOISY_SUITE_SEED: u64 = 20_261_221;

/// A second development suite at high noise: every case drawn exactly as in
/// [`development_suite`], except the noise, log-uniform in `[0.025, 0.06]`
/// (at 0.06 a step's noise is about twice a noiseless step, and a switch is
/// still plain over 10–20 steps). Even indices are its development half,
/// odd indices its held-out half.
pub fn noisy_suite(n: usize, seed: u64) -> Vec<SuiteCase> {
    suite(n, seed, 0.025, 2.4, None)
}

/// The seed of [`minjerk_suite`].
pub const MINJERK_SUITE_SEED: u64 = 20_261_222;

/// A third suite, of a family no default was chosen on: every case drawn
/// as in [`development_suite`] (the same options, 3–20 demonstrations, 2–5
/// sub-goals, 1–4 position dimensions), but every segment a minimum-jerk
/// reach with a correlated tracking error ([`Dynamics::MinJerk`]), and the
/// noise log-uniform in `[0.002, 0.03]`. Even indices are its development
/// half, odd indices its held-out half.
pub fn minjerk_suite(n: usize, seed: u64) -> Vec<SuiteCase> {
    suite(n, seed, 0.002, 15.0, Some(Dynamics::MinJerk))
}

/// The suites' generator, with the noise log-uniform in `[lo, lo · ratio]`;
/// `family` replaces the draw between linear feedback and arcs (which is
/// still made, so the other draws do not move).
pub(super) fn suite(
    n: usize,
    seed: u64,
    lo: f64,
    ratio: f64,
    family: Option<Dynamics>,
) -> Vec<SuiteCase> {
    let mut rng = swirl_core::seed::rng(seed);
    (0..n)
        .map(|i| {
            let u = rng.random::<f64>();
            let position_dims = if u < 0.15 {
                1
            } else if u < 0.7 {
                2
            } else if u < 0.9 {
                3
            } else {
                4
            };
            let arc = position_dims >= 2 && rng.random::<f64>() < 0.3;
            let noise = lo * ratio.powf(rng.random::<f64>());
            let noise_columns = if rng.random::<f64>() < 0.35 {
                rng.random_range(1..=2)
            } else {
                0
            };
            let constant_columns = (rng.random::<f64>() < 0.3) as usize;
            let velocity_columns = rng.random::<f64>() < 0.3;
            let time_warp = if rng.random::<bool>() {
                0.1 + 0.3 * rng.random::<f64>()
            } else {
                0.0
            };
            let demo_gain_spread = if rng.random::<bool>() { 0.2 } else { 0.0 };
            let demo_rotation_spread = if rng.random::<bool>() { 0.3 } else { 0.0 };
            let speed_change = if rng.random::<f64>() < 0.4 { 0.5 } else { 0.0 };
            let start_hold_spread = if rng.random::<bool>() { 20 } else { 0 };
            let end_dwell = rng.random::<f64>() < 0.7;
            let hold_gain = if rng.random::<bool>() { 0.3 } else { 1.0 };
            let pause = rng.random::<f64>() < 0.3;
            let jitter = 0.01 + 0.04 * rng.random::<f64>();
            let spec = SyntheticSpec {
                demos: [3, 4, 5, 6, 8, 10, 12, 15, 20][rng.random_range(0..9)],
                subgoals: rng.random_range(2..=5),
                position_dims,
                dynamics: family.unwrap_or(if arc { Dynamics::Arc } else { Dynamics::Linear }),
                noise,
                noise_columns,
                constant_columns,
                velocity_columns,
                time_warp,
                demo_gain_spread,
                demo_rotation_spread,
                speed_change,
                start_hold: 0,
                start_hold_spread,
                hold: if end_dwell { 10 } else { 0 },
                hold_spread: if end_dwell { 20 } else { 0 },
                hold_gain,
                pause_probability: if pause { 0.5 } else { 0.0 },
                pause_max: if pause { 15 } else { 0 },
                jitter,
                seed: swirl_core::seed::derive(seed, i as u64),
                ..Default::default()
            };
            SuiteCase {
                index: i,
                held_out: i % 2 == 1,
                spec,
            }
        })
        .collect()
}
