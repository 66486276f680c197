//! Draw one case of a synthetic suite with the regions Phase I finds, with
//! the default parameters and with the smooth-pass merge off, on the first
//! two position columns.
//!
//! ```text
//! cargo run --release -p swirl-cli --example suite_figure -- minjerk 70 docs/figures
//! ```
//!
//! Suites: `development`, `noisy`, `minjerk`. Writes
//! `phase1-SUITE-dINDEX.svg` and `phase1-SUITE-dINDEX-off.svg`.
use swirl_core::{Demonstration, as_dyn};
use swirl_segment::synthetic::{
    DEVELOPMENT_SUITE_SEED, MINJERK_SUITE_SEED, NOISY_SUITE_SEED, development_suite, generate,
    minjerk_suite, noisy_suite,
};
use swirl_segment::{SegmentParams, TscSegmenter, score};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [suite, index, out] = args.as_slice() else {
        eprintln!("usage: suite_figure SUITE INDEX OUT_DIR");
        std::process::exit(2);
    };
    let cases = match suite.as_str() {
        "development" => development_suite(120, DEVELOPMENT_SUITE_SEED),
        "noisy" => noisy_suite(80, NOISY_SUITE_SEED),
        "minjerk" => minjerk_suite(80, MINJERK_SUITE_SEED),
        other => {
            eprintln!("suite_figure: unknown suite {other}");
            std::process::exit(2);
        }
    };
    let Some(case) = index.parse::<usize>().ok().and_then(|i| cases.get(i)) else {
        eprintln!("suite_figure: no case {index} in the {suite} suite");
        std::process::exit(2);
    };
    let g = generate(&case.spec).expect("suite specs are valid");
    let demos = as_dyn(&g.demos);
    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
    let tag = case.tag();
    let short = &tag[..4];
    for (name, params) in [
        ("", SegmentParams::default()),
        (
            "-off",
            SegmentParams {
                merge_smooth_pass: None,
                ..SegmentParams::default()
            },
        ),
    ] {
        let seg = TscSegmenter::new(params)
            .expect("valid")
            .run(&demos)
            .expect("segments");
        let f1 = score::score(&seg.transitions, &g.switches, &lens).f1;
        let caption = format!(
            "{suite} suite {tag}: {} demonstrations, {} sub-goals; {}: {} regions, F1 {f1:.3}",
            g.demos.len(),
            case.spec.subgoals,
            if name.is_empty() {
                "default"
            } else {
                "smooth-pass merge off"
            },
            seg.len()
        );
        let svg = swirl_envs::render::render_plane(&g.demos, &seg.regions, (0, 1), &caption);
        let path = std::path::Path::new(out).join(format!("phase1-{suite}-{short}{name}.svg"));
        let tmp = path.with_extension("svg.tmp");
        std::fs::write(&tmp, svg).expect("write");
        std::fs::rename(&tmp, &path).expect("rename");
        println!("{} ({} regions, F1 {f1:.3})", path.display(), seg.len());
    }
}
