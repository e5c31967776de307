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
//! - with `resume`, an image is skipped only when its outputs are complete
//!   (every file's size and SHA-256 match its manifest record, the layout
//!   records beside HP-GL and G-code files included) and were made from the same
//!   image (its SHA-256) with the same settings (the record's settings
//!   hash); the rest are drawn again, and the report says why;
//! - each image's record is appended to the manifest (and synced) as soon
//!   as its outputs are written, so a run stopped in any way (Ctrl-C,
//!   SIGTERM, kill -9, a full disk) leaves a manifest that agrees with the
//!   files; a finished run rewrites it sorted by input;
//! - a run holds a lock on its manifest, so two runs of one shard into one
//!   folder (two `--resume`s, say) cannot draw every image twice;
//! - file names are kept byte for byte: a name that is not UTF-8 is also
//!   recorded in hex (`input_hex`), and its seed comes from its bytes;
//! - outputs never leave the output folder: a symbolic link to a folder
//!   inside it is refused, not followed.
//!
//! One bad image (corrupt, flat, …) is recorded in the manifest with its
//! error and never stops the batch. Images share the process's memory
//! budget (`SCRIBGEN_MEMORY_MIB`): with `jobs` > 1 an image waits until the
//! others leave room for it.

use crate::evaluate::metrics::Quality;
use crate::output::file::{Format, check_writable, write_atomic, write_set};
use crate::{Config, Drawing, Error};
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The extensions of the images a batch draws (compared case-insensitively).
pub const IMAGE_EXTENSIONS: [&str; 9] = [
    "png", "jpg", "jpeg", "gif", "tif", "tiff", "webp", "bmp", "dib",
];

/// Largest `jobs`: images in flight at once (they share one memory budget,
/// so more only adds waiting threads).
pub const MAX_JOBS: usize = 64;

/// What a batch does.
#[derive(Clone, Debug)]
pub struct Batch {
    /// The folder of images, listed recursively.
    pub indir: PathBuf,
    /// Created if missing; may be `indir` itself or inside it (then skipped
    /// when listing).
    pub outdir: PathBuf,
    /// One output file per format per image, in this order.
    pub formats: Vec<Format>,
    /// The drawing settings; `seed` is the run's seed, from which each
    /// image's is derived ([`item_seed`]).
    pub config: Config,
    /// The part of the image list this run draws; `None`: all of it.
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
    /// The memory rendering `formats` takes at its peak, bytes (PNG
    /// rasters), for the memory budget.
    fn memory(&self, _formats: &[Format]) -> u64 {
        0
    }
    /// Every setting of the rendering that changes the files (PNG size,
    /// plotter profile, …), for the settings hash `resume` compares.
    fn settings(&self) -> String {
        String::new()
    }
    /// A file to write beside the output `bytes` in `format`, if any (an
    /// HP-GL file's layout record, which `eval` reads), with the output.
    fn beside(&self, _drawing: &Drawing, _format: Format, _bytes: &[u8]) -> Option<Vec<u8>> {
        None
    }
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
    fnv1a64_bytes(text.as_bytes())
}

/// 64-bit FNV-1a of `bytes`.
pub fn fnv1a64_bytes(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// SHA-256 of `bytes`, in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(bytes))
}

/// SHA-256 of the file at `path`, lowercase hex, read in blocks (an input
/// image may be hundreds of megabytes).
fn file_sha256(path: &Path) -> std::io::Result<String> {
    use sha2::Digest;
    let mut file = std::fs::File::open(path)?;
    let mut hasher = sha2::Sha256::new();
    std::io::copy(&mut file, &mut hasher)?;
    Ok(hex(&hasher.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) {
        return None;
    }
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(text.get(i..i + 2)?, 16).ok())
        .collect()
}

/// The seed of the image at `rel` (relative to the input folder, `/`
/// separated) in a run seeded `run_seed`: it depends on nothing else, so an
/// image draws the same in any shard, order or number of jobs. The hash goes
/// in as two 32-bit halves because the seed derivation of composite runs
/// takes a `usize`, which may be 32 bits.
pub fn item_seed(run_seed: u64, rel: &str) -> u64 {
    item_seed_bytes(run_seed, rel.as_bytes())
}

/// [`item_seed`] of a path given as its exact bytes (`/` separated), so
/// that names that are not UTF-8 keep distinct seeds.
pub fn item_seed_bytes(run_seed: u64, rel: &[u8]) -> u64 {
    use crate::compose::derive_seed;
    let h = fnv1a64_bytes(rel);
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
    /// Its path relative to the input folder, `/` separated (names that are
    /// not UTF-8 shown with U+FFFD).
    pub rel: String,
    /// The same path's exact bytes, `/` separated: what seeds, sorting and
    /// the manifest's keys use.
    pub rel_bytes: Vec<u8>,
    /// Its path relative to the input folder, as the file system spells it.
    pub rel_path: PathBuf,
}

/// A file or folder of the input folder that is not drawn, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// Relative to the input folder, `/` separated.
    pub rel: String,
    /// Why it is not drawn, for the report.
    pub reason: String,
}

/// The exact bytes of a path's components joined with `/`.
fn path_bytes(path: &Path) -> Vec<u8> {
    let mut out = Vec::new();
    for (i, c) in path.components().enumerate() {
        if i > 0 {
            out.push(b'/');
        }
        #[cfg(unix)]
        {
            use std::os::unix::ffi::OsStrExt;
            out.extend_from_slice(c.as_os_str().as_bytes());
        }
        #[cfg(not(unix))]
        out.extend_from_slice(c.as_os_str().to_string_lossy().as_bytes());
    }
    out
}

fn lossy(path: &Path) -> String {
    path.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// Every image under `indir` (recursively; extensions [`IMAGE_EXTENSIONS`]),
/// sorted by relative path. Hidden files and folders (name starting with
/// `.`) are skipped, and so is the folder `skip` (compared canonically: the
/// output folder when it is inside `indir`). Symbolic links to files are
/// followed; links to folders are not, so a cycle cannot trap the walk.
pub fn list_images(indir: &Path, skip: Option<&Path>) -> Result<Vec<Image>, Error> {
    Ok(list_inputs(indir, skip)?.0)
}

/// [`list_images`], and every other entry of the input folder with the
/// reason it is not drawn (sorted by path).
pub fn list_inputs(indir: &Path, skip: Option<&Path>) -> Result<(Vec<Image>, Vec<Skipped>), Error> {
    let skip = skip.and_then(|p| p.canonicalize().ok());
    let mut images = Vec::new();
    let mut skipped = Vec::new();
    // Links are not followed: a link to a folder is listed as skipped, so
    // the walk never leaves `indir` nor loops.
    let mut walk = walkdir::WalkDir::new(indir)
        .min_depth(1)
        .follow_links(false)
        .into_iter();
    while let Some(entry) = walk.next() {
        let entry = entry.map_err(|e| {
            let folder = e.path().unwrap_or(indir);
            Error::runtime(format!("cannot read folder '{}': {e}", folder.display()))
        })?;
        let path = entry.path();
        let rel_path = path.strip_prefix(indir).unwrap_or(path).to_path_buf();
        let kind = entry.file_type();
        let mut skip_it = |reason: &str| {
            skipped.push(Skipped {
                rel: lossy(&rel_path),
                reason: reason.into(),
            })
        };
        if entry.file_name().to_string_lossy().starts_with('.') {
            skip_it(if kind.is_dir() {
                walk.skip_current_dir();
                "a hidden folder"
            } else {
                "a hidden file"
            });
        } else if kind.is_dir() {
            if skip
                .as_deref()
                .is_some_and(|s| path.canonicalize().is_ok_and(|p| p == s))
            {
                walk.skip_current_dir();
            }
        } else if kind.is_symlink() && path.is_dir() {
            skip_it("a link to a folder (not followed)");
        } else if !(kind.is_file() || (kind.is_symlink() && path.is_file())) {
            skip_it(match (kind.is_symlink(), path.exists()) {
                (true, false) => "a broken link",
                // A link to a device, a FIFO or a socket.
                (true, true) => "a link to something that is not a regular file",
                (false, _) => "not a regular file",
            });
        } else if is_image_name(&rel_path) {
            images.push(Image {
                rel: lossy(&rel_path),
                rel_bytes: path_bytes(&rel_path),
                rel_path,
            });
        } else {
            skip_it(&format!(
                "not an image name (.{})",
                IMAGE_EXTENSIONS.join(", .")
            ));
        }
    }
    images.sort_by(|a, b| a.rel_bytes.cmp(&b.rel_bytes));
    skipped.sort_by(|a, b| a.rel.cmp(&b.rel));
    Ok((images, skipped))
}

fn is_image_name(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// The measures of a drawing the manifest keeps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// The measures of QUALITY.md ("Definitions"); absent (0) in the
    /// manifests of scribgen before them.
    #[serde(default)]
    pub coverage: f64,
    /// The fraction of the ink mass within 2 px of the subject.
    #[serde(default)]
    pub precision: f64,
    /// The fraction of the ink mass in knots (cells darker than 0.75).
    #[serde(default)]
    pub knots: f64,
    /// The correlation of the drawing's light and dark with the photo's;
    /// absent (0) in the manifests of scribgen before it.
    #[serde(default)]
    pub tone: f64,
    /// The fraction of the ink mass in knots where the photo is light.
    #[serde(default)]
    pub blots: f64,
    /// The fraction of the pen-down length in long strokes; 0 when not
    /// measured (no paths, as in a PNG).
    #[serde(default)]
    pub long_strokes: f64,
    /// PSNR of the darkness against the demand, dB.
    pub psnr: f64,
    /// Mean SSIM of the darkness against the demand, 0 to 1.
    pub ssim: f64,
    /// Edge scores at r = 1 px.
    pub edge_f1: f64,
    /// Edge recall at r = 1 px.
    pub edge_recall: f64,
    /// Edge precision at r = 1 px.
    pub edge_precision: f64,
    /// Mean darkness.
    pub ink: f64,
}

impl From<&Quality> for Metrics {
    fn from(q: &Quality) -> Self {
        Self {
            coverage: q.coverage,
            precision: q.precision,
            knots: q.knots,
            tone: q.tone,
            blots: q.blots,
            long_strokes: q.long_strokes.unwrap_or(0.0),
            psnr: q.psnr,
            ssim: q.ssim,
            edge_f1: q.edge_r1.f1,
            edge_recall: q.edge_r1.recall,
            edge_precision: q.edge_r1.precision,
            ink: q.ink,
        }
    }
}

/// Size and SHA-256 of one written output, so `resume` can tell a
/// complete file from a truncated or replaced one.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileCheck {
    /// Size of the file, bytes.
    pub bytes: u64,
    /// SHA-256 of the file's content, lowercase hex.
    pub sha256: String,
}

impl FileCheck {
    /// The check of a file whose content is `bytes`.
    pub fn of(bytes: &[u8]) -> Self {
        Self {
            bytes: bytes.len() as u64,
            sha256: sha256_hex(bytes),
        }
    }

    /// Whether the file at `path` is the one recorded.
    pub fn matches(&self, path: &Path) -> bool {
        match std::fs::symlink_metadata(path) {
            Ok(meta) if meta.is_file() && meta.len() == self.bytes => {
                std::fs::read(path).is_ok_and(|b| sha256_hex(&b) == self.sha256)
            }
            _ => false,
        }
    }
}

/// A file written beside an output (a plotter file's layout record, which
/// eval needs), with its check.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BesideCheck {
    /// Relative to the output folder, `/` separated.
    pub path: String,
    /// Its size and hash.
    #[serde(flatten)]
    pub check: FileCheck,
}

/// One manifest line: an image and what became of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Relative to the input folder, `/` separated.
    pub input: String,
    /// The same path's exact bytes in hex, when it is not UTF-8 (`input`
    /// then shows U+FFFD and cannot tell such names apart).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_hex: Option<String>,
    /// Relative to the output folder, `/` separated, one per format.
    pub outputs: Vec<String>,
    /// Size and hash of each output, in the order of `outputs` (drawn
    /// images only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<FileCheck>,
    /// The files written beside the outputs, with their checks: an
    /// output without its layout record is incomplete.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub beside: Vec<BesideCheck>,
    /// SHA-256 of the input image as it was drawn, so that `resume`
    /// draws a replaced image again (drawn images only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_sha256: Option<String>,
    /// Hash of every setting that decides the files ([`settings_hash`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<String>,
    /// The image's seed: [`item_seed`] of the run's seed and its path.
    pub seed: u64,
    /// Of what was written: the smoothed document as rendered when the
    /// strokes are smoothed, else the optimiser's canvas. `None` when
    /// nothing was drawn (failed, or skipped without a previous line).
    pub metrics: Option<Metrics>,
    /// Points drawn; `None` when nothing was drawn.
    pub points: Option<usize>,
    /// Time spent on the image.
    pub seconds: f64,
    /// Why the image failed, on one line.
    pub error: Option<String>,
}

impl Record {
    /// The exact bytes of `input`: the key records are matched by.
    pub fn key(&self) -> Vec<u8> {
        self.input_hex
            .as_deref()
            .and_then(unhex)
            .unwrap_or_else(|| self.input.as_bytes().to_vec())
    }
}

/// What became of an image in this run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Drawn, its outputs written and its record appended to the manifest.
    Drawn,
    /// Not drawn or not recorded: the record's `error` says why.
    Failed,
    /// Its outputs all existed (`resume`); its record is the previous
    /// manifest's line when there was one.
    Skipped,
}

/// What became of one image in this run, and its manifest record.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Drawn, failed or skipped.
    pub status: Status,
    /// The image's record, as the manifest keeps it.
    pub record: Record,
    /// Its manifest line (no newline): `record` as JSON, or the previous
    /// line as it was for a skipped image (reserialising could change a
    /// float's last digit).
    pub line: String,
    /// Why a `resume` drew the image again although it had been drawn
    /// before (other settings, an incomplete output).
    pub redrawn: Option<String>,
}

impl Outcome {
    fn new(status: Status, record: Record) -> Self {
        let line = serde_json::to_string(&record).expect("records serialise");
        Self {
            status,
            record,
            line,
            redrawn: None,
        }
    }
}

/// The result of a batch: one outcome per image of the run (its shard),
/// sorted by input, the manifest written, and what in the input folder was
/// not drawn.
#[derive(Clone, Debug)]
pub struct Report {
    /// One per image of the run (its shard), sorted by input.
    pub outcomes: Vec<Outcome>,
    /// The path of the manifest written.
    pub manifest: PathBuf,
    /// What in the input folder was not drawn, and why.
    pub skipped: Vec<Skipped>,
}

/// The settings hash of a batch: SHA-256 (first 16 hex digits) of every
/// setting that decides an image's files, the run's seed included and the
/// shard and jobs excluded (they never change a file).
pub fn settings_hash(config: &Config, formats: &[Format], render_settings: &str) -> String {
    let formats: Vec<&str> = formats.iter().map(|f| f.extension()).collect();
    let text = serde_json::json!({
        "config": config,
        "formats": formats,
        "render": render_settings,
    })
    .to_string();
    sha256_hex(text.as_bytes())[..16].to_string()
}

/// The manifest being appended to, one synced line per finished image.
struct Journal {
    file: Mutex<std::fs::File>,
    path: PathBuf,
}

impl Journal {
    fn append(&self, line: &str) -> Result<(), Error> {
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        file.write_all(format!("{line}\n").as_bytes())
            .and_then(|_| file.sync_data())
            .map_err(|e| {
                Error::runtime(format!(
                    "cannot append to the manifest '{}': {e}",
                    self.path.display()
                ))
            })
    }
}

impl Report {
    /// How many images of the run ended with `status`.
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

/// The run-wide facts every image needs.
struct Context<'a> {
    batch: &'a Batch,
    render: &'a dyn Render,
    previous: HashMap<Vec<u8>, (Record, String)>,
    settings: String,
    outdir: PathBuf,
    journal: Journal,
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
    check_batch(batch)?;
    let (images, skipped) = list_inputs(&batch.indir, Some(&batch.outdir))?;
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
    refuse_link(&manifest)?;
    check_writable(&manifest)?;
    let plans: Vec<Planned> = plan(batch, images)?
        .into_iter()
        .enumerate()
        .filter(|(position, _)| batch.shard.is_none_or(|s| s.takes(*position)))
        .map(|(_, p)| p)
        .collect();
    let file = open_locked(&manifest)?;
    let previous = if batch.resume {
        previous_records(&batch.outdir, &manifest_name(batch.shard))
    } else {
        // A fresh run: its manifest starts empty and grows image by image.
        file.set_len(0)
            .map_err(|e| Error::runtime(format!("cannot write '{}': {e}", manifest.display())))?;
        HashMap::new()
    };
    let context = Context {
        batch,
        render,
        previous,
        settings: settings_hash(&batch.config, &batch.formats, &render.settings()),
        outdir: batch.outdir.canonicalize().map_err(|e| {
            Error::runtime(format!(
                "cannot read folder '{}': {e}",
                batch.outdir.display()
            ))
        })?,
        journal: Journal {
            file: Mutex::new(file),
            path: manifest.clone(),
        },
    };
    let outcomes = process_all(&plans, &context, batch.jobs, on_item)?;
    // Complete: the manifest rewritten in input order, one line per image.
    write_atomic(&manifest, manifest_text(&outcomes).as_bytes())?;
    Ok(Report {
        outcomes,
        manifest,
        skipped,
    })
}

/// Refuses settings no batch can run with, before anything is read.
fn check_batch(batch: &Batch) -> Result<(), Error> {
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
    Ok(())
}

/// Refuses a manifest that is a link: appending through it would write
/// wherever the link points, outside the output folder (as batch refuses
/// links to folders).
fn refuse_link(manifest: &Path) -> Result<(), Error> {
    match std::fs::symlink_metadata(manifest) {
        Ok(meta) if meta.file_type().is_symlink() => Err(Error::runtime(format!(
            "'{}' is a link: batch never writes through one; remove it, or choose another output folder",
            manifest.display()
        ))),
        _ => Ok(()),
    }
}

/// The manifest, opened for appending and locked: it is the run's lock, so
/// a second run of this shard into this folder is refused while this one
/// works.
fn open_locked(manifest: &Path) -> Result<std::fs::File, Error> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .append(true)
        .create(true)
        .open(manifest)
        .map_err(|e| Error::runtime(format!("cannot open '{}': {e}", manifest.display())))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(Error::runtime(format!(
                "another scribgen batch is writing '{}': wait for it to finish (two runs would draw every image twice)",
                manifest.display()
            )));
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(Error::runtime(format!(
                "cannot lock '{}': {e}",
                manifest.display()
            )));
        }
    }
    Ok(file)
}

/// Every planned image drawn by `jobs` workers, the outcomes in plan order.
fn process_all(
    plans: &[Planned],
    context: &Context<'_>,
    jobs: usize,
    on_item: &(dyn Fn(&Outcome, usize, usize) + Sync),
) -> Result<Vec<Outcome>, Error> {
    // `jobs` workers, each with a one-thread pool of its own: an image's
    // inner parallel work never steals another image, so a worker holding
    // one image's memory reservation can never wait on another's (which
    // would deadlock the shared budget), and each image scores on one
    // thread whatever `jobs` is.
    let pools = (0..jobs.min(plans.len()).max(1))
        .map(|_| rayon::ThreadPoolBuilder::new().num_threads(1).build())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Error::runtime(format!("cannot start {} threads: {e}", jobs)))?;
    let done = AtomicUsize::new(0);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Outcome>>> = plans.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for pool in &pools {
            scope.spawn(|| {
                pool.install(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(p) = plans.get(i) else { break };
                        let outcome = process(p, context);
                        on_item(
                            &outcome,
                            done.fetch_add(1, Ordering::Relaxed) + 1,
                            plans.len(),
                        );
                        *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
                    }
                })
            });
        }
    });
    let outcomes: Vec<Outcome> = slots
        .into_iter()
        .map(|slot| {
            slot.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every image is processed")
        })
        .collect();
    Ok(outcomes)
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
            seed: item_seed_bytes(batch.config.seed, &image.rel_bytes),
            image,
            outputs,
            conflict,
        });
    }
    Ok(plans)
}

/// Draws one image, or skips or fails it; a drawn or failed image's record
/// is appended to the manifest at once.
fn process(p: &Planned, cx: &Context<'_>) -> Outcome {
    let started = Instant::now();
    let utf8 = std::str::from_utf8(&p.image.rel_bytes).is_ok();
    let mut record = Record {
        input: p.image.rel.clone(),
        input_hex: (!utf8).then(|| hex(&p.image.rel_bytes)),
        outputs: p.outputs.iter().map(|o| o.0.clone()).collect(),
        files: Vec::new(),
        beside: Vec::new(),
        input_sha256: None,
        settings: Some(cx.settings.clone()),
        seed: p.seed,
        metrics: None,
        points: None,
        seconds: 0.0,
        error: None,
    };
    let journal = |outcome: Outcome| -> Outcome {
        match cx.journal.append(&outcome.line) {
            Ok(()) => outcome,
            Err(e) => {
                let mut record = outcome.record;
                record.error = Some(e.message);
                Outcome::new(Status::Failed, record)
            }
        }
    };
    if let Some(conflict) = &p.conflict {
        record.error = Some(conflict.clone());
        return journal(Outcome::new(Status::Failed, record));
    }
    let mut redrawn = None;
    if cx.batch.resume {
        match resumable(p, cx) {
            Ok((previous, line)) => {
                return Outcome {
                    status: Status::Skipped,
                    record: previous.clone(),
                    line: line.clone(),
                    redrawn: None,
                };
            }
            Err(why) => redrawn = why,
        }
    }
    let status = match draw_one(p, cx) {
        Ok(drawn) => {
            record.metrics = Some(drawn.metrics);
            record.points = Some(drawn.points);
            record.files = drawn.files;
            record.beside = drawn.beside;
            record.input_sha256 = Some(drawn.input_sha256);
            Status::Drawn
        }
        Err(e) => {
            record.error = Some(e.message.lines().collect::<Vec<_>>().join(" "));
            Status::Failed
        }
    };
    record.seconds = started.elapsed().as_secs_f64();
    let mut outcome = journal(Outcome::new(status, record));
    outcome.redrawn = redrawn;
    outcome
}

/// The previous record and line of an image `resume` may skip: drawn with
/// the same settings, every output there, complete and unchanged.
/// Otherwise why it is drawn (again): `None` when it never was.
fn resumable<'c>(p: &Planned, cx: &'c Context<'_>) -> Result<&'c (Record, String), Option<String>> {
    let Some(entry) = cx.previous.get(&p.image.rel_bytes) else {
        return Err(None);
    };
    let record = &entry.0;
    if record.error.is_some() {
        return Err(None);
    }
    if record.settings.as_deref() != Some(cx.settings.as_str()) {
        return Err(Some(
            "drawn before with other settings (or by an older scribgen)".into(),
        ));
    }
    if record.files.len() != p.outputs.len() {
        return Err(Some("its outputs were not all recorded".into()));
    }
    // The manifest is read back, so it is untrusted: a file beside an
    // output is only ever one of this image's layout records, never a
    // path the line names elsewhere.
    let records: Vec<String> = p.outputs.iter().map(|(rel, _)| record_rel(rel)).collect();
    if let Some(stray) = record.beside.iter().find(|b| !records.contains(&b.path)) {
        return Err(Some(format!(
            "its manifest line names '{}', which is none of its outputs' layout records",
            stray.path
        )));
    }
    let beside = record
        .beside
        .iter()
        .map(|b| (&b.path, cx.outdir.join(&b.path), &b.check));
    let outputs = p
        .outputs
        .iter()
        .zip(&record.files)
        .map(|((rel, path), check)| (rel, path.clone(), check));
    for (rel, path, check) in outputs.chain(beside) {
        if !path.exists() {
            return Err(Some(format!("'{rel}' is missing")));
        }
        if !check.matches(&path) {
            return Err(Some(format!(
                "'{rel}' is incomplete or changed (size or SHA-256 differ from the manifest)"
            )));
        }
    }
    let input = cx.batch.indir.join(&p.image.rel_path);
    match &record.input_sha256 {
        Some(hash) if file_sha256(&input).is_ok_and(|h| &h == hash) => Ok(entry),
        Some(_) => Err(Some("its input image changed since it was drawn".into())),
        None => Err(Some(
            "its input image was not recorded (drawn by an older scribgen)".into(),
        )),
    }
}

/// Creates the folders from `outdir` down to `path`'s, refusing any that
/// is a symbolic link (outputs never land outside `outdir`).
fn output_folder(outdir: &Path, path: &Path) -> Result<(), Error> {
    let Some(dir) = path.parent() else {
        return Ok(());
    };
    let rel = dir.strip_prefix(outdir).unwrap_or(Path::new(""));
    let mut at = outdir.to_path_buf();
    for part in rel.components() {
        at.push(part);
        match std::fs::symlink_metadata(&at) {
            Ok(meta) if meta.file_type().is_symlink() => {
                return Err(Error::runtime(format!(
                    "'{}' is a symbolic link inside the output folder: scribgen writes only inside it, so remove the link or choose another output folder",
                    at.display()
                )));
            }
            Ok(meta) if meta.is_dir() => {}
            Ok(_) => {
                return Err(Error::runtime(format!(
                    "cannot create folder '{}': a file has that name",
                    at.display()
                )));
            }
            Err(_) => std::fs::create_dir(&at).map_err(|e| {
                Error::runtime(format!("cannot create folder '{}': {e}", at.display()))
            })?,
        }
    }
    Ok(())
}

/// The layout record beside the output `rel` (relative to the output
/// folder, `/` separated), as the manifest names it.
fn record_rel(rel: &str) -> String {
    crate::output::record::path_for(Path::new(rel))
        .to_string_lossy()
        .into_owned()
}

/// What drawing one image made, for its manifest line.
struct Drawn {
    metrics: Metrics,
    points: usize,
    files: Vec<FileCheck>,
    beside: Vec<BesideCheck>,
    input_sha256: String,
}

/// Reads, draws and writes one image: its memory reserved first (waiting
/// for other images to leave room), every output rendered before any is
/// written, and all written as a set.
fn draw_one(p: &Planned, cx: &Context<'_>) -> Result<Drawn, Error> {
    let batch = cx.batch;
    let path = batch.indir.join(&p.image.rel_path);
    // Hashed before it is read: an image replaced while it is drawn is
    // drawn again by the next resume, never trusted as the new one.
    let input_sha256 = file_sha256(&path)
        .map_err(|e| Error::runtime(format!("cannot read '{}': {e}", path.display())))?;
    let probe = crate::read::image::probe_file(&path)?;
    let config = Config {
        seed: p.seed,
        ..batch.config.clone()
    };
    let mut estimate = crate::budget::image_estimate(&probe, &config);
    estimate.add("its outputs", cx.render.memory(&batch.formats));
    let _memory = crate::budget::reserve(&estimate, &format!("drawing '{}'", p.image.rel), true)?;
    let image = probe.decode()?;
    cx.render.check(&image, &config, &batch.formats)?;
    let mut drawing = crate::draw(&image, &config, &mut |_| {})?;
    drop(image);
    let files = cx.render.render(&mut drawing, &batch.formats)?;
    for (_, path) in &p.outputs {
        output_folder(&cx.outdir, path)?;
    }
    let besides: Vec<(String, PathBuf, Vec<u8>)> = p
        .outputs
        .iter()
        .zip(&files)
        .zip(&batch.formats)
        .filter_map(|(((rel, path), bytes), &format)| {
            let beside = cx.render.beside(&drawing, format, bytes)?;
            Some((
                record_rel(rel),
                crate::output::record::path_for(path),
                beside,
            ))
        })
        .collect();
    let set: Vec<(&Path, &[u8])> = p
        .outputs
        .iter()
        .map(|(_, path)| path)
        .zip(&files)
        .chain(besides.iter().map(|(_, path, bytes)| (path, bytes)))
        .map(|(path, bytes)| (path.as_path(), bytes.as_slice()))
        .collect();
    write_set(&set)?;
    let quality = drawing
        .smoothed_quality
        .as_ref()
        .unwrap_or(&drawing.quality);
    Ok(Drawn {
        metrics: quality.into(),
        points: drawing.point_count(),
        files: files.iter().map(|b| FileCheck::of(b)).collect(),
        beside: besides
            .iter()
            .map(|(rel, _, bytes)| BesideCheck {
                path: rel.clone(),
                check: FileCheck::of(bytes),
            })
            .collect(),
        input_sha256,
    })
}

/// The manifest: one JSON object per line.
fn manifest_text(outcomes: &[Outcome]) -> String {
    outcomes.iter().map(|o| o.line.clone() + "\n").collect()
}

/// The records (and lines) of the images of earlier runs, keyed by their
/// exact input bytes, from the manifests already in `outdir`: `own` (this
/// run's) first, then the other runs' and shards' in name order. Within one
/// manifest the last line of an input wins (a stopped `resume` appended
/// it); across manifests the first manifest that has it. Lines that do not
/// parse are ignored: a manifest is a record of work done, and losing a
/// line only costs a redrawing.
fn previous_records(outdir: &Path, own: &str) -> HashMap<Vec<u8>, (Record, String)> {
    let mut names: Vec<String> = std::fs::read_dir(outdir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n != own && is_manifest_name(n))
        .collect();
    names.sort();
    names.insert(0, own.to_string());
    let mut records: HashMap<Vec<u8>, (Record, String)> = HashMap::new();
    for name in names {
        let Ok(bytes) = crate::limits::read_file(
            &outdir.join(&name),
            crate::limits::MAX_MANIFEST_BYTES,
            &name,
        ) else {
            continue;
        };
        let text = String::from_utf8_lossy(&bytes);
        let mut own_lines: HashMap<Vec<u8>, (Record, String)> = HashMap::new();
        for line in text.lines() {
            if let Ok(r) = serde_json::from_str::<Record>(line) {
                own_lines.insert(r.key(), (r, line.to_string()));
            }
        }
        for (key, entry) in own_lines {
            records.entry(key).or_insert(entry);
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
