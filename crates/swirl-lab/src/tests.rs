//! Engine tests with test doubles: a toy chain environment and toy phases
//! (these never enter the shipped method table).
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rand::RngExt;
use swirl_core::{
    CurvePoint, Demonstration, EllipsoidRegion, Env, LearningCurve, Model, Policy, PolicyLearner,
    PolicyTask, Result, RewardLearner, RewardSeq, Segmentation, Segmenter, SingleSegment,
    StepOutcome, Swirl, TrainBudget, Trained, Trajectory, TransitionRegion, evaluate, seed,
};

use super::engine::{self, Composition, Lab, Plan, Point, UnitResult};
use super::report;

/// A noisy chain 0..=5: action 1 moves right, 0 left; 20% of actions flip.
#[derive(Clone)]
struct Chain {
    x: f64,
    t: usize,
    rng: seed::Rng,
    obs: Vec<f64>,
    state: Vec<f64>,
    /// Observe the velocity column too.
    with_v: bool,
}

impl Chain {
    fn new(with_v: bool) -> Self {
        Chain {
            x: 0.0,
            t: 0,
            rng: seed::rng(0),
            obs: vec![],
            state: vec![0.0, 0.0],
            with_v,
        }
    }
    fn refresh(&mut self, v: f64) {
        self.state = vec![self.x, v];
        self.obs = if self.with_v {
            vec![self.x, v]
        } else {
            vec![self.x]
        };
    }
}

impl Env for Chain {
    fn name(&self) -> &str {
        "chain"
    }
    fn obs_dim(&self) -> usize {
        self.obs.len()
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 5.0); self.obs_dim()]
    }
    fn obs_names(&self) -> Vec<String> {
        if self.with_v {
            vec!["x".into(), "v".into()]
        } else {
            vec!["x".into()]
        }
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "v".into()]
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        self.rng = seed::rng(seed.unwrap_or(0));
        self.x = 0.0;
        self.t = 0;
        self.refresh(0.0);
        &self.obs
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        let flip = self.rng.random::<f64>() < 0.2;
        let right = (action == 1) != flip;
        let v = if right { 1.0 } else { -1.0 };
        self.x = (self.x + v).clamp(0.0, 5.0);
        self.t += 1;
        self.refresh(v);
        let done = self.x >= 5.0;
        StepOutcome {
            reward: if done { 1.0 } else { 0.0 },
            terminated: done,
            truncated: !done && self.t >= 12,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.state
    }
    fn set_state(&mut self, state: &[f64]) -> Result<()> {
        self.x = state[0];
        self.refresh(state[1]);
        Ok(())
    }
    fn success(&self) -> bool {
        self.x >= 5.0
    }
    fn max_steps(&self) -> usize {
        12
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// Goes right while `x < threshold`.
struct Threshold(f64);
impl Policy for Threshold {
    fn reset(&mut self) {}
    fn act(&mut self, obs: &[f64]) -> usize {
        (obs[0] < self.0) as usize
    }
}

/// A "learner" that tries a random threshold at every evaluation point; it
/// sees more of the chain when it has more segments, and records the
/// observation dimension it was given through the demonstrations.
struct RandomSearch {
    seen_dims: Mutex<Vec<usize>>,
}
impl PolicyLearner for RandomSearch {
    fn learn(&self, env: &mut dyn Env, task: &PolicyTask<'_>) -> Result<Trained> {
        task.budget.validate()?;
        self.seen_dims.lock().unwrap().push(task.demos[0].dim());
        let mut rng = seed::rng(task.seed);
        let k = task.rewards.as_ref().map_or(0, |r| r.len()) as f64;
        let mut points = vec![];
        let mut best = 0.0;
        let mut step = 0;
        while step <= task.budget.steps {
            let th: f64 = rng.random_range(0.0..6.0) + k;
            best = f64::max(best, th);
            let mut p = Threshold(best);
            let (r, s) = evaluate(
                env,
                &mut p,
                task.budget.eval_episodes,
                seed::derive(task.seed, step),
            );
            points.push(CurvePoint {
                step,
                mean_return: r,
                success_rate: s,
                ended_early: s,
            });
            step += task.budget.eval_every;
        }
        Ok(Trained {
            policy: Box::new(Threshold(best)),
            curve: LearningCurve {
                points,
                ..LearningCurve::default()
            },
        })
    }
}

struct CountingSegmenter(Arc<AtomicUsize>);
impl Segmenter for CountingSegmenter {
    fn segment(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        self.0.fetch_add(1, Ordering::SeqCst);
        SingleSegment::default().segment(demos)
    }
}

struct OneRegion(EllipsoidRegion);
impl RewardSeq for OneRegion {
    fn len(&self) -> usize {
        1
    }
    fn region(&self, _: usize) -> &dyn TransitionRegion {
        &self.0
    }
    fn reward(&self, _: usize, x: &[f64], _: usize) -> f64 {
        -self.0.distance(x)
    }
}

struct CountingRewards(Arc<AtomicUsize>, bool);
impl RewardLearner for CountingRewards {
    fn learn(
        &self,
        demos: &[&dyn Demonstration],
        s: &Segmentation,
        model: Option<&dyn Model>,
    ) -> Result<Option<Box<dyn RewardSeq>>> {
        self.0.fetch_add(1, Ordering::SeqCst);
        assert_eq!(
            model.is_some(),
            self.1,
            "the model is given exactly to model-based methods"
        );
        s.check_against(demos)?;
        Ok(Some(Box::new(OneRegion(s.regions[0].clone()))))
    }
}

struct NoModel;
impl Model for NoModel {
    fn state_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 5.0); 2]
    }
    fn observe(&self, s: &[f64], o: &mut Vec<f64>) {
        o.clear();
        o.push(s[0]);
    }
    fn outcomes(&self, _: &[f64], _: usize, _: &mut Vec<(Vec<f64>, f64)>) {}
    fn is_terminal(&self, _: &[f64]) -> bool {
        false
    }
}

/// Two methods: "seg" (segments, with model) and "plain" (the task's reward).
struct ToyLab {
    segments: Arc<AtomicUsize>,
    rewards: Arc<AtomicUsize>,
    learner_dims: Arc<Mutex<Vec<usize>>>,
    /// Whether the env observes the velocity (the demonstrations always have it).
    env_sees_v: bool,
}

impl ToyLab {
    fn new(env_sees_v: bool) -> Self {
        ToyLab {
            segments: Default::default(),
            rewards: Default::default(),
            learner_dims: Default::default(),
            env_sees_v,
        }
    }
}

struct SharedLearner(Arc<Mutex<Vec<usize>>>);
impl PolicyLearner for SharedLearner {
    fn learn(&self, env: &mut dyn Env, task: &PolicyTask<'_>) -> Result<Trained> {
        let inner = RandomSearch {
            seen_dims: Default::default(),
        };
        let t = inner.learn(env, task)?;
        self.0
            .lock()
            .unwrap()
            .extend(inner.seen_dims.lock().unwrap().iter());
        Ok(t)
    }
}

impl Lab for ToyLab {
    fn composition(&self, method: &str) -> Result<Composition> {
        let (seg, rew) = (self.segments.clone(), self.rewards.clone());
        let learner = Box::new(SharedLearner(self.learner_dims.clone()));
        match method {
            "seg" | "seg2" => Ok(Composition {
                segmenter_key: "single".into(),
                swirl: Swirl::new(
                    Box::new(CountingSegmenter(seg)),
                    Box::new(CountingRewards(rew, true)),
                    learner,
                ),
                needs_model: true,
            }),
            "plain" => Ok(Composition {
                segmenter_key: "none".into(),
                swirl: Swirl::new(
                    Box::new(swirl_core::NoSegments),
                    Box::new(swirl_core::TaskReward),
                    learner,
                ),
                needs_model: false,
            }),
            other => Err(swirl_core::Error::Invalid(format!(
                "unknown method {other}"
            ))),
        }
    }
    fn demos(&self, set: usize) -> Result<Vec<Trajectory>> {
        // Set s has s+2 demonstrations of walking right, with velocity.
        (0..set + 2)
            .map(|i| {
                let n = 5 + i;
                let mut data = vec![];
                for t in 0..n {
                    data.push((t as f64 * 5.0 / (n - 1) as f64).min(5.0));
                    data.push(1.0 + 0.01 * (t + i) as f64);
                }
                Trajectory::new(vec!["x".into(), "v".into()], data, Some(vec![1; n]))
            })
            .collect()
    }
    fn env(&self, _point: usize) -> Result<Box<dyn Env>> {
        Ok(Box::new(Chain::new(self.env_sees_v)))
    }
    fn model(&self) -> Result<Option<Box<dyn Model>>> {
        Ok(Some(Box::new(NoModel)))
    }
    fn unit_metrics(
        &self,
        _point: usize,
        env: &mut dyn Env,
        policy: &mut dyn Policy,
        seed: u64,
    ) -> Result<BTreeMap<String, f64>> {
        let (r, _) = evaluate(env, policy, 3, seed);
        Ok([("final_eval".to_string(), r)].into_iter().collect())
    }
}

fn plan(name: &str, threads: usize, points: Vec<Point>) -> Plan {
    Plan {
        name: name.into(),
        methods: vec!["seg".into(), "plain".into(), "seg2".into()],
        seeds: 4,
        base_seed: 7,
        points,
        budget: TrainBudget {
            steps: 100,
            eval_every: 20,
            eval_episodes: 5,
        },
        fingerprint: engine::fingerprint(name),
        threads,
        progress: false,
    }
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("swirl-exp-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_all(lab: &ToyLab, plan: &Plan, out: &Path) -> usize {
    let o = engine::run_units(lab, plan, out).unwrap();
    let sweep = (plan.points.len() > 1).then(|| report::SweepLabel {
        param: "n".into(),
        label: "n".into(),
    });
    report::write_outputs(plan, "toy", sweep.as_ref(), &o.units, out).unwrap();
    o.computed
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn one_point() -> Vec<Point> {
    vec![Point {
        value: None,
        demo_set: 0,
    }]
}

#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    run_all(&ToyLab::new(true), &plan("toy", 1, one_point()), &a);
    run_all(&ToyLab::new(true), &plan("toy", 2, one_point()), &b);
    for f in ["curves.csv", "summary.json", "table.md"] {
        assert_eq!(read(&a.join(f)), read(&b.join(f)), "{f}");
    }
    let csv = String::from_utf8(read(&a.join("curves.csv"))).unwrap();
    assert!(csv.starts_with("method,seed,step,mean_return,success_rate\nseg,0,0,"));
    // 3 methods × 4 seeds × 6 points + header.
    assert_eq!(csv.lines().count(), 1 + 3 * 4 * 6);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn resume_recomputes_only_missing_units_and_ends_identical() {
    let (a, b) = (tmp("full"), tmp("resumed"));
    let p = plan("toy", 2, one_point());
    assert_eq!(run_all(&ToyLab::new(true), &p, &a), 12);
    assert_eq!(run_all(&ToyLab::new(true), &p, &b), 12);
    // Interrupt: some units and every final file gone.
    for f in ["seg-s001.json", "plain-s003.json", "seg2-s000.json"] {
        std::fs::remove_file(b.join("units").join(f)).unwrap();
    }
    for f in ["curves.csv", "summary.json", "table.md"] {
        std::fs::remove_file(b.join(f)).unwrap();
    }
    let lab = ToyLab::new(true);
    assert_eq!(run_all(&lab, &p, &b), 3);
    for f in ["curves.csv", "summary.json", "table.md"] {
        assert_eq!(read(&a.join(f)), read(&b.join(f)), "{f}");
    }
    // Nothing left to do: no phase runs at all.
    let lab = ToyLab::new(true);
    assert_eq!(run_all(&lab, &p, &b), 0);
    assert_eq!(lab.segments.load(Ordering::SeqCst), 0);
    // A corrupt unit file (a killed writer never leaves one, but a user might) is redone.
    std::fs::write(b.join("units").join("plain-s000.json"), "{").unwrap();
    assert_eq!(run_all(&ToyLab::new(true), &p, &b), 1);
    // A changed experiment (new fingerprint) recomputes everything.
    let mut q = p.clone();
    q.fingerprint = engine::fingerprint("changed");
    assert_eq!(run_all(&ToyLab::new(true), &q, &b), 12);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn phase_one_and_two_are_shared_by_units() {
    let a = tmp("share");
    let lab = ToyLab::new(true);
    // Two points on demonstration set 0, one on set 1.
    let points = vec![
        Point {
            value: Some(0.0),
            demo_set: 0,
        },
        Point {
            value: Some(1.0),
            demo_set: 0,
        },
        Point {
            value: Some(2.0),
            demo_set: 1,
        },
    ];
    let p = plan("share", 2, points);
    run_all(&lab, &p, &a);
    // One segmentation per (set, segmenter key): "seg" and "seg2" share "single";
    // "plain" uses NoSegments which is not counted.
    assert_eq!(lab.segments.load(Ordering::SeqCst), 2);
    // One reward per (set, method) with a counting reward learner: seg, seg2 × 2 sets.
    assert_eq!(lab.rewards.load(Ordering::SeqCst), 4);
    let csv = String::from_utf8(read(&a.join("curves.csv"))).unwrap();
    assert!(csv.starts_with("n,method,seed,step,"), "{csv}");
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&a.join("summary.json"))).unwrap();
    assert_eq!(summary["sweep"]["points"].as_array().unwrap().len(), 3);
    let fs = &summary["methods"]["seg"]["final_success"];
    assert!(fs["lo"].as_f64().unwrap() <= fs["mean"].as_f64().unwrap());
    assert!(summary["methods"]["seg"]["metrics"]["final_eval"]["mean"].is_number());
    assert!(summary["methods"]["plain"]["segments"] == 0);
    assert!(summary["methods"]["seg"]["segments"] == 1);
    let _ = std::fs::remove_dir_all(&a);
}

#[test]
fn demonstrations_are_projected_onto_the_observed_columns() {
    let a = tmp("proj");
    let lab = ToyLab::new(false);
    run_all(&lab, &plan("proj", 1, one_point()), &a);
    // The env observes only x: the learners were given 1-column demonstrations.
    assert!(lab.learner_dims.lock().unwrap().iter().all(|&d| d == 1));
    let lab = ToyLab::new(true);
    run_all(&lab, &plan("proj2", 1, one_point()), &tmp("proj2"));
    assert!(lab.learner_dims.lock().unwrap().iter().all(|&d| d == 2));
    let _ = std::fs::remove_dir_all(&a);
}

#[test]
fn marginal_regions_keep_their_probability() {
    let r = EllipsoidRegion::new(
        vec![1.0, 2.0, 3.0],
        vec![4.0, 1.0, 0.0, 1.0, 2.0, 0.5, 0.0, 0.5, 3.0],
        [1.0, 4.0],
        None,
    )
    .unwrap();
    let s = Segmentation {
        regions: vec![r],
        transitions: vec![vec![2]],
        columns: vec!["a".into(), "b".into(), "c".into()],
        lengths: vec![3],
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    };
    let p = s.marginal(&[2, 0]).unwrap();
    let m = &p.regions[0];
    assert_eq!(m.center(), &[3.0, 1.0]);
    assert_eq!(m.covariance(), &[3.0, 0.0, 0.0, 4.0]);
    assert_eq!(p.columns, vec!["c".to_string(), "a".to_string()]);
    assert_eq!(p.transitions, vec![vec![2]]);
    // 95% in 3 dimensions -> 95% in 2 dimensions.
    let want = swirl_core::stats::chi2_quantile(0.95, 2);
    assert!(
        (m.threshold() - want).abs() < 1e-6,
        "{} vs {want}",
        m.threshold()
    );
}

#[test]
fn unit_seeds_depend_on_every_coordinate() {
    let s = engine::unit_seed(1, "swirl-mb", 0, 0);
    assert_eq!(s, engine::unit_seed(1, "swirl-mb", 0, 0));
    assert_ne!(s, engine::unit_seed(2, "swirl-mb", 0, 0));
    assert_ne!(s, engine::unit_seed(1, "swirl-mf", 0, 0));
    assert_ne!(s, engine::unit_seed(1, "swirl-mb", 1, 0));
    assert_ne!(s, engine::unit_seed(1, "swirl-mb", 0, 1));
}

#[test]
fn summary_metrics_match_hand_computation() {
    let curve = |v: &[f64]| LearningCurve {
        points: v
            .iter()
            .enumerate()
            .map(|(i, &x)| CurvePoint {
                step: 10 * i as u64,
                mean_return: x,
                success_rate: x,
                ended_early: x,
            })
            .collect(),
        ..LearningCurve::default()
    };
    let unit = |seed_index, v: &[f64]| UnitResult {
        point: 0,
        method: "m".into(),
        seed_index,
        seed: 0,
        fingerprint: String::new(),
        segments: 2,
        curve: curve(v),
        metrics: BTreeMap::new(),
    };
    let mut p = plan("hand", 1, one_point());
    p.methods = vec!["m".into()];
    p.seeds = 2;
    let units = vec![unit(0, &[0.0, 0.7, 0.5]), unit(1, &[0.0, 0.3, 0.9])];
    let s = report::summarize(&p, None, &units);
    let m = &s.methods["m"];
    assert!((m.auc.mean - 1.2).abs() < 1e-12);
    assert!((m.max.mean - 0.8).abs() < 1e-12);
    assert!((m.final_success.mean - 0.7).abs() < 1e-12);
    // The bootstrap means of (0.5, 0.9) are 0.5, 0.7 and 0.9 with
    // probabilities 1/4, 1/2, 1/4: the 2.5% and 97.5% quantiles are the
    // extremes (Student t's interval would reach 3.2, outside [0, 1]).
    assert_eq!((m.final_success.lo, m.final_success.hi), (0.5, 0.9));
    assert_eq!(m.reached_60, 2);
    assert_eq!(m.steps_to_60.unwrap().mean, 15.0);
    // The mean curve is (0, 0.5, 0.7): it reaches 60% at step 20.
    assert_eq!(m.mean_curve_steps_to_60, Some(20));
}

mod props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// The interval holds the mean, and reordering seeds changes nothing but
        /// the last bits of the sums.
        #[test]
        fn intervals_hold_the_mean(xs in proptest::collection::vec(0.0f64..1.0, 1..20)) {
            let i = report::Interval::of(&xs).unwrap();
            prop_assert!(i.lo <= i.mean + 1e-12 && i.mean <= i.hi + 1e-12);
            let mut r = xs.clone();
            r.reverse();
            let j = report::Interval::of(&r).unwrap();
            prop_assert!((i.mean - j.mean).abs() < 1e-12);
        }

        /// Every built-in experiment file, with other seeds and budgets,
        /// written as RON reads back equal; so does a unit file as JSON.
        #[test]
        fn experiment_and_unit_files_round_trip(
            pick in 0usize..64, seeds in 1usize..50, steps in 1u64..1_000_000,
            base_seed in any::<u64>(), returns in proptest::collection::vec(-10.0f64..10.0, 1..6),
        ) {
            let names = super::super::shipped::experiment_names();
            let name = &names[pick % names.len()];
            let mut e = super::super::spec::load_builtin(name, &Default::default()).unwrap().file;
            e.seeds = seeds;
            e.budget.steps = steps;
            e.budget.eval_points = e.budget.eval_points.min(steps);
            e.base_seed = base_seed;
            let text = swirl_core::io::to_string(&e, swirl_core::io::Format::Ron).unwrap();
            let back = super::super::spec::load_text(&text, "rt.ron", "rt".into(),
                super::super::spec::Base::Dir(PathBuf::from(".")), &Default::default()).unwrap();
            prop_assert_eq!(&back.file, &e, "{}", name);
            let unit = UnitResult {
                point: 1, method: "swirl-mb".into(), seed_index: 3, seed: base_seed,
                fingerprint: "00ff".into(), segments: 2,
                curve: swirl_core::LearningCurve {
                    points: returns.iter().enumerate().map(|(i, r)| swirl_core::CurvePoint {
                        step: i as u64 * 10, mean_return: *r, success_rate: r.abs() / 10.0,
                        ended_early: r.abs() / 20.0,
                    }).collect(),
                    ..Default::default()
                },
                metrics: [("learning_episodes".to_string(), returns[0])].into_iter().collect(),
            };
            let json = serde_json::to_string_pretty(&unit).unwrap();
            let back: UnitResult = serde_json::from_str(&json).unwrap();
            prop_assert_eq!(back, unit);
        }

        /// Projecting a region onto all its columns in order is the identity.
        #[test]
        fn projection_onto_every_column_is_identity(
            m in proptest::collection::vec(-3.0f64..3.0, 3),
            l in proptest::collection::vec(-1.0f64..1.0, 6),
        ) {
            // Covariance L Lᵀ + I from a random lower triangle.
            let lt = [[l[0], 0.0, 0.0], [l[1], l[2], 0.0], [l[3], l[4], l[5]]];
            let mut c = vec![0.0; 9];
            for i in 0..3 { for j in 0..3 {
                c[i * 3 + j] = (0..3).map(|k| lt[i][k] * lt[j][k]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
            }}
            let r = EllipsoidRegion::new(m.clone(), c.clone(), [0.0, 1.0], None).unwrap();
            let s = Segmentation { regions: vec![r.clone()], transitions: vec![vec![0]], columns: vec![],
                lengths: vec![], sources: vec![], diagnostics: serde_json::Value::Null };
            let p = s.marginal(&[0, 1, 2]).unwrap();
            prop_assert_eq!(p.regions[0].center(), r.center());
            prop_assert_eq!(p.regions[0].covariance(), r.covariance());
            prop_assert!((p.regions[0].threshold() - r.threshold()).abs() < 1e-6);
        }
    }
}
