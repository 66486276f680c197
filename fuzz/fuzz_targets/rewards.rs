//! Reward files (Phase II output, read by `swirl train --rewards` and the
//! experiment engine): `swirl_reward::LearnedRewards` as JSON or RON.
//!
//! The first byte picks the format (even: JSON, odd: RON). Parsing checks
//! the file (`LearnedRewards::new`); a file that passes must write back and
//! read back equal, and every segment's region and reward are evaluated at
//! its centre and at the origin, and past the last segment, as Phase III
//! evaluates them, with its recorded scale (finite, positive spread).
//! None of it may panic (the values are not checked).
#![no_main]

use libfuzzer_sys::fuzz_target;
use swirl_core::io::{Format, from_str, to_string};
use swirl_core::{RewardSeq, TransitionRegion};
use swirl_reward::LearnedRewards;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let format = if pick % 2 == 0 {
        Format::Json
    } else {
        Format::Ron
    };
    let Ok(r) = from_str::<LearnedRewards>(text, format, "fuzz") else {
        return;
    };
    let written = to_string(&r, format).unwrap();
    let back: LearnedRewards = from_str(&written, format, "fuzz").unwrap();
    assert_eq!(back, r);

    let d = r.dim();
    assert!(r.len() > 0);
    let origin = vec![0.0; d];
    for j in 0..=r.len() {
        let centre = r.region(j).center().to_vec();
        assert_eq!(centre.len(), d);
        for x in [&centre, &origin] {
            let _ = r.region(j).contains(x);
            let _ = r.reward(j, x, 0);
        }
        // A recorded scale is usable by the shaping potential.
        if let Some((m, sd)) = r.potential_scale(j) {
            assert!(m.is_finite() && sd.is_finite() && sd > 0.0);
        }
    }
    for s in r.segments() {
        assert_eq!(s.reward.input_dim(), d);
        let _ = s.reward.eval(s.region.center());
    }
});
