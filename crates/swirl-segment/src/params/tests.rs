//! Tests of the parameters.
use super::*;

#[test]
fn defaults_validate_and_round_trip() {
    let p = SegmentParams::default();
    p.validate().unwrap();
    SegmentParams::plain().validate().unwrap();
    let s = serde_json::to_string(&p).unwrap();
    let back: SegmentParams = serde_json::from_str(&s).unwrap();
    assert_eq!(back, p);
    let partial: SegmentParams = serde_json::from_str("{\"window\": 3}").unwrap();
    assert_eq!(partial.window, 3);
    assert!(serde_json::from_str::<SegmentParams>("{\"windw\": 3}").is_err());
    let k: SegmentParams =
        serde_json::from_str("{\"kernel\": {\"rbf\": {\"gamma\": 0.5}}}").unwrap();
    assert_eq!(k.kernel, Kernel::Rbf { gamma: Some(0.5) });
}

#[test]
fn one_field_is_set_from_text() {
    let d = SegmentParams::default();
    let p = d.clone().with_field("merge_threshold", "3.2").unwrap();
    assert_eq!(p.merge_threshold, 3.2);
    assert_eq!(
        SegmentParams {
            merge_threshold: 4.0,
            ..p.clone()
        },
        d
    );
    let p = d.clone().with_field("pause_min_steps", "null").unwrap();
    assert_eq!(p.pause_min_steps, None);
    let p = d
        .clone()
        .with_field("merge_smooth_pass", "[0.85, 0.4]")
        .unwrap();
    assert_eq!(p.merge_smooth_pass, Some((0.85, 0.4)));
    let p = d.clone().with_field("time_split", "always").unwrap();
    assert_eq!(p.time_split, TimeSplit::Always);
    let e = d.clone().with_field("no_such_field", "1").unwrap_err();
    assert!(e.contains("`no_such_field` is not a field"), "{e}");
    let e = d
        .clone()
        .with_field("corner_time", "[5, 15, 0.5]")
        .unwrap_err();
    assert!(e.contains("`corner_time` was removed"), "{e}");
    assert!(e.contains(REMOVED_TAG), "{e}");
    assert!(d.clone().with_field("merge_threshold", "abc").is_err());
    assert!(d.with_field("window", "[1, 2]").is_err());
}

#[test]
fn bad_values_are_named() {
    let e = SegmentParams {
        window: 0,
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("`window`"), "{e}");
    let e = SegmentParams {
        prune: Some(1.5),
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("`prune`"), "{e}");
    assert!(
        SegmentParams {
            tol: 0.0,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
    assert!(
        SegmentParams {
            kernel: Kernel::Rbf { gamma: Some(-1.0) },
            ..Default::default()
        }
        .validate()
        .is_err()
    );
    let e = SegmentParams {
        pause_after_ramp: Some(0.5),
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("`pause_after_ramp`"), "{e}");
    let e = SegmentParams {
        pause_after_ramp_start: Some((0.25, f64::NAN)),
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("`pause_after_ramp_start`"), "{e}");
    let e = SegmentParams {
        dwell_max_drift: Some(-0.25),
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("`dwell_max_drift`"), "{e}");
    for p in [0.0, 1.0, f64::NAN] {
        let e = SegmentParams {
            two_law_margin: Some(p),
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`two_law_margin`"), "{p}: {e}");
    }
}

#[test]
fn prune_rule_from_demo_count() {
    let p = SegmentParams::default();
    assert_eq!(p.prune_rule(1).1, 1);
    assert_eq!(p.prune_rule(2).1, 2);
    assert_eq!(p.prune_rule(3).1, 2);
    assert_eq!(p.prune_rule(5).1, 4);
    assert_eq!(p.prune_rule(10).1, 8);
    assert_eq!(p.prune_rule(20).1, 16);
    let q = SegmentParams {
        prune: Some(0.9),
        ..Default::default()
    };
    assert_eq!(q.prune_rule(3).1, 3);
}
