//! Side-by-side comparison of backbones: the same image, settings and seed,
//! one drawing per backbone, with the figures a user comparing styles needs.

use crate::{Config, Drawing, Error};
use serde::Serialize;
use std::time::Instant;

/// One backbone's drawing and how long it took.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The backbone.
    pub algo: crate::optimize::Algo,
    /// What it drew.
    pub drawing: Drawing,
    /// Wall time of the whole `draw` call.
    pub seconds: f64,
}

/// Draws `image` once per backbone in `algos`, every other setting as in
/// `config`.
pub fn compare(
    image: &image::DynamicImage,
    config: &Config,
    algos: &[crate::optimize::Algo],
) -> Result<Vec<Entry>, Error> {
    algos
        .iter()
        .map(|algo| {
            let config = Config {
                algo: *algo,
                ..config.clone()
            };
            let started = Instant::now();
            let drawing = crate::draw(image, &config, &mut |_| {})?;
            Ok(Entry {
                algo: *algo,
                drawing,
                seconds: started.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// The per-backbone figures of `summary.json`, of each drawing as written
/// (its fitted curves, if smoothed: [`Drawing::written_quality`]): the
/// measures that follow the eye (QUALITY.md, "Definitions"), then the
/// classic ones.
#[derive(Clone, Debug, Serialize)]
pub struct SummaryRow {
    /// The backbone's name.
    pub algo: String,
    /// The correlation of the drawing's light and dark with the photo's.
    pub tone: f64,
    /// The fraction of the subject's pixels within 2 px of ink.
    pub coverage: f64,
    /// The fraction of the subject's edges (the top 15 % of the gradient)
    /// within 2 px of ink.
    pub edge_coverage: f64,
    /// The fraction of the ink mass within 2 px of the subject.
    pub precision: f64,
    /// The fraction of the ink mass in knots (cells darker than 0.75).
    pub knots: f64,
    /// The fraction of the ink mass in knots where the photo is light.
    pub blots: f64,
    /// The fraction of the pen-down length in long strokes; `None` without
    /// paths.
    pub long_strokes: Option<f64>,
    /// Ink mass: the mean darkness, 0 to 1.
    pub ink: f64,
    /// PSNR against the demand, dB.
    pub psnr: f64,
    /// Mean SSIM against the demand.
    pub ssim: f64,
    /// Edge F1 at r = 1 px.
    pub edge_f1: f64,
    /// Candidate evaluations of all runs.
    pub evaluations: u64,
    /// Wall time of the whole drawing, seconds.
    pub seconds: f64,
}

impl From<&Entry> for SummaryRow {
    fn from(e: &Entry) -> Self {
        let q = e.drawing.written_quality();
        Self {
            algo: e.algo.to_string(),
            tone: q.tone,
            coverage: q.coverage,
            edge_coverage: q.edge_coverage,
            precision: q.precision,
            knots: q.knots,
            blots: q.blots,
            long_strokes: q.long_strokes,
            ink: q.ink,
            psnr: q.psnr,
            ssim: q.ssim,
            edge_f1: q.edge_r1.f1,
            evaluations: e.drawing.evaluations(),
            seconds: e.seconds,
        }
    }
}

/// The summary as JSON: settings and one row per backbone.
pub fn summary_json(config: &Config, entries: &[Entry]) -> String {
    let rows: Vec<SummaryRow> = entries.iter().map(SummaryRow::from).collect();
    let value = serde_json::json!({ "config": config.recorded(), "backbones": rows });
    let mut out = serde_json::to_string_pretty(&value).expect("summary serialises");
    out.push('\n');
    out
}

/// The summary as a Markdown table.
pub fn summary_markdown(input: &str, config: &Config, entries: &[Entry]) -> String {
    let rows: Vec<SummaryRow> = entries.iter().map(SummaryRow::from).collect();
    let mut out = format!(
        "# Backbone comparison: {input}\n\n{} points, population {}, seed {}, {} px working raster.\n\n",
        config.points, config.backbone.population, config.seed, config.target.resolution
    );
    out.push_str("| backbone | tone | coverage | edge coverage | precision | knots | blots | long strokes | ink | PSNR (dB) | SSIM | edge F1 (r=1) | evaluations | seconds |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &rows {
        out.push_str(&format!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4} | {:.2} | {:.3} | {:.3} | {} | {:.2} |\n",
            r.algo,
            r.tone,
            r.coverage,
            r.edge_coverage,
            r.precision,
            r.knots,
            r.blots,
            r.long_strokes.unwrap_or(0.0),
            r.ink,
            r.psnr,
            r.ssim,
            r.edge_f1,
            r.evaluations,
            r.seconds
        ));
    }
    out
}
