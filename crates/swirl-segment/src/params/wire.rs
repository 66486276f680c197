//! The wire format: serde of the flat struct, with the removed fields named.
use super::*;

/// Fields measured, not kept and removed from the code
/// (`docs/SEGMENTATION.md`, *Tried and not kept*); the tag
/// [`REMOVED_TAG`] still has them. Naming one is refused with one line
/// that says so.
pub const REMOVED_FIELDS: &[&str] = &[
    "corner_time",
    "corner_steady",
    "corner_at_speed",
    "corner_quiet",
    "refine_boundaries",
    "stop_transitions",
    "stop_transitions_turn",
    "stop_transitions_turn_steps",
    "stop_transitions_quiet",
    "merge_stop_turn",
    "merge_reverse_bend",
    "end_arrival_hinge",
    "end_arrival_hinge_noisy",
    "pause_excess",
    "pause_excess_still",
    "region_smooth_pass",
    "region_smooth_pass_1d",
    "window_restarts",
    "merge_variance_cap",
    "merge_union_f",
    "merge_union_noise",
    "denoise_prune",
    "arrival_ramp",
    "arrival_ramp_steps",
    "arrival_ramp_stop",
    "arrival_ramp_climb",
    "arrival_ramp_inside",
    "denoise_dwell_any",
    "denoise_dwell_start",
    "merge_opposite_turns",
    "pause_after_ramp_noisy",
    "pause_after_ramp_noise",
    "dwell_pauses",
    "pause_max_trend",
    "min_segment",
    "end_arrival_smooth_radius_states",
    "two_law_span",
    "merge_smooth_pass_speed",
    "end_arrival_sustain",
    "end_arrival_sustain_noisy",
    "pause_noise",
    "denoise_pause_noise",
    "pause_smooth",
    "denoise_edges",
];

/// The git tag at which the [`REMOVED_FIELDS`] are still in the code.
pub const REMOVED_TAG: &str = "phase1-before-prune";

/// The one-line message for a field that was removed.
pub(super) fn removed_message(field: &str) -> String {
    format!(
        "`{field}` was removed from the Phase I parameters (tried and not kept, docs/SEGMENTATION.md; git tag {REMOVED_TAG} still has it)"
    )
}

impl Serialize for SegmentParams {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        SegmentParams::serialize(self, s)
    }
}

/// As the derived form, with an unknown field that is one of the
/// [`REMOVED_FIELDS`] reported as removed.
impl<'de> Deserialize<'de> for SegmentParams {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        SegmentParams::deserialize(d).map_err(|e| {
            let msg = e.to_string();
            match REMOVED_FIELDS
                .iter()
                .find(|f| msg.contains(&format!("`{f}`")))
            {
                Some(f) => serde::de::Error::custom(removed_message(f)),
                None => e,
            }
        })
    }
}
