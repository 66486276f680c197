//! Aggregation of unit results into `curves.csv`, `summary.json` and `table.md`.
//!
//! Every number is a function of the unit files only, in a fixed order, and
//! floats are printed with Rust's shortest round-trip formatting, so the
//! files are byte-identical whatever the thread count or interruption.
use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;
use swirl_core::stats::mean_bootstrap95;

use super::engine::{Plan, UnitResult};

/// Success level of the "steps to X% success" metrics (the paper's 60%).
pub const SUCCESS_LEVEL: f64 = 0.6;

/// Mean and 95% percentile-bootstrap interval over seeds
/// ([`mean_bootstrap95`]): it never leaves the range of the seeds' values,
/// so a success rate's interval stays in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Mean over seeds.
    pub mean: f64,
    /// Lower end of the 95% interval.
    pub lo: f64,
    /// Upper end of the 95% interval.
    pub hi: f64,
    /// Number of seeds it is taken over.
    pub n: usize,
}

impl Interval {
    /// Mean and interval of `xs` (`None` when empty).
    pub fn of(xs: &[f64]) -> Option<Interval> {
        if xs.is_empty() {
            return None;
        }
        let (mean, lo, hi) = mean_bootstrap95(xs);
        Some(Interval {
            mean,
            lo,
            hi,
            n: xs.len(),
        })
    }
    /// `0.958 [0.931, 0.985]`.
    pub fn show(&self) -> String {
        format!("{} [{}, {}]", fmt3(self.mean), fmt3(self.lo), fmt3(self.hi))
    }
}

/// Three significant decimals for tables (files keep full precision).
pub fn fmt3(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// The summary of one method at one sweep point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodSummary {
    /// Sum of the mean-return curve's points (the paper's AUC).
    pub auc: Interval,
    /// Best point of the mean-return curve (the paper's Max).
    pub max: Interval,
    /// Success rate at the last evaluation.
    pub final_success: Interval,
    /// Mean return at the last evaluation.
    pub final_return: Interval,
    /// Best success rate along the curve.
    pub max_success: Interval,
    /// The other reading of success: the share of greedy episodes that
    /// ended before the step limit, whatever ended them (a collision too),
    /// as the authors' earlier evaluation harness counted; at the last
    /// evaluation, and the best along the curve.
    pub final_ended_early: Interval,
    /// Best share of greedy episodes that ended before the step limit.
    pub max_ended_early: Interval,
    /// Steps to reach 60% success, over the seeds that reached it.
    pub steps_to_60: Option<Interval>,
    /// How many seeds reached 60% success.
    pub reached_60: usize,
    /// Steps at which the seed-averaged success curve first reaches 60%.
    pub mean_curve_steps_to_60: Option<u64>,
    /// Number of learned segments (0 for the task's own reward).
    pub segments: usize,
    /// Extra metrics of the lab (mean and interval over seeds).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub metrics: BTreeMap<String, Interval>,
    /// The seed-averaged curve: `[step, mean_return, success_rate]` rows.
    pub mean_curve: Vec<[f64; 3]>,
}

/// One sweep point's summaries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointSummary {
    /// The swept value.
    pub value: f64,
    /// Per method.
    pub methods: BTreeMap<String, MethodSummary>,
}

/// The sweep part of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// Swept parameter.
    pub param: String,
    /// Points in order.
    pub points: Vec<PointSummary>,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Experiment name.
    pub experiment: String,
    /// Seeds per method (and point).
    pub seeds: usize,
    /// Learning steps per unit.
    pub steps: u64,
    /// Per method; for a sweep, at its first point.
    pub methods: BTreeMap<String, MethodSummary>,
    /// Per sweep point, when the experiment sweeps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSummary>,
}

fn summarize_method(units: &[&UnitResult]) -> MethodSummary {
    let col = |f: &dyn Fn(&UnitResult) -> f64| -> Interval {
        Interval::of(&units.iter().map(|u| f(u)).collect::<Vec<_>>()).expect("at least one seed")
    };
    let reached: Vec<f64> = units
        .iter()
        .filter_map(|u| u.curve.steps_to_success(SUCCESS_LEVEL))
        .map(|s| s as f64)
        .collect();
    // Seed-averaged curve (curves of one method share the schedule).
    let n_points = units
        .iter()
        .map(|u| u.curve.points.len())
        .min()
        .unwrap_or(0);
    let mean_curve: Vec<[f64; 3]> = (0..n_points)
        .map(|i| {
            let n = units.len() as f64;
            let step = units[0].curve.points[i].step as f64;
            let r = units
                .iter()
                .map(|u| u.curve.points[i].mean_return)
                .sum::<f64>()
                / n;
            let s = units
                .iter()
                .map(|u| u.curve.points[i].success_rate)
                .sum::<f64>()
                / n;
            [step, r, s]
        })
        .collect();
    let mean_curve_steps_to_60 = mean_curve
        .iter()
        .find(|p| p[2] >= SUCCESS_LEVEL)
        .map(|p| p[0] as u64);
    let mut names: Vec<&String> = units.iter().flat_map(|u| u.metrics.keys()).collect();
    names.sort();
    names.dedup();
    let metrics = names
        .into_iter()
        .filter_map(|k| {
            let xs: Vec<f64> = units
                .iter()
                .filter_map(|u| u.metrics.get(k).copied())
                .filter(|x| x.is_finite())
                .collect();
            Interval::of(&xs).map(|i| (k.clone(), i))
        })
        .collect();
    MethodSummary {
        auc: col(&|u| u.curve.auc()),
        max: col(&|u| u.curve.max()),
        final_success: col(&|u| u.curve.final_success()),
        final_return: col(&|u| u.curve.points.last().map_or(0.0, |p| p.mean_return)),
        max_success: col(&|u| {
            u.curve
                .points
                .iter()
                .map(|p| p.success_rate)
                .fold(0.0, f64::max)
        }),
        final_ended_early: col(&|u| u.curve.points.last().map_or(0.0, |p| p.ended_early)),
        max_ended_early: col(&|u| {
            u.curve
                .points
                .iter()
                .map(|p| p.ended_early)
                .fold(0.0, f64::max)
        }),
        steps_to_60: Interval::of(&reached),
        reached_60: reached.len(),
        mean_curve_steps_to_60,
        segments: units.iter().map(|u| u.segments).max().unwrap_or(0),
        metrics,
        mean_curve,
    }
}

fn summarize_point(
    plan: &Plan,
    units: &[UnitResult],
    point: usize,
) -> BTreeMap<String, MethodSummary> {
    plan.methods
        .iter()
        .map(|m| {
            let us: Vec<&UnitResult> = units
                .iter()
                .filter(|u| u.point == point && &u.method == m)
                .collect();
            (m.clone(), summarize_method(&us))
        })
        .collect()
}

/// Build the summary of a finished run.
pub fn summarize(plan: &Plan, sweep_param: Option<&str>, units: &[UnitResult]) -> Summary {
    let sweep = sweep_param.map(|param| SweepSummary {
        param: param.to_string(),
        points: plan
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| PointSummary {
                value: p.value.unwrap_or(f64::NAN),
                methods: summarize_point(plan, units, i),
            })
            .collect(),
    });
    Summary {
        experiment: plan.name.clone(),
        seeds: plan.seeds,
        steps: plan.budget.steps,
        methods: summarize_point(plan, units, 0),
        sweep,
    }
}

/// `curves.csv`: `method,seed,step,mean_return,success_rate` (a sweep adds
/// its parameter as the first column), ordered by point, method, seed, step.
pub fn curves_csv(plan: &Plan, sweep_param: Option<&str>, units: &[UnitResult]) -> String {
    let mut s = String::new();
    if let Some(p) = sweep_param {
        s.push_str(p);
        s.push(',');
    }
    s.push_str("method,seed,step,mean_return,success_rate\n");
    for u in units {
        for p in &u.curve.points {
            if sweep_param.is_some() {
                let v = plan.points[u.point].value.unwrap_or(f64::NAN);
                let _ = write!(s, "{v},");
            }
            let _ = writeln!(
                s,
                "{},{},{},{},{}",
                u.method, u.seed_index, p.step, p.mean_return, p.success_rate
            );
        }
    }
    s
}

/// `summary.json` text.
pub fn summary_json(summary: &Summary) -> String {
    let mut s = serde_json::to_string_pretty(summary).expect("summary serializes");
    s.push('\n');
    s
}

fn steps_cell(m: &MethodSummary, seeds: usize) -> String {
    let curve = m
        .mean_curve_steps_to_60
        .map_or("never".to_string(), |s| s.to_string());
    format!("{curve} ({}/{seeds} seeds)", m.reached_60)
}

/// `table.md`: one row per method (a sweep: one row per point and method).
pub fn table_md(plan: &Plan, title: &str, summary: &Summary) -> String {
    let mut s = format!(
        "# {title}\n\n`{}`: {} seeds, {} learning steps, {} greedy episodes every {} steps; mean [95% bootstrap interval] over seeds.\n\n",
        plan.name, plan.seeds, plan.budget.steps, plan.budget.eval_episodes, plan.budget.eval_every
    );
    let metric_names: Vec<String> = {
        let mut v: Vec<String> = summary
            .methods
            .values()
            .flat_map(|m| m.metrics.keys().cloned())
            .collect();
        if let Some(sw) = &summary.sweep {
            v.extend(
                sw.points
                    .iter()
                    .flat_map(|p| p.methods.values().flat_map(|m| m.metrics.keys().cloned())),
            );
        }
        v.sort();
        v.dedup();
        v
    };
    let header = |s: &mut String, first: &str| {
        let _ = write!(
            s,
            "| {first}method | Max | AUC | final success | ended early: final / best | steps to 60% (mean curve) | segments |"
        );
        for m in &metric_names {
            let _ = write!(s, " {m} |");
        }
        s.push('\n');
        s.push_str(if first.is_empty() {
            "|---|---|---|---|---|---|---|"
        } else {
            "|---|---|---|---|---|---|---|---|"
        });
        for _ in &metric_names {
            s.push_str("---|");
        }
        s.push('\n');
    };
    let row = |s: &mut String, first: Option<String>, name: &str, m: &MethodSummary| {
        let _ = write!(s, "| ");
        if let Some(f) = first {
            let _ = write!(s, "{f} | ");
        }
        let _ = write!(
            s,
            "{name} | {} | {} | {} | {} / {} | {} | {} |",
            m.max.show(),
            m.auc.show(),
            m.final_success.show(),
            m.final_ended_early.show(),
            m.max_ended_early.show(),
            steps_cell(m, plan.seeds),
            m.segments
        );
        for k in &metric_names {
            let _ = write!(
                s,
                " {} |",
                m.metrics.get(k).map_or("-".into(), |i| i.show())
            );
        }
        s.push('\n');
    };
    match &summary.sweep {
        None => {
            header(&mut s, "");
            for name in &plan.methods {
                row(&mut s, None, name, &summary.methods[name]);
            }
        }
        Some(sw) => {
            let _ = writeln!(s, "## Final success rate by {}\n", sw.param);
            let _ = write!(s, "| {} |", sw.param);
            for name in &plan.methods {
                let _ = write!(s, " {name} |");
            }
            s.push_str("\n|---|");
            for _ in &plan.methods {
                s.push_str("---|");
            }
            s.push('\n');
            for p in &sw.points {
                let _ = write!(s, "| {} |", p.value);
                for name in &plan.methods {
                    let _ = write!(s, " {} |", p.methods[name].final_success.show());
                }
                s.push('\n');
            }
            let _ = writeln!(s, "\n## Every point\n");
            header(&mut s, &format!("{} | ", sw.param));
            for p in &sw.points {
                for name in &plan.methods {
                    row(&mut s, Some(p.value.to_string()), name, &p.methods[name]);
                }
            }
        }
    }
    s
}

/// Per-step mean and 95% band of one method's curves at one point.
fn band(
    plan: &Plan,
    units: &[UnitResult],
    point: usize,
    method: &str,
    success: bool,
) -> super::plot::Band {
    let us: Vec<&UnitResult> = units
        .iter()
        .filter(|u| u.point == point && u.method == method)
        .collect();
    let n = us.iter().map(|u| u.curve.points.len()).min().unwrap_or(0);
    let mut b = super::plot::Band {
        label: method.to_string(),
        x: vec![],
        mean: vec![],
        lo: vec![],
        hi: vec![],
    };
    let _ = plan;
    for i in 0..n {
        let xs: Vec<f64> = us
            .iter()
            .map(|u| {
                let p = &u.curve.points[i];
                if success {
                    p.success_rate
                } else {
                    p.mean_return
                }
            })
            .collect();
        let (m, lo, hi) = mean_bootstrap95(&xs);
        b.x.push(us[0].curve.points[i].step as f64);
        b.mean.push(m);
        b.lo.push(lo);
        b.hi.push(hi);
    }
    b
}

/// How a sweep is labelled in plots and tables.
#[derive(Clone, Debug)]
pub struct SweepLabel {
    /// Parameter name (column of `curves.csv`).
    pub param: String,
    /// Axis label.
    pub label: String,
}

/// Write `curves.csv`, `summary.json`, `table.md` and the plots into `out`.
pub fn write_outputs(
    plan: &Plan,
    title: &str,
    sweep: Option<&SweepLabel>,
    units: &[UnitResult],
    out: &std::path::Path,
) -> swirl_core::Result<Summary> {
    use swirl_core::io::atomic_write;
    let param = sweep.map(|s| s.param.as_str());
    let summary = summarize(plan, param, units);
    atomic_write(
        &out.join("curves.csv"),
        curves_csv(plan, param, units).as_bytes(),
    )?;
    atomic_write(&out.join("summary.json"), summary_json(&summary).as_bytes())?;
    atomic_write(
        &out.join("table.md"),
        table_md(plan, title, &summary).as_bytes(),
    )?;
    let returns_differ = units.iter().any(|u| {
        u.curve
            .points
            .iter()
            .any(|p| (p.mean_return - p.success_rate).abs() > 1e-12)
    });
    for point in 0..plan.points.len() {
        let suffix = match (sweep, plan.points[point].value) {
            (Some(_), _) if plan.points.len() > 1 => format!("-p{point:02}"),
            _ => String::new(),
        };
        let at = match (sweep, plan.points[point].value) {
            (Some(s), Some(v)) => format!(" ({} = {v})", s.param),
            _ => String::new(),
        };
        let mut fig = super::plot::Figure {
            title: format!("{title}{at}"),
            x_label: "learning steps".into(),
            y_label: "success rate".into(),
            bands: plan
                .methods
                .iter()
                .map(|m| band(plan, units, point, m, true))
                .collect(),
            unit_y: true,
        };
        super::plot::write_both(&fig, out, &format!("curves{suffix}"));
        if returns_differ {
            fig.y_label = "mean true return".into();
            fig.unit_y = false;
            fig.bands = plan
                .methods
                .iter()
                .map(|m| band(plan, units, point, m, false))
                .collect();
            super::plot::write_both(&fig, out, &format!("returns{suffix}"));
        }
    }
    if let (Some(s), Some(sw)) = (sweep, &summary.sweep) {
        let fig = super::plot::Figure {
            title: format!("{title}: success after {} steps", plan.budget.steps),
            x_label: s.label.clone(),
            y_label: "final success rate".into(),
            bands: plan
                .methods
                .iter()
                .map(|m| {
                    let mut b = super::plot::Band {
                        label: m.clone(),
                        x: vec![],
                        mean: vec![],
                        lo: vec![],
                        hi: vec![],
                    };
                    for p in &sw.points {
                        let f = p.methods[m].final_success;
                        b.x.push(p.value);
                        b.mean.push(f.mean);
                        b.lo.push(f.lo);
                        b.hi.push(f.hi);
                    }
                    b
                })
                .collect(),
            unit_y: true,
        };
        super::plot::write_both(&fig, out, "sweep");
    }
    Ok(summary)
}
