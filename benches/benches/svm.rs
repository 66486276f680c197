//! The supervised baseline: one Gaussian-kernel SVM fit (one-vs-rest,
//! C = 1, tol 1e-3) on the committed Acrobot demonstrations
//! (`fixtures/demos/acrobot`, 5 rollouts, 3,618 (observation, action)
//! pairs: the kernel matrix is cached), as `acrobot`, `acrobot-link` and
//! the 5-demonstration point of `acrobot-demos` fit it once per seed.
//!
//! `cargo bench -p swirl-benches --bench svm -- --warm-up-time 1 --measurement-time 8`
use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use swirl_core::as_dyn;
use swirl_policy::{Kernel, SvmLearner, SvmParams, fit_svm};

fn svm(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/demos/acrobot");
    let demos =
        swirl_core::io::read_demos(&[PathBuf::from(dir)]).expect("committed demonstrations");
    let dd = as_dyn(&demos);
    let (x, y) = SvmLearner::pairs(&dd, 4, 3).expect("acrobot pairs");
    let params = SvmParams {
        kernel: Kernel::Rbf { gamma: None },
        ..Default::default()
    };
    let mut g = c.benchmark_group("svm");
    g.sample_size(10);
    g.bench_function(format!("rbf-ovr acrobot {} pairs", y.len()), |b| {
        b.iter(|| fit_svm(black_box(&x), 4, &y, &params, 7).unwrap())
    });
    g.finish();
}

criterion_group!(benches, svm);
criterion_main!(benches);
