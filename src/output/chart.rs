//! The convergence chart (the paper's figure of convergence curves): PSNR
//! per generation for one or more runs, as a small SVG with axes, ticks,
//! labels and a legend, built with the `svg` crate. Drawn here rather than
//! with a plotting crate, which would pull a font stack into every build
//! for one line chart.

use crate::optimize::GenerationStats;
use svg::Document;
use svg::node::element::{Path, Rectangle, Text};

/// Colours of the series, in order.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f",
];

const WIDTH: f64 = 720.0;
const HEIGHT: f64 = 420.0;
const LEFT: f64 = 64.0;
const RIGHT: f64 = 150.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 50.0;
const PLOT_W: f64 = WIDTH - LEFT - RIGHT;
const PLOT_H: f64 = HEIGHT - TOP - BOTTOM;

/// Where values land on the chart.
struct Axes {
    max_gen: f64,
    lo: f64,
    hi: f64,
}

impl Axes {
    fn of(series: &[(&str, &[GenerationStats])]) -> Self {
        let max_gen = series
            .iter()
            .flat_map(|(_, s)| s.last())
            .map(|s| s.generation + 1)
            .max()
            .unwrap_or(1)
            .max(1) as f64;
        let psnrs = || {
            series
                .iter()
                .flat_map(|(_, s)| s.iter().map(|s| s.psnr).filter(|p| p.is_finite()))
        };
        let lo = psnrs().fold(f64::INFINITY, f64::min);
        let hi = psnrs().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() {
            nice_range(lo, hi)
        } else {
            (0.0, 1.0)
        };
        Self { max_gen, lo, hi }
    }

    fn x(&self, generation: f64) -> f64 {
        LEFT + PLOT_W * generation / self.max_gen
    }

    fn y(&self, psnr: f64) -> f64 {
        TOP + PLOT_H * (1.0 - (psnr - self.lo) / (self.hi - self.lo))
    }
}

/// A label at (x, y).
fn label(x: f64, y: f64, text: &str) -> Text {
    Text::new(text).set("x", round(x)).set("y", round(y))
}

/// A path with data `d` stroked in `stroke`.
fn line(d: String, stroke: &str) -> Path {
    Path::new()
        .set("d", d)
        .set("fill", "none")
        .set("stroke", stroke)
}

fn round(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// An SVG line chart of PSNR against generation, one line per named run.
pub fn convergence_svg(title: &str, series: &[(&str, &[GenerationStats])]) -> String {
    let axes = Axes::of(series);
    let mut chart = Document::new()
        .set("width", WIDTH)
        .set("height", HEIGHT)
        .set("viewBox", (0.0, 0.0, WIDTH, HEIGHT))
        .set("font-family", "sans-serif")
        .set("font-size", 12)
        .add(
            Rectangle::new()
                .set("width", WIDTH)
                .set("height", HEIGHT)
                .set("fill", "white"),
        )
        .add(
            label(LEFT + PLOT_W / 2.0, 18.0, title)
                .set("text-anchor", "middle")
                .set("font-size", 14),
        );
    chart = chart.add(line(
        format!("M{LEFT} {TOP}V{}H{}", TOP + PLOT_H, LEFT + PLOT_W),
        "black",
    ));
    for i in 0..=5 {
        let g = axes.max_gen * i as f64 / 5.0;
        let x = round(axes.x(g));
        let p = axes.lo + (axes.hi - axes.lo) * i as f64 / 5.0;
        let y = round(axes.y(p));
        chart = chart
            .add(line(format!("M{x} {}v5", TOP + PLOT_H), "black"))
            .add(label(x, TOP + PLOT_H + 18.0, &g.round().to_string()).set("text-anchor", "middle"))
            .add(line(format!("M{LEFT} {y}h-5"), "black"))
            .add(line(format!("M{LEFT} {y}h{PLOT_W}"), "#ddd"))
            .add(label(LEFT - 8.0, y + 4.0, &format!("{p:.1}")).set("text-anchor", "end"));
    }
    chart = chart
        .add(label(LEFT + PLOT_W / 2.0, HEIGHT - 12.0, "generation").set("text-anchor", "middle"))
        .add(
            Text::new("PSNR of the polyline (dB)")
                .set(
                    "transform",
                    format!("translate(16 {}) rotate(-90)", TOP + PLOT_H / 2.0),
                )
                .set("text-anchor", "middle"),
        );
    for (k, (name, stats)) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let d: Vec<String> = stats
            .iter()
            .filter(|s| s.psnr.is_finite())
            .enumerate()
            .map(|(i, s)| {
                let cmd = if i == 0 { 'M' } else { 'L' };
                let (x, y) = (axes.x((s.generation + 1) as f64), axes.y(s.psnr));
                format!("{cmd}{:.1} {:.1}", x, y)
            })
            .collect();
        let (lx, ly) = (WIDTH - RIGHT + 16.0, TOP + 10.0 + 20.0 * k as f64);
        chart = chart
            .add(line(d.concat(), color).set("stroke-width", 1.5))
            .add(line(format!("M{lx} {ly}h24"), color).set("stroke-width", 3))
            .add(label(lx + 30.0, ly + 4.0, name));
    }
    let mut out = chart.to_string();
    out.push('\n');
    out
}

/// A range around [lo, hi] rounded outwards to whole decibels.
fn nice_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = (lo.floor(), hi.ceil());
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 1.0, hi + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chart_parses_and_has_one_curve_per_series() {
        let stats: Vec<GenerationStats> = (0..50)
            .map(|g| GenerationStats {
                generation: g,
                mse: 0.0,
                psnr: 10.0 + (g as f64).sqrt(),
                evaluations: 0,
                x: 0.0,
                y: 0.0,
            })
            .collect();
        let svg = convergence_svg("test <run>", &[("ga", &stats), ("de", &stats[..20])]);
        let tree = crate::evaluate::raster::parse_svg(&svg).expect("valid SVG");
        assert!(tree.size().width() > 100.0);
        assert_eq!(svg.matches(r#"stroke-width="1.5""#).count(), 2);
        assert!(svg.contains("test &lt;run&gt;"));
    }
}
