//! SVG drawings of the domains with trajectories and sub-goal regions.
//!
//! Each domain is drawn on two of its observation axes: grids on
//! (column, row) with row 0 at the top, parking and cutting on (x, y),
//! Acrobot on (θ1, θ2). A region (an ellipsoid in the observation space)
//! is drawn as its projection on those two axes: the ellipse
//! `dᵀ Σ₂⁻¹ d ≤ τ` of the 2×2 block Σ₂ of its covariance — the exact
//! shadow of the ellipsoid on the plane.
use std::fmt::Write;

use swirl_core::{Demonstration, EllipsoidRegion, Trajectory, TransitionRegion};

use crate::config::DomainConfig;
use crate::grid::{Cell, GridMap};

const W: f64 = 720.0;
const COLORS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

struct Frame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    /// y grows downward in the world (grids).
    y_down: bool,
    w: f64,
    h: f64,
}

impl Frame {
    fn new(x0: f64, x1: f64, y0: f64, y1: f64, y_down: bool) -> Frame {
        let aspect = (y1 - y0) / (x1 - x0);
        let w = W;
        let h = (W * aspect).clamp(200.0, 900.0);
        Frame {
            x0,
            x1,
            y0,
            y1,
            y_down,
            w,
            h,
        }
    }
    fn px(&self, x: f64) -> f64 {
        20.0 + (x - self.x0) / (self.x1 - self.x0) * self.w
    }
    fn py(&self, y: f64) -> f64 {
        let f = (y - self.y0) / (self.y1 - self.y0);
        20.0 + if self.y_down { f } else { 1.0 - f } * self.h
    }
    fn rect(&self, s: &mut String, x0: f64, x1: f64, y0: f64, y1: f64, style: &str) {
        let (a, b) = (self.px(x0), self.px(x1));
        let (c, d) = (self.py(y0), self.py(y1));
        let _ = writeln!(
            s,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" {style}/>"#,
            a.min(b),
            c.min(d),
            (b - a).abs(),
            (d - c).abs()
        );
    }
}

/// Axes (observation indices) used for a domain's drawing.
fn axes(config: &DomainConfig) -> (usize, usize) {
    match config.name() {
        "gridworld" | "gridworld2" | "two-bridges" => (1, 0),
        _ => (0, 1),
    }
}

/// Draw a domain (see the module docs).
pub fn render(config: &DomainConfig, demos: &[Trajectory], regions: &[EllipsoidRegion]) -> String {
    let (ax, ay) = axes(config);
    let mut body = String::new();
    let frame = match config.name() {
        "gridworld" | "gridworld2" | "two-bridges" => {
            let map = config.grid_map().ok().flatten();
            match map {
                Some(m) => draw_grid(&mut body, &m),
                None => Frame::new(-0.5, 9.5, -0.5, 9.5, true),
            }
        }
        "pp-fo" | "pp-po" | "pp-transfer" => draw_parking(&mut body, config),
        _ => match config {
            DomainConfig::Cutting(p) => draw_cutting(&mut body, p),
            DomainConfig::Acrobot(_) => {
                use std::f64::consts::PI;
                let f = Frame::new(-PI, PI, -PI, PI, false);
                f.rect(
                    &mut body,
                    -PI,
                    PI,
                    -PI,
                    PI,
                    r##"fill="#fafafa" stroke="#000000""##,
                );
                let _ = writeln!(
                    body,
                    r#"<text x="{:.0}" y="{:.0}" font-size="14" font-family="sans-serif">θ1 →, θ2 ↑ (rad)</text>"#,
                    f.px(-PI) + 6.0,
                    f.py(PI) + 18.0
                );
                f
            }
            _ => auto_frame(demos, ax, ay),
        },
    };
    let caption = format!(
        "{}: {} trajectories, {} regions",
        config.name(),
        demos.len(),
        regions.len()
    );
    finish(body, &frame, demos, regions, (ax, ay), &caption)
}

/// Draw demonstrations and regions on two of their columns (`ax`, `ay`),
/// on a plain frame fitted to the demonstrations, with a caption below:
/// for data that belong to no domain, such as the synthetic suites.
pub fn render_plane(
    demos: &[Trajectory],
    regions: &[EllipsoidRegion],
    (ax, ay): (usize, usize),
    caption: &str,
) -> String {
    let frame = auto_frame(demos, ax, ay);
    finish(String::new(), &frame, demos, regions, (ax, ay), caption)
}

/// The demonstrations (a polyline each, a dot at the start), the regions
/// (the shadow ellipse of each, numbered in order) and the caption, over
/// `body` (the domain's map) on `frame`.
fn finish(
    mut body: String,
    frame: &Frame,
    demos: &[Trajectory],
    regions: &[EllipsoidRegion],
    (ax, ay): (usize, usize),
    caption: &str,
) -> String {
    for (i, d) in demos.iter().enumerate() {
        if d.dim() <= ax.max(ay) || d.is_empty() {
            continue;
        }
        let color = COLORS[i % COLORS.len()];
        let mut pts = String::new();
        for t in 0..d.len() {
            let s = d.state(t);
            let _ = write!(pts, "{:.2},{:.2} ", frame.px(s[ax]), frame.py(s[ay]));
        }
        let _ = writeln!(
            body,
            r#"<polyline points="{pts}" fill="none" stroke="{color}" stroke-width="2" stroke-opacity="0.8"/>"#
        );
        let s = d.state(0);
        let _ = writeln!(
            body,
            r#"<circle cx="{:.2}" cy="{:.2}" r="4" fill="{color}"/>"#,
            frame.px(s[ax]),
            frame.py(s[ay])
        );
    }
    for (k, r) in regions.iter().enumerate() {
        if r.dim() <= ax.max(ay) {
            continue;
        }
        let d = r.dim();
        let c = r.covariance();
        let (a, b, cc) = (c[ax * d + ax], c[ax * d + ay], c[ay * d + ay]);
        let tr = 0.5 * (a + cc);
        let disc = (0.25 * (a - cc) * (a - cc) + b * b).sqrt();
        let (l1, l2) = ((tr + disc).max(0.0), (tr - disc).max(0.0));
        let theta = 0.5 * (2.0 * b).atan2(a - cc);
        let tau = r.threshold();
        let (r1, r2) = ((tau * l1).sqrt(), (tau * l2).sqrt());
        let m = r.center();
        let mut pts = String::new();
        for i in 0..72 {
            let u = i as f64 / 72.0 * std::f64::consts::TAU;
            let (e1, e2) = (r1 * u.cos(), r2 * u.sin());
            let x = m[ax] + e1 * theta.cos() - e2 * theta.sin();
            let y = m[ay] + e1 * theta.sin() + e2 * theta.cos();
            let _ = write!(pts, "{:.2},{:.2} ", frame.px(x), frame.py(y));
        }
        let _ = writeln!(
            body,
            r##"<polygon points="{pts}" fill="#000000" fill-opacity="0.12" stroke="#000000" stroke-width="2" stroke-dasharray="6 3"/>"##
        );
        let _ = writeln!(
            body,
            r#"<text x="{:.2}" y="{:.2}" font-size="16" font-family="sans-serif" text-anchor="middle">ρ{}</text>"#,
            frame.px(m[ax]),
            frame.py(m[ay]) + 5.0,
            k + 1
        );
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.0} {:.0}">"#,
        frame.w + 40.0,
        frame.h + 60.0,
        frame.w + 40.0,
        frame.h + 60.0
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    s.push_str(&body);
    let _ = writeln!(
        s,
        r#"<text x="20" y="{:.0}" font-size="14" font-family="sans-serif">{}</text>"#,
        frame.h + 45.0,
        xml_text(caption)
    );
    s.push_str("</svg>\n");
    s
}

/// `text` with the XML special characters escaped.
fn xml_text(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn draw_grid(s: &mut String, m: &GridMap) -> Frame {
    let f = Frame::new(-0.5, m.cols as f64 - 0.5, -0.5, m.rows as f64 - 0.5, true);
    for r in 0..m.rows {
        for c in 0..m.cols {
            let fill = match m.cell(r, c) {
                Cell::Empty => "#ffffff",
                Cell::Wall => "#404040",
                Cell::Pit => "#e06060",
            };
            let (x, y) = (c as f64, r as f64);
            f.rect(
                s,
                x - 0.5,
                x + 0.5,
                y - 0.5,
                y + 0.5,
                &format!(r##"fill="{fill}" stroke="#bbbbbb""##),
            );
        }
    }
    let (sr, sc) = m.start;
    let _ = writeln!(
        s,
        r#"<text x="{:.2}" y="{:.2}" font-size="22" font-family="sans-serif" text-anchor="middle">S</text>"#,
        f.px(sc as f64),
        f.py(sr as f64) + 8.0
    );
    for (k, &(r, c)) in m.goals.iter().enumerate() {
        let _ = writeln!(
            s,
            r##"<text x="{:.2}" y="{:.2}" font-size="26" font-weight="bold" fill="#2060c0" font-family="sans-serif" text-anchor="middle">{k}</text>"##,
            f.px(c as f64),
            f.py(r as f64) + 9.0
        );
    }
    f
}

fn draw_parking(s: &mut String, config: &DomainConfig) -> Frame {
    use crate::parking::{ROOM_X, ROOM_Y};
    let g = config
        .parking_params()
        .map(|p| p.layout.geometry())
        .unwrap_or_else(crate::parking::ParkingGeometry::calibrated);
    let (slot, zone, obstacles) = (g.slot(), g.parked_zone(), g.obstacles());
    let f = Frame::new(-ROOM_X, ROOM_X, -ROOM_Y, ROOM_Y, false);
    f.rect(
        s,
        -ROOM_X,
        ROOM_X,
        -ROOM_Y,
        ROOM_Y,
        r##"fill="#fafafa" stroke="#000000" stroke-width="3""##,
    );
    // Where a parked car's body may reach (the slot and the tolerance
    // above it), then the slot itself, between the parked cars.
    f.rect(
        s,
        zone[0],
        zone[1],
        zone[2],
        zone[3],
        r##"fill="#eef8ee" stroke="#60a060" stroke-dasharray="2 3""##,
    );
    f.rect(
        s,
        slot[0],
        slot[1],
        slot[2],
        slot[3],
        r##"fill="#d8f0d8" stroke="#60a060" stroke-dasharray="4 3""##,
    );
    for o in &obstacles {
        f.rect(
            s,
            o[0],
            o[1],
            o[2],
            o[3],
            r##"fill="#808080" stroke="#000000""##,
        );
    }
    f
}

fn draw_cutting(s: &mut String, p: &crate::cutting::CuttingParams) -> Frame {
    let f = Frame::new(-4.0, 7.0, -4.0, 6.0, false);
    f.rect(
        s,
        -4.0,
        7.0,
        -4.0,
        6.0,
        r##"fill="#fbf8f0" stroke="#000000""##,
    );
    let line = p.line();
    let mut pts = String::new();
    for k in 0..=200 {
        let q = line.point(line.length * k as f64 / 200.0);
        let _ = write!(pts, "{:.2},{:.2} ", f.px(q[0]), f.py(q[1]));
    }
    let _ = writeln!(
        s,
        r##"<polyline points="{pts}" fill="none" stroke="#000000" stroke-width="4"/>"##
    );
    let tol_px = p.tolerance / 11.0 * f.w;
    let _ = writeln!(
        s,
        r##"<circle cx="{:.2}" cy="{:.2}" r="{tol_px:.2}" fill="none" stroke="#60a060" stroke-dasharray="4 3"/>"##,
        f.px(0.0),
        f.py(0.0)
    );
    f
}

/// A frame fitted to the trajectories (with a margin), for domains without a map.
fn auto_frame(demos: &[Trajectory], ax: usize, ay: usize) -> Frame {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for d in demos {
        for t in 0..d.len() {
            let s = d.state(t);
            if s.len() > ax.max(ay) {
                x0 = x0.min(s[ax]);
                x1 = x1.max(s[ax]);
                y0 = y0.min(s[ay]);
                y1 = y1.max(s[ay]);
            }
        }
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let mx = 0.1 * (x1 - x0).max(1e-3);
    let my = 0.1 * (y1 - y0).max(1e-3);
    Frame::new(x0 - mx, x1 + mx, y0 - my, y1 + my, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_domain_draws_demos_and_regions() {
        for &n in crate::names() {
            let c = DomainConfig::from_name(n).unwrap();
            let mut env = c.build_env().unwrap();
            let mut data = env.reset(Some(1)).to_vec();
            for t in 0..10 {
                env.step(t % env.n_actions());
                data.extend_from_slice(env.observation());
            }
            let d = env.obs_dim();
            let demo = Trajectory::new(env.obs_names(), data, None).unwrap();
            let mut cov = vec![0.0; d * d];
            for i in 0..d {
                cov[i * d + i] = 0.01 * (i + 1) as f64;
            }
            cov[1] = 0.005;
            cov[d] = 0.005;
            let region =
                EllipsoidRegion::new(demo.state(5).to_vec(), cov, [0.0, 9.0], None).unwrap();
            let svg = c.render_svg(&[demo], &[region]);
            assert!(
                svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
                "{n}"
            );
            assert_eq!(
                svg.matches("<polyline").count() - (n == "cutting") as usize,
                1,
                "{n}"
            );
            assert!(svg.contains("<polygon") && svg.contains("ρ1"), "{n}");
            assert!(!svg.contains("NaN"), "{n}");
        }
    }

    #[test]
    fn a_plane_drawing_has_every_demo_and_region_and_an_escaped_caption() {
        let demo = |shift: f64| {
            let data: Vec<f64> = (0..10)
                .flat_map(|t| [t as f64 + shift, 0.5 * t as f64])
                .collect();
            Trajectory::from_rows(2, data, None).unwrap()
        };
        let demos = [demo(0.0), demo(0.3), demo(0.6)];
        let r = EllipsoidRegion::new(vec![4.0, 2.0], vec![0.1, 0.0, 0.0, 0.1], [0.0, 9.0], None)
            .unwrap();
        let svg = render_plane(&demos, &[r.clone(), r], (0, 1), "a < b & c");
        assert_eq!(svg.matches("<polyline").count(), 3);
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert!(svg.contains("a &lt; b &amp; c"));
        assert!(svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn projected_ellipse_has_the_exact_radii() {
        // Axis-aligned covariance diag(4, 1) with τ = 1 in parking (x, y):
        // the ellipse spans x ± 2 and y ± 1 around the mean.
        let c = DomainConfig::from_name("pp-fo").unwrap();
        let r = EllipsoidRegion::new(
            vec![0.0, 0.0, 0.0, 0.0],
            vec![
                0.04, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ],
            [0.0, 1.0],
            Some(1.0),
        )
        .unwrap();
        let svg = c.render_svg(&[], &[r]);
        let poly = svg.lines().find(|l| l.starts_with("<polygon")).unwrap();
        let pts: Vec<(f64, f64)> = poly
            .split('"')
            .nth(1)
            .unwrap()
            .split_whitespace()
            .map(|p| {
                let (a, b) = p.split_once(',').unwrap();
                (a.parse().unwrap(), b.parse().unwrap())
            })
            .collect();
        let f = Frame::new(-1.5, 1.5, -1.0, 1.0, false);
        let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let span_x = xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min);
        let span_y = ys.iter().cloned().fold(f64::MIN, f64::max)
            - ys.iter().cloned().fold(f64::MAX, f64::min);
        assert!((span_x - (f.px(0.2) - f.px(-0.2))).abs() < 0.05, "{span_x}");
        assert!((span_y - (f.py(-0.1) - f.py(0.1))).abs() < 0.05, "{span_y}");
    }
}
