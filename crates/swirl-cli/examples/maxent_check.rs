//! Does MaxEnt-IRL's reward rise along the demonstrations on a domain's
//! discretized model? A Phase II check, independent of any policy learning.
//! A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example maxent_check -- DOMAIN DEMO_DIR [MAXENT_PARAMS.ron]
//! ```
//!
//! Learns one MaxEnt-IRL reward over whole demonstrations (one segment, as
//! the MaxEnt-IRL baseline) with the given parameters (default
//! `MaxEntParams::default()`), then prints, per demonstration, the reward
//! at its first and last state, and how many demonstrations end higher than
//! they start; and the same per segment of the default Phase I segmentation.
use std::path::PathBuf;

use swirl_core::{Demonstration, RewardLearner, Segmentation, Segmenter, as_dyn, io};
use swirl_envs::DomainConfig;
use swirl_reward::{MaxEntLearner, MaxEntParams};
use swirl_segment::{SegmentParams, TscSegmenter};

type Res<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let domain = args
        .first()
        .ok_or("usage: maxent_check DOMAIN DEMO_DIR [PARAMS.ron]")?;
    let dir = args
        .get(1)
        .ok_or("usage: maxent_check DOMAIN DEMO_DIR [PARAMS.ron]")?;
    let params: MaxEntParams = match args.get(2) {
        Some(p) => ron::from_str(&std::fs::read_to_string(p)?)?,
        None => MaxEntParams::default(),
    };
    let cfg = DomainConfig::from_name(domain)?;
    let model = cfg.build_model()?.ok_or("the domain has no model")?;
    let env = cfg.build_env()?;
    let keep: Vec<usize> = (0..env.obs_dim()).collect();
    let full = io::read_demos(&[PathBuf::from(dir)])?;
    let demos: Vec<_> = full
        .iter()
        .map(|d| d.select_columns(&keep))
        .collect::<swirl_core::Result<_>>()?;
    let dd = as_dyn(&demos);
    let learner = MaxEntLearner::new(params)?;
    let single = Segmentation::single(&dd, 1e-3)?;
    let r = learner
        .learn(&dd, &single, Some(model.as_ref()))?
        .ok_or("no rewards")?;
    let mut higher = 0;
    for d in &demos {
        let (a, b) = (
            r.reward(0, d.state(0), 0),
            r.reward(0, d.state(d.len() - 1), 0),
        );
        higher += (b > a) as usize;
        println!("  one segment: start {a:.3}, end {b:.3}");
    }
    println!(
        "one segment: {higher} of {} demonstrations end higher",
        demos.len()
    );
    let seg = TscSegmenter::new(SegmentParams::default())?
        .segment(&as_dyn(&full))?
        .marginal(&keep)?;
    let r = learner
        .learn(&dd, &seg, Some(model.as_ref()))?
        .ok_or("no rewards")?;
    let (mut up, mut all) = (0, 0);
    for (i, d) in demos.iter().enumerate() {
        for (j, range) in seg.segment_ranges(i).into_iter().enumerate() {
            if range.len() < 2 {
                continue;
            }
            let a = r.reward(j, d.state(range.start), 0);
            let b = r.reward(j, d.state(range.end - 1), 0);
            up += (b > a) as usize;
            all += 1;
        }
    }
    println!(
        "Phase I's {} segments: {up} of {all} demonstration segments end higher than they start",
        seg.len()
    );
    Ok(())
}
