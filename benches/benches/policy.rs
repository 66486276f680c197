//! Phase III throughput: learning steps per second of Q-learning.
//!
//! - tabular Q-learning on the paper's GridWorld (plain, and on the
//!   augmented state with two goal regions);
//! - Gaussian RBF Q-learning with 1000 centres on Parallel Parking (PP-FO,
//!   4-D state, 9 actions): plain, and with 2 segments under both stage
//!   encodings.
//!
//! Each iteration learns `STEPS` steps with one greedy evaluation (10
//! episodes) at the end; throughput is reported in learning steps per
//! second of the benchmark thread's CPU time (`/proc/thread-self/schedstat`,
//! Linux), so the figures are per core even on a machine shared with other
//! work. Without schedstat the wall clock is used.
use std::hint::black_box;
use std::sync::Arc;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use swirl_core::{PolicyTask, RewardSeq, TrainBudget, TransitionRegion};
use swirl_envs::DomainConfig;
use swirl_policy::{QLearner, QParams, RbfParams, Representation, StageEncoding};

/// On-CPU nanoseconds of the current thread.
fn cpu_ns() -> u64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or_else(|| {
            START
                .get_or_init(std::time::Instant::now)
                .elapsed()
                .as_nanos() as u64
        })
}

/// Criterion measurement: CPU time of the benchmark thread.
struct CpuTime;
struct CpuFormatter;

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (d, u) = if typical < 1e3 {
            (1.0, "ns cpu")
        } else if typical < 1e6 {
            (1e3, "µs cpu")
        } else if typical < 1e9 {
            (1e6, "ms cpu")
        } else {
            (1e9, "s cpu")
        };
        values.iter_mut().for_each(|v| *v /= d);
        u
    }
    fn scale_throughputs(&self, typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match t {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => {
                *n as f64
            }
            _ => 1.0,
        };
        let per_s = n * 1e9 / typical;
        let (d, u) = if per_s < 1e6 {
            (1e3, "Kelem/s cpu")
        } else {
            (1e6, "Melem/s cpu")
        };
        values.iter_mut().for_each(|v| *v = n * 1e9 / *v / d);
        u
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// A ball region.
struct Ball {
    c: Vec<f64>,
    r2: f64,
}
impl TransitionRegion for Ball {
    fn dim(&self) -> usize {
        self.c.len()
    }
    fn center(&self) -> &[f64] {
        &self.c
    }
    fn distance(&self, x: &[f64]) -> f64 {
        x.iter().zip(&self.c).map(|(a, b)| (a - b) * (a - b)).sum()
    }
    fn contains(&self, x: &[f64]) -> bool {
        self.distance(x) <= self.r2
    }
}
/// Goals in order, reward = −distance to the current goal.
struct Goals(Vec<Ball>);
impl RewardSeq for Goals {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn region(&self, j: usize) -> &dyn TransitionRegion {
        &self.0[j]
    }
    fn reward(&self, j: usize, x: &[f64], _a: usize) -> f64 {
        -self.0[j].distance(x).sqrt()
    }
}

fn task(steps: u64, rewards: Option<Arc<dyn RewardSeq>>) -> PolicyTask<'static> {
    PolicyTask {
        demos: &[],
        rewards,
        budget: TrainBudget {
            steps,
            eval_every: steps,
            eval_episodes: 10,
        },
        seed: 1,
    }
}

fn tabular(c: &mut Criterion<CpuTime>) {
    const STEPS: u64 = 1_000_000;
    let mut g = c.benchmark_group("policy/tabular-gridworld");
    g.throughput(Throughput::Elements(STEPS));
    g.sample_size(10);
    let goals: Arc<dyn RewardSeq> = Arc::new(Goals(vec![
        Ball {
            c: vec![7.0, 5.0],
            r2: 0.01,
        },
        Ball {
            c: vec![1.0, 2.0],
            r2: 0.01,
        },
    ]));
    for (name, rewards) in [("plain", None), ("augmented-k2", Some(goals))] {
        g.bench_function(name, |b| {
            let mut env = DomainConfig::from_name("gridworld")
                .unwrap()
                .build_env()
                .unwrap();
            let l = QLearner::new(QParams::grid());
            let t = task(STEPS, rewards.clone());
            b.iter(|| black_box(l.learn_q(env.as_mut(), &t).unwrap().1))
        });
    }
    g.finish();
}

fn rbf(c: &mut Criterion<CpuTime>) {
    const STEPS: u64 = 200_000;
    let mut g = c.benchmark_group("policy/rbf1000-ppfo");
    g.throughput(Throughput::Elements(STEPS));
    g.sample_size(10);
    let goals: Arc<dyn RewardSeq> = Arc::new(Goals(vec![
        Ball {
            c: vec![0.5, -0.2, 0.0, 0.0],
            r2: 0.04,
        },
        Ball {
            c: vec![0.0, -0.6, 0.0, 0.0],
            r2: 0.04,
        },
    ]));
    let cases = [
        ("plain", None, StageEncoding::Concatenate),
        ("blocks-k2", Some(goals.clone()), StageEncoding::Blocks),
        ("concatenate-k2", Some(goals), StageEncoding::Concatenate),
    ];
    for (name, rewards, encoding) in cases {
        g.bench_function(name, |b| {
            let mut env = DomainConfig::from_name("pp-fo")
                .unwrap()
                .build_env()
                .unwrap();
            let params = QParams {
                representation: Representation::Rbf(RbfParams {
                    encoding,
                    ..RbfParams::default()
                }),
                ..QParams::car()
            };
            let l = QLearner::new(params);
            let t = task(STEPS, rewards.clone());
            b.iter(|| black_box(l.learn_q(env.as_mut(), &t).unwrap().1))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = tabular, rbf
}
criterion_main!(benches);
