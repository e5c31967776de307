//! Batch and dataset mode: every image of a folder drawn into a folder of the
//! same structure, with a JSON-lines manifest of what was made.
//!
//! Built for datasets that are split over machines and resumed after an
//! interruption, so every decision depends only on the image's path relative
//! to the input folder, never on the run:
//! - the images are listed recursively and sorted by that path (written
//!   with `/`), so the order is the same on every platform;
//! - each image's seed is [`item_seed`] of the run's seed and that path, so
//!   an image draws the same whatever shard, `--jobs` or other images the
//!   run has: any shard of any run is reproducible alone, and any image too
//!   (`scribgen draw IMAGE --seed SEED` with the manifest's seed writes the
//!   same file);
//! - a shard `i/n` takes the images at positions ≡ i − 1 (mod n) of the full
//!   list, and writes its own manifest, so concurrent shards share no file;
//! - with `resume`, an image whose outputs all exist is skipped.
//!
//! One bad image (corrupt, flat, …) is recorded in the manifest with its
//! error and never stops the batch.

use crate::metrics::Quality;
use crate::output::file::{Format, check_writable, write_atomic};
use crate::{Config, Drawing, Error};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The extensions of the images a batch draws (compared case-insensitively).
pub const IMAGE_EXTENSIONS: [&str; 4] = ["png", "jpg", "jpeg", "gif"];

/// Largest `jobs`.
pub const MAX_JOBS: usize = 1024;

/// What a batch does.
#[derive(Clone, Debug)]
pub struct Batch {
    pub indir: PathBuf,
    /// Created if missing; may be `indir` itself or inside it (then skipped
    /// when listing).
    pub outdir: PathBuf,
    /// One output file per format per image, in this order.
    pub formats: Vec<Format>,
    /// The drawing settings; `seed` is the run's seed, from which each
    /// image's is derived ([`item_seed`]).
    pub config: Config,
    pub shard: Option<Shard>,
    /// Skip the images whose outputs all exist.
    pub resume: bool,
    /// Worker threads: images drawn at a time (they also share the scoring
    /// work within an image).
    pub jobs: usize,
}

/// How drawings become the bytes of files. The caller supplies it because
/// plotter formats need a plotter profile, which is the command line's
/// choice.
pub trait Render: Sync {
    /// Refuses, before the optimisation, an image whose drawing could not be
    /// written (a layout that leaves a plotter's area).
    fn check(
        &self,
        image: &image::DynamicImage,
        config: &Config,
        formats: &[Format],
    ) -> Result<(), Error>;
    /// The bytes of `drawing` in each of `formats`, in order; may add
    /// metadata to the document first.
    fn render(&self, drawing: &mut Drawing, formats: &[Format]) -> Result<Vec<Vec<u8>>, Error>;
}

/// Shard `index` of `count` (1-based), written `i/n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Whether the image at `position` (0-based, in the sorted list of all
    /// images) belongs to this shard.
    pub fn takes(self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = || {
            Error::usage(format!(
                "'{s}' is not a shard: use I/N with 1 ≤ I ≤ N, e.g. 2/4"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// The manifest's file name: `manifest.jsonl`, or `manifest-I-of-N.jsonl`
/// for a shard.
pub fn manifest_name(shard: Option<Shard>) -> String {
    match shard {
        None => "manifest.jsonl".into(),
        Some(s) => format!("manifest-{}-of-{}.jsonl", s.index, s.count),
    }
}

/// 64-bit FNV-1a of `text`'s UTF-8 bytes: a fixed, platform-independent
/// hash (std's hashers are randomised or unspecified).
pub fn fnv1a64(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The seed of the image at `rel` (relative to the input folder, `/`
/// separated) in a run seeded `run_seed`: it depends on nothing else, so an
/// image draws the same in any shard, order or number of jobs. The hash goes
/// in as two 32-bit halves because [`crate::compose::derive_seed`] takes a
/// `usize`, which may be 32 bits.
pub fn item_seed(run_seed: u64, rel: &str) -> u64 {
    use crate::compose::derive_seed;
    let h = fnv1a64(rel);
    derive_seed(derive_seed(run_seed, (h >> 32) as usize), h as u32 as usize)
}

/// `a/b/cat.jpg` → `a/b/cat.svg`.
pub fn output_rel(rel: &str, format: Format) -> String {
    let stem = rel.rsplit_once('.').map_or(rel, |(stem, _)| stem);
    format!("{stem}.{}", format.extension())
}

/// One image found in the input folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Its path relative to the input folder, `/` separated.
    pub rel: String,
    /// Its path relative to the input folder, as the file system spells it.
    pub rel_path: PathBuf,
}

/// Every image under `indir` (recursively; extensions [`IMAGE_EXTENSIONS`]),
/// sorted by relative path. Hidden files and folders (name starting with
/// `.`) are skipped, and so is the folder `skip` (compared canonically: the
/// output folder when it is inside `indir`). Symbolic links to files are
/// followed; links to folders are not, so a cycle cannot trap the walk.
pub fn list_images(indir: &Path, skip: Option<&Path>) -> Result<Vec<Image>, Error> {
    let skip = skip.and_then(|p| p.canonicalize().ok());
    let mut images = Vec::new();
    walk(indir, Path::new(""), skip.as_deref(), &mut images)?;
    images.sort_by(|a, b| a.rel.cmp(&b.rel));
    Ok(images)
}

fn walk(root: &Path, rel: &Path, skip: Option<&Path>, out: &mut Vec<Image>) -> Result<(), Error> {
    let dir = root.join(rel);
    let cannot =
        |e: std::io::Error| Error::runtime(format!("cannot read folder '{}': {e}", dir.display()));
    for entry in std::fs::read_dir(&dir).map_err(cannot)? {
        let entry = entry.map_err(cannot)?;
        let name = entry.file_name();
        if name.to_string_lossy().starts_with('.') {
            continue;
        }
        let path = entry.path();
        let kind = entry.file_type().map_err(cannot)?;
        let rel_path = rel.join(&name);
        if kind.is_dir() {
            let skipped = skip.is_some_and(|s| path.canonicalize().is_ok_and(|p| p == s));
            if !skipped {
                walk(root, &rel_path, skip, out)?;
            }
        } else if (kind.is_file() || (kind.is_symlink() && path.is_file()))
            && is_image_name(&rel_path)
        {
            let rel = rel_path
                .components()
                .map(|c| c.as_os_str().to_string_lossy())
                .collect::<Vec<_>>()
                .join("/");
            out.push(Image { rel, rel_path });
        }
    }
    Ok(())
}

fn is_image_name(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// The measures of a drawing the manifest keeps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub psnr: f64,
    pub ssim: f64,
    /// Edge scores at r = 1 px.
    pub edge_f1: f64,
    pub edge_recall: f64,
    pub edge_precision: f64,
    /// Mean darkness.
    pub ink: f64,
}

impl From<&Quality> for Metrics {
    fn from(q: &Quality) -> Self {
        Self {
            psnr: q.psnr,
            ssim: q.ssim,
            edge_f1: q.edge_r1.f1,
            edge_recall: q.edge_r1.recall,
            edge_precision: q.edge_r1.precision,
            ink: q.ink,
        }
    }
}

/// One manifest line: an image and what became of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Relative to the input folder, `/` separated.
    pub input: String,
    /// Relative to the output folder, `/` separated, one per format.
    pub outputs: Vec<String>,
    pub seed: u64,
    /// Of what was written: the smoothed document as rendered when the
    /// strokes are smoothed, else the optimiser's canvas. `None` when
    /// nothing was drawn (failed, or skipped without a previous line).
    pub metrics: Option<Metrics>,
    pub points: Option<usize>,
    /// Time spent on the image.
    pub seconds: f64,
    /// Why the image failed, on one line.
    pub error: Option<String>,
}

/// What became of an image in this run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Drawn,
    Failed,
    /// Its outputs all existed (`resume`); its record is the previous
    /// manifest's line when there was one.
    Skipped,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub status: Status,
    pub record: Record,
    /// Its manifest line (no newline): `record` as JSON, or the previous
    /// line as it was for a skipped image (reserialising could change a
    /// float's last digit).
    pub line: String,
}

impl Outcome {
    fn new(status: Status, record: Record) -> Self {
        let line = serde_json::to_string(&record).expect("records serialise");
        Self {
            status,
            record,
            line,
        }
    }
}

/// The result of a batch: one outcome per image of the run (its shard),
/// sorted by input, and the manifest written.
#[derive(Clone, Debug)]
pub struct Report {
    pub outcomes: Vec<Outcome>,
    pub manifest: PathBuf,
}

impl Report {
    pub fn count(&self, status: Status) -> usize {
        self.outcomes.iter().filter(|o| o.status == status).count()
    }
}

/// An image with everything decided before any drawing.
struct Planned {
    image: Image,
    seed: u64,
    /// Relative (manifest) and full path of each output.
    outputs: Vec<(String, PathBuf)>,
    /// Why the image cannot be drawn without overwriting a file it must not.
    conflict: Option<String>,
}

/// Runs `batch`: draws every image of its shard, `batch.jobs` at a time,
/// writes the outputs through `render` and the manifest at the end (lines
/// sorted by input). `on_item` sees each outcome as soon as it is known, on
/// a worker thread, with the count of images done so far and their total.
/// Errors are those that stop the whole batch (bad settings, unreadable
/// input folder, no images, unwritable output folder); an image's own
/// failure is in its outcome.
pub fn run(
    batch: &Batch,
    render: &dyn Render,
    on_item: &(dyn Fn(&Outcome, usize, usize) + Sync),
) -> Result<Report, Error> {
    batch.config.validate()?;
    if !(1..=MAX_JOBS).contains(&batch.jobs) {
        return Err(Error::usage(format!(
            "--jobs {} is out of range: use a value from 1 to {MAX_JOBS}",
            batch.jobs
        )));
    }
    if batch.formats.is_empty() {
        return Err(Error::usage("give at least one output --format"));
    }
    if !batch.indir.is_dir() {
        return Err(Error::runtime(format!(
            "cannot read folder '{}': it does not exist or is not a folder",
            batch.indir.display()
        )));
    }
    let images = list_images(&batch.indir, Some(&batch.outdir))?;
    if images.is_empty() {
        return Err(Error::runtime(format!(
            "no images in '{}': looked for .{} files",
            batch.indir.display(),
            IMAGE_EXTENSIONS.join(", .")
        )));
    }
    std::fs::create_dir_all(&batch.outdir).map_err(|e| {
        Error::runtime(format!(
            "cannot create folder '{}': {e}",
            batch.outdir.display()
        ))
    })?;
    let manifest = batch.outdir.join(manifest_name(batch.shard));
    check_writable(&manifest)?;
    let plans: Vec<Planned> = plan(batch, images)?
        .into_iter()
        .enumerate()
        .filter(|(position, _)| batch.shard.is_none_or(|s| s.takes(*position)))
        .map(|(_, p)| p)
        .collect();
    let previous = if batch.resume {
        previous_records(&batch.outdir, &manifest_name(batch.shard))
    } else {
        HashMap::new()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(batch.jobs)
        .build()
        .map_err(|e| Error::runtime(format!("cannot start {} threads: {e}", batch.jobs)))?;
    let done = AtomicUsize::new(0);
    let outcomes: Vec<Outcome> = pool.install(|| {
        plans
            .par_iter()
            .map(|p| {
                let outcome = process(p, batch, render, &previous);
                on_item(
                    &outcome,
                    done.fetch_add(1, Ordering::Relaxed) + 1,
                    plans.len(),
                );
                outcome
            })
            .collect()
    });
    write_atomic(&manifest, manifest_text(&outcomes).as_bytes())?;
    Ok(Report { outcomes, manifest })
}

/// Seeds and output paths of every image (all shards, so that they agree
/// on conflicts): an output that is an input image, or that an earlier
/// image (in sorted order) already writes, makes the image fail.
fn plan(batch: &Batch, images: Vec<Image>) -> Result<Vec<Planned>, Error> {
    let canonical = |dir: &Path| {
        dir.canonicalize()
            .map_err(|e| Error::runtime(format!("cannot read folder '{}': {e}", dir.display())))
    };
    let (indir, outdir) = (canonical(&batch.indir)?, canonical(&batch.outdir)?);
    let inputs: HashSet<PathBuf> = images.iter().map(|i| indir.join(&i.rel_path)).collect();
    let mut claimed: HashMap<PathBuf, String> = HashMap::new();
    let mut plans = Vec::with_capacity(images.len());
    for image in images {
        let outputs: Vec<(String, PathBuf)> = batch
            .formats
            .iter()
            .map(|&f| {
                let path = outdir.join(&image.rel_path).with_extension(f.extension());
                (output_rel(&image.rel, f), path)
            })
            .collect();
        let conflict = outputs.iter().find_map(|(rel, path)| {
            if inputs.contains(path) {
                Some(format!("output '{rel}' would overwrite an input image"))
            } else {
                claimed
                    .get(path)
                    .map(|other| format!("output '{rel}' is also the output of '{other}'"))
            }
        });
        if conflict.is_none() {
            for (_, path) in &outputs {
                claimed.insert(path.clone(), image.rel.clone());
            }
        }
        plans.push(Planned {
            seed: item_seed(batch.config.seed, &image.rel),
            image,
            outputs,
            conflict,
        });
    }
    Ok(plans)
}

/// Draws one image, or skips or fails it.
fn process(
    p: &Planned,
    batch: &Batch,
    render: &dyn Render,
    previous: &HashMap<String, (Record, String)>,
) -> Outcome {
    let started = Instant::now();
    let mut record = Record {
        input: p.image.rel.clone(),
        outputs: p.outputs.iter().map(|o| o.0.clone()).collect(),
        seed: p.seed,
        metrics: None,
        points: None,
        seconds: 0.0,
        error: None,
    };
    if let Some(conflict) = &p.conflict {
        record.error = Some(conflict.clone());
        return Outcome::new(Status::Failed, record);
    }
    if batch.resume && p.outputs.iter().all(|o| o.1.is_file()) {
        return match previous.get(&record.input) {
            Some((record, line)) => Outcome {
                status: Status::Skipped,
                record: record.clone(),
                line: line.clone(),
            },
            None => Outcome::new(Status::Skipped, record),
        };
    }
    let status = match draw_one(p, batch, render) {
        Ok((metrics, points)) => {
            record.metrics = Some(metrics);
            record.points = Some(points);
            Status::Drawn
        }
        Err(e) => {
            record.error = Some(e.message.lines().collect::<Vec<_>>().join(" "));
            Status::Failed
        }
    };
    record.seconds = started.elapsed().as_secs_f64();
    Outcome::new(status, record)
}

/// Reads, draws and writes one image: every output is rendered before any
/// is written, each atomically.
fn draw_one(p: &Planned, batch: &Batch, render: &dyn Render) -> Result<(Metrics, usize), Error> {
    let image = crate::input::open(&batch.indir.join(&p.image.rel_path))?;
    let config = Config {
        seed: p.seed,
        ..batch.config.clone()
    };
    render.check(&image, &config, &batch.formats)?;
    let mut drawing = crate::draw(&image, &config, &mut |_| {})?;
    let files = render.render(&mut drawing, &batch.formats)?;
    for ((_, path), bytes) in p.outputs.iter().zip(&files) {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| {
                Error::runtime(format!("cannot create folder '{}': {e}", dir.display()))
            })?;
        }
        write_atomic(path, bytes)?;
    }
    let quality = drawing
        .smoothed_quality
        .as_ref()
        .unwrap_or(&drawing.quality);
    Ok((quality.into(), drawing.point_count()))
}

/// The manifest: one JSON object per line.
fn manifest_text(outcomes: &[Outcome]) -> String {
    outcomes.iter().map(|o| o.line.clone() + "\n").collect()
}

/// The records (and lines) of the images that were drawn, from the
/// manifests already in `outdir`: `own` (this run's) first, then the other
/// runs' and shards' in name order, the first line of an input winning. Lines that do not parse
/// are ignored: a manifest is a record of work done, and losing a line only
/// costs its metrics, never a redrawing.
fn previous_records(outdir: &Path, own: &str) -> HashMap<String, (Record, String)> {
    let mut names: Vec<String> = std::fs::read_dir(outdir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n != own && is_manifest_name(n))
        .collect();
    names.sort();
    names.insert(0, own.to_string());
    let mut records = HashMap::new();
    for name in names {
        let Ok(text) = std::fs::read_to_string(outdir.join(name)) else {
            continue;
        };
        for line in text.lines() {
            if let Ok(r) = serde_json::from_str::<Record>(line)
                && r.error.is_none()
            {
                records
                    .entry(r.input.clone())
                    .or_insert_with(|| (r, line.to_string()));
            }
        }
    }
    records
}

/// `manifest.jsonl` or `manifest-I-of-N.jsonl`.
fn is_manifest_name(name: &str) -> bool {
    name == manifest_name(None)
        || name
            .strip_prefix("manifest-")
            .and_then(|n| n.strip_suffix(".jsonl"))
            .and_then(|n| n.split_once("-of-"))
            .is_some_and(|(i, n)| format!("{i}/{n}").parse::<Shard>().is_ok())
}
