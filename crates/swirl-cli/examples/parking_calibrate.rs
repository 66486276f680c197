//! The calibration of the parking domain's open parameters on plain
//! Q-learning (docs/DOMAINS.md, *Calibration*). A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example parking_calibrate -- [--round 1|2|3|4] [OUT.csv]
//! ```
//!
//! Rounds 1 (the default), 2, 3 and 4 are the grids declared in
//! docs/DOMAINS.md, *Calibration*; progress goes to standard error.
//! Rounds 1–3 ran with the earlier "parked" test (the body within the
//! gap's x range, up to the tolerance above the parked cars: `Lane`);
//! round 4 with "parked between the parked cars" (`Parked::BetweenCars`).
//!
//! For every point of the grid below:
//! 1. the project's A* search (`swirl_envs::search`, weight 1.5, 190 steps,
//!    400,000 expansions) looks for a *forward-only* park from three
//!    start states (the start box's centre and its two x extremes); a point
//!    where one is found is dropped, since the paper's manoeuvre
//!    ("orienting the car correctly before reversing") must be required;
//! 2. a uniformly random policy runs 2,000 PP-FO episodes;
//! 3. plain Q-learning, with the experiment files' shared settings
//!    (`QParams::car()`: 1000 RBFs of width range/25, α₀ 0.7, N₀ 700,
//!    ε 0.3, γ 0.9), learns PP-FO and PP-PO for 250,000 steps with the
//!    paper's schedule (20 evaluations of 10 greedy episodes), 10 seeds;
//!    Max is the best point of each seed's curve, averaged over seeds, as
//!    `summary.json` reports it.
//!
//! Rounds 1–3 chose the point minimising `(FO − 0.911)² + (PO − 0.311)²`,
//! the paper's plain Q-learning Max on PP-FO and PP-PO (Table 1). Round 4
//! minimises, with equal weights, the squared distances to all four of the
//! paper's plain Q-learning figures: Max 0.911 (PP-FO) and 0.311 (PP-PO),
//! and the success after 250,000 steps, 0.36 (PP-FO) and "< 10%" taken as
//! 0.05 (PP-PO), compared with the last point of each curve. Nothing of
//! SWIRL runs here. The seeds are `0..10`, independent of the experiments'
//! seeds.
use rand::RngExt;
use rayon::prelude::*;
use std::fmt::Write as _;
use swirl_core::{Demonstration, Env, PolicyLearner, PolicyTask, TrainBudget, seed};
use swirl_envs::parking::{
    ACCELERATION, Layout, MAX_SPEED, Parked, Parking, ParkingDynamics, ParkingGeometry,
    ParkingParams, ParkingVariant, ROOM_Y, Walls, ZeroSpeed,
};
use swirl_envs::search::{Motion, SearchOutcome, search};
use swirl_policy::{QLearner, QParams};

const SEEDS: u64 = 10;
const STEPS: u64 = 250_000;
const PAPER_FO: f64 = 0.911;
const PAPER_PO: f64 = 0.311;
const PAPER_FO_FINAL: f64 = 0.36;
const PAPER_PO_FINAL: f64 = 0.05;

#[derive(Clone, Copy, Debug)]
enum Start {
    /// In the lane beside the slot (the strict layout's start).
    Beside,
    /// Alongside the front parked car, ready to reverse.
    Ahead,
    /// The room's centre, as the authors' car code started.
    Centre,
    /// Anywhere along the lane, from beside the slot to ahead of it.
    Lane,
}

#[derive(Clone, Copy, Debug)]
struct Point {
    axle: f64,
    slot: f64,
    tol: f64,
    zero: ZeroSpeed,
    walls: Walls,
    start: Start,
    rolling: bool,
    /// Fastest rolling start (m/s), when `rolling`.
    vmax: f64,
    /// Speed limit (m/s).
    top: f64,
    /// Acceleration per command (m/s²).
    accel: f64,
    /// The "parked" test.
    parked: Parked,
}

fn geometry(p: &Point) -> ParkingGeometry {
    let Point {
        axle: axle_offset,
        slot: slot_length,
        tol: tolerance,
        zero: zero_speed,
        walls,
        start,
        rolling,
        vmax,
        top,
        accel,
        parked,
    } = *p;
    let base = ParkingGeometry::strict();
    let lane_y = -ROOM_Y + base.slot_depth + 0.15;
    let (start_x, start_y, start_heading) = match start {
        Start::Beside => (base.start_x, base.start_y, 5.0),
        // Body centre 5–25 cm past the front edge of the gap.
        Start::Ahead => {
            let x0 = 0.5 * slot_length + 0.05 - axle_offset;
            ((x0, x0 + 0.2), (lane_y, lane_y + 0.05), 5.0)
        }
        Start::Centre => ((-0.05, 0.05), (-0.05, 0.05), 5.0),
        Start::Lane => {
            let x0 = 0.5 * slot_length - 0.2 - axle_offset;
            ((x0, x0 + 0.45), (lane_y, lane_y + 0.05), 5.0)
        }
    };
    ParkingGeometry {
        axle_offset,
        slot_length,
        tolerance,
        zero_speed,
        walls,
        start_x,
        start_y,
        start_heading,
        start_speed: if rolling { (0.0, vmax) } else { (0.0, 0.0) },
        max_speed: top,
        acceleration: accel,
        parked,
        ..base
    }
}

fn params(g: ParkingGeometry, noise: bool) -> ParkingParams {
    ParkingParams {
        noise: if noise { 0.1 } else { 0.0 },
        layout: Layout::Custom(g),
        ..ParkingParams::default()
    }
}

/// Whether the search finds a forward-only park from the start box's
/// centre or its x extremes: `Some(true)` found, `Some(false)` exhausted
/// everywhere, `None` budget reached somewhere without a find.
fn forward_park(g: ParkingGeometry) -> Option<bool> {
    let d = ParkingDynamics::new(ParkingVariant::FullObs, &params(g, false)).expect("valid");
    let ymid = 0.5 * (g.start_y.0 + g.start_y.1);
    let starts = [
        [0.5 * (g.start_x.0 + g.start_x.1), ymid, 0.0, 0.0],
        [g.start_x.0, ymid, 0.0, 0.0],
        [g.start_x.1, ymid, 0.0, 0.0],
    ];
    let mut exhausted = true;
    for s in starts {
        match search(&d, s, Motion::ForwardOnly, 1.5, 190, 400_000) {
            SearchOutcome::Found(_) => return Some(true),
            SearchOutcome::Budget => exhausted = false,
            SearchOutcome::Exhausted => {}
        }
    }
    if exhausted { Some(false) } else { None }
}

fn random_success(g: ParkingGeometry, episodes: u64) -> f64 {
    let mut env = Parking::new(ParkingVariant::FullObs, &params(g, true)).expect("valid");
    let mut rng = seed::rng(0x7a11);
    env.reset(Some(1));
    let mut parked = 0;
    for _ in 0..episodes {
        env.reset(None);
        loop {
            let o = env.step(rng.random_range(0..9));
            if o.terminated || o.truncated {
                parked += env.success() as u64;
                break;
            }
        }
    }
    parked as f64 / episodes as f64
}

fn q_max(g: ParkingGeometry, variant: ParkingVariant, s: u64) -> (f64, f64) {
    let mut env = Parking::new(variant, &params(g, true)).expect("valid");
    let demos: Vec<&dyn Demonstration> = Vec::new();
    let task = PolicyTask {
        demos: &demos,
        rewards: None,
        budget: TrainBudget::paper(STEPS),
        seed: s,
    };
    let trained = QLearner::new(QParams::car())
        .learn(&mut env, &task)
        .expect("valid task");
    let c = &trained.curve;
    (c.max(), c.final_success())
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let round = args
        .windows(2)
        .find(|w| w[0] == "--round")
        .map_or(1, |w| w[1].parse::<u32>().expect("--round 1, 2, 3 or 4"));
    let out = args.iter().rfind(|a| a.ends_with(".csv")).cloned();
    let mut grid = Vec::new();
    if round == 1 {
        for axle in [0.0, 0.1] {
            for slot in [0.5, 0.6, 0.7] {
                for tol in [0.05, 0.15] {
                    for zero in [ZeroSpeed::Exact, ZeroSpeed::OneIncrement] {
                        for walls in [Walls::End, Walls::Stop] {
                            for start in [Start::Beside, Start::Ahead, Start::Centre] {
                                grid.push(Point {
                                    top: MAX_SPEED,
                                    accel: ACCELERATION,
                                    parked: Parked::BesideGap,
                                    axle,
                                    slot,
                                    tol,
                                    zero,
                                    walls,
                                    start,
                                    rolling: false,
                                    vmax: 0.0,
                                });
                            }
                        }
                    }
                }
            }
        }
    } else if round == 4 {
        for slot in [0.8, 1.0] {
            for tol in [0.025, 0.07] {
                for zero in [ZeroSpeed::Exact, ZeroSpeed::OneIncrement] {
                    for top in [0.3, 0.45] {
                        for accel in [0.1, 0.2] {
                            for rolling in [false, true] {
                                grid.push(Point {
                                    axle: 0.0,
                                    slot,
                                    tol,
                                    zero,
                                    walls: Walls::Stop,
                                    start: Start::Ahead,
                                    rolling,
                                    vmax: top,
                                    top,
                                    accel,
                                    parked: Parked::BetweenCars,
                                });
                            }
                        }
                    }
                }
            }
        }
    } else if round == 3 {
        for vmax in [0.15, 0.21, 0.3] {
            for tol in [0.25, 0.3] {
                for axle in [0.0, 0.1] {
                    for zero in [ZeroSpeed::Exact, ZeroSpeed::OneIncrement] {
                        grid.push(Point {
                            top: MAX_SPEED,
                            accel: ACCELERATION,
                            parked: Parked::BesideGap,
                            axle,
                            slot: 0.8,
                            tol,
                            zero,
                            walls: Walls::Stop,
                            start: Start::Ahead,
                            rolling: true,
                            vmax,
                        });
                    }
                }
            }
        }
    } else {
        for axle in [0.0, 0.1] {
            for slot in [0.8, 0.9] {
                for tol in [0.25, 0.35] {
                    for zero in [ZeroSpeed::Exact, ZeroSpeed::OneIncrement] {
                        for start in [Start::Ahead, Start::Lane] {
                            for rolling in [false, true] {
                                grid.push(Point {
                                    top: MAX_SPEED,
                                    accel: ACCELERATION,
                                    parked: Parked::BesideGap,
                                    axle,
                                    slot,
                                    tol,
                                    zero,
                                    walls: Walls::Stop,
                                    start,
                                    rolling,
                                    vmax: 0.15,
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("{} grid points", grid.len());
    // 1. The forward-only filter.
    let filtered: Vec<(Point, ParkingGeometry, Option<bool>)> = grid
        .par_iter()
        .map(|p| {
            let g = geometry(p);
            (*p, g, forward_park(g))
        })
        .collect();
    let kept: Vec<usize> = (0..filtered.len())
        .filter(|&i| filtered[i].2 != Some(true))
        .collect();
    eprintln!("{} points need the reversing manoeuvre", kept.len());
    // 2.–3. Random policy and plain Q-learning on the kept points.
    let jobs: Vec<(usize, bool, u64)> = kept
        .iter()
        .flat_map(|&i| (0..SEEDS).flat_map(move |s| [(i, false, s), (i, true, s)]))
        .collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let runs: Vec<(usize, bool, f64, f64)> = jobs
        .par_iter()
        .map(|&(i, po, s)| {
            let v = if po {
                ParkingVariant::PartialObs
            } else {
                ParkingVariant::FullObs
            };
            let (m, f) = q_max(filtered[i].1, v, s);
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if n.is_multiple_of(100) {
                eprintln!("{n} of {} learning runs", jobs.len());
            }
            (i, po, m, f)
        })
        .collect();
    let randoms: Vec<(usize, f64)> = kept
        .par_iter()
        .map(|&i| (i, random_success(filtered[i].1, 2_000)))
        .collect();
    let mut csv = String::from(
        "axle_offset,slot_length,tolerance,zero_speed,walls,start,start_speed_max,max_speed,acceleration,parked,forward_park,random_parks,fo_max,po_max,fo_final,po_final,distance\n",
    );
    let mut rows = Vec::new();
    for (i, (p, _, fwd)) in filtered.iter().enumerate() {
        let fwd_s = match fwd {
            Some(true) => "found",
            Some(false) => "none (exhausted)",
            None => "none (budget)",
        };
        let key = format!(
            "{},{},{},{:?},{:?},{:?},{},{},{},{:?}",
            p.axle,
            p.slot,
            p.tol,
            p.zero,
            p.walls,
            p.start,
            if p.rolling { p.vmax } else { 0.0 },
            p.top,
            p.accel,
            p.parked
        );
        let Some(&(_, random)) = randoms.iter().find(|r| r.0 == i) else {
            let _ = writeln!(csv, "{key},{fwd_s},,,,,,");
            continue;
        };
        let pick = |po: bool, fin: bool| {
            let x: Vec<f64> = runs
                .iter()
                .filter(|r| r.0 == i && r.1 == po)
                .map(|r| if fin { r.3 } else { r.2 })
                .collect();
            mean(&x)
        };
        let (fo, po, fof, pof) = (
            pick(false, false),
            pick(true, false),
            pick(false, true),
            pick(true, true),
        );
        let mut d2 = (fo - PAPER_FO).powi(2) + (po - PAPER_PO).powi(2);
        if round == 4 {
            d2 += (fof - PAPER_FO_FINAL).powi(2) + (pof - PAPER_PO_FINAL).powi(2);
        }
        let dist = d2.sqrt();
        let _ = writeln!(
            csv,
            "{key},{fwd_s},{random:.4},{fo:.3},{po:.3},{fof:.3},{pof:.3},{dist:.3}"
        );
        rows.push((dist, *p, random, fo, po, fof, pof, fwd_s));
    }
    rows.sort_by(|x, y| x.0.total_cmp(&y.0));
    println!(
        "| rank | axle offset | slot length | tolerance | zero speed | walls | start | fastest start speed | top speed | acceleration | forward-only park | random parks | PP-FO Q Max | PP-PO Q Max | PP-FO final | PP-PO final | distance |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (k, r) in rows.iter().enumerate() {
        let p = r.1;
        println!(
            "| {} | {} | {} | {} | {:?} | {:?} | {:?} | {} | {} | {} | {} | {:.2}% | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            k + 1,
            p.axle,
            p.slot,
            p.tol,
            p.zero,
            p.walls,
            p.start,
            if p.rolling { p.vmax } else { 0.0 },
            p.top,
            p.accel,
            r.7,
            100.0 * r.2,
            r.3,
            r.4,
            r.5,
            r.6,
            r.0
        );
    }
    let dropped = filtered.len() - kept.len();
    println!(
        "\n{dropped} of {} points dropped: a forward-only park exists.",
        filtered.len()
    );
    if let Some(path) = out {
        let tmp = format!("{path}.tmp");
        std::fs::write(&tmp, csv).expect("write the CSV");
        std::fs::rename(&tmp, &path).expect("rename the CSV");
        eprintln!("-> {path}");
    }
}
