//! The convergence chart (the paper's figure of convergence curves): PSNR
//! per generation for one or more runs, as a small hand-made SVG with axes,
//! ticks, labels and a legend. Hand-made because a plotting crate would pull
//! a font stack into every build for one line chart.

use crate::optimize::GenerationStats;
use std::fmt::Write;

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

/// An SVG line chart of PSNR against generation, one line per named run.
pub fn convergence_svg(title: &str, series: &[(&str, &[GenerationStats])]) -> String {
    let finite = |s: &&GenerationStats| s.psnr.is_finite();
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
            .flat_map(|(_, s)| s.iter().filter(finite).map(|s| s.psnr))
    };
    let (lo, hi) = (
        psnrs().fold(f64::INFINITY, f64::min),
        psnrs().fold(f64::NEG_INFINITY, f64::max),
    );
    let (lo, hi) = if lo.is_finite() {
        nice_range(lo, hi)
    } else {
        (0.0, 1.0)
    };
    let plot_w = WIDTH - LEFT - RIGHT;
    let plot_h = HEIGHT - TOP - BOTTOM;
    let x_of = |g: f64| LEFT + plot_w * g / max_gen;
    let y_of = |p: f64| TOP + plot_h * (1.0 - (p - lo) / (hi - lo));

    let mut svg = String::new();
    let _ = write!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let _ = write!(
        svg,
        r#"<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/>"#
    );
    let _ = write!(
        svg,
        r#"<text x="{}" y="18" text-anchor="middle" font-size="14">{}</text>"#,
        LEFT + plot_w / 2.0,
        escape(title)
    );
    // Axes with ticks.
    let _ = write!(
        svg,
        r#"<path d="M{LEFT} {TOP}V{}H{}" fill="none" stroke="black"/>"#,
        TOP + plot_h,
        LEFT + plot_w
    );
    for i in 0..=5 {
        let g = max_gen * i as f64 / 5.0;
        let x = x_of(g);
        let _ = write!(
            svg,
            r#"<path d="M{x:.1} {}v5" stroke="black"/><text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"#,
            TOP + plot_h,
            TOP + plot_h + 18.0,
            g.round()
        );
        let p = lo + (hi - lo) * i as f64 / 5.0;
        let y = y_of(p);
        let _ = write!(
            svg,
            r##"<path d="M{LEFT} {y:.1}h-5" stroke="black"/><path d="M{LEFT} {y:.1}h{plot_w}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{p:.1}</text>"##,
            LEFT - 8.0,
            y + 4.0
        );
    }
    let _ = write!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle">generation</text>"#,
        LEFT + plot_w / 2.0,
        HEIGHT - 12.0
    );
    let _ = write!(
        svg,
        r#"<text transform="translate(16 {}) rotate(-90)" text-anchor="middle">PSNR (dB)</text>"#,
        TOP + plot_h / 2.0
    );
    // Curves and legend.
    for (k, (name, stats)) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let mut d = String::new();
        for s in stats.iter().filter(finite) {
            let cmd = if d.is_empty() { 'M' } else { 'L' };
            let _ = write!(
                d,
                "{cmd}{:.1} {:.1}",
                x_of((s.generation + 1) as f64),
                y_of(s.psnr)
            );
        }
        let _ = write!(
            svg,
            r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.5"/>"#
        );
        let ly = TOP + 10.0 + 20.0 * k as f64;
        let lx = WIDTH - RIGHT + 16.0;
        let _ = write!(
            svg,
            r#"<path d="M{lx} {ly}h24" stroke="{color}" stroke-width="3"/><text x="{}" y="{}">{}</text>"#,
            lx + 30.0,
            ly + 4.0,
            escape(name)
        );
    }
    svg.push_str("</svg>\n");
    svg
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

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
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
        let tree = crate::raster::parse_svg(&svg).expect("valid SVG");
        assert!(tree.size().width() > 100.0);
        assert_eq!(svg.matches(r#"stroke-width="1.5""#).count(), 2);
        assert!(svg.contains("test &lt;run&gt;"));
    }
}
