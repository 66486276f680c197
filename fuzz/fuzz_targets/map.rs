//! Grid map files (`crates/swirl-envs/maps/*.txt`, a grid domain's `map`
//! setting): `swirl_envs::GridMap::parse`.
//!
//! A map that parses must build a `GridWorld`, or be refused with an error,
//! and its distances, costs and (for maps of at most 400 cells)
//! demonstrations must compute: none of it may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swirl_core::{Demonstration, Env};
use swirl_envs::grid::{Cell, grid_demo_ok, grid_demos};
use swirl_envs::{GridDemoParams, GridMap, GridParams, GridWorld};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(map) = GridMap::parse(text, "fuzz.txt") else {
        return;
    };
    assert_eq!(map.cells.len(), map.rows * map.cols);
    assert!(map.start.0 < map.rows && map.start.1 < map.cols);
    assert!(!map.goals.is_empty());
    for &g in &map.goals {
        assert_eq!(map.cell(g.0, g.1), Cell::Empty);
        let d = map.distances_to(g);
        assert_eq!(d[g.0 * map.cols + g.1], 0);
        let _ = map.safe_costs_to(g, 5);
    }
    let small = map.rows * map.cols <= 400;
    if small && let Ok(demos) = grid_demos(&map, 2, 7, &GridDemoParams::default()) {
        for d in &demos {
            assert!(d.len() > 0);
            assert!(grid_demo_ok(&map, d));
        }
    }
    let Ok(mut world) = GridWorld::new("fuzz", map, GridParams::default()) else {
        return;
    };
    world.reset(Some(3));
    for a in 0..(if small { 64 } else { 8 }) {
        let o = world.step(a % 4);
        if o.terminated || o.truncated {
            break;
        }
    }
});
