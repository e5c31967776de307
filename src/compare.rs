//! Side-by-side comparison of backbones: the same image, settings and seed,
//! one drawing per backbone, with the figures a user comparing styles needs.

use crate::{Config, Drawing, Error};
use serde::Serialize;
use std::time::Instant;

/// One backbone's drawing and how long it took.
#[derive(Clone, Debug)]
pub struct Entry {
    pub algo: String,
    pub drawing: Drawing,
    /// Wall time of the whole `draw` call.
    pub seconds: f64,
}

/// Draws `image` once per backbone in `algos`, every other setting as in
/// `config`.
pub fn compare(
    image: &image::DynamicImage,
    config: &Config,
    algos: &[String],
) -> Result<Vec<Entry>, Error> {
    algos
        .iter()
        .map(|algo| {
            let config = Config {
                algo: algo.clone(),
                ..config.clone()
            };
            let started = Instant::now();
            let drawing = crate::draw(image, &config, &mut |_| {})?;
            Ok(Entry {
                algo: algo.clone(),
                drawing,
                seconds: started.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// The per-backbone figures of `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SummaryRow {
    pub algo: String,
    pub psnr: f64,
    pub ssim: f64,
    pub edge_precision: f64,
    pub edge_recall: f64,
    pub edge_f1: f64,
    pub edge_f1_r2: f64,
    pub ink: f64,
    pub evaluations: u64,
    pub seconds: f64,
}

impl From<&Entry> for SummaryRow {
    fn from(e: &Entry) -> Self {
        let q = &e.drawing.quality;
        Self {
            algo: e.algo.clone(),
            psnr: q.psnr,
            ssim: q.ssim,
            edge_precision: q.edge_r1.precision,
            edge_recall: q.edge_r1.recall,
            edge_f1: q.edge_r1.f1,
            edge_f1_r2: q.edge_r2.f1,
            ink: q.ink,
            evaluations: e.drawing.evaluations(),
            seconds: e.seconds,
        }
    }
}

/// The summary as JSON: settings and one row per backbone.
pub fn summary_json(config: &Config, entries: &[Entry]) -> String {
    let rows: Vec<SummaryRow> = entries.iter().map(SummaryRow::from).collect();
    let value = serde_json::json!({ "config": config, "backbones": rows });
    let mut out = serde_json::to_string_pretty(&value).expect("summary serialises");
    out.push('\n');
    out
}

/// The summary as a Markdown table, best edge F1 marked.
pub fn summary_markdown(input: &str, config: &Config, entries: &[Entry]) -> String {
    let rows: Vec<SummaryRow> = entries.iter().map(SummaryRow::from).collect();
    let best = rows
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.edge_f1.total_cmp(&b.1.edge_f1).then(b.0.cmp(&a.0)))
        .map(|(i, _)| i);
    let mut out = format!(
        "# Backbone comparison: {input}\n\n{} points, population {}, seed {}, {} px working raster.\n\n",
        config.points, config.backbone.population, config.seed, config.target.resolution
    );
    out.push_str("| backbone | PSNR (dB) | SSIM | edge P | edge R | edge F1 (r=1) | edge F1 (r=2) | ink | evaluations | seconds |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for (i, r) in rows.iter().enumerate() {
        let mark = if Some(i) == best { " **best**" } else { "" };
        out.push_str(&format!(
            "| {}{mark} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4} | {} | {:.2} |\n",
            r.algo,
            r.psnr,
            r.ssim,
            r.edge_precision,
            r.edge_recall,
            r.edge_f1,
            r.edge_f1_r2,
            r.ink,
            r.evaluations,
            r.seconds
        ));
    }
    out
}
