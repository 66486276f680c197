//! Stage 7, transitions: wherever a demonstration's window label changes,
//! and each demonstration's last step (`end_transitions`).
use serde_json::json;

use crate::pipeline::Context;

/// A transition: a demonstration and a step of its kept (trimmed) series.
pub(crate) struct Transition {
    pub(crate) demo: usize,
    pub(crate) t: usize,
}

/// The standardized kept-column state of a transition (`[0]` without kept
/// columns): what the transition clustering clusters.
pub(crate) fn state(z: &[Vec<f64>], q: usize, x: &Transition) -> Vec<f64> {
    if q == 0 {
        vec![0.0]
    } else {
        z[x.demo][x.t * q..(x.t + 1) * q].to_vec()
    }
}

/// Stage 7: the transitions of every demonstration (diagnostics key
/// `transitions_detected`).
pub(crate) fn detect(cx: &mut Context<'_>, labels: &[Vec<usize>]) -> Vec<Transition> {
    let (prm, n_demos) = (cx.prm, cx.n_demos);
    let (left, lens) = (cx.left, &cx.lens);
    // Transitions.
    let mut trans: Vec<Transition> = Vec::new();
    for (i, l) in labels.iter().enumerate() {
        let len = lens[i];
        for k in 1..l.len().saturating_sub(1) {
            if l[k] != l[k + 1] {
                let t = k + left;
                if t + 1 < len {
                    trans.push(Transition { demo: i, t });
                }
            }
        }
        if prm.end_transitions {
            trans.push(Transition {
                demo: i,
                t: len - 1,
            });
        }
    }
    cx.diag.insert(
        "transitions_detected".into(),
        json!(
            (0..n_demos)
                .map(|i| trans.iter().filter(|x| x.demo == i).count())
                .collect::<Vec<_>>()
        ),
    );
    trans
}
