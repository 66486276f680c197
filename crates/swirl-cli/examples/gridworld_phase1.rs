//! GridWorld's Phase I settings, chosen on Phase I's own output: the
//! protocol of `docs/SEGMENTATION.md` ("GridWorld's Phase I settings").
//! A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example gridworld_phase1 [-- --round 2 | --merge-variance]
//! cargo run --release -p swirl-cli --example gridworld_phase1 -- --domain gridworld2
//! ```
//!
//! For every candidate (`merge_threshold` × `window`), segments five
//! demonstrations of `swirl env demos gridworld -n 5 --seed S` for the
//! development seeds 101..110 and the held-out seeds 1..20, and the three
//! committed demonstrations; prints, per candidate, on how many seeds both
//! goals were found (a region within 1 cell of goal "0" at (7, 5) and a
//! later one within 1 cell of goal "1" at (1, 2)) and the mean number of
//! regions. Only the development columns choose. `--round 2` is the second
//! round: development seeds 101..170, held-out seeds 1001..1060 (and the
//! first round's 1..20, reported). `--domain gridworld2` is GridWorld-2's
//! protocol: four demonstrations per seed (as committed), development seeds
//! 101..170, held-out seeds 1001..1060, goals "0" at (9, 7) and "1" at
//! (3, 0).
use swirl_core::{Trajectory, TransitionRegion, as_dyn};
use swirl_envs::DomainConfig;
use swirl_segment::{SegmentParams, TscSegmenter};

fn both_goals(demos: &[Trajectory], params: &SegmentParams, goals: [[f64; 2]; 2]) -> (bool, usize) {
    let seg = TscSegmenter::new(params.clone()).expect("valid parameters");
    let s = seg.run(&as_dyn(demos)).expect("segmentation");
    let near = |r: &swirl_core::EllipsoidRegion, g: [f64; 2]| {
        let m = r.center();
        ((m[0] - g[0]).powi(2) + (m[1] - g[1]).powi(2)).sqrt() <= 1.0
    };
    let first = s.regions.iter().position(|r| near(r, goals[0]));
    let found = first.is_some_and(|i| s.regions[i + 1..].iter().any(|r| near(r, goals[1])));
    (found, s.regions.len())
}

/// On how many sets both goals are found, and the mean number of regions.
fn score(sets: &[Vec<Trajectory>], p: &SegmentParams, goals: [[f64; 2]; 2]) -> (usize, f64) {
    let r: Vec<(bool, usize)> = sets.iter().map(|d| both_goals(d, p, goals)).collect();
    let hits = r.iter().filter(|x| x.0).count();
    let mean = r.iter().map(|x| x.1 as f64).sum::<f64>() / r.len() as f64;
    (hits, mean)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--domain") {
        let name = args
            .iter()
            .skip_while(|a| *a != "--domain")
            .nth(1)
            .expect("--domain NAME");
        assert_eq!(
            name, "gridworld2",
            "only gridworld2 has a protocol of its own"
        );
        gridworld2();
        return;
    }
    let variances = std::env::args().any(|a| a == "--merge-variance");
    let goals = [[7.0, 5.0], [1.0, 2.0]];
    let config = DomainConfig::from_name("gridworld").expect("gridworld");
    let sets = |seeds: std::ops::RangeInclusive<u64>| -> Vec<Vec<Trajectory>> {
        seeds
            .map(|s| config.demonstrate(5, s).expect("demonstrations"))
            .collect()
    };
    let round2 = std::env::args().any(|a| a == "--round") && std::env::args().any(|a| a == "2");
    let dev = sets(if round2 { 101..=170 } else { 101..=110 });
    let held = sets(1..=20);
    let fresh = if round2 {
        sets(1001..=1060)
    } else {
        Vec::new()
    };
    let committed = swirl_core::io::read_demos(&[std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/demos/gridworld"
    ))])
    .expect("committed demonstrations");
    if round2 {
        println!(
            "| merge_threshold | window | development: both goals (of 70) | development: mean regions | held-out 1001..1060: both goals (of 60) | held-out 1001..1060: mean regions | seeds 1..20: both goals | committed 3: both goals, regions |"
        );
        println!("|---|---|---|---|---|---|---|---|");
    } else {
        println!(
            "| merge_threshold | window | development: both goals (of 10) | development: mean regions | held-out: both goals (of 20) | held-out: mean regions | committed 3: both goals, regions |"
        );
        println!("|---|---|---|---|---|---|---|");
    }
    let grid: Vec<(f64, usize, swirl_segment::MergeVariance)> = if variances {
        use swirl_segment::MergeVariance::*;
        [Pair, Initial, Smaller]
            .into_iter()
            .map(|v| (3.0, 2, v))
            .collect()
    } else {
        [1.0, 1.5, 2.0, 3.0, 4.0]
            .into_iter()
            .flat_map(|t| [2usize, 3, 4].map(|w| (t, w, swirl_segment::MergeVariance::Pair)))
            .collect()
    };
    for (thr, w, mv) in grid {
        {
            let p = SegmentParams {
                merge_threshold: thr,
                window: w,
                merge_variance: mv,
                ..SegmentParams::default()
            };
            let score = |sets: &[Vec<Trajectory>]| score(sets, &p, goals);
            let (dh, dm) = score(&dev);
            let (hh, hm) = score(&held);
            let (ch, cn) = both_goals(&committed, &p, goals);
            let label = if variances {
                format!("{thr}, {mv:?}")
            } else {
                format!("{thr}")
            };
            let yes = if ch { "yes" } else { "no" };
            if round2 {
                let (fh, fm) = score(&fresh);
                println!(
                    "| {label} | {w} | {dh} | {dm:.1} | {fh} | {fm:.1} | {hh} | {yes}, {cn} |"
                );
            } else {
                println!("| {label} | {w} | {dh} | {dm:.1} | {hh} | {hm:.1} | {yes}, {cn} |");
            }
        }
    }
}

/// GridWorld-2's protocol (`docs/SEGMENTATION.md`, "GridWorld-2's Phase I
/// settings"): the same candidates and rule, four demonstrations per seed.
fn gridworld2() {
    let goals = [[9.0, 7.0], [3.0, 0.0]];
    let config = DomainConfig::from_name("gridworld2").expect("gridworld2");
    let sets = |seeds: std::ops::RangeInclusive<u64>| -> Vec<Vec<Trajectory>> {
        seeds
            .map(|s| config.demonstrate(4, s).expect("demonstrations"))
            .collect()
    };
    let dev = sets(101..=170);
    let held = sets(1001..=1060);
    let committed = swirl_core::io::read_demos(&[std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/demos/gridworld2"
    ))])
    .expect("committed demonstrations");
    println!(
        "| merge_threshold | window | development: both goals (of 70) | development: mean regions | held-out 1001..1060: both goals (of 60) | held-out 1001..1060: mean regions | committed 4: both goals, regions |"
    );
    println!("|---|---|---|---|---|---|---|");
    for thr in [1.0, 1.5, 2.0, 3.0, 4.0] {
        for w in [2usize, 3, 4] {
            let p = SegmentParams {
                merge_threshold: thr,
                window: w,
                ..SegmentParams::default()
            };
            let score = |sets: &[Vec<Trajectory>]| score(sets, &p, goals);
            let (dh, dm) = score(&dev);
            let (hh, hm) = score(&held);
            let (ch, cn) = both_goals(&committed, &p, goals);
            let yes = if ch { "yes" } else { "no" };
            println!("| {thr} | {w} | {dh} | {dm:.1} | {hh} | {hm:.1} | {yes}, {cn} |");
        }
    }
}
