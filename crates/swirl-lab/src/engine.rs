//! The experiment engine: units of work, shared Phase I/II results,
//! parallel Phase III, resumable unit files.
//!
//! The engine knows nothing of the concrete domains or learners: a [`Lab`]
//! supplies demonstrations, environments, the dynamics model and, for every
//! method name, the three phases as swirl-core trait objects. The shipped
//! lab is `lab::PaperLab`; the unit tests use a toy one.
//!
//! Determinism: every unit's seed is
//! `derive(derive(derive_str(base, method), seed_index), point)`, Phase I/II
//! are deterministic functions of the demonstrations, and the final files
//! are always built from the unit files read back from disk, in a fixed
//! order. So the outputs do not depend on the number of threads, on the
//! order units finish in, or on whether the run was interrupted.
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use swirl_core::{
    Env, Error, LearningCurve, Model, Policy, PolicyLearner, PolicyTask, Result, RewardLearner,
    RewardSeq, Segmentation, Segmenter, Swirl, TrainBudget, Trajectory, as_dyn, io, seed,
};

/// The three phases of a method as trait objects: a [`Swirl`] composition.
pub type DynSwirl = Swirl<Box<dyn Segmenter>, Box<dyn RewardLearner>, Box<dyn PolicyLearner>>;

/// One method as the engine runs it: its [`Swirl`] composition, and what
/// the engine needs to share work between units.
///
/// The engine does not call [`Swirl::run`] per unit: it runs Phase I once
/// per (demonstration set, `segmenter_key`) and Phase II once per
/// (demonstration set, method), then Phase III per unit (point, seed),
/// projecting the demonstrations and the segmentation onto the columns the
/// environment observes in between (Phase I sees every recorded column).
/// Sharing is an engine detail: a method is defined by its composition
/// alone.
pub struct Composition {
    /// Methods with the same `segmenter_key` share one Phase I result per
    /// demonstration set (SWIRL model-based and model-free both use the
    /// transition-state clustering).
    pub segmenter_key: String,
    /// The three phases.
    pub swirl: DynSwirl,
    /// Whether Phase II is given the dynamics model.
    pub needs_model: bool,
}

/// What an experiment is run on: the domain side of the engine.
pub trait Lab: Sync {
    /// The phases of `method`.
    fn composition(&self, method: &str) -> Result<Composition>;
    /// The demonstrations of demonstration set `set` (see [`Point::demo_set`]).
    fn demos(&self, set: usize) -> Result<Vec<Trajectory>>;
    /// A fresh environment of sweep point `point` (where policies learn and are measured).
    fn env(&self, point: usize) -> Result<Box<dyn Env>>;
    /// The dynamics model given to model-based reward learners (`None` if the domain has none).
    fn model(&self) -> Result<Option<Box<dyn Model>>>;
    /// Extra per-unit metrics measured on the learned policy (e.g. the
    /// cutting errors of Table 2). Keys are metric names.
    fn unit_metrics(
        &self,
        _point: usize,
        _env: &mut dyn Env,
        _policy: &mut dyn Policy,
        _seed: u64,
    ) -> Result<BTreeMap<String, f64>> {
        Ok(BTreeMap::new())
    }
}

/// One sweep point (an experiment without a sweep has exactly one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// The swept value (`None` without a sweep).
    pub value: Option<f64>,
    /// Which demonstration set the point learns its rewards from. Points
    /// with the same set share their Phase I/II results.
    pub demo_set: usize,
}

/// Everything the engine needs to know about the run.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Experiment name (for messages).
    pub name: String,
    /// Method names, in report order.
    pub methods: Vec<String>,
    /// Number of seeds per (point, method).
    pub seeds: usize,
    /// The experiment's base seed.
    pub base_seed: u64,
    /// Sweep points.
    pub points: Vec<Point>,
    /// Phase III budget of every unit.
    pub budget: TrainBudget,
    /// Hash of everything that determines a unit's result (the resolved
    /// experiment minus the number of seeds); stale unit files are recomputed.
    pub fingerprint: String,
    /// Number of worker threads.
    pub threads: usize,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
}

/// The identity of one unit of work.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct UnitKey {
    /// Sweep point index.
    pub point: usize,
    /// Index into [`Plan::methods`].
    pub method: usize,
    /// Seed index `0..seeds`.
    pub seed_index: usize,
}

/// A finished unit, as stored in `units/<...>.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitResult {
    /// Sweep point index.
    pub point: usize,
    /// Method name.
    pub method: String,
    /// Seed index.
    pub seed_index: usize,
    /// The derived seed Phase III ran with.
    pub seed: u64,
    /// [`Plan::fingerprint`] of the run that produced it.
    pub fingerprint: String,
    /// Number of learned segments the policy was given (0: the task's own reward).
    pub segments: usize,
    /// The learning curve on the true reward.
    pub curve: LearningCurve,
    /// Extra metrics ([`Lab::unit_metrics`]).
    #[serde(default)]
    pub metrics: BTreeMap<String, f64>,
}

/// The Phase I result of one (demonstration set, segmenter), as written to
/// `phase1/`.
pub struct PhaseOne {
    /// The segmentation, in the demonstrations' own columns.
    pub segmentation: Segmentation,
    /// Demonstration set.
    pub demo_set: usize,
    /// Segmenter key.
    pub segmenter_key: String,
}

/// Run `f`, turning a panic inside a phase into an error `"{what} panicked: .."`
/// (a phase crate's bug then ends the run with one line, not a backtrace
/// from a worker thread); `f`'s own errors are prefixed with `what`.
fn guarded<T>(what: &dyn Fn() -> String, f: impl FnOnce() -> Result<T>) -> Result<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(|e| Error::Invalid(format!("{}: {e}", what()))),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(Error::Invalid(format!("{} panicked: {msg}", what())))
        }
    }
}

/// The seed of a unit: depends only on what the unit is.
pub fn unit_seed(base: u64, method: &str, seed_index: usize, point: usize) -> u64 {
    seed::derive(
        seed::derive(seed::derive_str(base, method), seed_index as u64),
        point as u64,
    )
}

/// A hash of the toolkit sources this library was built from (see its
/// `build.rs`): part of every fingerprint, so results computed by another
/// build of the toolkit are recomputed, not reused.
pub const SOURCE_HASH: &str = env!("SWIRL_SOURCE_HASH");

/// FNV-1a 64 of a string and [`SOURCE_HASH`], as 16 hex digits (fingerprints).
pub fn fingerprint(text: &str) -> String {
    format!("{:016x}", seed::fnv1a(&format!("{SOURCE_HASH}\n{text}")))
}

/// Where a unit's result lives.
pub fn unit_path(out: &Path, plan: &Plan, key: &UnitKey) -> PathBuf {
    let point = if plan.points.len() > 1 {
        format!("p{:02}-", key.point)
    } else {
        String::new()
    };
    out.join("units").join(format!(
        "{point}{}-s{:03}.json",
        plan.methods[key.method], key.seed_index
    ))
}

fn read_unit(path: &Path, plan: &Plan, key: &UnitKey) -> Option<UnitResult> {
    let text = std::fs::read_to_string(path).ok()?;
    let u: UnitResult = serde_json::from_str(&text).ok()?;
    (u.fingerprint == plan.fingerprint
        && u.point == key.point
        && u.method == plan.methods[key.method]
        && u.seed_index == key.seed_index)
        .then_some(u)
}

/// What [`run_units`] returns.
pub struct Outcome {
    /// Every unit's result, ordered by (point, method, seed).
    pub units: Vec<UnitResult>,
    /// Phase I results computed in this run (none when every unit was already done).
    pub phase_one: Vec<PhaseOne>,
    /// Units computed in this run (the rest were resumed from disk).
    pub computed: usize,
}

/// Project demonstrations onto `columns` (by name). Returns `None` when they
/// already have exactly these columns.
pub fn projection(demo_cols: &[String], target: &[String]) -> Result<Option<Vec<usize>>> {
    if demo_cols == target {
        return Ok(None);
    }
    let idx = target
        .iter()
        .map(|c| {
            demo_cols.iter().position(|d| d == c).ok_or_else(|| {
                Error::Invalid(format!(
                    "the environment observes `{c}` but the demonstrations have only [{}]",
                    demo_cols.join(", ")
                ))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Some(idx))
}

/// Run every unit of `plan` that has no valid unit file in `out/units/`,
/// in parallel, and return all units' results read back from disk.
pub fn run_units(lab: &dyn Lab, plan: &Plan, out: &Path) -> Result<Outcome> {
    let (phase_one, computed) = compute_missing(lab, plan, out, &unit_keys(plan), true)?;
    let units = read_units(plan, out)?;
    Ok(Outcome {
        units,
        phase_one,
        computed,
    })
}

/// Every unit of `plan`, in output order (point, method, seed).
pub fn unit_keys(plan: &Plan) -> Vec<UnitKey> {
    let mut keys = Vec::new();
    for point in 0..plan.points.len() {
        for method in 0..plan.methods.len() {
            for seed_index in 0..plan.seeds {
                keys.push(UnitKey {
                    point,
                    method,
                    seed_index,
                });
            }
        }
    }
    keys
}

/// The units of shard `index` (0-based) of `count`: every `count`-th unit
/// of [`unit_keys`], starting at the `index`-th, so every shard gets a
/// share of every method.
pub fn shard_keys(plan: &Plan, index: usize, count: usize) -> Vec<UnitKey> {
    unit_keys(plan)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| count > 0 && i % count == index)
        .map(|(_, k)| k)
        .collect()
}

/// Compute the units of `keys` that have no valid unit file (one shard of a
/// run). Other shards may be writing into the same directory, so their
/// temporary files are left alone. Returns the Phase I results computed and
/// the number of units computed.
pub fn run_some(
    lab: &dyn Lab,
    plan: &Plan,
    out: &Path,
    keys: &[UnitKey],
) -> Result<(Vec<PhaseOne>, usize)> {
    compute_missing(lab, plan, out, keys, false)
}

/// Every unit's result read back from `out/units/`, in output order; an
/// error names how many are missing and the first missing file.
pub fn read_units(plan: &Plan, out: &Path) -> Result<Vec<UnitResult>> {
    let keys = unit_keys(plan);
    let mut units = Vec::with_capacity(keys.len());
    let mut missing: Vec<PathBuf> = vec![];
    for k in &keys {
        let path = unit_path(out, plan, k);
        match read_unit(&path, plan, k) {
            Some(u) => units.push(u),
            None => missing.push(path),
        }
    }
    if let Some(first) = missing.first() {
        return Err(Error::Invalid(format!(
            "{}: {} of {} units have no valid unit file (first: {}); run the missing units (or shards) first",
            plan.name,
            missing.len(),
            keys.len(),
            first.display()
        )));
    }
    Ok(units)
}

fn compute_missing(
    lab: &dyn Lab,
    plan: &Plan,
    out: &Path,
    keys: &[UnitKey],
    clean_temporaries: bool,
) -> Result<(Vec<PhaseOne>, usize)> {
    budget_check(plan)?;
    if clean_temporaries {
        remove_stale_temporaries(&out.join("units"));
    }
    let pending: Vec<UnitKey> = keys
        .iter()
        .filter(|k| read_unit(&unit_path(out, plan, k), plan, k).is_none())
        .cloned()
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(plan.threads.max(1))
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start {} threads: {e}", plan.threads)))?;
    let phase_one = if pending.is_empty() {
        vec![]
    } else {
        pool.install(|| compute(lab, plan, out, &pending))?
    };
    Ok((phase_one, pending.len()))
}

/// A run killed while writing a unit leaves `.<name>.tmp<pid>`; such a file
/// is never read, and is removed when the next run starts.
fn remove_stale_temporaries(units: &Path) {
    let Ok(dir) = std::fs::read_dir(units) else {
        return;
    };
    for e in dir.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.contains(".tmp") {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

fn budget_check(plan: &Plan) -> Result<()> {
    plan.budget.validate()?;
    if plan.methods.is_empty() {
        return Err(Error::Invalid(format!("{}: no methods to run", plan.name)));
    }
    if plan.seeds == 0 {
        return Err(Error::param("seeds", "must be positive"));
    }
    if plan.points.is_empty() {
        return Err(Error::Invalid(format!("{}: no sweep points", plan.name)));
    }
    Ok(())
}

/// Phase I/II of one (demonstration set, method): the projected
/// demonstrations and the rewards given to the policy learner.
struct Prepared {
    demos: Vec<Trajectory>,
    rewards: Option<Arc<dyn RewardSeq>>,
    segments: usize,
}

fn compute(lab: &dyn Lab, plan: &Plan, out: &Path, pending: &[UnitKey]) -> Result<Vec<PhaseOne>> {
    let pipelines: Vec<Composition> = plan
        .methods
        .iter()
        .map(|m| lab.composition(m))
        .collect::<Result<_>>()?;
    // Which (demo set, method) pairs are needed, and which (demo set, segmenter).
    let needed: BTreeSet<(usize, usize)> = pending
        .iter()
        .map(|k| (plan.points[k.point].demo_set, k.method))
        .collect();
    let sets: BTreeSet<usize> = needed.iter().map(|&(s, _)| s).collect();
    // The observation columns policies see, from the first point's env.
    let target: Vec<String> = lab.env(0)?.obs_names();
    let demos: BTreeMap<usize, Vec<Trajectory>> = sets
        .iter()
        .map(|&s| {
            let d = lab.demos(s)?;
            if d.is_empty() {
                return Err(Error::Invalid(format!(
                    "{}: demonstration set {s} is empty",
                    plan.name
                )));
            }
            Ok((s, d))
        })
        .collect::<Result<_>>()?;
    let model: Option<Box<dyn Model>> = if needed.iter().any(|&(_, m)| pipelines[m].needs_model) {
        lab.model()?
    } else {
        None
    };
    // Phase I, once per (set, segmenter key), in parallel.
    let seg_jobs: BTreeMap<(usize, String), usize> = needed
        .iter()
        .map(|&(s, m)| ((s, pipelines[m].segmenter_key.clone()), m))
        .collect();
    let seg_jobs: Vec<((usize, String), usize)> = seg_jobs.into_iter().collect();
    let segs: Vec<Segmentation> = seg_jobs
        .par_iter()
        .map(|((s, key), m)| {
            let d = as_dyn(&demos[s]);
            let what = || format!("{}: Phase I ({key}, demonstration set {s})", plan.name);
            guarded(&what, || pipelines[*m].swirl.segmenter.segment(&d))
        })
        .collect::<Result<_>>()?;
    let seg_of: HashMap<(usize, String), &Segmentation> = seg_jobs
        .iter()
        .map(|(k, _)| k.clone())
        .zip(segs.iter())
        .collect();
    // Phase II, once per (set, method), in parallel.
    let needed: Vec<(usize, usize)> = needed.into_iter().collect();
    let prepared: Vec<Prepared> = needed
        .par_iter()
        .map(|&(s, m)| -> Result<Prepared> {
            let p = &pipelines[m];
            let raw = &demos[&s];
            let seg = seg_of[&(s, p.segmenter_key.clone())];
            let (pd, pseg) = match projection(raw[0].column_names(), &target)? {
                None => (raw.clone(), seg.clone()),
                Some(idx) => (
                    raw.iter()
                        .map(|d| d.select_columns(&idx))
                        .collect::<Result<Vec<_>>>()?,
                    seg.marginal(&idx)?,
                ),
            };
            let dd = as_dyn(&pd);
            let model = if p.needs_model {
                model.as_deref()
            } else {
                None
            };
            let what = || {
                format!(
                    "{}: Phase II ({}, demonstration set {s})",
                    plan.name, plan.methods[m]
                )
            };
            let rewards =
                guarded(&what, || p.swirl.reward_learner.learn(&dd, &pseg, model))?.map(Arc::from);
            let segments = rewards.as_ref().map_or(0, |r: &Arc<dyn RewardSeq>| r.len());
            Ok(Prepared {
                demos: pd,
                rewards,
                segments,
            })
        })
        .collect::<Result<_>>()?;
    let prep_of: HashMap<(usize, usize), &Prepared> =
        needed.iter().cloned().zip(prepared.iter()).collect();

    // Phase III: every pending unit, in parallel.
    let bar = progress_bar(plan, pending.len());
    let failed = AtomicBool::new(false);
    let results: Vec<Result<()>> = pending
        .par_iter()
        .map(|k| {
            if failed.load(Ordering::Relaxed) {
                return Ok(());
            }
            let what = || {
                format!(
                    "{}: {}, seed {}, point {}",
                    plan.name, plan.methods[k.method], k.seed_index, k.point
                )
            };
            let r = guarded(&what, || run_unit(lab, plan, out, &pipelines, &prep_of, k));
            if r.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            if let Some(b) = &bar {
                b.inc(1);
            }
            r
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    results.into_iter().collect::<Result<Vec<()>>>()?;
    Ok(seg_jobs
        .into_iter()
        .zip(segs)
        .map(|(((demo_set, segmenter_key), _), segmentation)| PhaseOne {
            segmentation,
            demo_set,
            segmenter_key,
        })
        .collect())
}

fn run_unit(
    lab: &dyn Lab,
    plan: &Plan,
    out: &Path,
    pipelines: &[Composition],
    prep_of: &HashMap<(usize, usize), &Prepared>,
    k: &UnitKey,
) -> Result<()> {
    let method = &plan.methods[k.method];
    let prep = prep_of[&(plan.points[k.point].demo_set, k.method)];
    let seed = unit_seed(plan.base_seed, method, k.seed_index, k.point);
    let mut env = lab.env(k.point)?;
    let dd = as_dyn(&prep.demos);
    let task = PolicyTask {
        demos: &dd,
        rewards: prep.rewards.clone(),
        budget: plan.budget,
        seed,
    };
    let mut trained = pipelines[k.method]
        .swirl
        .policy_learner
        .learn(env.as_mut(), &task)?;
    let mut metrics = lab.unit_metrics(
        k.point,
        env.as_mut(),
        trained.policy.as_mut(),
        seed::derive_str(seed, "metrics"),
    )?;
    // How often the delayed reward was met while learning (not for the
    // supervised policy, which never acts while it learns).
    if trained.curve.learning_episodes > 0 {
        metrics.insert(
            "learning_successes".to_string(),
            trained.curve.learning_successes as f64,
        );
        metrics.insert(
            "learning_episodes".to_string(),
            trained.curve.learning_episodes as f64,
        );
    }
    let unit = UnitResult {
        point: k.point,
        method: method.clone(),
        seed_index: k.seed_index,
        seed,
        fingerprint: plan.fingerprint.clone(),
        segments: prep.segments,
        curve: trained.curve,
        metrics,
    };
    let text = serde_json::to_string_pretty(&unit).map_err(|e| Error::Invalid(e.to_string()))?;
    io::atomic_write(&unit_path(out, plan, k), (text + "\n").as_bytes())
}

fn progress_bar(plan: &Plan, n: usize) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !plan.progress || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} units  {elapsed_precise} (eta {eta})",
    ) {
        b.set_style(style.progress_chars("=> "));
    }
    b.set_prefix(plan.name.clone());
    Some(b)
}
