//! The shipped [`Lab`]: the paper's domains (swirl-envs) and methods
//! (swirl-segment, swirl-reward, swirl-policy) as an experiment file names them.
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::OnceLock;

use swirl_core::{
    Env, Error, Model, NoSegments, Policy, Result, SingleSegment, StationaryLearner, Swirl,
    TaskReward, Trajectory, io,
};
use swirl_envs::DomainConfig;
use swirl_envs::cutting::cutting_errors;
use swirl_policy::{Kernel, QLearner, SvmLearner, SvmParams};
use swirl_reward::{MaxEntLearner, QuadraticLearner};
use swirl_segment::TscSegmenter;

use super::engine::{Composition, Lab, Point};
use super::spec::{Base, Demonstrations, Experiment, ExperimentFile, Method};

/// Name of the sweep parameter that varies the number of demonstrations.
pub const DEMO_SWEEP: &str = "demonstrations";

/// The paper's lab for one experiment file.
pub struct PaperLab {
    file: ExperimentFile,
    /// Where relative paths of the file resolve.
    base: Base,
    /// The file as errors name it.
    src: String,
    /// Per sweep point, the policy domain.
    domains: Vec<DomainConfig>,
    /// Per demonstration set, how many demonstrations it uses.
    set_counts: Vec<usize>,
    points: Vec<Point>,
    all_demos: OnceLock<std::result::Result<Vec<Trajectory>, String>>,
    /// Where generated demonstrations are cached (`results/NAME/demos.json`).
    cache: Option<PathBuf>,
}

/// The demonstration cache file: demonstrations with the fingerprint of
/// what produced them.
#[derive(serde::Serialize, serde::Deserialize)]
struct DemoCache {
    fingerprint: String,
    demos: Vec<Trajectory>,
}

/// A number as `DomainConfig::set` reads it.
fn value_text(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// A grid domain's relative `map` file is relative to the experiment file
/// (`builtin:NAME` maps are built into swirl-envs).
fn resolve_map(d: &mut DomainConfig, base: &std::path::Path) {
    if let DomainConfig::GridWorld(p) | DomainConfig::GridWorld2(p) | DomainConfig::TwoBridges(p) =
        d
        && let Some(m) = &p.map
        && !m.starts_with("builtin:")
        && std::path::Path::new(m).is_relative()
    {
        p.map = Some(base.join(m).display().to_string());
    }
}

impl PaperLab {
    /// The lab of a loaded experiment.
    pub fn of(exp: &Experiment) -> Result<PaperLab> {
        PaperLab::with_base(
            exp.file.clone(),
            &exp.path.display().to_string(),
            exp.base.clone(),
        )
    }

    /// The lab of `file`, named `src` in errors, its relative paths resolving against `base`.
    pub fn with_base(file: ExperimentFile, src: &str, base: Base) -> Result<PaperLab> {
        let src = src.to_string();
        let mut file = file;
        if let Base::Dir(dir) = &base {
            for d in std::iter::once(&mut file.domain)
                .chain(file.reward_domain.as_mut())
                .chain(file.demo_domain.as_mut())
            {
                resolve_map(d, dir);
            }
        }
        let max_count = match &file.demonstrations {
            Demonstrations::Fixture { count, .. } => *count,
            Demonstrations::Generate { count, .. } | Demonstrations::Rollout { count, .. } => {
                Some(*count)
            }
        };
        let mut domains = vec![];
        let mut points = vec![];
        let mut set_counts = vec![];
        match &file.sweep {
            None => {
                domains.push(file.domain.clone());
                points.push(Point {
                    value: None,
                    demo_set: 0,
                });
                set_counts.push(max_count.unwrap_or(usize::MAX));
            }
            Some(s) if s.param == DEMO_SWEEP => {
                for (i, &v) in s.values.iter().enumerate() {
                    let n = v as usize;
                    if let Some(m) = max_count
                        && n > m
                    {
                        return Err(Error::input(
                            &src,
                            format!(
                                "the sweep asks for {n} demonstrations but `demonstrations.count` is {m}"
                            ),
                        ));
                    }
                    domains.push(file.domain.clone());
                    points.push(Point {
                        value: Some(v),
                        demo_set: i,
                    });
                    set_counts.push(n);
                }
            }
            Some(s) => {
                for &v in &s.values {
                    let mut d = file.domain.clone();
                    d.set(&s.param, &value_text(v)).map_err(|e| {
                        Error::input(&src, format!("sweep of `{}` = {v}: {e}", s.param))
                    })?;
                    domains.push(d);
                    points.push(Point {
                        value: Some(v),
                        demo_set: 0,
                    });
                }
                set_counts.push(max_count.unwrap_or(usize::MAX));
            }
        }
        for d in domains
            .iter()
            .chain(&file.reward_domain)
            .chain(&file.demo_domain)
        {
            d.validate()
                .map_err(|e| Error::input(&src, format!("domain `{}`: {e}", d.name())))?;
        }
        Ok(PaperLab {
            file,
            base,
            src,
            domains,
            set_counts,
            points,
            all_demos: OnceLock::new(),
            cache: None,
        })
    }

    /// Cache generated demonstrations in `path` (reused while the
    /// demonstrations' description and domain are unchanged).
    pub fn with_cache(mut self, path: PathBuf) -> Self {
        self.cache = Some(path);
        self
    }

    fn demo_fingerprint(&self) -> String {
        let text = serde_json::to_string(&(&self.file.demonstrations, self.demo_domain()))
            .unwrap_or_default();
        super::engine::fingerprint(&text)
    }

    /// The sweep points.
    pub fn points(&self) -> Vec<Point> {
        self.points.clone()
    }

    /// The domain the demonstrations come from.
    pub fn demo_domain(&self) -> &DomainConfig {
        self.file
            .demo_domain
            .as_ref()
            .or(self.file.reward_domain.as_ref())
            .unwrap_or(&self.file.domain)
    }

    fn reward_domain(&self) -> &DomainConfig {
        self.file
            .reward_domain
            .as_ref()
            .unwrap_or(&self.file.domain)
    }

    /// Every demonstration the experiment may use (loaded or generated once).
    pub fn all_demos(&self) -> Result<Vec<Trajectory>> {
        self.all_demos
            .get_or_init(|| self.cached_demos().map_err(|e| e.to_string()))
            .clone()
            .map_err(Error::Invalid)
    }

    fn cached_demos(&self) -> Result<Vec<Trajectory>> {
        let cache = match (&self.cache, &self.file.demonstrations) {
            (Some(c), Demonstrations::Generate { .. } | Demonstrations::Rollout { .. }) => c,
            _ => return self.load_demos(),
        };
        let fp = self.demo_fingerprint();
        if let Ok(text) = std::fs::read_to_string(cache)
            && let Ok(c) = serde_json::from_str::<DemoCache>(&text)
            && c.fingerprint == fp
        {
            return Ok(c.demos);
        }
        let demos = self.load_demos()?;
        let c = DemoCache {
            fingerprint: fp,
            demos,
        };
        let text = serde_json::to_string(&c).map_err(|e| Error::Invalid(e.to_string()))?;
        io::atomic_write(cache, text.as_bytes())?;
        Ok(c.demos)
    }

    fn load_demos(&self) -> Result<Vec<Trajectory>> {
        match &self.file.demonstrations {
            Demonstrations::Fixture { dir, count } => {
                let (mut d, shown) = match &self.base {
                    Base::Dir(base) => {
                        let p = base.join(dir);
                        (
                            io::read_demos(std::slice::from_ref(&p))?,
                            p.display().to_string(),
                        )
                    }
                    Base::BuiltIn(base) => {
                        let not_built_in = || {
                            Error::input(
                                &self.src,
                                format!(
                                    "`demonstrations.dir` \"{dir}\" is not built into this binary"
                                ),
                            )
                        };
                        let v = super::shipped::join(base, dir).ok_or_else(not_built_in)?;
                        let d = super::shipped::demos(&v).ok_or_else(not_built_in)??;
                        (d, format!("built-in {v}"))
                    }
                };
                if let Some(n) = count {
                    if d.len() < *n {
                        return Err(Error::input(
                            shown,
                            format!("holds {} demonstrations, {n} wanted", d.len()),
                        ));
                    }
                    d.truncate(*n);
                }
                Ok(d)
            }
            Demonstrations::Generate { seed, count } => {
                Ok(self.demo_domain().demonstrate(*count, *seed)?)
            }
            Demonstrations::Rollout {
                seed,
                count,
                train_steps,
                q,
            } => {
                let trainer = QLearner {
                    params: q.clone().unwrap_or_else(|| self.file.q.clone()),
                };
                let mut env = self.demo_domain().build_env()?;
                let no_demos: Vec<&dyn swirl_core::Demonstration> = vec![];
                let task = swirl_core::PolicyTask {
                    demos: &no_demos,
                    rewards: None,
                    budget: swirl_core::TrainBudget {
                        steps: *train_steps,
                        eval_every: *train_steps,
                        eval_episodes: 1,
                    },
                    seed: swirl_core::seed::derive_str(*seed, "demonstrator"),
                };
                let mut trained = swirl_core::PolicyLearner::learn(&trainer, env.as_mut(), &task)?;
                Ok(swirl_envs::demos::rollout_demos(
                    env.as_mut(),
                    trained.policy.as_mut(),
                    *count,
                    *seed,
                )?)
            }
        }
    }

    fn q(&self) -> QLearner {
        QLearner {
            params: self.file.q.clone(),
        }
    }
}

impl Lab for PaperLab {
    fn composition(&self, method: &str) -> Result<Composition> {
        let m = Method::from_name(method)
            .ok_or_else(|| Error::Invalid(format!("unknown method `{method}`")))?;
        let f = &self.file;
        let tsc = || -> Result<Box<dyn swirl_core::Segmenter>> {
            Ok(Box::new(TscSegmenter::new(f.segment.clone())?))
        };
        Ok(match m {
            Method::SwirlMb => Composition {
                segmenter_key: "tsc".into(),
                swirl: Swirl::new(
                    tsc()?,
                    Box::new(MaxEntLearner::new(f.maxent.clone())?),
                    Box::new(self.q()),
                ),
                needs_model: true,
            },
            Method::SwirlMf => Composition {
                segmenter_key: "tsc".into(),
                swirl: Swirl::new(
                    tsc()?,
                    Box::new(QuadraticLearner::new(f.quadratic)?),
                    Box::new(self.q()),
                ),
                needs_model: false,
            },
            Method::QLearning => Composition {
                segmenter_key: "none".into(),
                swirl: Swirl::new(
                    Box::new(NoSegments),
                    Box::new(TaskReward),
                    Box::new(self.q()),
                ),
                needs_model: false,
            },
            Method::MaxentIrl => Composition {
                segmenter_key: "single".into(),
                swirl: Swirl::new(
                    Box::new(SingleSegment::default()),
                    Box::new(StationaryLearner(MaxEntLearner::new(f.maxent.clone())?)),
                    Box::new(self.q()),
                ),
                needs_model: true,
            },
            Method::Svm => Composition {
                segmenter_key: "none".into(),
                swirl: Swirl::new(
                    Box::new(NoSegments),
                    Box::new(TaskReward),
                    Box::new(SvmLearner {
                        params: f.svm.clone(),
                    }),
                ),
                needs_model: false,
            },
            Method::SvmRbf => Composition {
                segmenter_key: "none".into(),
                swirl: Swirl::new(
                    Box::new(NoSegments),
                    Box::new(TaskReward),
                    Box::new(SvmLearner {
                        params: f.svm_rbf.clone().unwrap_or_else(|| SvmParams {
                            kernel: Kernel::Rbf { gamma: None },
                            ..f.svm.clone()
                        }),
                    }),
                ),
                needs_model: false,
            },
        })
    }

    fn demos(&self, set: usize) -> Result<Vec<Trajectory>> {
        let mut d = self.all_demos()?;
        let n = self.set_counts[set];
        if n != usize::MAX {
            if d.len() < n {
                return Err(Error::Invalid(format!(
                    "{n} demonstrations wanted, {} available",
                    d.len()
                )));
            }
            d.truncate(n);
        }
        Ok(d)
    }

    fn env(&self, point: usize) -> Result<Box<dyn Env>> {
        Ok(self.domains[point].build_env()?)
    }

    fn model(&self) -> Result<Option<Box<dyn Model>>> {
        Ok(self.reward_domain().build_model()?)
    }

    fn unit_metrics(
        &self,
        point: usize,
        env: &mut dyn Env,
        policy: &mut dyn Policy,
        seed: u64,
    ) -> Result<BTreeMap<String, f64>> {
        let DomainConfig::Cutting(p) = &self.domains[point] else {
            return Ok(BTreeMap::new());
        };
        // Table 2: position and tracking errors of greedy rollouts.
        let line = p.line();
        let episodes = self.file.budget.eval_episodes;
        let (mut pos, mut track, mut wins) = (0.0, 0.0, 0.0);
        for e in 0..episodes {
            env.reset(Some(swirl_core::seed::derive(seed, e as u64)));
            policy.reset();
            let mut data = env.observation().to_vec();
            loop {
                let a = policy.act(env.observation());
                let o = env.step(a);
                data.extend_from_slice(env.observation());
                if o.terminated || o.truncated {
                    break;
                }
            }
            let t = Trajectory::new(env.obs_names(), data, None)?;
            let err = cutting_errors(&line, &t);
            pos += err.position;
            track += err.tracking;
            wins += env.success() as u8 as f64;
        }
        let n = episodes.max(1) as f64;
        Ok([
            ("position_error_cm".to_string(), pos / n),
            ("tracking_error_cm".to_string(), track / n),
            ("task_success".to_string(), wins / n),
        ]
        .into_iter()
        .collect())
    }
}
