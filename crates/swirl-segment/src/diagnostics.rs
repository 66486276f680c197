//! The diagnostics every segmentation carries beside the ones the stages
//! record: the kept steps, the warnings, the dropped and kept columns, each
//! region's support and the parameters.
use serde_json::json;
use swirl_core::{EllipsoidRegion, Segmentation};

use crate::input::col_name;
use crate::pipeline::Context;
use crate::regions::Draft;

/// The segmentation of one run, its diagnostics completed.
pub(crate) fn finish(
    cx: Context<'_>,
    drafts: &[Draft],
    regions: Vec<EllipsoidRegion>,
    transitions: Vec<Vec<usize>>,
) -> Segmentation {
    let Context {
        prm,
        p_all,
        cols,
        demos,
        off,
        lens,
        warnings,
        mut diag,
        ..
    } = cx;
    let demos = &swirl_core::as_dyn(&demos);
    diag.insert(
        "kept_steps".into(),
        json!(
            off.iter()
                .zip(&lens)
                .map(|(&o, &l)| [o, o + l - 1])
                .collect::<Vec<_>>()
        ),
    );
    diag.insert("warnings".into(), json!(warnings));
    diag.insert("dropped_columns".into(), json!(cols.dropped));
    diag.insert(
        "kept_columns".into(),
        json!(
            cols.kept
                .iter()
                .map(|&j| col_name(demos, j))
                .collect::<Vec<_>>()
        ),
    );
    diag.insert(
        "region_support".into(),
        json!(
            drafts
                .iter()
                .map(|d| d.reps.iter().filter(|r| r.is_some()).count())
                .collect::<Vec<_>>()
        ),
    );
    diag.insert(
        "params".into(),
        serde_json::to_value(prm).unwrap_or_default(),
    );
    Segmentation {
        regions,
        transitions,
        columns: (0..p_all).map(|j| col_name(demos, j)).collect(),
        lengths: lens,
        sources: demos.iter().map(|d| d.source().to_string()).collect(),
        diagnostics: serde_json::Value::Object(diag),
    }
}
