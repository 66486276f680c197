//! Line plots with 95% bands (learning curves, sweeps), as SVG and PNG.
//!
//! One drawing routine, generic over the plotters backend, draws both the
//! SVG and the PNG of a figure. Text is laid out with the system fonts; on
//! a machine without fonts the plot is skipped with a warning (plots are
//! never needed by the numeric outputs).
use std::error::Error as StdError;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// One line with its band.
#[derive(Clone, Debug)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// The line.
    pub mean: Vec<f64>,
    /// Lower edge of the band.
    pub lo: Vec<f64>,
    /// Upper edge of the band.
    pub hi: Vec<f64>,
}

/// What a figure shows.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title on top.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The lines.
    pub bands: Vec<Band>,
    /// Clamp the y axis to at least `[0, 1]`.
    pub unit_y: bool,
}

const SIZE: (u32, u32) = (960, 500);

/// Width (px) of the legend column right of the plot area, so that the
/// legend never covers a curve.
const LEGEND_WIDTH: u32 = 170;

/// The end of an axis that starts at 0 and must show its last tick: `x1`
/// rounded up to a multiple of a 1-2-2.5-5 step giving about five ticks.
fn nice_end(x1: f64) -> f64 {
    if !(x1.is_finite() && x1 > 0.0) {
        return 1.0;
    }
    let raw = x1 / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&st| st >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * mag);
    (x1 / step - 1e-9).ceil() * step
}

fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(0x1f, 0x77, 0xb4),
        RGBColor(0xd6, 0x27, 0x28),
        RGBColor(0x2c, 0xa0, 0x2c),
        RGBColor(0xff, 0x7f, 0x0e),
        RGBColor(0x94, 0x67, 0xbd),
        RGBColor(0x8c, 0x56, 0x4b),
        RGBColor(0xe3, 0x77, 0xc2),
        RGBColor(0x7f, 0x7f, 0x7f),
    ];
    C[i % C.len()]
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), Box<dyn StdError>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (root, legend) = root.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let finite = |v: &f64| v.is_finite();
    let xs = fig
        .bands
        .iter()
        .flat_map(|b| b.x.iter().copied())
        .filter(finite);
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    // Step counts and sweep values that start at or above 0 get an axis
    // from 0 to a round end, so the last tick is drawn.
    if x0 >= 0.0 {
        x0 = 0.0;
        x1 = nice_end(x1);
    }
    let x_pad = 0.01 * (x1 - x0);
    let ys = fig
        .bands
        .iter()
        .flat_map(|b| b.lo.iter().chain(&b.hi).chain(&b.mean).copied())
        .filter(finite);
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    if fig.unit_y {
        y0 = y0.min(0.0);
        y1 = y1.max(1.0);
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pad = 0.04 * (y1 - y0);
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..(x1 + x_pad), (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .light_line_style(WHITE.mix(0.0))
        .x_label_formatter(&|v| short(*v))
        .y_label_formatter(&|v| short(*v))
        .draw()?;
    for (i, b) in fig.bands.iter().enumerate() {
        let c = color(i);
        let mut poly: Vec<(f64, f64)> = b.x.iter().copied().zip(b.hi.iter().copied()).collect();
        poly.extend(b.x.iter().copied().zip(b.lo.iter().copied()).rev());
        poly.retain(|(x, y)| x.is_finite() && y.is_finite());
        if poly.len() >= 3 {
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))?;
        }
        let line: Vec<(f64, f64)> =
            b.x.iter()
                .copied()
                .zip(b.mean.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
        chart.draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))?;
        chart.draw_series(line.into_iter().map(|p| Circle::new(p, 3, c.filled())))?;
        // The legend, in its own column beside the plot area.
        let y = 60 + 24 * i as i32;
        legend.draw(&PathElement::new(vec![(8, y), (32, y)], c.stroke_width(2)))?;
        legend.draw(&Text::new(
            b.label.clone(),
            (38, y - 8),
            ("sans-serif", 15).into_font(),
        ))?;
    }
    root.present()?;
    legend.present()?;
    Ok(())
}

/// Axis numbers without needless decimals (`20000`, `0.5`, `1.2e6`).
fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() >= 1e6 {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The SVG text of `fig`.
pub fn svg(fig: &Figure) -> Result<String, String> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
        draw(root, fig).map_err(|e| e.to_string())?;
    }
    Ok(s)
}

/// Write `fig` as PNG to `path` (through a temporary file and a rename).
pub fn png(fig: &Figure, path: &Path) -> Result<(), String> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp{}.png",
        path.file_stem()
            .map(|s| s.to_string_lossy())
            .unwrap_or_default(),
        std::process::id()
    ));
    {
        let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
        draw(root, fig).map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}

/// Write `<dir>/<stem>.svg` and `<dir>/<stem>.png`; failures are warnings.
pub fn write_both(fig: &Figure, dir: &Path, stem: &str) {
    match svg(fig) {
        Ok(text) => {
            if let Err(e) =
                swirl_core::io::atomic_write(&dir.join(format!("{stem}.svg")), text.as_bytes())
            {
                eprintln!("swirl: warning: {e}");
            }
        }
        Err(e) => eprintln!("swirl: warning: plot {stem}.svg not drawn: {e}"),
    }
    if let Err(e) = png(fig, &dir.join(format!("{stem}.png"))) {
        eprintln!("swirl: warning: plot {stem}.png not drawn: {e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axis_ends_on_a_round_tick() {
        assert_eq!(nice_end(250_000.0), 250_000.0);
        assert_eq!(nice_end(237_500.0), 250_000.0);
        assert_eq!(nice_end(50_000.0), 50_000.0);
        assert_eq!(nice_end(15.0), 15.0);
        assert_eq!(nice_end(16.0), 20.0);
        assert_eq!(nice_end(0.9), 1.0);
    }

    #[test]
    fn the_svg_names_every_line_and_the_last_step() {
        let band = |label: &str| Band {
            label: label.into(),
            x: vec![12_500.0, 250_000.0],
            mean: vec![0.1, 0.9],
            lo: vec![0.0, 0.8],
            hi: vec![0.2, 1.0],
        };
        let fig = Figure {
            title: "t".into(),
            x_label: "steps".into(),
            y_label: "success".into(),
            bands: vec![band("q-learning"), band("swirl-mb")],
            unit_y: true,
        };
        let Ok(text) = svg(&fig) else {
            return; // no system fonts on this machine: plots are skipped
        };
        assert!(text.contains("q-learning") && text.contains("swirl-mb"));
        assert!(text.contains("\n250000\n"), "the last tick is drawn");
    }
}
