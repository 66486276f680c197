//! Raw stepping speed of the domains (no learning): `cargo bench -p swirl-benches --bench envs`.
//!
//! Each iteration takes 1000 steps with a fixed cyclic action pattern,
//! resetting when an episode ends, so the figure is steps per second of
//! `Env::step` (plus the rare reset).
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use swirl_core::Env;
use swirl_envs::DomainConfig;

const STEPS: u64 = 1000;

fn run(env: &mut dyn Env, n_actions: usize) -> f64 {
    let mut acc = 0.0;
    for t in 0..STEPS as usize {
        let o = env.step(black_box((t * 7 + t / 3) % n_actions));
        acc += o.reward;
        if o.terminated || o.truncated {
            env.reset(None);
        }
    }
    acc + env.observation()[0]
}

fn bench_domain<E: Env + Clone + 'static>(c: &mut Criterion, label: &str, mut env: E) {
    let mut g = c.benchmark_group("env_step");
    g.throughput(Throughput::Elements(STEPS));
    env.reset(Some(1));
    let n = env.n_actions();
    g.bench_function(label, |b| b.iter(|| black_box(run(&mut env, n))));
    g.finish();
}

fn envs(c: &mut Criterion) {
    use swirl_envs::{
        Acrobot, AcrobotParams, GridMap, GridParams, GridWorld, Parking, ParkingParams,
        ParkingVariant,
    };
    let map = GridMap::parse(swirl_envs::grid::GRIDWORLD_MAP, "gridworld").unwrap();
    bench_domain(
        c,
        "gridworld",
        GridWorld::new("gridworld", map, GridParams::default()).unwrap(),
    );
    bench_domain(
        c,
        "pp-fo",
        Parking::new(ParkingVariant::FullObs, &ParkingParams::default()).unwrap(),
    );
    bench_domain(
        c,
        "pp-fo-strict",
        Parking::new(ParkingVariant::FullObs, &ParkingParams::strict()).unwrap(),
    );
    bench_domain(
        c,
        "acrobot",
        Acrobot::new(&AcrobotParams::default()).unwrap(),
    );
    // Through the boxed trait object, as the learners see it.
    let mut g = c.benchmark_group("env_step_dyn");
    g.throughput(Throughput::Elements(STEPS));
    for name in ["gridworld", "pp-fo", "acrobot", "cutting"] {
        let mut env = DomainConfig::from_name(name).unwrap().build_env().unwrap();
        env.reset(Some(1));
        let n = env.n_actions();
        g.bench_function(name, |b| b.iter(|| black_box(run(env.as_mut(), n))));
    }
    g.finish();
}

/// The A* reference planner (`swirl_envs::search`) from a calibrated start,
/// and the shortcut smoothing of an RRT plan against it.
fn planner(c: &mut Criterion) {
    use swirl_envs::parking::{ParkingDynamics, ParkingParams, ParkingVariant};
    use swirl_envs::rrt::{self, RrtParams};
    use swirl_envs::search::{Motion, SearchOutcome, search};
    let quiet = ParkingParams {
        noise: 0.0,
        ..ParkingParams::default()
    };
    let d = ParkingDynamics::new(ParkingVariant::FullObs, &quiet).unwrap();
    let start = [0.55, -0.62, 0.0, 0.12];
    let mut g = c.benchmark_group("parking_planner");
    g.sample_size(20);
    g.bench_function("astar_reverse_park", |b| {
        b.iter(|| {
            let out = search(
                &d,
                black_box(start),
                Motion::EndsBackward,
                1.5,
                190,
                2_000_000,
            );
            assert!(matches!(out, SearchOutcome::Found(_)));
            out
        })
    });
    let raw = RrtParams {
        smooth_ratio: 0.0,
        ..RrtParams::default()
    };
    let plan = rrt::plan(&d, start, &raw, &mut swirl_core::seed::rng(3)).unwrap();
    g.bench_function("rrt_then_smooth", |b| {
        b.iter(|| rrt::smooth(&d, black_box(start), &plan, 1.25, true))
    });
    g.finish();
}

/// `swirl_envs::VecEnv` (the engine of the Python package's `make_vec`):
/// `N` copies of acrobot stepped per call, next-step autoreset, the replay
/// log kept; throughput in env steps (vector steps × `N`).
fn vector(c: &mut Criterion) {
    use swirl_envs::{VecBuffers, VecEnv};
    const VSTEPS: usize = 100;
    let config = DomainConfig::from_name("acrobot").unwrap();
    let mut g = c.benchmark_group("vec_env_step");
    for n in [1usize, 8, 64, 256] {
        let mut v = VecEnv::new(&config, n, None).unwrap();
        let na = v.n_actions();
        let mut buf = VecBuffers::for_env(&v);
        let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
        let acts: Vec<Vec<usize>> = (0..VSTEPS)
            .map(|t| (0..n).map(|i| (t * 7 + i * 3 + t / 3) % na).collect())
            .collect();
        g.throughput(Throughput::Elements((VSTEPS * n) as u64));
        g.bench_function(format!("acrobot_n{n}"), |b| {
            b.iter(|| {
                // A seeded reset clears the logs: their length stays bounded.
                v.reset(&seeds, &mut buf.obs).unwrap();
                for a in &acts {
                    v.step(black_box(a), buf.out()).unwrap();
                }
                black_box(buf.obs[0] + buf.reward[0])
            })
        });
    }
    g.finish();
}

criterion_group!(benches, envs, planner, vector);
criterion_main!(benches);
