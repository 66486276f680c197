//! Measure Phase I variants against ground truth on synthetic cases.
//!
//! ```text
//! cargo run --release -p swirl-segment --example eval_synthetic -- --suite [--dev | --held-out] [--brief] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --suite-b [--dev | --held-out] [--brief] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --suite-seed N [--dev | --held-out] [--brief] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --noisy-suite --draw N [--brief] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --noisy-suite [--dev | --held-out] [--brief] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --minjerk-suite [--dev | --held-out] [--brief] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --suite --dev --brief --seeds 5 [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --suite --dev --brief --seeds 5 --by-feature [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --noise-probe [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --fixtures [--verbose] [VARIANT ...]
//! cargo run --release -p swirl-segment --example eval_synthetic -- --random N [--verbose] [VARIANT ...]
//! ```
//!
//! `--suite` is the development suite (`synthetic::development_suite`, 120
//! cases): its development half (even indices, where defaults are chosen)
//! and its held-out half (odd indices, reported only), each with its mean
//! F1, right-k count and one line per case (`--suite-b`: a second draw of
//! the same generator, `SECOND_SUITE_SEED`; `--suite-seed N`: a draw at
//! the seed `N`; `--draw N`: the chosen suite's generator at the seed `N`;
//! `--brief`: summaries only;
//! `--dev` / `--held-out`: one half). `--fixtures` uses the committed
//! fixture specs, `--random N` the older random suite of `N` cases.
//! Variants: `plain`, the cumulative steps `+merge`, `+diff`, `+velocity`,
//! `+white`, `+own`, `+spherical`, `+end`, `+repr`, `+trunc20` (= `default`),
//! leave-one-out variants (see `variant`), and `field=JSON`: the defaults
//! with one field of `SegmentParams` set (`merge_threshold=3.2`).
//! Every variant after the first is also compared with the first, case by
//! case at every seed, on each half it ran (`| V vs REF | half | dF1 …`):
//! the mean change of F1 with its paired standard error, the case-seeds
//! whose F1 rises and falls, and those that gain and lose the right k.
//! `--by-feature`: per half and variant, over every seed, the cases with
//! and without each property of the generator (dynamics, dimensions,
//! number of sub-goals and of demonstrations, each optional part such as
//! pauses) and the share of the half's F1 loss in the cases with it: where
//! the errors are.
use swirl_core::{Demonstration, as_dyn};
use swirl_segment::dpgmm::CovarianceType;
use swirl_segment::synthetic::{
    DEVELOPMENT_SUITE_SEED, Dynamics, SPEC_PARTS, SyntheticSpec, development_suite, fixture_specs,
    generate, random_suite,
};
use swirl_segment::{Dof, Kernel, Representation, SegmentParams, TimeSplit, TscSegmenter, score};

/// A variant by name; `A&B` is `A` with every field `B` changes from the
/// defaults changed as in `B` (rows of a round combined).
fn variant(name: &str) -> Option<SegmentParams> {
    let Some((a, b)) = name.split_once('&') else {
        return one_variant(name);
    };
    let base = serde_json::to_value(SegmentParams::default()).ok()?;
    let mut out = serde_json::to_value(variant(a)?).ok()?;
    let b = serde_json::to_value(variant(b)?).ok()?;
    for (k, v) in b.as_object()? {
        if base.get(k) != Some(v) {
            out.as_object_mut()?.insert(k.clone(), v.clone());
        }
    }
    serde_json::from_value(out).ok()
}

fn one_variant(name: &str) -> Option<SegmentParams> {
    // `field=JSON`: the defaults with one field set (`merge_threshold=3.2`,
    // `merge_smooth_pass=[0.85,0.4]`, `pause_min_steps=null`).
    if let Some((field, value)) = name.split_once('=') {
        return SegmentParams::default().with_field(field, value).ok();
    }
    let plain = SegmentParams::plain();
    let merge = SegmentParams {
        merge: true,
        ..plain.clone()
    };
    let diff = SegmentParams {
        representation: Representation::Differences,
        ..merge.clone()
    };
    let vel = SegmentParams {
        drop_velocity_columns: true,
        ..diff.clone()
    };
    let white = SegmentParams {
        drop_white_columns: true,
        ..vel.clone()
    };
    let own = SegmentParams {
        own_transitions: true,
        ..white.clone()
    };
    let sph = SegmentParams {
        transition_covariance: CovarianceType::Spherical,
        time_split: TimeSplit::Revisit,
        ..own.clone()
    };
    let end = SegmentParams {
        end_transitions: true,
        ..sph.clone()
    };
    let repr = SegmentParams {
        representative: true,
        ..end.clone()
    };
    let d = SegmentParams::default();
    Some(match name {
        "plain" => plain,
        "+merge" => merge,
        "+diff" => diff,
        "+velocity" => vel,
        "+white" => white,
        "+own" => own,
        "+spherical" => sph,
        "+end" => end,
        "+repr" => repr,
        "+trunc20" | "default" => d,
        "-merge" => SegmentParams { merge: false, ..d },
        "-end" => SegmentParams {
            end_transitions: false,
            ..d
        },
        "-white" => SegmentParams {
            drop_white_columns: false,
            ..d
        },
        "-velocity" => SegmentParams {
            drop_velocity_columns: false,
            ..d
        },
        "-diff" => SegmentParams {
            representation: Representation::Stacked,
            ..d
        },
        "-repr" => SegmentParams {
            representative: false,
            ..d
        },
        "+entrykept" => SegmentParams {
            entry_kept_columns: true,
            ..d
        },
        "mv-initial" => SegmentParams {
            merge_variance: swirl_segment::MergeVariance::Initial,
            ..d
        },
        "mv-smaller" => SegmentParams {
            merge_variance: swirl_segment::MergeVariance::Smaller,
            ..d
        },
        "+ordered" => SegmentParams {
            ordered_representatives: true,
            ..d
        },
        "-own" => SegmentParams {
            own_transitions: false,
            ..d
        },
        "-spherical" => SegmentParams {
            transition_covariance: CovarianceType::Full,
            ..d
        },
        "timealways" => SegmentParams {
            time_split: TimeSplit::Always,
            ..d
        },
        "dof2d1" => SegmentParams {
            dof: Dof::TwoDPlus1,
            ..d
        },
        "trunc50" => SegmentParams {
            truncation: 50,
            ..d
        },
        "rho0.6" => SegmentParams {
            prune: Some(0.6),
            ..d
        },
        "rho0.8" => SegmentParams {
            prune: Some(0.8),
            ..d
        },
        "rho0.9" => SegmentParams {
            prune: Some(0.9),
            ..d
        },
        "alpha0.1" => SegmentParams {
            concentration: 0.1,
            estimate_concentration: false,
            ..d
        },
        "alpha10" => SegmentParams {
            concentration: 10.0,
            estimate_concentration: false,
            ..d
        },
        "mass0.9" => SegmentParams {
            weight_mass: 0.9,
            ..d
        },
        "rbf" => SegmentParams {
            kernel: Kernel::Rbf { gamma: None },
            ..d
        },
        "w3" => SegmentParams { window: 3, ..d },
        "w1" => SegmentParams { window: 1, ..d },
        "centre" => SegmentParams {
            anchor: swirl_segment::WindowAnchor::Centre,
            ..d
        },
        "thr2" => SegmentParams {
            merge_threshold: 2.0,
            ..d
        },
        "thr8" => SegmentParams {
            merge_threshold: 8.0,
            ..d
        },
        "thr16" => SegmentParams {
            merge_threshold: 16.0,
            ..d
        },
        "ctx1" => SegmentParams {
            merge_context: 1,
            ..d
        },
        "ctx5" => SegmentParams {
            merge_context: 5,
            ..d
        },
        "tsd0.05" => SegmentParams {
            transition_prior_sd: 0.05,
            ..d
        },
        "tsd0.2" => SegmentParams {
            transition_prior_sd: 0.2,
            ..d
        },
        "tsd0.3" => SegmentParams {
            transition_prior_sd: 0.3,
            ..d
        },
        "tsd0.5" => SegmentParams {
            transition_prior_sd: 0.5,
            ..d
        },
        "tsd0.7" => SegmentParams {
            transition_prior_sd: 0.7,
            ..d
        },
        "tsd1" => SegmentParams {
            transition_prior_sd: 1.0,
            ..d
        },
        "-leverage" => SegmentParams {
            merge_leverage: false,
            ..d
        },
        "thr1" => SegmentParams {
            merge_threshold: 1.0,
            ..d
        },
        "thr3" => SegmentParams {
            merge_threshold: 3.0,
            ..d
        },
        "thr6" => SegmentParams {
            merge_threshold: 6.0,
            ..d
        },
        "ctx8" => SegmentParams {
            merge_context: 8,
            ..d
        },
        "ctx12" => SegmentParams {
            merge_context: 12,
            ..d
        },
        "ctx8-lev" => SegmentParams {
            merge_context: 8,
            merge_leverage: false,
            ..d
        },
        "ctx8-thr3" => SegmentParams {
            merge_context: 8,
            merge_threshold: 3.0,
            ..d
        },
        "ctx8-thr6" => SegmentParams {
            merge_context: 8,
            merge_threshold: 6.0,
            ..d
        },
        "u0.1" => SegmentParams {
            merge_union: Some(0.1),
            ..d
        },
        "u0.25" => SegmentParams {
            merge_union: Some(0.25),
            ..d
        },
        "u0.5" => SegmentParams {
            merge_union: Some(0.5),
            ..d
        },
        "before" => SegmentParams {
            trim_dwell: false,
            ..d
        },
        "u1" => SegmentParams {
            merge_union: Some(1.0),
            ..d
        },
        "u1.5" => SegmentParams {
            merge_union: Some(1.5),
            ..d
        },
        "u0.75-sp1000" => SegmentParams {
            merge_union: Some(0.75),
            dwell_max_spread: 1000.0,
            ..d
        },
        "u2" => SegmentParams {
            merge_union: Some(2.0),
            ..d
        },
        "u0.75" => SegmentParams {
            merge_union: Some(0.75),
            ..d
        },
        "-union" => SegmentParams {
            merge_union: None,
            ..d
        },
        "u0.25-ctx5" => SegmentParams {
            merge_union: Some(0.25),
            merge_context: 5,
            ..d
        },
        "u0.5-ctx5" => SegmentParams {
            merge_union: Some(0.5),
            merge_context: 5,
            ..d
        },
        "-leader" => SegmentParams {
            transition_leader_init: None,
            ..d
        },
        "leader0.5" => SegmentParams {
            transition_leader_init: Some(0.5),
            ..d
        },
        "leader2" => SegmentParams {
            transition_leader_init: Some(2.0),
            ..d
        },
        "tol1e-4" => SegmentParams { tol: 1e-4, ..d },
        "tol1e-3" => SegmentParams { tol: 1e-3, ..d },
        "-dwell" => SegmentParams {
            trim_dwell: false,
            ..d
        },
        "-spread-each" => SegmentParams {
            dwell_spread_each: None,
            ..d
        },
        v if v.starts_with("se") && !v.starts_with("seed") => SegmentParams {
            dwell_spread_each: Some(v[2..].parse().ok()?),
            ..d
        },
        "+tnorm" => SegmentParams {
            time_split_normalized: true,
            ..d
        },
        "-pause" => SegmentParams {
            pause_min_steps: None,
            ..d
        },
        "-pramp" => SegmentParams {
            pause_after_ramp: None,
            ..d
        },
        v if v.starts_with("pm") => SegmentParams {
            pause_min_steps: Some(v[2..].parse().ok()?),
            ..d
        },
        "round2" => SegmentParams {
            arrival_radius: None,
            dwell_spread_each: None,
            pause_min_steps: None,
            merge_fixed_point: None,
            ..d
        },
        "round3" => SegmentParams {
            arrival_noise: None,
            time_split_normalized_1d: false,
            end_representative_1d: false,
            arrival_slowdown_1d: None,
            merge_fixed_point: Some(0.5),
            ..d
        },
        "-arrival" => SegmentParams {
            arrival_radius: None,
            ..d
        },
        v if v.starts_with("ts") && !v.starts_with("tsd") => SegmentParams {
            transition_prior_sd: v[2..].parse().ok()?,
            ..d
        },
        "-fixedpoint" => SegmentParams {
            merge_fixed_point: None,
            ..d
        },
        v if v.starts_with("fp") && !v.starts_with("fpd") => SegmentParams {
            merge_fixed_point: Some(v[2..].parse().ok()?),
            ..d
        },
        "-arrival-noise" => SegmentParams {
            arrival_noise: None,
            ..d
        },
        "round4" => SegmentParams {
            time_split_normalized_1d: false,
            end_representative_1d: false,
            arrival_slowdown_1d: None,
            merge_fixed_point: Some(0.5),
            ..d
        },
        "-tnorm1d" => SegmentParams {
            time_split_normalized_1d: false,
            ..d
        },
        "+endrep" => SegmentParams {
            end_representative: true,
            ..d
        },
        "-endrep1d" => SegmentParams {
            end_representative_1d: false,
            ..d
        },
        "-slow1d" => SegmentParams {
            arrival_slowdown_1d: None,
            ..d
        },
        v if v.starts_with("slownd") => SegmentParams {
            arrival_slowdown_nd: Some(v[6..].parse().ok()?),
            ..d
        },
        v if v.starts_with("slownear") => SegmentParams {
            arrival_slowdown_near: v[8..].parse().ok()?,
            ..d
        },
        v if v.starts_with("slow1d") => SegmentParams {
            arrival_slowdown_1d: Some(v[6..].parse().ok()?),
            ..d
        },
        v if v.starts_with("an") => SegmentParams {
            arrival_noise: Some(v[2..].parse().ok()?),
            ..d
        },
        v if v.starts_with("ar") => SegmentParams {
            arrival_radius: Some(v[2..].parse().ok()?),
            ..d
        },
        v if v.starts_with("dr") => SegmentParams {
            dwell_radius: v[2..].parse().ok()?,
            ..d
        },
        v if v.starts_with("dn") => SegmentParams {
            dwell_min_steps: v[2..].parse().ok()?,
            ..d
        },
        "-start" => SegmentParams {
            dwell_start: false,
            ..d
        },
        v if v.starts_with("sp") => SegmentParams {
            dwell_max_spread: v[2..].parse().ok()?,
            ..d
        },
        "-start-each" => SegmentParams {
            dwell_start_each: false,
            ..d
        },
        v if v.starts_with("ds") => SegmentParams {
            dwell_start_steps: v[2..].parse().ok()?,
            ..d
        },
        v if v.starts_with("de") => SegmentParams {
            dwell_max_trend_each: v[2..].parse().ok()?,
            ..d
        },
        "-nwide" => SegmentParams {
            denoise_wide: None,
            ..d
        },
        v if v.starts_with("nwide") => {
            let (r, w) = v[5..].split_once('w')?;
            SegmentParams {
                denoise_wide: Some((r.parse().ok()?, w.parse().ok()?)),
                ..d
            }
        }
        v if v.starts_with("nmerge") => SegmentParams {
            denoise_features: false,
            denoise_width: v[6..].parse().ok()?,
            ..d
        },
        v if v.starts_with("nfeat") => SegmentParams {
            denoise_merge: false,
            denoise_width: v[5..].parse().ok()?,
            ..d
        },
        v if v.starts_with("edrift") => SegmentParams {
            dwell_max_drift: Some(v[6..].parse().ok()?),
            ..d
        },
        "-pass" => SegmentParams {
            merge_smooth_pass: None,
            ..d
        },
        "+order2-mvinit" => SegmentParams {
            merge_order: 2,
            merge_variance: swirl_segment::MergeVariance::Initial,
            ..d
        },
        "+order2" => SegmentParams {
            merge_order: 2,
            ..d
        },
        "-ue" => SegmentParams {
            merge_union_each: None,
            ..d
        },
        "-ndwell" => SegmentParams {
            denoise_dwell: None,
            ..d
        },
        v if v.starts_with("ndwell") => SegmentParams {
            denoise_dwell: Some(v[6..].parse().ok()?),
            ..d
        },
        "-noisy" => SegmentParams {
            denoise_ratio: None,
            ..d
        },
        v if v.starts_with("noisy") => {
            let (r, w) = v[5..].split_once('w')?;
            SegmentParams {
                denoise_ratio: Some(r.parse().ok()?),
                denoise_width: w.parse().ok()?,
                ..d
            }
        }
        // `r48`: the defaults before the forty-ninth round (no two-law
        // time, the per-demonstration union test from the noise ratio 0.7).
        "r48" => SegmentParams {
            two_law_time: None,
            two_law_quiet: false,
            two_law_guard: false,
            two_law_still: false,
            merge_union_each_ratio: Some(0.7),
            ..d
        },
        // `uer0.6`: the per-demonstration union test also above the noise
        // ratio 0.6, below the smoothing's gate.
        "-uer" => SegmentParams {
            merge_union_each_ratio: None,
            ..d
        },
        v if v.starts_with("uer") => SegmentParams {
            merge_union_each_ratio: Some(v[3..].parse().ok()?),
            ..d
        },
        v if v.starts_with("uea") => SegmentParams {
            merge_union_each: Some(v[3..].parse().ok()?),
            merge_union_each_noisy: false,
            ..d
        },
        v if v.starts_with("uen") => SegmentParams {
            merge_union_each: Some(v[3..].parse().ok()?),
            merge_union_each_noisy: true,
            ..d
        },
        v if v.starts_with("ue") => SegmentParams {
            merge_union_each: Some(v[2..].parse().ok()?),
            ..d
        },
        "-slowrep1d" => SegmentParams {
            slow_representative_1d: false,
            ..d
        },
        "-tsd1d" => SegmentParams {
            transition_prior_sd_1d: None,
            ..d
        },
        v if v.starts_with("tsd1d") => SegmentParams {
            transition_prior_sd_1d: Some(v[5..].parse().ok()?),
            ..d
        },
        // `seed7`: the defaults with another Phase I seed (how much of a
        // half's score is the seed's).
        v if v.starts_with("seed") => SegmentParams {
            seed: v[4..].parse().ok()?,
            ..d
        },
        // `ens5`: the pipeline at five seeds, the most common number of
        // regions kept.
        // `ens3-nl`: not on lattice states.
        v if v.starts_with("ens") => {
            let (n, lattice) = match v[3..].strip_suffix("-nl") {
                Some(n) => (n, false),
                None => (&v[3..], true),
            };
            SegmentParams {
                seed_ensemble: n.parse().ok()?,
                seed_ensemble_lattice: lattice,
                ..d
            }
        }
        // `mt3.5`: the merge threshold; `mu0.6`: the union test's allowance.
        v if v.starts_with("mt") => SegmentParams {
            merge_threshold: v[2..].parse().ok()?,
            ..d
        },
        v if v.starts_with("mu") => SegmentParams {
            merge_union: Some(v[2..].parse().ok()?),
            ..d
        },
        "-fpd" => SegmentParams {
            merge_fixed_point_damping: None,
            ..d
        },
        // `fpd0.01`: the damped fixed point where the exact one is missing;
        // `fpd0.01a`: for every law.
        v if v.starts_with("fpd") => {
            let (l, always) = match v[3..].strip_suffix('a') {
                Some(l) => (l, true),
                None => (&v[3..], false),
            };
            SegmentParams {
                merge_fixed_point_damping: Some((l.parse().ok()?, always)),
                ..d
            }
        }
        // `dms5`: `min_segment` 5 at high noise only.
        v if v.starts_with("dms") => SegmentParams {
            denoise_min_segment: Some(v[3..].parse().ok()?),
            ..d
        },
        v if v.starts_with("dt") => SegmentParams {
            dwell_max_trend: v[2..].parse().ok()?,
            ..d
        },
        _ => return None,
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut random = 40;
    let mut fixtures = false;
    let mut split = false;
    let mut which = Suite::Development;
    // Another draw of the chosen suite's generator (`--draw N`).
    let mut draw: Option<u64> = None;
    let mut probe = false;
    let mut halves = (true, true);
    let mut brief = false;
    let mut verbose = false;
    let mut seeds = 1u64;
    let mut by_feature = false;
    let mut names = Vec::new();
    // A bad argument is one line and exit status 2, not a panic.
    let usage = |what: String| -> ! {
        eprintln!(
            "eval_synthetic: {what} (usage: the top of crates/swirl-segment/examples/eval_synthetic.rs)"
        );
        std::process::exit(2)
    };
    let count = |args: &[String], i: usize, flag: &str| -> u64 {
        match args.get(i).map(|v| v.parse::<u64>()) {
            Some(Ok(n)) => n,
            _ => usage(format!("{flag} needs a whole number")),
        }
    };
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--random" => {
                i += 1;
                random = count(&args, i, "--random") as usize;
            }
            "--suite" => split = true,
            "--noise-probe" => probe = true,
            "--suite-b" => {
                split = true;
                which = Suite::Second;
            }
            "--suite-seed" => {
                i += 1;
                split = true;
                draw = Some(count(&args, i, "--suite-seed"));
            }
            "--draw" => {
                i += 1;
                draw = Some(count(&args, i, "--draw"));
            }
            "--noisy-suite" => {
                split = true;
                which = Suite::Noisy;
            }
            "--minjerk-suite" => {
                split = true;
                which = Suite::MinJerk;
            }
            "--dev" => halves = (true, false),
            "--held-out" => halves = (false, true),
            "--brief" => brief = true,
            "--fixtures" => fixtures = true,
            "--verbose" => verbose = true,
            "--by-feature" => by_feature = true,
            "--seeds" => {
                i += 1;
                seeds = count(&args, i, "--seeds");
            }
            v if v.starts_with("--") => usage(format!("unknown flag `{v}`")),
            v => names.push(v.to_string()),
        }
        i += 1;
    }
    for name in &names {
        match variant(name) {
            None => usage(format!("unknown variant `{name}`")),
            Some(p) => {
                if let Err(e) = p.validate() {
                    usage(format!("variant `{name}`: {e}"))
                }
            }
        }
    }
    if std::env::var_os("EVAL_BENCH").is_some() {
        for (n, t, p) in [(5, 200, 4), (20, 1000, 6)] {
            let demos = swirl_segment::synthetic::bench_demos(n, t, p, 1);
            let tol: f64 = std::env::var("EVAL_TOL").map_or(1e-5, |v| v.parse().unwrap());
            let seg = TscSegmenter::new(SegmentParams {
                tol,
                ..Default::default()
            })
            .unwrap();
            let t0 = std::time::Instant::now();
            let (f, d) = seg.window_features(&as_dyn(&demos)).unwrap();
            let t1 = t0.elapsed();
            let gm = swirl_segment::dpgmm::DpGmm::new(swirl_segment::dpgmm::DpGmmParams::default())
                .unwrap();
            let t0 = std::time::Instant::now();
            let fit = gm.fit(&f, d).unwrap();
            let t2 = t0.elapsed();
            let t0 = std::time::Instant::now();
            let s = seg.run(&as_dyn(&demos)).unwrap();
            let t3 = t0.elapsed();
            println!(
                "counts {:?}",
                fit.counts
                    .iter()
                    .map(|c| format!("{c:.2e}"))
                    .collect::<Vec<_>>()
            );
            println!(
                "{n}x{t}x{p}: features {t1:?}, dpgmm {t2:?} ({} iters, {} used), run {t3:?}, k={} {}",
                fit.elbo.len(),
                fit.effective_components,
                s.len(),
                s.diagnostics["window_dpgmm"]
            );
        }
        return;
    }
    if let Ok(sp) = std::env::var("EVAL_SPEEDS") {
        let speeds: Vec<f64> = sp.split(',').map(|v| v.parse().unwrap()).collect();
        let case = generate(&SyntheticSpec {
            demos: speeds.len(),
            subgoals: std::env::var("EVAL_K").map_or(3, |v| v.parse().unwrap()),
            speeds: Some(speeds),
            seed: std::env::var("EVAL_SEED").map_or(9, |v| v.parse().unwrap()),
            time_warp: 0.3,
            noise_columns: 1,
            constant_columns: 1,
            ..Default::default()
        })
        .unwrap();
        let s = TscSegmenter::new(SegmentParams::default())
            .unwrap()
            .run(&as_dyn(&case.demos))
            .unwrap();
        println!(
            "truth {:?}\nfound {:?}\n{}",
            case.switches, s.transitions, s.diagnostics
        );
        return;
    }
    if names.is_empty() {
        names.push("default".into());
    }
    if probe {
        noise_probe(&names);
        return;
    }
    if split {
        let which = match (draw, which) {
            (Some(seed), Suite::Development | Suite::Second) => Suite::Draw(seed),
            (Some(seed), Suite::Noisy) => Suite::NoisyDraw(seed),
            (Some(seed), Suite::MinJerk) => Suite::MinJerkDraw(seed),
            (_, w) => w,
        };
        run_split(&names, halves, (brief, verbose, by_feature), which, seeds);
        return;
    }
    let cases: Vec<(String, SyntheticSpec)> = if fixtures {
        fixture_specs()
            .into_iter()
            .map(|c| (c.name.to_string(), c.spec))
            .collect()
    } else {
        random_suite(random, 20_240_601)
            .into_iter()
            .enumerate()
            .map(|(i, s)| {
                let tag = format!(
                    "r{i:02}-{}{}x{}{}{}{}{}{}",
                    if s.dynamics == Dynamics::Arc {
                        "arc"
                    } else {
                        "lin"
                    },
                    s.demos,
                    s.subgoals,
                    if s.noise > 0.01 { "-noisy" } else { "" },
                    if s.noise_columns > 0 { "-n" } else { "" },
                    if s.constant_columns > 0 { "-c" } else { "" },
                    if s.velocity_columns { "-v" } else { "" },
                    if s.time_warp > 0.0 { "-w" } else { "" },
                );
                (tag, s)
            })
            .collect()
    };
    let generated: Vec<_> = cases
        .iter()
        .map(|(_, s)| generate(s).expect("spec"))
        .collect();
    println!("| variant | mean F1 | right count | min F1 | time (s) |");
    println!("|---|---|---|---|---|");
    for name in &names {
        let params = variant(name).unwrap_or_else(|| panic!("unknown variant {name}"));
        let seg = TscSegmenter::new(params).expect("params");
        let mut f1s = Vec::new();
        let mut right = 0;
        let start = std::time::Instant::now();
        for ((tag, spec), case) in cases.iter().zip(&generated) {
            let demos = as_dyn(&case.demos);
            let lens: Vec<usize> = case.demos.iter().map(|d| d.len()).collect();
            match seg.run(&demos) {
                Ok(s) => {
                    let sc = score::score(&s.transitions, &case.switches, &lens);
                    f1s.push(sc.f1);
                    let ok = s.len() == spec.subgoals;
                    right += ok as usize;
                    if verbose {
                        println!(
                            "  {tag:32} k={} found={} F1={:.3} P={:.2} R={:.2} {}",
                            spec.subgoals,
                            s.len(),
                            sc.f1,
                            sc.precision,
                            sc.recall,
                            {
                                let mut d = s.diagnostics.clone();
                                if let Some(o) = d.as_object_mut() {
                                    o.remove("params");
                                }
                                d
                            }
                        );
                    }
                }
                Err(e) => {
                    f1s.push(0.0);
                    println!("  {tag}: error {e}");
                }
            }
            let _ = case.demos[0].dim();
        }
        let mean = f1s.iter().sum::<f64>() / f1s.len() as f64;
        let min = f1s.iter().cloned().fold(1.0, f64::min);
        println!(
            "| {name} | {mean:.3} | {right}/{} ({:.0}%) | {min:.3} | {:.2} |",
            f1s.len(),
            100.0 * right as f64 / f1s.len() as f64,
            start.elapsed().as_secs_f64()
        );
    }
}

/// Which seeded suite `run_split` reads.
#[derive(Clone, Copy, PartialEq)]
enum Suite {
    Development,
    Second,
    /// A draw of the first suite's generator at another seed
    /// (`--suite-seed N`, `--suite --draw N`).
    Draw(u64),
    /// The noisy suite's generator at another seed (`--noisy-suite --draw N`).
    NoisyDraw(u64),
    /// The minimum-jerk suite's generator at another seed
    /// (`--minjerk-suite --draw N`).
    MinJerkDraw(u64),
    Noisy,
    MinJerk,
}

/// The mean of `x` and its standard error (0 for fewer than two values).
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n.max(1.0);
    let se = if n > 1.0 {
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
    } else {
        0.0
    };
    (mean, se)
}

/// One half's F1 and whether the number of regions is right, per case-seed.
type PerCase = (Vec<f64>, Vec<bool>);

/// The properties of a generated case that `--by-feature` groups by: its
/// dynamics, position dimensions, number of sub-goals, a band of the
/// number of demonstrations, and each optional part it was generated with
/// (the letters of its tag, `SyntheticSpec::parts`: `p` pauses, …).
fn features(s: &SyntheticSpec) -> Vec<String> {
    let mut f = vec![
        s.dynamics.short_name().to_string(),
        format!("{}d", s.position_dims),
        format!("k{}", s.subgoals),
        match s.demos {
            0..=5 => "3-5 demos",
            6..=12 => "6-12 demos",
            _ => "15-20 demos",
        }
        .to_string(),
    ];
    f.extend(s.parts().iter().map(|(l, what)| format!("{l} {what}")));
    f
}

/// `--by-feature`: for each property, the case-seeds with and without it,
/// their mean F1 and right k, and the share of the half's F1 loss
/// (`Σ (1 − F1)`) that falls in the cases with it.
fn print_by_feature(name: &str, half: &str, rows: &[(Vec<String>, f64, bool)]) {
    // In the order `features` gives them: the first four of a case are one
    // of each kind (dynamics, dimensions, sub-goals, demonstrations), then
    // its optional parts, in `SPEC_PARTS` order.
    let part = |f: &str| SPEC_PARTS.iter().position(|(l, w)| format!("{l} {w}") == f);
    let mut all: Vec<(usize, usize, &String)> = rows
        .iter()
        .flat_map(|r| {
            r.0.iter()
                .enumerate()
                .map(|(i, f)| (i.min(4), part(f).unwrap_or(0), f))
        })
        .collect();
    all.sort();
    all.dedup();
    let all = all.into_iter().map(|(_, _, f)| f);
    let loss: f64 = rows.iter().map(|r| 1.0 - r.1).sum();
    println!(
        "| {name} | {half}: feature | case-seeds with | mean F1 with | right k with | mean F1 without | right k without | share of the F1 loss |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for feat in all {
        let (with, without): (Vec<_>, Vec<_>) = rows.iter().partition(|r| r.0.contains(feat));
        let f1 = |v: &[&(Vec<String>, f64, bool)]| {
            if v.is_empty() {
                "-".to_string()
            } else {
                format!("{:.4}", v.iter().map(|r| r.1).sum::<f64>() / v.len() as f64)
            }
        };
        let k = |v: &[&(Vec<String>, f64, bool)]| {
            format!("{}/{}", v.iter().filter(|r| r.2).count(), v.len())
        };
        let share: f64 = with.iter().map(|r| 1.0 - r.1).sum::<f64>() / loss.max(1e-12);
        println!(
            "| {name} | {feat} | {} | {} | {} | {} | {} | {share:.2} |",
            with.len(),
            f1(&with),
            k(&with),
            f1(&without),
            k(&without),
        );
    }
}

/// A suite, both halves (or one), per variant.
fn run_split(
    names: &[String],
    halves: (bool, bool),
    (brief, verbose, by_feature): (bool, bool, bool),
    which: Suite,
    seeds: u64,
) {
    use swirl_segment::synthetic::{
        MINJERK_SUITE_SEED, NOISY_SUITE_SEED, SECOND_SUITE_SEED, minjerk_suite, noisy_suite,
    };
    let (suite, label, seed) = match which {
        Suite::Development => (
            development_suite(SUITE_CASES, DEVELOPMENT_SUITE_SEED),
            "development",
            DEVELOPMENT_SUITE_SEED,
        ),
        Suite::Second => (
            development_suite(SUITE_CASES, SECOND_SUITE_SEED),
            "development (second draw)",
            SECOND_SUITE_SEED,
        ),
        Suite::Draw(seed) => (
            development_suite(SUITE_CASES, seed),
            "development (another draw)",
            seed,
        ),
        Suite::Noisy => (
            noisy_suite(NOISY_SUITE_CASES, NOISY_SUITE_SEED),
            "noisy",
            NOISY_SUITE_SEED,
        ),
        Suite::MinJerk => (
            minjerk_suite(MINJERK_SUITE_CASES, MINJERK_SUITE_SEED),
            "minimum-jerk",
            MINJERK_SUITE_SEED,
        ),
        Suite::NoisyDraw(seed) => (
            noisy_suite(NOISY_SUITE_CASES, seed),
            "noisy (another draw)",
            seed,
        ),
        Suite::MinJerkDraw(seed) => (
            minjerk_suite(MINJERK_SUITE_CASES, seed),
            "minimum-jerk (another draw)",
            seed,
        ),
    };
    let generated: Vec<_> = suite
        .iter()
        .map(|c| generate(&c.spec).expect("spec"))
        .collect();
    println!(
        "{} suite: {} cases, seed {}; development half = even indices, held-out half = odd",
        label,
        suite.len(),
        seed
    );
    // The first variant's per-case F1s and right k, per half, in the order
    // every variant runs them (seeds, then cases): the reference of the
    // paired comparison.
    let mut reference: Option<(String, [PerCase; 2])> = None;
    for base in names {
        let params = variant(base).unwrap_or_else(|| panic!("unknown variant {base}"));
        // Per half, over every seed: the F1s and the right-k count.
        let mut pooled: [(Vec<f64>, usize); 2] = Default::default();
        let mut each: [PerCase; 2] = Default::default();
        // Per half, over every seed: each case-seed's properties, F1 and
        // right k (`--by-feature`).
        let mut tagged: [Vec<(Vec<String>, f64, bool)>; 2] = Default::default();
        for s in 0..seeds.max(1) {
            let name = if seeds > 1 {
                format!("{base}@{s}")
            } else {
                base.clone()
            };
            let seg = TscSegmenter::new(SegmentParams {
                seed: if seeds > 1 {
                    params.seed + s
                } else {
                    params.seed
                },
                ..params.clone()
            })
            .expect("params");
            for (held, on) in [(false, halves.0), (true, halves.1)] {
                if !on {
                    continue;
                }
                let half = if held { "held-out" } else { "development" };
                let mut f1s = Vec::new();
                let mut right = 0;
                let mut rights = Vec::new();
                let mut secs = 0.0;
                for (c, case) in suite.iter().zip(&generated).filter(|(c, _)| {
                    c.held_out == held
                        && std::env::var("EVAL_ONLY")
                            .ok()
                            .is_none_or(|v| c.tag().starts_with(&v))
                }) {
                    let demos = as_dyn(&case.demos);
                    let lens: Vec<usize> = case.demos.iter().map(|d| d.len()).collect();
                    let t0 = std::time::Instant::now();
                    let res = seg.run(&demos);
                    let dt = t0.elapsed().as_secs_f64();
                    secs += dt;
                    match res {
                        Ok(s) => {
                            let valid = s.check_against(&demos).is_ok();
                            let sc = score::score(&s.transitions, &case.switches, &lens);
                            f1s.push(if valid { sc.f1 } else { 0.0 });
                            let ok = s.len() == c.spec.subgoals;
                            right += ok as usize;
                            rights.push(ok);
                            tagged[usize::from(held)].push((
                                features(&c.spec),
                                if valid { sc.f1 } else { 0.0 },
                                ok,
                            ));
                            if !brief {
                                println!(
                                    "  {name} {half} {:44} k={} found={} F1={:.3} P={:.2} R={:.2}{} {dt:.3}s",
                                    c.tag(),
                                    c.spec.subgoals,
                                    s.len(),
                                    sc.f1,
                                    sc.precision,
                                    sc.recall,
                                    if valid { "" } else { " INVALID" },
                                );
                            }
                            if std::env::var("EVAL_DUMP").is_ok_and(|v| c.tag().starts_with(&v)) {
                                dump(&case.demos, &case.switches, &s.transitions);
                            }
                            if verbose && (!ok || sc.f1 < 0.999) {
                                println!(
                                    "    truth {:?}\n    found {:?}",
                                    case.switches, s.transitions
                                );
                                let mut d = s.diagnostics.clone();
                                if let Some(o) = d.as_object_mut() {
                                    o.remove("params");
                                }
                                println!("    {d}");
                            }
                        }
                        Err(e) => {
                            f1s.push(0.0);
                            rights.push(false);
                            tagged[usize::from(held)].push((features(&c.spec), 0.0, false));
                            println!("  {name} {half} {}: error {e}", c.tag());
                        }
                    }
                }
                let min = f1s.iter().cloned().fold(1.0, f64::min);
                // The standard error of the mean F1 over the half's cases: what
                // a difference between two variants must exceed to be more than
                // the draw of the cases.
                let (mean, se) = mean_se(&f1s);
                println!(
                    "| {name} | {half} | {mean:.3} | {right}/{} ({:.0}%) | {min:.3} | {secs:.2} | se {se:.3} |",
                    f1s.len(),
                    100.0 * right as f64 / f1s.len().max(1) as f64,
                );
                let p = &mut pooled[usize::from(held)];
                p.0.extend(&f1s);
                p.1 += right;
                let e = &mut each[usize::from(held)];
                e.0.extend(&f1s);
                e.1.extend(rights);
            }
        }
        // Over the seeds `s, s + 1, …` (`--seeds N`): every case at every
        // seed, the mean F1 to five decimals and the summed right k.
        if seeds > 1 {
            for (held, (f1s, right)) in pooled.iter().enumerate() {
                if f1s.is_empty() {
                    continue;
                }
                let half = if held == 1 { "held-out" } else { "development" };
                println!(
                    "| {base} over {seeds} seeds | {half} | {:.5} | {right}/{} |",
                    f1s.iter().sum::<f64>() / f1s.len() as f64,
                    f1s.len(),
                );
            }
        }
        if by_feature {
            for (held, rows) in tagged.iter().enumerate() {
                if !rows.is_empty() {
                    let half = if held == 1 { "held-out" } else { "development" };
                    print_by_feature(base, half, rows);
                }
            }
        }
        // Paired with the first variant, case-seed by case-seed: the mean
        // change of F1 and its standard error, the case-seeds whose F1 rises
        // / falls (by more than 1e-9), and those that gain / lose the right k.
        match &reference {
            None => reference = Some((base.clone(), each)),
            Some((rname, r)) => {
                for (held, ((f, k), (rf, rk))) in each.iter().zip(r).enumerate() {
                    if f.is_empty() || f.len() != rf.len() {
                        continue;
                    }
                    let half = if held == 1 { "held-out" } else { "development" };
                    let d: Vec<f64> = f.iter().zip(rf).map(|(a, b)| a - b).collect();
                    let (mean, se) = mean_se(&d);
                    let up = d.iter().filter(|&&x| x > 1e-9).count();
                    let down = d.iter().filter(|&&x| x < -1e-9).count();
                    let gain = k.iter().zip(rk).filter(|(a, b)| **a && !**b).count();
                    let loss = k.iter().zip(rk).filter(|(a, b)| !**a && **b).count();
                    println!(
                        "| {base} vs {rname} | {half} | dF1 {mean:+.5} (paired se {se:.5}) | F1 up {up} / down {down} of {} | right k +{gain} / -{loss} |",
                        d.len()
                    );
                }
            }
        }
    }
}

/// Cases of the development suite.
const SUITE_CASES: usize = 120;
const NOISY_SUITE_CASES: usize = 80;
const MINJERK_SUITE_CASES: usize = 80;

/// Diagnostic (`EVAL_DUMP=TAG`): per demonstration and region, the true and
/// found times and, over the steps around them, the distance of each state
/// to the state at the found time and the step length, in the position
/// columns (`x*`) standardized over the pooled states.
fn dump(demos: &[swirl_core::Trajectory], truth: &[Vec<usize>], found: &[Vec<usize>]) {
    let cols: Vec<usize> = demos[0]
        .columns()
        .map(|c| {
            c.iter()
                .enumerate()
                .filter(|(_, n)| n.starts_with('x'))
                .map(|(j, _)| j)
                .collect()
        })
        .unwrap_or_default();
    let n: usize = demos.iter().map(|d| d.len()).sum();
    let mean: Vec<f64> = cols
        .iter()
        .map(|&j| {
            demos
                .iter()
                .flat_map(|d| (0..d.len()).map(move |t| d.state(t)[j]))
                .sum::<f64>()
                / n as f64
        })
        .collect();
    let sd: Vec<f64> = cols
        .iter()
        .zip(&mean)
        .map(|(&j, m)| {
            (demos
                .iter()
                .flat_map(|d| (0..d.len()).map(move |t| (d.state(t)[j] - m).powi(2)))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        })
        .collect();
    for (i, d) in demos.iter().enumerate() {
        let z = |t: usize| -> Vec<f64> {
            cols.iter()
                .enumerate()
                .map(|(k, &j)| (d.state(t)[j] - mean[k]) / sd[k])
                .collect()
        };
        let dist = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(u, v)| (u - v).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        println!(
            "    demo {i} len {} truth {:?} found {:?}",
            d.len(),
            truth[i],
            found[i]
        );
        for (j, &f) in found[i].iter().enumerate() {
            let lo = f.saturating_sub(18);
            let hi = (f + 3).min(d.len() - 1);
            let zf = z(f);
            let s: Vec<String> = (lo..=hi)
                .map(|t| {
                    let step = if t > 0 { dist(&z(t), &z(t - 1)) } else { 0.0 };
                    format!("{t}:{:.3}/{:.3}", dist(&z(t), &zf), step)
                })
                .collect();
            println!("      r{j} found {f}: {}", s.join(" "));
        }
    }
}

/// The noise probe that prompted the ninth round (docs/SEGMENTATION.md):
/// 20 cases per row of 5 demonstrations, 3 sub-goals, two position columns
/// and an end dwell of 10–30 steps (seeds 50,000–50,019), linear and arc
/// dynamics at noise 0.01 / 0.03 / 0.04 / 0.06.
fn noise_probe(names: &[String]) {
    println!("| variant | dynamics | noise | mean F1 | right k |");
    println!("|---|---|---|---|---|");
    for name in names {
        let params = variant(name).unwrap_or_else(|| panic!("unknown variant {name}"));
        let seg = TscSegmenter::new(params).expect("params");
        for dynamics in [Dynamics::Linear, Dynamics::Arc] {
            for noise in [0.01, 0.03, 0.04, 0.06] {
                let (mut f1, mut right, n) = (0.0, 0, 20u64);
                for s in 0..n {
                    let spec = SyntheticSpec {
                        demos: 5,
                        subgoals: 3,
                        noise,
                        dynamics,
                        hold: 10,
                        hold_spread: 20,
                        seed: 50_000 + s,
                        ..Default::default()
                    };
                    let g = generate(&spec).expect("spec");
                    let r = seg.run(&as_dyn(&g.demos)).expect("segmentation");
                    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
                    f1 += score::score(&r.transitions, &g.switches, &lens).f1;
                    right += (r.len() == 3) as usize;
                }
                println!(
                    "| {name} | {dynamics:?} | {noise} | {:.3} | {right}/{n} |",
                    f1 / n as f64
                );
            }
        }
    }
}
