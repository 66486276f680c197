//! Parallel Parking (PP-FO, PP-PO and the transfer variant).
//!
//! A car with bicycle kinematics (RLPy's RCCar, in a 3 m × 2 m room) must
//! park in the slot between two parked cars along the bottom wall.
//!
//! - State `(x, y, heading, speed)`: `(x, y)` is the centre of the car (m),
//!   `heading` in `[−π, π]` (0 = facing +x), `speed` in `[−0.3, 0.3]` m/s.
//! - Actions `a = 3·i + j`: acceleration `{−1, 0, +1}[i]` × steering angle
//!   `{−π/6, 0, +π/6}[j]` (9 actions).
//! - Dynamics (Euler, Δt = 0.3 s, car length L = 0.3 m, as RLPy):
//!   `x' = x + v cos θ Δt`, `y' = y + v sin θ Δt`,
//!   `θ' = wrap(θ + v/L · tan(φ) Δt)`, `v' = clip(v + 0.1·acc·Δt, ±0.3)`,
//!   where φ is the commanded steering angle plus `left_bias` plus the noise:
//!   with probability `noise` (0.1) φ gets ±`noise_angle` (5°), each sign
//!   with probability `noise/2`. A speed below 1e-9 in magnitude is set to 0.
//! - Collision: the car (0.3 × 0.15 m rectangle) overlapping a parked car or
//!   leaving the room, checked at the midpoint and at the end of each step,
//!   ends the episode with reward 0. The state is then the end pose with the
//!   centre clamped into the room.
//! - Success: the whole car inside the slot, `|v| = 0`, heading within 15°
//!   of 0: reward 1 and the episode terminates. Otherwise reward 0; the
//!   episode is truncated after 200 steps.
//! - Start: `x ~ U(−0.5, −0.1)`, `y ~ U(−0.5, −0.4)`, `θ ~ U(−5°, 5°)`,
//!   `v = 0`: in the lane beside the slot, as a driver pulls up alongside.
//!
//! PP-FO observes the whole state; PP-PO observes `(x, y, heading)`; the
//! transfer variant (PP-FO observation) adds `left_bias` (default 5°) to
//! every steering angle.
use rand::RngExt;
use serde::{Deserialize, Serialize};
use swirl_core::{Env, Model, StepOutcome, seed};

use crate::error::{EnvError, Result};

/// Room half-extent in x (m).
pub const ROOM_X: f64 = 1.5;
/// Room half-extent in y (m).
pub const ROOM_Y: f64 = 1.0;
/// Car length (m).
pub const CAR_LENGTH: f64 = 0.3;
/// Car width (m).
pub const CAR_WIDTH: f64 = 0.15;
/// Time step (s).
pub const DT: f64 = 0.3;
/// RLPy's acceleration per unit command (m/s²), the strict layout's.
pub const ACCELERATION: f64 = 0.1;
/// RLPy's speed limit (m/s), the strict layout's.
pub const MAX_SPEED: f64 = 0.3;
/// Steering angle of the ±steer commands (rad).
pub const STEER: f64 = std::f64::consts::PI / 6.0;
/// Success tolerance on the heading (rad): 15°.
pub const HEADING_TOLERANCE: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// Speeds below this are "zero" (m/s).
pub const ZERO_SPEED: f64 = 1e-9;
/// The strict layout's parked cars `[xmin, xmax, ymin, ymax]` (m).
pub const OBSTACLES: [[f64; 4]; 2] = [[-1.0, -0.4, -1.0, -0.8], [0.4, 1.0, -1.0, -0.8]];
/// The strict layout's parking slot `[xmin, xmax, ymin, ymax]` (m).
pub const SLOT: [f64; 4] = [-0.4, 0.4, -1.0, -0.75];
/// Target heading in the slot (rad).
pub const TARGET_HEADING: f64 = 0.0;
/// The strict layout's start distribution: x range (m).
pub const START_X: (f64, f64) = (-0.5, -0.1);
/// The strict layout's start distribution: y range (m).
pub const START_Y: (f64, f64) = (-0.5, -0.4);
/// The strict layout's start distribution: heading half-range (rad): 5°.
pub const START_HEADING: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Speed change of one acceleration command over one step at RLPy's
/// acceleration (m/s): 0.03. A layout's own is [`ParkingGeometry::speed_step`].
pub const SPEED_STEP: f64 = ACCELERATION * DT;

/// What touching a wall of the room does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Walls {
    /// The episode ends, as a collision with a parked car does.
    End,
    /// The car stops where it was (speed 0) and the episode goes on, as
    /// RLPy's RCCar and the authors' car code clip at the walls.
    Stop,
}

/// What "0 velocity" means in the success test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ZeroSpeed {
    /// `|v| < 1e-9`: stopped.
    Exact,
    /// `|v| <= 0.03`: within one acceleration increment of stopped.
    OneIncrement,
}

/// Which poses count as parked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Parked {
    /// Between the parked cars (the paper's "parks between the
    /// obstacles"): the body's centre in the slot, no farther from the
    /// curb than the parked cars' outer edge, the whole body between them
    /// in x and sticking out into the lane by at most `tolerance` (less
    /// than half the car's width).
    #[default]
    BetweenCars,
    /// The body within the gap's x range and at most `tolerance` (up to
    /// 0.5 m) above the parked cars' outer edge: a car stopped in the lane
    /// beside the gap counts as parked. Kept only for the `Lane` layout.
    BesideGap,
}

/// The open parts of the parking domain: where the parked cars and the slot
/// are, where the kinematic reference point sits on the car, what counts as
/// parked, what a wall does and where the car starts. The paper fixes
/// none of them; [`ParkingGeometry::strict`] is the first reconstruction,
/// [`ParkingGeometry::calibrated`] the one chosen on plain Q-learning
/// (docs/DOMAINS.md, *Calibration*).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParkingGeometry {
    /// Distance (m) from the centre of the car's body back to the kinematic
    /// reference point `(x, y)`: 0 puts it at the centre (mirror-symmetric
    /// forward and backward motion); 0.1 at a rear axle 5 cm from the rear
    /// bumper, the body ahead of it, as on a real car (rear off-tracking).
    pub axle_offset: f64,
    /// Length of the gap between the two parked cars (m).
    pub slot_length: f64,
    /// Depth of the parked cars, from the bottom wall (m).
    pub slot_depth: f64,
    /// Length of each parked car (m).
    pub obstacle_length: f64,
    /// How far the parked car's body may stick out into the lane, above
    /// the parked cars' outer edge (m): less than half the car's width, so
    /// that a parked car lies between the parked cars, not in the lane
    /// beside them.
    pub tolerance: f64,
    /// What "0 velocity" means.
    pub zero_speed: ZeroSpeed,
    /// What a wall does.
    pub walls: Walls,
    /// Start: range of the reference point's x (m).
    pub start_x: (f64, f64),
    /// Start: range of the reference point's y (m).
    pub start_y: (f64, f64),
    /// Start: heading half-range (degrees) around 0.
    pub start_heading: f64,
    /// Start: range of the forward speed (m/s), drawn uniformly among the
    /// multiples of one acceleration increment (0.03 m/s) in the range: a
    /// car that pulls up still rolling. Default `(0, 0)`: at rest.
    #[serde(default)]
    pub start_speed: (f64, f64),
    /// Speed limit (m/s); RLPy's 0.3 by default.
    #[serde(default = "default_max_speed")]
    pub max_speed: f64,
    /// Acceleration per unit command (m/s²); RLPy's 0.1 by default, a
    /// speed change of 0.03 m/s per step.
    #[serde(default = "default_acceleration")]
    pub acceleration: f64,
    /// Which poses count as parked (default [`Parked::BetweenCars`]).
    #[serde(default)]
    pub parked: Parked,
}

fn default_max_speed() -> f64 {
    MAX_SPEED
}

fn default_acceleration() -> f64 {
    ACCELERATION
}

impl ParkingGeometry {
    /// The first reconstruction (the experiments `pp-fo-strict` and
    /// `pp-po-strict`): reference at the centre, a 0.8 m slot between two
    /// 0.6 m × 0.2 m parked cars, the whole car within 5 cm of the slot's
    /// top, stopped exactly, walls end the episode, start in the lane
    /// beside the slot.
    pub const fn strict() -> Self {
        ParkingGeometry {
            axle_offset: 0.0,
            slot_length: 0.8,
            slot_depth: 0.2,
            obstacle_length: 0.6,
            tolerance: 0.05,
            zero_speed: ZeroSpeed::Exact,
            walls: Walls::End,
            start_x: START_X,
            start_y: START_Y,
            start_heading: 5.0,
            start_speed: (0.0, 0.0),
            max_speed: MAX_SPEED,
            acceleration: ACCELERATION,
            parked: Parked::BetweenCars,
        }
    }

    /// The layout chosen by the calibration on plain Q-learning
    /// (docs/DOMAINS.md, *Calibration*): the default of every parking domain.
    pub const fn calibrated() -> Self {
        CALIBRATED
    }

    /// This layout with another "parked" test.
    pub const fn with_parked(mut self, parked: Parked) -> Self {
        self.parked = parked;
        self
    }

    /// The calibration's earlier frozen point, whose "parked" accepts a car
    /// stopped in the lane beside the gap (the experiments `pp-fo-lane` and
    /// `pp-po-lane`).
    pub const fn lane() -> Self {
        LANE
    }

    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        let finite_in = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !finite_in(self.axle_offset, 0.0, 0.5 * CAR_LENGTH) {
            return Err(EnvError::param("axle_offset", "must be in [0, 0.15] m"));
        }
        if !finite_in(self.slot_depth, CAR_WIDTH, 0.6) {
            return Err(EnvError::param("slot_depth", "must be in [0.15, 0.6] m"));
        }
        if !finite_in(self.obstacle_length, 0.05, 1.2) {
            return Err(EnvError::param(
                "obstacle_length",
                "must be in [0.05, 1.2] m",
            ));
        }
        if !finite_in(
            self.slot_length,
            CAR_LENGTH,
            2.0 * ROOM_X - 2.0 * self.obstacle_length,
        ) {
            return Err(EnvError::param(
                "slot_length",
                "must be at least the car's length (0.3 m) and leave room for both parked cars",
            ));
        }
        match self.parked {
            Parked::BetweenCars => {
                if !(finite_in(self.tolerance, 0.0, 0.5 * CAR_WIDTH)
                    && self.tolerance < 0.5 * CAR_WIDTH)
                {
                    return Err(EnvError::param(
                        "tolerance",
                        "must be in [0, 0.075) m: less than half the car's width, so that a parked car lies between the parked cars",
                    ));
                }
            }
            Parked::BesideGap => {
                if !finite_in(self.tolerance, 0.0, 0.5) {
                    return Err(EnvError::param("tolerance", "must be in [0, 0.5] m"));
                }
            }
        }
        if !finite_in(self.max_speed, 0.05, 1.0) {
            return Err(EnvError::param("max_speed", "must be in [0.05, 1] m/s"));
        }
        if !finite_in(self.acceleration, 0.01, 1.0) {
            return Err(EnvError::param("acceleration", "must be in [0.01, 1] m/s²"));
        }
        let (x0, x1) = self.start_x;
        let (y0, y1) = self.start_y;
        if !(finite_in(x0, -ROOM_X, ROOM_X) && finite_in(x1, x0, ROOM_X)) {
            return Err(EnvError::param(
                "start_x",
                "must be an increasing range inside the room",
            ));
        }
        if !(finite_in(y0, -ROOM_Y, ROOM_Y) && finite_in(y1, y0, ROOM_Y)) {
            return Err(EnvError::param(
                "start_y",
                "must be an increasing range inside the room",
            ));
        }
        if !finite_in(self.start_heading, 0.0, 180.0) {
            return Err(EnvError::param(
                "start_heading",
                "must be in [0, 180] degrees",
            ));
        }
        let (v0, v1) = self.start_speed;
        let vmax = self.max_speed;
        if !(finite_in(v0, -vmax, vmax) && finite_in(v1, v0, vmax)) {
            return Err(EnvError::param(
                "start_speed",
                format!("must be an increasing range within the speed limit (|v| <= {vmax})"),
            ));
        }
        // Every corner of the start box, straight and at the heading
        // bounds, must be a free pose.
        let hd = self.start_heading.to_radians();
        for x in [x0, x1] {
            for y in [y0, y1] {
                for h in [-hd, 0.0, hd] {
                    if self.pose_collides(x, y, h) {
                        return Err(EnvError::param(
                            "start_x/start_y",
                            format!(
                                "the start pose ({x}, {y}, {:.1}°) overlaps a parked car or a wall",
                                h.to_degrees()
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The parked cars `[xmin, xmax, ymin, ymax]` (m).
    pub fn obstacles(&self) -> [[f64; 4]; 2] {
        let h = 0.5 * self.slot_length;
        let top = -ROOM_Y + self.slot_depth;
        [
            [-h - self.obstacle_length, -h, -ROOM_Y, top],
            [h, h + self.obstacle_length, -ROOM_Y, top],
        ]
    }

    /// The slot `[xmin, xmax, ymin, ymax]`: the gap between the parked
    /// cars, from the curb (the bottom wall) to their outer edge.
    pub fn slot(&self) -> [f64; 4] {
        let h = 0.5 * self.slot_length;
        [-h, h, -ROOM_Y, -ROOM_Y + self.slot_depth]
    }

    /// The box a parked car's body must lie in `[xmin, xmax, ymin, ymax]`:
    /// the slot, up to `tolerance` above the parked cars.
    pub fn parked_zone(&self) -> [f64; 4] {
        let s = self.slot();
        [s[0], s[1], s[2], s[3] + self.tolerance]
    }

    /// Speed change of one acceleration command over one step (m/s).
    #[inline]
    pub fn speed_step(&self) -> f64 {
        self.acceleration * DT
    }

    /// Bounds of the state `(x, y, heading, speed)` on this layout.
    pub fn state_bounds(&self) -> Vec<(f64, f64)> {
        use std::f64::consts::PI;
        vec![
            (-ROOM_X, ROOM_X),
            (-ROOM_Y, ROOM_Y),
            (-PI, PI),
            (-self.max_speed, self.max_speed),
        ]
    }

    /// Centre of the car's body at pose `(x, y, heading)` of the reference point.
    #[inline]
    pub fn body_centre(&self, x: f64, y: f64, h: f64) -> (f64, f64) {
        if self.axle_offset == 0.0 {
            (x, y)
        } else {
            let (s, c) = h.sin_cos();
            (x + self.axle_offset * c, y + self.axle_offset * s)
        }
    }

    /// The four corners of the car's body at pose `(x, y, heading)`.
    #[inline]
    pub fn corners(&self, x: f64, y: f64, h: f64) -> [[f64; 2]; 4] {
        let (bx, by) = self.body_centre(x, y, h);
        corners(bx, by, h)
    }

    /// Whether the body leaves the room at this pose.
    #[inline]
    pub fn outside_room(&self, x: f64, y: f64, h: f64) -> bool {
        // Far from every wall (bounding circle inside the room) the body
        // cannot leave it: skip the corners.
        let (bx, by) = self.body_centre(x, y, h);
        let r = CAR_RADIUS + 1e-9;
        if bx.abs() + r < ROOM_X && by.abs() + r < ROOM_Y {
            return false;
        }
        corners(bx, by, h)
            .iter()
            .any(|p| p[0].abs() > ROOM_X || p[1].abs() > ROOM_Y)
    }

    /// Whether the body overlaps a parked car at this pose.
    #[inline]
    pub fn hits_obstacle(&self, x: f64, y: f64, h: f64) -> bool {
        let (bx, by) = self.body_centre(x, y, h);
        let r = CAR_RADIUS + 1e-9;
        let obstacles = self.obstacles();
        if obstacles.iter().all(|o| {
            let dx = (o[0] - bx).max(bx - o[1]).max(0.0);
            let dy = (o[2] - by).max(by - o[3]).max(0.0);
            dx * dx + dy * dy > r * r
        }) {
            return false;
        }
        let k = corners(bx, by, h);
        obstacles.iter().any(|o| rect_overlaps(&k, bx, by, h, o))
    }

    /// Whether the car at this pose overlaps a parked car or leaves the room.
    #[inline]
    pub fn pose_collides(&self, x: f64, y: f64, h: f64) -> bool {
        self.outside_room(x, y, h) || self.hits_obstacle(x, y, h)
    }

    /// Whether the car is between the parked cars at this pose: the body's
    /// centre lies in the [`slot`](Self::slot) (between the parked cars in
    /// x, no farther from the curb than their outer edge), the whole body
    /// lies between them in x and above the curb, and it sticks out above
    /// their outer edge by at most `tolerance` (less than half the car's
    /// width).
    /// With [`Parked::BesideGap`], only the whole body's test applies.
    #[inline]
    pub fn in_slot(&self, x: f64, y: f64, h: f64) -> bool {
        let slot = self.slot();
        let (bx, by) = self.body_centre(x, y, h);
        if self.parked == Parked::BetweenCars
            && !(bx >= slot[0] && bx <= slot[1] && by > slot[2] && by <= slot[3])
        {
            return false;
        }
        let zone = self.parked_zone();
        self.corners(x, y, h)
            .iter()
            .all(|p| p[0] >= zone[0] && p[0] <= zone[1] && p[1] > zone[2] && p[1] <= zone[3])
    }

    /// Whether the speed counts as "0 velocity".
    #[inline]
    pub fn stopped(&self, v: f64) -> bool {
        match self.zero_speed {
            ZeroSpeed::Exact => v.abs() < ZERO_SPEED,
            ZeroSpeed::OneIncrement => v.abs() <= self.speed_step() + 1e-9,
        }
    }

    /// The parking success condition on a state.
    #[inline]
    pub fn is_parked(&self, s: &[f64]) -> bool {
        self.stopped(s[3])
            && wrap_angle(s[2] - TARGET_HEADING).abs() <= HEADING_TOLERANCE
            && self.in_slot(s[0], s[1], s[2])
    }

    /// Draw a start state from the start distribution.
    pub fn sample_start(&self, rng: &mut seed::Rng) -> [f64; 4] {
        let hd = self.start_heading.to_radians();
        let draw = |rng: &mut seed::Rng, (lo, hi): (f64, f64)| {
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        };
        let x = draw(rng, self.start_x);
        let y = draw(rng, self.start_y);
        let h = if hd > 0.0 {
            rng.random_range(-hd..hd)
        } else {
            0.0
        };
        // Multiples of the acceleration increment, so that braking reaches
        // exactly 0.
        let step = self.speed_step();
        let (k0, k1) = (
            (self.start_speed.0 / step - 1e-9).ceil() as i64,
            (self.start_speed.1 / step + 1e-9).floor() as i64,
        );
        let v = if k1 > k0 {
            rng.random_range(k0..=k1) as f64 * step
        } else if k1 == k0 {
            k0 as f64 * step
        } else {
            0.0
        };
        [x, y, h, v]
    }
}

/// The lane layout (`pp-fo-lane`, `pp-po-lane`): the calibration's earlier
/// frozen point, whose "parked" accepts a car stopped in the lane beside
/// the gap ([`Parked::BesideGap`], up to 0.25 m above the parked cars).
/// Reference at the centre, a 0.8 m gap, stopped within one acceleration
/// increment, walls stop the car, start alongside the front parked car
/// still rolling forward at up to 0.3 m/s.
const LANE: ParkingGeometry = ParkingGeometry {
    axle_offset: 0.0,
    slot_length: 0.8,
    slot_depth: 0.2,
    obstacle_length: 0.6,
    tolerance: 0.25,
    zero_speed: ZeroSpeed::OneIncrement,
    walls: Walls::Stop,
    start_x: (0.45, 0.65),
    start_y: (-0.65, -0.6),
    start_heading: 5.0,
    start_speed: (0.0, 0.3),
    max_speed: MAX_SPEED,
    acceleration: ACCELERATION,
    parked: Parked::BesideGap,
};

/// The calibrated layout (docs/DOMAINS.md, *Calibration*): the nearest
/// point of the calibration to the paper's four plain Q-learning figures,
/// parked between the parked cars.
///
/// Reference at the centre, a 1.0 m gap between 0.6 m × 0.2 m parked cars,
/// the body at most 0.07 m above their outer edge, stopped within one
/// acceleration increment (0.06 m/s), speed limit 0.45 m/s, acceleration
/// 0.2 m/s², walls stop the car, start alongside the front parked car still
/// rolling forward at up to 0.45 m/s.
const CALIBRATED: ParkingGeometry = ParkingGeometry {
    slot_length: 1.0,
    tolerance: 0.07,
    start_x: (0.55, 0.75),
    start_speed: (0.0, 0.45),
    max_speed: 0.45,
    acceleration: 0.2,
    parked: Parked::BetweenCars,
    ..LANE
};

/// Which layout a parking domain uses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum Layout {
    /// [`ParkingGeometry::calibrated`] (the default).
    #[default]
    Calibrated,
    /// [`ParkingGeometry::strict`].
    Strict,
    /// [`ParkingGeometry::lane`]: "parked" accepts a car in the lane.
    Lane,
    /// Any other layout.
    Custom(ParkingGeometry),
}

impl Layout {
    /// The geometry of this layout.
    pub fn geometry(&self) -> ParkingGeometry {
        match self {
            Layout::Calibrated => ParkingGeometry::calibrated(),
            Layout::Strict => ParkingGeometry::strict(),
            Layout::Lane => ParkingGeometry::lane(),
            Layout::Custom(g) => *g,
        }
    }
}

/// Acceleration command of action `a`.
#[inline]
pub fn accel_of(a: usize) -> f64 {
    (a / 3) as f64 - 1.0
}
/// Steering command (rad) of action `a`.
#[inline]
pub fn steer_of(a: usize) -> f64 {
    ((a % 3) as f64 - 1.0) * STEER
}

/// Parameters of the parking domains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParkingParams {
    /// Probability that the steering angle is perturbed by ±`noise_angle` (default 0.1).
    pub noise: f64,
    /// Size of the steering perturbation in degrees (default 5).
    pub noise_angle: f64,
    /// Constant steering bias toward the left (counter-clockwise), degrees;
    /// `None` = the domain's default: 0 for PP-FO and PP-PO, 5 for PP-transfer.
    pub left_bias: Option<f64>,
    /// Episode step limit (default 200).
    pub max_steps: usize,
    /// The slot, parked cars, success test, walls and start (default
    /// [`Layout::Calibrated`]; [`Layout::Strict`] is the first reconstruction).
    pub layout: Layout,
}

impl Default for ParkingParams {
    fn default() -> Self {
        ParkingParams {
            noise: 0.1,
            noise_angle: 5.0,
            left_bias: None,
            max_steps: 200,
            layout: Layout::Calibrated,
        }
    }
}

/// Default left bias of the transfer variant (degrees).
pub const TRANSFER_LEFT_BIAS: f64 = 5.0;

impl ParkingParams {
    /// The defaults on the strict layout.
    pub fn strict() -> Self {
        ParkingParams {
            layout: Layout::Strict,
            ..ParkingParams::default()
        }
    }

    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.noise) {
            return Err(EnvError::param("noise", "must be a probability in [0, 1]"));
        }
        if !(self.noise_angle.is_finite() && (0.0..=90.0).contains(&self.noise_angle)) {
            return Err(EnvError::param("noise_angle", "must be in [0, 90] degrees"));
        }
        if let Some(b) = self.left_bias
            && !(b.is_finite() && b.abs() <= 60.0)
        {
            return Err(EnvError::param("left_bias", "must be in [-60, 60] degrees"));
        }
        if self.max_steps == 0 {
            return Err(EnvError::param("max_steps", "must be positive"));
        }
        self.layout.geometry().validate()
    }
}

/// Which parking variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParkingVariant {
    /// Full observation `(x, y, heading, speed)`.
    FullObs,
    /// Partial observation `(x, y, heading)`.
    PartialObs,
    /// Full observation, steering biased to the left.
    Transfer,
}

impl ParkingVariant {
    /// The domain name.
    pub fn name(self) -> &'static str {
        match self {
            ParkingVariant::FullObs => "pp-fo",
            ParkingVariant::PartialObs => "pp-po",
            ParkingVariant::Transfer => "pp-transfer",
        }
    }
    /// Observation dimension.
    pub fn obs_dim(self) -> usize {
        if self == ParkingVariant::PartialObs {
            3
        } else {
            4
        }
    }
}

/// The checked dynamics of one parking variant (shared by the environment,
/// the model and the planner).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParkingDynamics {
    /// Perturbation probability.
    pub noise: f64,
    /// Perturbation angle (rad).
    pub noise_angle: f64,
    /// Steering bias (rad).
    pub bias: f64,
    /// Step limit.
    pub max_steps: usize,
    /// Variant.
    pub variant: ParkingVariant,
    /// Layout.
    pub geometry: ParkingGeometry,
    /// `tan` of the steering angle per steering command and noise branch.
    tan_table: [[f64; 3]; 3],
}

impl ParkingDynamics {
    /// Check `params` and resolve the variant's defaults.
    pub fn new(variant: ParkingVariant, params: &ParkingParams) -> Result<Self> {
        params.validate()?;
        let bias = params
            .left_bias
            .unwrap_or(if variant == ParkingVariant::Transfer {
                TRANSFER_LEFT_BIAS
            } else {
                0.0
            });
        let (noise_angle, bias) = (params.noise_angle.to_radians(), bias.to_radians());
        let mut tan_table = [[0.0; 3]; 3];
        for (j, row) in tan_table.iter_mut().enumerate() {
            for (b, eps) in [0.0, noise_angle, -noise_angle].into_iter().enumerate() {
                row[b] = (steer_of(j) + bias + eps).tan();
            }
        }
        Ok(ParkingDynamics {
            noise: params.noise,
            noise_angle,
            bias,
            max_steps: params.max_steps,
            variant,
            geometry: params.layout.geometry(),
            tan_table,
        })
    }

    /// One step with the steering perturbation `eps` (rad) already chosen.
    /// Returns the next state and whether the car collided on the way.
    #[inline]
    pub fn advance(&self, s: &[f64; 4], action: usize, eps: f64) -> ([f64; 4], bool) {
        let tan_phi = (steer_of(action) + self.bias + eps).tan();
        self.advance_tan(s, action, tan_phi)
    }

    /// [`advance`](Self::advance) on noise branch `b` (0: none, 1: +noise_angle,
    /// 2: −noise_angle), with the steering tangents precomputed.
    #[inline]
    pub fn advance_branch(&self, s: &[f64; 4], action: usize, b: usize) -> ([f64; 4], bool) {
        self.advance_tan(s, action, self.tan_table[action % 3][b])
    }

    #[inline]
    fn advance_tan(&self, s: &[f64; 4], action: usize, tan_phi: f64) -> ([f64; 4], bool) {
        let g = &self.geometry;
        let n = kinematics_tan(s, accel_of(action), tan_phi, g.speed_step(), g.max_speed);
        let mid = [
            0.5 * (s[0] + n[0]),
            0.5 * (s[1] + n[1]),
            s[2] + 0.5 * wrap_angle(n[2] - s[2]),
        ];
        let mut hit = g.hits_obstacle(n[0], n[1], n[2]) || g.hits_obstacle(mid[0], mid[1], mid[2]);
        if !hit && (g.outside_room(n[0], n[1], n[2]) || g.outside_room(mid[0], mid[1], mid[2])) {
            match g.walls {
                Walls::End => hit = true,
                // The car stops where it was.
                Walls::Stop => return ([s[0], s[1], s[2], 0.0], false),
            }
        }
        if hit {
            let c = [
                n[0].clamp(-ROOM_X, ROOM_X),
                n[1].clamp(-ROOM_Y, ROOM_Y),
                n[2],
                n[3],
            ];
            (c, true)
        } else {
            (n, false)
        }
    }
}

/// Wrap an angle to `[−π, π]`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..=PI).contains(&a) {
        a
    } else {
        let r = (a + PI).rem_euclid(TAU) - PI;
        if r < -PI { r + TAU } else { r }
    }
}

/// The deterministic bicycle step with steering angle `steer` (rad), at
/// RLPy's acceleration and speed limit.
#[inline]
pub fn kinematics(s: &[f64; 4], accel: f64, steer: f64) -> [f64; 4] {
    kinematics_tan(s, accel, steer.tan(), SPEED_STEP, MAX_SPEED)
}

/// The bicycle step given `tan(steer)`, the speed change of one
/// acceleration command (m/s) and the speed limit (m/s).
#[inline]
pub fn kinematics_tan(
    s: &[f64; 4],
    accel: f64,
    tan_steer: f64,
    speed_step: f64,
    max_speed: f64,
) -> [f64; 4] {
    let [x, y, h, v] = *s;
    let (sh, ch) = h.sin_cos();
    let nx = x + v * ch * DT;
    let ny = y + v * sh * DT;
    let nh = wrap_angle(h + v / CAR_LENGTH * tan_steer * DT);
    let mut nv = (v + accel * speed_step).clamp(-max_speed, max_speed);
    if nv.abs() < ZERO_SPEED {
        nv = 0.0;
    }
    [nx, ny, nh, nv]
}

/// The four corners of the car at pose `(x, y, heading)`.
#[inline]
pub fn corners(x: f64, y: f64, h: f64) -> [[f64; 2]; 4] {
    let (s, c) = h.sin_cos();
    let (hl, hw) = (0.5 * CAR_LENGTH, 0.5 * CAR_WIDTH);
    let (fx, fy) = (c * hl, s * hl);
    let (lx, ly) = (-s * hw, c * hw);
    [
        [x + fx + lx, y + fy + ly],
        [x + fx - lx, y + fy - ly],
        [x - fx - lx, y - fy - ly],
        [x - fx + lx, y - fy + ly],
    ]
}

/// Half the car's diagonal: the radius of its bounding circle.
const CAR_RADIUS: f64 = 0.167_705_098_312_484_23; // sqrt(0.15² + 0.075²)

/// Separating-axis test of the car (corners `k`, pose `x, y, h`) against an
/// axis-aligned box `[xmin, xmax, ymin, ymax]`. Touching is not overlapping.
#[inline]
fn rect_overlaps(k: &[[f64; 2]; 4], x: f64, y: f64, h: f64, o: &[f64; 4]) -> bool {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in k {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    if x1 <= o[0] || x0 >= o[1] || y1 <= o[2] || y0 >= o[3] {
        return false;
    }
    // The car's own axes: project the box corners.
    let (s, c) = h.sin_cos();
    let box_pts = [[o[0], o[2]], [o[1], o[2]], [o[1], o[3]], [o[0], o[3]]];
    for (ax, ay, half) in [(c, s, 0.5 * CAR_LENGTH), (-s, c, 0.5 * CAR_WIDTH)] {
        let centre = x * ax + y * ay;
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for p in &box_pts {
            let d = p[0] * ax + p[1] * ay;
            lo = lo.min(d);
            hi = hi.max(d);
        }
        if hi <= centre - half || lo >= centre + half {
            return false;
        }
    }
    true
}

/// A parking environment.
#[derive(Clone, Debug)]
pub struct Parking {
    dynamics: ParkingDynamics,
    state: [f64; 4],
    obs: [f64; 4],
    t: usize,
    success: bool,
    rng: seed::Rng,
}

impl Parking {
    /// Build a variant with checked parameters.
    pub fn new(variant: ParkingVariant, params: &ParkingParams) -> Result<Parking> {
        let dynamics = ParkingDynamics::new(variant, params)?;
        let mut p = Parking {
            dynamics,
            state: [0.0; 4],
            obs: [0.0; 4],
            t: 0,
            success: false,
            rng: seed::rng(0),
        };
        p.reset(Some(0));
        Ok(p)
    }

    /// The resolved dynamics.
    pub fn dynamics(&self) -> &ParkingDynamics {
        &self.dynamics
    }

    /// The dynamics model of this variant.
    pub fn model(&self) -> ParkingModel {
        ParkingModel {
            dynamics: self.dynamics,
        }
    }

    /// Draw a start state from this domain's start distribution.
    pub fn sample_start(&self, rng: &mut seed::Rng) -> [f64; 4] {
        self.dynamics.geometry.sample_start(rng)
    }

    #[inline]
    fn refresh_obs(&mut self) {
        self.obs = self.state;
    }
}

impl Env for Parking {
    fn name(&self) -> &str {
        self.dynamics.variant.name()
    }
    fn obs_dim(&self) -> usize {
        self.dynamics.variant.obs_dim()
    }
    fn n_actions(&self) -> usize {
        9
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        let mut b = self.dynamics.geometry.state_bounds();
        b.truncate(self.obs_dim());
        b
    }
    fn obs_names(&self) -> Vec<String> {
        let mut n = self.state_names();
        n.truncate(self.obs_dim());
        n
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y", "heading", "speed"].map(String::from).to_vec()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Some(s) = seed {
            self.rng = seed::rng(s);
        }
        self.state = self.dynamics.geometry.sample_start(&mut self.rng);
        self.t = 0;
        self.success = false;
        self.refresh_obs();
        &self.obs[..self.dynamics.variant.obs_dim()]
    }
    #[inline]
    fn step(&mut self, action: usize) -> StepOutcome {
        assert!(action < 9, "parking action {action} out of range 0..9");
        let d = &self.dynamics;
        let mut branch = 0;
        if d.noise > 0.0 {
            let u: f64 = self.rng.random();
            if u < 0.5 * d.noise {
                branch = 1;
            } else if u < d.noise {
                branch = 2;
            }
        }
        let (n, hit) = d.advance_branch(&self.state, action, branch);
        self.state = n;
        self.t += 1;
        self.refresh_obs();
        let parked = !hit && self.dynamics.geometry.is_parked(&n);
        self.success = parked;
        let terminated = hit || parked;
        StepOutcome {
            reward: if parked { 1.0 } else { 0.0 },
            terminated,
            truncated: !terminated && self.t >= self.dynamics.max_steps,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs[..self.dynamics.variant.obs_dim()]
    }
    fn state(&self) -> &[f64] {
        &self.state
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        if state.len() != 4 {
            return Err(EnvError::State(format!(
                "a parking state is (x, y, heading, speed): got {} values",
                state.len()
            ))
            .into());
        }
        if state.iter().any(|v| !v.is_finite())
            || state[0].abs() > ROOM_X
            || state[1].abs() > ROOM_Y
            || state[3].abs() > self.dynamics.geometry.max_speed
        {
            return Err(EnvError::State(format!(
                "parking state {state:?} is outside the room (|x| <= 1.5, |y| <= 1) or the speed limit (|v| <= {})",
                self.dynamics.geometry.max_speed
            ))
            .into());
        }
        self.state = [state[0], state[1], wrap_angle(state[2]), state[3]];
        self.success = false;
        self.refresh_obs();
        Ok(())
    }
    fn success(&self) -> bool {
        self.success
    }
    fn max_steps(&self) -> usize {
        self.dynamics.max_steps
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// Bounds of the parking state at RLPy's speed limit (a layout's own are
/// [`ParkingGeometry::state_bounds`]).
pub fn state_bounds() -> Vec<(f64, f64)> {
    ParkingGeometry::strict().state_bounds()
}

/// The parking dynamics as a [`Model`]: `outcomes()` enumerates the three
/// steering branches (no perturbation, +noise_angle, −noise_angle).
/// `is_terminal` is "parked, or the pose overlaps an obstacle or a wall";
/// a collision seen only at a step's midpoint is not visible to it.
#[derive(Clone, Copy, Debug)]
pub struct ParkingModel {
    dynamics: ParkingDynamics,
}

impl ParkingModel {
    /// The model of a variant.
    pub fn new(variant: ParkingVariant, params: &ParkingParams) -> Result<Self> {
        Ok(ParkingModel {
            dynamics: ParkingDynamics::new(variant, params)?,
        })
    }
}

impl Model for ParkingModel {
    fn state_dim(&self) -> usize {
        4
    }
    fn n_actions(&self) -> usize {
        9
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        self.dynamics.geometry.state_bounds()
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        obs.clear();
        obs.extend_from_slice(&state[..self.dynamics.variant.obs_dim()]);
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        out.clear();
        let s = [state[0], state[1], state[2], state[3]];
        let d = &self.dynamics;
        let branches: &[(f64, f64)] = if d.noise > 0.0 && d.noise_angle > 0.0 {
            &[
                (0.0, 1.0 - d.noise),
                (d.noise_angle, 0.5 * d.noise),
                (-d.noise_angle, 0.5 * d.noise),
            ]
        } else {
            &[(0.0, 1.0)]
        };
        for (b, &(_, p)) in branches.iter().enumerate() {
            if p > 0.0 {
                out.push((d.advance_branch(&s, action, b).0.to_vec(), p));
            }
        }
    }
    fn is_terminal(&self, state: &[f64]) -> bool {
        let g = &self.dynamics.geometry;
        g.is_parked(state)
            || g.hits_obstacle(state[0], state[1], state[2])
            || (g.walls == Walls::End && g.outside_room(state[0], state[1], state[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tests pin the strict layout, whose numbers they quote.
    const G: ParkingGeometry = ParkingGeometry::strict();

    fn quiet(v: ParkingVariant) -> Parking {
        let p = ParkingParams {
            noise: 0.0,
            layout: Layout::Strict,
            ..Default::default()
        };
        Parking::new(v, &p).unwrap()
    }

    #[test]
    fn action_table() {
        assert_eq!((accel_of(0), steer_of(0)), (-1.0, -STEER));
        assert_eq!((accel_of(4), steer_of(4)), (0.0, 0.0));
        assert_eq!((accel_of(8), steer_of(8)), (1.0, STEER));
    }

    #[test]
    fn kinematics_closed_form() {
        let s = [0.1, 0.2, 0.3, 0.2];
        let n = kinematics(&s, 1.0, STEER);
        assert!((n[0] - (0.1 + 0.2 * 0.3f64.cos() * 0.3)).abs() < 1e-15);
        assert!((n[1] - (0.2 + 0.2 * 0.3f64.sin() * 0.3)).abs() < 1e-15);
        assert!((n[2] - (0.3 + 0.2 / 0.3 * STEER.tan() * 0.3)).abs() < 1e-15);
        assert!((n[3] - 0.23).abs() < 1e-12);
        // Speed limit and snap to zero.
        assert_eq!(kinematics(&[0.0, 0.0, 0.0, 0.29], 1.0, 0.0)[3], 0.3);
        let mut s = [0.0, 0.0, 0.0, 0.3];
        for _ in 0..10 {
            s = kinematics(&s, -1.0, 0.0);
        }
        assert_eq!(s[3], 0.0);
    }

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        for a in [-10.0, -PI - 0.1, -PI, 0.0, PI, PI + 0.1, 7.0, 100.0] {
            let w = wrap_angle(a);
            assert!((-PI..=PI).contains(&w));
            assert!(
                ((w - a) / (2.0 * PI)).fract().abs() < 1e-9
                    || ((w - a) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9
            );
        }
    }

    #[test]
    fn collisions_with_obstacles_and_walls() {
        assert!(!G.pose_collides(0.0, 0.0, 0.0));
        assert!(G.pose_collides(0.7, -0.9, 0.0)); // inside the front car
        assert!(G.pose_collides(0.5, -0.75, 0.0)); // overlaps its top edge
        assert!(!G.pose_collides(0.5, -0.7, 0.0)); // just above it
        assert!(G.pose_collides(1.45, 0.0, 0.0)); // nose through the right wall
        assert!(G.pose_collides(0.0, 0.95, 0.0)); // side through the top wall
        assert!(!G.pose_collides(0.0, -0.875, 0.0)); // in the slot
        assert!(G.pose_collides(0.0, -0.95, 0.0)); // on the curb
    }

    #[test]
    fn separating_axis_test_agrees_with_dense_sampling() {
        let mut rng = seed::rng(9);
        let mut checked = 0;
        for _ in 0..3000 {
            let x = rng.random_range(0.1..0.8);
            let y = rng.random_range(-0.95..-0.55);
            let h = rng.random_range(-3.2..3.2);
            let sat = OBSTACLES
                .iter()
                .any(|o| rect_overlaps(&corners(x, y, h), x, y, h, o));
            // Dense sample of the car's rectangle; skip near-touching cases.
            let (s, c) = f64::sin_cos(h);
            let (mut inside, mut margin) = (false, f64::MAX);
            for i in 0..=60 {
                for j in 0..=30 {
                    let u = (i as f64 / 60.0 - 0.5) * CAR_LENGTH;
                    let w = (j as f64 / 30.0 - 0.5) * CAR_WIDTH;
                    let (px, py) = (x + c * u - s * w, y + s * u + c * w);
                    for o in &OBSTACLES {
                        let d = (px - o[0]).min(o[1] - px).min(py - o[2]).min(o[3] - py);
                        if d > 0.0 {
                            inside = true;
                        }
                        margin = margin.min(d.abs());
                    }
                }
            }
            if margin < 0.01 {
                continue;
            }
            checked += 1;
            assert_eq!(sat, inside, "pose ({x}, {y}, {h})");
        }
        assert!(checked > 1000);
    }

    #[test]
    fn bounding_circle_prefilter_is_conservative() {
        // Against the exact test without the prefilter, over random poses.
        let mut rng = seed::rng(4);
        for _ in 0..20_000 {
            let (x, y, h) = (
                rng.random_range(-1.6..1.6),
                rng.random_range(-1.1..1.1),
                rng.random_range(-3.2..3.2),
            );
            let k = corners(x, y, h);
            let exact = k.iter().any(|p| p[0].abs() > ROOM_X || p[1].abs() > ROOM_Y)
                || OBSTACLES.iter().any(|o| rect_overlaps(&k, x, y, h, o));
            assert_eq!(G.pose_collides(x, y, h), exact, "({x}, {y}, {h})");
        }
    }

    #[test]
    fn branch_table_matches_direct_angles() {
        let d = ParkingDynamics::new(ParkingVariant::Transfer, &ParkingParams::default()).unwrap();
        let s = [0.1, -0.2, 0.4, 0.21];
        for a in 0..9 {
            for (b, eps) in [0.0, d.noise_angle, -d.noise_angle].into_iter().enumerate() {
                assert_eq!(d.advance_branch(&s, a, b), d.advance(&s, a, eps));
            }
        }
    }

    #[test]
    fn slot_and_success() {
        assert!(G.is_parked(&[0.0, -0.875, 0.0, 0.0]));
        assert!(G.is_parked(&[0.0, -0.875, 0.2, 0.0]));
        assert!(!G.is_parked(&[0.0, -0.875, 0.3, 0.0])); // > 15 degrees
        assert!(!G.is_parked(&[0.0, -0.875, 0.0, 0.03])); // moving
        assert!(!G.is_parked(&[0.3, -0.875, 0.0, 0.0])); // nose out of the slot
        assert!(!G.is_parked(&[0.0, -0.7, 0.0, 0.0])); // sticking out
        assert!(!G.is_parked(&[0.0, -0.875, std::f64::consts::PI, 0.0])); // facing backwards
    }

    #[test]
    fn parked_is_between_the_parked_cars_not_beside_the_gap() {
        // A car stopped straight in the lane just above the gap: its body
        // lies wholly above the parked cars' outer edge (-0.8).
        let lane_pose = [0.0, -0.7, 0.0, 0.0];
        assert!(ParkingGeometry::lane().is_parked(&lane_pose));
        let between = ParkingGeometry {
            tolerance: 0.07,
            ..ParkingGeometry::lane()
        }
        .with_parked(Parked::BetweenCars);
        assert!(!between.is_parked(&lane_pose));
        // Centre on the outer edge: the body sticks out 0.075 m, more than
        // the 0.07 m allowed.
        assert!(!between.is_parked(&[0.0, -0.8, 0.0, 0.0]));
        // Centre 1 cm below it: 0.065 m out, parked.
        assert!(between.is_parked(&[0.0, -0.81, 0.0, 0.0]));
        // Nose past the gap's front edge (0.4 m) while the centre is inside.
        assert!(!between.is_parked(&[0.3, -0.875, 0.0, 0.0]));
    }

    #[test]
    fn validation_refuses_a_tolerance_that_lets_a_car_park_in_the_lane() {
        for tol in [0.075, 0.1, 0.25, -0.01, f64::NAN] {
            let g = ParkingGeometry {
                tolerance: tol,
                ..ParkingGeometry::calibrated()
            };
            let e = g.validate().unwrap_err().to_string();
            assert!(
                e.contains("tolerance") && e.contains("half the car's width"),
                "{e}"
            );
        }
        // The lane layout's own test takes up to 0.5 m.
        assert!(ParkingGeometry::lane().validate().is_ok());
        let g = ParkingGeometry {
            max_speed: 0.0,
            ..ParkingGeometry::calibrated()
        };
        assert!(g.validate().unwrap_err().to_string().contains("max_speed"));
    }

    #[test]
    fn parking_gives_reward_and_terminates() {
        let mut p = quiet(ParkingVariant::FullObs);
        p.reset(Some(0));
        // Rolling at 0.03 m/s into the slot centre, braking: parked.
        p.set_state(&[0.0, -0.875, 0.0, 0.03]).unwrap();
        let o = p.step(1); // brake, no steer
        assert_eq!(p.state()[3], 0.0);
        assert!(o.terminated && o.reward == 1.0 && p.success());
    }

    #[test]
    fn collision_terminates_with_zero() {
        let mut p = quiet(ParkingVariant::FullObs);
        p.reset(Some(0));
        p.set_state(&[0.0, -0.75, 0.0, 0.3]).unwrap();
        let mut last = None;
        for _ in 0..20 {
            let o = p.step(4);
            if o.terminated {
                last = Some(o);
                break;
            }
        }
        let o = last.expect("the car must hit the front obstacle");
        assert_eq!(o.reward, 0.0);
        assert!(!p.success());
        // Walls.
        p.set_state(&[1.2, 0.0, 0.0, 0.3]).unwrap();
        let mut hit = false;
        for _ in 0..10 {
            let o = p.step(4);
            assert!(p.state()[0].abs() <= ROOM_X);
            if o.terminated {
                hit = true;
                break;
            }
        }
        assert!(hit);
    }

    #[test]
    fn truncation_at_200() {
        let mut p = quiet(ParkingVariant::FullObs);
        p.reset(Some(3));
        for t in 0..200 {
            let o = p.step(4); // stand still in the lane
            assert!(!o.terminated);
            assert_eq!(o.truncated, t == 199);
        }
    }

    #[test]
    fn noise_branches_have_the_stated_frequencies() {
        let mut p = Parking::new(ParkingVariant::FullObs, &ParkingParams::default()).unwrap();
        p.reset(Some(5));
        let (n, mut plus, mut minus) = (40_000, 0, 0);
        let s0 = [0.0, 0.0, 0.0, 0.2];
        let base = kinematics(&s0, 0.0, 0.0)[2];
        for _ in 0..n {
            p.set_state(&s0).unwrap();
            p.step(4);
            let dh = p.state()[2] - base;
            if dh > 1e-9 {
                plus += 1;
            } else if dh < -1e-9 {
                minus += 1;
            }
        }
        let se = (0.05f64 * 0.95 / n as f64).sqrt();
        assert!((plus as f64 / n as f64 - 0.05).abs() < 5.0 * se);
        assert!((minus as f64 / n as f64 - 0.05).abs() < 5.0 * se);
        // The model enumerates the same three branches.
        let mut out = Vec::new();
        p.model().outcomes(&s0, 4, &mut out);
        assert_eq!(out.len(), 3);
        assert!((out[0].1 - 0.9).abs() < 1e-12);
        let expect = kinematics(&s0, 0.0, 5f64.to_radians());
        assert!((out[1].0[2] - expect[2]).abs() < 1e-15);
    }

    #[test]
    fn transfer_bias_turns_left() {
        let p = ParkingParams {
            noise: 0.0,
            ..Default::default()
        };
        let mut t = Parking::new(ParkingVariant::Transfer, &p).unwrap();
        t.reset(Some(0));
        t.set_state(&[0.0, 0.0, 0.0, 0.2]).unwrap();
        t.step(4); // straight
        let expect = 0.2 / CAR_LENGTH * 5f64.to_radians().tan() * DT;
        assert!((t.state()[2] - expect).abs() < 1e-15);
        let p = ParkingParams {
            noise: 0.0,
            left_bias: Some(0.0),
            ..Default::default()
        };
        let mut t = Parking::new(ParkingVariant::Transfer, &p).unwrap();
        t.set_state(&[0.0, 0.0, 0.0, 0.2]).unwrap();
        t.step(4);
        assert_eq!(t.state()[2], 0.0);
    }

    #[test]
    fn partial_observation_hides_speed() {
        let mut p = quiet(ParkingVariant::PartialObs);
        let o = p.reset(Some(1)).to_vec();
        assert_eq!(o.len(), 3);
        assert_eq!(&p.state()[..3], &o[..]);
        assert_eq!(p.obs_names(), vec!["x", "y", "heading"]);
    }

    #[test]
    fn a_start_box_overlapping_a_parked_car_is_rejected() {
        let g = ParkingGeometry {
            slot_depth: 0.3,
            slot_length: 0.35,
            ..ParkingGeometry::calibrated()
        };
        let e = g.validate().unwrap_err().to_string();
        assert!(e.contains("overlaps a parked car"), "{e}");
        assert!(ParkingGeometry::calibrated().validate().is_ok());
        assert!(ParkingGeometry::strict().validate().is_ok());
    }

    #[test]
    fn bad_params_and_states_are_rejected() {
        let p = ParkingParams {
            noise: 1.5,
            ..Default::default()
        };
        assert!(Parking::new(ParkingVariant::FullObs, &p).is_err());
        let mut e = quiet(ParkingVariant::FullObs);
        assert!(e.set_state(&[0.0, 0.0, 0.0]).is_err());
        assert!(e.set_state(&[2.0, 0.0, 0.0, 0.0]).is_err());
        assert!(e.set_state(&[0.0, 0.0, 0.0, 0.5]).is_err());
    }
}
