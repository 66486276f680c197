//! Phase I benchmarks: the whole `TscSegmenter::run` on fixed-size
//! synthetic demonstrations (`swirl_segment::synthetic::bench_demos`).
//!
//! `cargo bench -p swirl-benches --bench segment -- --warm-up-time 1 --measurement-time 3`
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use swirl_core::as_dyn;
use swirl_segment::dpgmm::{DpGmm, DpGmmParams};
use swirl_segment::synthetic::bench_demos;
use swirl_segment::{Kernel, SegmentParams, TscSegmenter};

fn phase1(c: &mut Criterion) {
    let small = bench_demos(5, 200, 4, 1);
    let large = bench_demos(20, 1000, 6, 1);
    let linear = TscSegmenter::new(SegmentParams::default()).unwrap();
    // One run of the pipeline (the default runs it at three seeds).
    let one = TscSegmenter::new(SegmentParams {
        seed_ensemble: 1,
        ..Default::default()
    })
    .unwrap();
    let rbf = TscSegmenter::new(SegmentParams {
        kernel: Kernel::Rbf { gamma: None },
        ..Default::default()
    })
    .unwrap();
    let rbf_exact = TscSegmenter::new(SegmentParams {
        kernel: Kernel::Rbf { gamma: None },
        kpca_exact_max: 2000,
        ..Default::default()
    })
    .unwrap();
    let mut g = c.benchmark_group("segment");
    g.sample_size(10);
    g.bench_function("5x200x4 w=2 linear", |b| {
        b.iter(|| linear.run(black_box(&as_dyn(&small))).unwrap())
    });
    g.bench_function("5x200x4 w=2 linear one run", |b| {
        b.iter(|| one.run(black_box(&as_dyn(&small))).unwrap())
    });
    g.bench_function("5x200x4 w=2 rbf kpca (nystrom)", |b| {
        b.iter(|| rbf.run(black_box(&as_dyn(&small))).unwrap())
    });
    g.bench_function("5x200x4 w=2 rbf kpca (exact)", |b| {
        b.iter(|| rbf_exact.run(black_box(&as_dyn(&small))).unwrap())
    });
    g.bench_function("20x1000x6 w=2 linear", |b| {
        b.iter(|| linear.run(black_box(&as_dyn(&large))).unwrap())
    });
    g.bench_function("20x1000x6 w=2 linear one run", |b| {
        b.iter(|| one.run(black_box(&as_dyn(&large))).unwrap())
    });
    // The window DP-GMM alone, as scikit-learn's side-by-side fits it.
    let (f, d) = linear.window_features(&as_dyn(&small)).unwrap();
    let gm = DpGmm::new(DpGmmParams::default()).unwrap();
    g.bench_function("dpgmm 5x200x4 windows", |b| {
        b.iter(|| gm.fit(black_box(&f), d).unwrap())
    });
    let (f, d) = linear.window_features(&as_dyn(&large)).unwrap();
    g.bench_function("dpgmm 20x1000x6 windows", |b| {
        b.iter(|| gm.fit(black_box(&f), d).unwrap())
    });
    g.finish();
}

criterion_group!(benches, phase1);
criterion_main!(benches);
