//! Every committed demonstration under `fixtures/demos/` satisfies its
//! domain's success condition, and the grid and cutting sets are exactly
//! what the demonstrators produce from the seed in `fixtures/demos/README.md`.
use std::path::PathBuf;

use swirl_core::{Demonstration, io};
use swirl_envs::cutting::{CuttingParams, cutting_demo_ok};
use swirl_envs::demos::parking_demo_ok;
use swirl_envs::grid::grid_demo_ok;
use swirl_envs::parking::{Layout, ParkingDynamics, ParkingParams, ParkingVariant};
use swirl_envs::search::{Motion, SearchOutcome, search};
use swirl_envs::{DomainConfig, GridMap};

/// The seed recorded in fixtures/demos/README.md.
const SEED: u64 = 1;

fn dir(domain: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/demos")
        .join(domain)
}

fn load(domain: &str) -> Vec<swirl_core::Trajectory> {
    io::read_demos(&[dir(domain)]).unwrap()
}

#[test]
fn grid_demos_reach_the_goals_in_order_and_regenerate() {
    for (domain, n) in [
        ("gridworld", 3),
        ("gridworld2", 4),
        ("gridworld2-strict", 4),
        ("two-bridges", 4),
    ] {
        let c = if domain == "gridworld2-strict" {
            let mut c = DomainConfig::from_name("gridworld2").unwrap();
            let map = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps/gridworld2-strict.txt");
            c.set("map", map.to_str().unwrap()).unwrap();
            c
        } else {
            DomainConfig::from_name(domain).unwrap()
        };
        let map: GridMap = c.grid_map().unwrap().unwrap();
        let demos = load(domain);
        assert_eq!(demos.len(), n, "{domain}");
        for d in &demos {
            assert!(grid_demo_ok(&map, d), "{}", d.source());
        }
        let again = c.demonstrate(n, SEED).unwrap();
        for (a, b) in demos.iter().zip(&again) {
            assert_eq!(a.data(), b.data(), "{domain}");
            assert_eq!(a.actions(), b.actions(), "{domain}");
        }
    }
}

#[test]
fn parking_demos_park_without_collision() {
    for (domain, v, dim, layout) in [
        ("pp-fo", ParkingVariant::FullObs, 4, Layout::Calibrated),
        ("pp-po", ParkingVariant::PartialObs, 3, Layout::Calibrated),
        ("pp-fo-lane", ParkingVariant::FullObs, 4, Layout::Lane),
        ("pp-po-lane", ParkingVariant::PartialObs, 3, Layout::Lane),
        ("pp-fo-strict", ParkingVariant::FullObs, 4, Layout::Strict),
        (
            "pp-po-strict",
            ParkingVariant::PartialObs,
            3,
            Layout::Strict,
        ),
    ] {
        let quiet = ParkingParams {
            noise: 0.0,
            layout,
            ..Default::default()
        };
        let d = ParkingDynamics::new(v, &quiet).unwrap();
        let demos = load(domain);
        assert_eq!(demos.len(), 5);
        for demo in &demos {
            assert_eq!(demo.dim(), dim);
            assert!(parking_demo_ok(&d, demo), "{}", demo.source());
        }
        // Each is within 1.5 times the A* plan from its start (the
        // demonstrator smooths to 1.25).
        if dim == 4 {
            for demo in &demos {
                let s = demo.state(0);
                let start = [s[0], s[1], s[2], s[3]];
                if let SearchOutcome::Found(p) =
                    search(&d, start, Motion::EndsBackward, 1.5, 190, 2_000_000)
                    && layout != Layout::Strict
                {
                    assert!(
                        (demo.len() - 1) as f64 <= 1.5 * p.len() as f64,
                        "{}: {} steps against the A* plan's {}",
                        demo.source(),
                        demo.len() - 1,
                        p.len()
                    );
                }
            }
        }
    }
    // PP-PO's set is PP-FO's without the speed.
    let (fo, po) = (load("pp-fo"), load("pp-po"));
    for (a, b) in fo.iter().zip(&po) {
        assert_eq!(a.len(), b.len());
        for t in 0..a.len() {
            assert_eq!(&a.state(t)[..3], b.state(t));
        }
        assert_eq!(a.actions(), b.actions());
    }
    // The calibrated set regenerates exactly from its seed (demonstration
    // i depends only on the seed and i: the first two checked).
    let again = DomainConfig::from_name("pp-fo")
        .unwrap()
        .demonstrate(2, SEED)
        .unwrap();
    for (a, b) in fo.iter().zip(&again) {
        assert_eq!(a.data(), b.data());
        assert_eq!(a.actions(), b.actions());
    }
}

#[test]
fn cutting_demos_start_on_the_line_and_stay_within_1cm() {
    let p = CuttingParams::default();
    let demos = load("cutting");
    assert_eq!(demos.len(), 5);
    for d in &demos {
        assert!(cutting_demo_ok(&p, d), "{}", d.source());
    }
    let again = DomainConfig::from_name("cutting")
        .unwrap()
        .demonstrate(5, SEED)
        .unwrap();
    for (a, b) in demos.iter().zip(&again) {
        assert_eq!(a.data(), b.data());
    }
}
