//! Property tests of every domain: reproducibility, bounds, determinism
//! without noise, and PP-PO = PP-FO without the speed.
use proptest::prelude::*;
use swirl_core::Env;
use swirl_envs::{DomainConfig, names};

fn domain() -> impl Strategy<Value = &'static str> {
    prop::sample::select(names().to_vec())
}

/// Run `actions` (taken modulo the action count) from `reset(Some(seed))`,
/// resetting (stream continued) when an episode ends; returns all observations.
fn run(env: &mut dyn Env, seed: u64, actions: &[usize]) -> Vec<f64> {
    let mut out = env.reset(Some(seed)).to_vec();
    for &a in actions {
        let o = env.step(a % env.n_actions());
        out.extend_from_slice(env.observation());
        if o.terminated || o.truncated {
            out.extend_from_slice(env.reset(None));
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn same_seed_same_trajectory(name in domain(), seed in any::<u64>(), actions in prop::collection::vec(0usize..9, 1..300)) {
        let c = DomainConfig::from_name(name).unwrap();
        let mut a = c.build_env().unwrap();
        let mut b = c.build_env().unwrap();
        prop_assert_eq!(run(a.as_mut(), seed, &actions), run(b.as_mut(), seed, &actions));
        // A clone mid-episode continues identically.
        let mut x = c.build_env().unwrap();
        x.reset(Some(seed));
        x.step(actions[0] % x.n_actions());
        let mut y = x.clone_box();
        for &k in &actions {
            let (ox, oy) = (x.step(k % x.n_actions()), y.step(k % y.n_actions()));
            prop_assert_eq!(ox, oy);
            prop_assert_eq!(x.observation(), y.observation());
            if ox.terminated || ox.truncated { break; }
        }
    }

    #[test]
    fn observations_stay_in_bounds(name in domain(), seed in any::<u64>(), actions in prop::collection::vec(0usize..9, 1..400)) {
        let c = DomainConfig::from_name(name).unwrap();
        let mut e = c.build_env().unwrap();
        let bounds = e.obs_bounds();
        prop_assert_eq!(bounds.len(), e.obs_dim());
        prop_assert_eq!(e.obs_names().len(), e.obs_dim());
        let obs = run(e.as_mut(), seed, &actions);
        for row in obs.chunks(e.obs_dim()) {
            for (v, (lo, hi)) in row.iter().zip(&bounds) {
                prop_assert!(v.is_finite() && *v >= *lo && *v <= *hi, "{} {:?} outside {:?}", name, row, bounds);
            }
        }
    }

    #[test]
    fn noise_off_is_deterministic(name in domain(), s1 in any::<u64>(), s2 in any::<u64>(), actions in prop::collection::vec(0usize..9, 1..200)) {
        let mut c = DomainConfig::from_name(name).unwrap();
        c.set("noise", "0").unwrap();
        let mut a = c.build_env().unwrap();
        let mut b = c.build_env().unwrap();
        a.reset(Some(s1));
        b.reset(Some(s2));
        let start = a.state().to_vec();
        b.set_state(&start).unwrap();
        a.set_state(&start).unwrap();
        for &k in &actions {
            let (oa, ob) = (a.step(k % a.n_actions()), b.step(k % b.n_actions()));
            prop_assert_eq!(oa, ob);
            prop_assert_eq!(a.state(), b.state());
            if oa.terminated || oa.truncated { break; }
        }
    }

    #[test]
    fn pp_po_observes_pp_fo_without_speed(seed in any::<u64>(), actions in prop::collection::vec(0usize..9, 1..250)) {
        let mut fo = DomainConfig::from_name("pp-fo").unwrap().build_env().unwrap();
        let mut po = DomainConfig::from_name("pp-po").unwrap().build_env().unwrap();
        let a = run(fo.as_mut(), seed, &actions);
        let b = run(po.as_mut(), seed, &actions);
        let stripped: Vec<f64> = a.chunks(4).flat_map(|r| r[..3].to_vec()).collect();
        prop_assert_eq!(stripped, b);
        prop_assert_eq!(fo.state(), po.state());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A map written as text (one character per cell) parses back to the
    /// same cells, start and goals.
    #[test]
    fn map_text_round_trips(rows in 1usize..9, cols in 2usize..9,
                            kinds in prop::collection::vec(0u8..3, 64),
                            picks in prop::collection::vec(any::<prop::sample::Index>(), 2..5)) {
        use swirl_envs::grid::{Cell, GridMap};
        let n = rows * cols;
        let mut cells: Vec<Cell> = (0..n)
            .map(|i| [Cell::Empty, Cell::Wall, Cell::Pit][kinds[i % kinds.len()] as usize])
            .collect();
        // Start and goals on distinct cells.
        let mut free: Vec<usize> = (0..n).collect();
        let mut chosen = vec![];
        for p in &picks {
            if free.is_empty() { break; }
            chosen.push(free.remove(p.index(free.len())));
        }
        prop_assume!(chosen.len() >= 2);
        for &c in &chosen { cells[c] = Cell::Empty; }
        let start = (chosen[0] / cols, chosen[0] % cols);
        let goals: Vec<(usize, usize)> = chosen[1..].iter().map(|&c| (c / cols, c % cols)).collect();
        let mut text = String::from("// a generated map\n");
        for r in 0..rows {
            for c in 0..cols {
                let ch = if (r, c) == start {
                    'S'
                } else if let Some(g) = goals.iter().position(|&g| g == (r, c)) {
                    char::from(b'0' + g as u8)
                } else {
                    match cells[r * cols + c] { Cell::Empty => '.', Cell::Wall => '#', Cell::Pit => 'X' }
                };
                text.push(ch);
            }
            text.push('\n');
        }
        let m = GridMap::parse(&text, "gen.txt").unwrap();
        prop_assert_eq!((m.rows, m.cols), (rows, cols));
        prop_assert_eq!(&m.cells, &cells);
        prop_assert_eq!(m.start, start);
        prop_assert_eq!(&m.goals, &goals);
    }
}

/// A parking layout around the calibrated one: every open parameter drawn
/// within its range.
fn layout() -> impl Strategy<Value = swirl_envs::parking::ParkingGeometry> {
    use swirl_envs::parking::{ParkingGeometry, Walls, ZeroSpeed};
    (
        0.0f64..0.15,
        0.35f64..1.0,
        0.15f64..0.3,
        0.0f64..0.0749,
        any::<bool>(),
        any::<bool>(),
        0.0f64..1.0,
        (0.2f64..0.6, 0.05f64..0.3),
    )
        .prop_map(
            |(axle, slot, depth, tol, exact, stop, vfrac, (max_speed, acceleration))| {
                ParkingGeometry {
                    axle_offset: axle,
                    slot_length: slot,
                    slot_depth: depth,
                    tolerance: tol,
                    zero_speed: if exact {
                        ZeroSpeed::Exact
                    } else {
                        ZeroSpeed::OneIncrement
                    },
                    walls: if stop { Walls::Stop } else { Walls::End },
                    start_speed: (0.0, vfrac * max_speed),
                    max_speed,
                    acceleration,
                    ..ParkingGeometry::calibrated()
                }
            },
        )
        .prop_filter("a layout whose start is free", |g| g.validate().is_ok())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// On any layout: starts lie in the start box at a speed that is a
    /// multiple of the acceleration increment; a step never leaves the room
    /// without a collision being reported; a parked state never overlaps a
    /// parked car; and while an episode goes on the car overlaps nothing.
    #[test]
    fn parking_layout_invariants(g in layout(), seed in any::<u64>(), actions in prop::collection::vec(0usize..9, 1..200)) {
        use swirl_envs::parking::{
            Layout, Parking, ParkingParams, ParkingVariant, ROOM_X, ROOM_Y,
        };
        let params = ParkingParams { layout: Layout::Custom(g), ..ParkingParams::default() };
        let mut env = Parking::new(ParkingVariant::FullObs, &params).unwrap();
        let s0 = env.reset(Some(seed)).to_vec();
        prop_assert!(s0[0] >= g.start_x.0 && s0[0] <= g.start_x.1);
        prop_assert!(s0[1] >= g.start_y.0 && s0[1] <= g.start_y.1);
        let k = s0[3] / g.speed_step();
        prop_assert!((k - k.round()).abs() < 1e-9 && s0[3] >= 0.0 && s0[3] <= g.start_speed.1 + 1e-12);
        for &a in &actions {
            let o = env.step(a);
            let s = env.state().to_vec();
            prop_assert!(s[0].abs() <= ROOM_X && s[1].abs() <= ROOM_Y);
            if env.success() {
                prop_assert!(g.is_parked(&s));
                prop_assert!(!g.hits_obstacle(s[0], s[1], s[2]));
            }
            if !o.terminated {
                // Still going: the body overlaps no parked car and lies in the
                // room (a wall either ended the episode or stopped the car).
                prop_assert!(!g.pose_collides(s[0], s[1], s[2]), "{:?}", s);
            }
            if o.terminated || o.truncated {
                break;
            }
        }
    }

    /// On any layout, whatever its parameters: no pose whose body lies
    /// wholly outside the slot (the gap between the parked cars, from the
    /// curb to their outer edge) is ever parked, and a parked pose has its
    /// body's centre in the slot and sticks out into the lane by less than
    /// half the car's width. Poses are drawn around the slot, where the
    /// test is decided, and over the whole room.
    #[test]
    fn parked_means_between_the_parked_cars(
        g in layout(),
        near in any::<bool>(),
        u in (0.0f64..1.0, 0.0f64..1.0),
        heading in -0.3f64..0.3,
    ) {
        use swirl_envs::parking::{CAR_WIDTH, ROOM_X, ROOM_Y};
        let slot = g.slot();
        let (x, y) = if near {
            // The slot widened by a car length in x and by 0.3 m above.
            (slot[0] - 0.3 + u.0 * (slot[1] - slot[0] + 0.6), slot[2] + u.1 * (slot[3] - slot[2] + 0.3))
        } else {
            (-ROOM_X + 2.0 * ROOM_X * u.0, -ROOM_Y + 2.0 * ROOM_Y * u.1)
        };
        let state = [x, y, heading, 0.0];
        let corners = g.corners(x, y, heading);
        // Separating axes of two convex polygons: the slot's and the car's.
        let outside = {
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for p in &corners {
                x0 = x0.min(p[0]);
                x1 = x1.max(p[0]);
                y0 = y0.min(p[1]);
                y1 = y1.max(p[1]);
            }
            let box_apart = x1 <= slot[0] || x0 >= slot[1] || y1 <= slot[2] || y0 >= slot[3];
            let (sn, cs) = heading.sin_cos();
            let (bx, by) = g.body_centre(x, y, heading);
            let box_pts = [[slot[0], slot[2]], [slot[1], slot[2]], [slot[1], slot[3]], [slot[0], slot[3]]];
            let car_apart = [(cs, sn, 0.15), (-sn, cs, 0.075)].iter().any(|&(ax, ay, half)| {
                let c = bx * ax + by * ay;
                let d: Vec<f64> = box_pts.iter().map(|p| p[0] * ax + p[1] * ay).collect();
                d.iter().cloned().fold(f64::MIN, f64::max) <= c - half
                    || d.iter().cloned().fold(f64::MAX, f64::min) >= c + half
            });
            box_apart || car_apart
        };
        if g.is_parked(&state) {
            prop_assert!(!outside, "parked with the body outside the slot: {:?}", state);
            let (bx, by) = g.body_centre(x, y, heading);
            prop_assert!(bx >= slot[0] && bx <= slot[1] && by > slot[2] && by <= slot[3]);
            let top = corners.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
            prop_assert!(top - slot[3] < 0.5 * CAR_WIDTH, "sticks out {} m", top - slot[3]);
        }
        if outside {
            prop_assert!(!g.is_parked(&state));
        }
    }
}
