//! One memory budget for the whole process, enforced before allocating.
//!
//! Every command estimates, before it decodes or allocates anything large,
//! what its big buffers will take ([`Estimate`]): the decoded image and any
//! copy its EXIF rotation makes, the working rasters (target, canvases and
//! their per-thread replicas, metrics), rendered PNG outputs, previews and
//! animation frames, and `eval`'s supersampled rendering. The estimate is
//! then [`reserve`]d from the process budget ([`budget`], 3 GiB unless
//! `SCRIBGEN_MEMORY_MIB` says otherwise): a run that cannot fit is refused
//! with a message naming what takes the memory, before any of it is taken.
//! `batch` reserves each image's estimate while it draws it, so `--jobs N`
//! shares the one budget: an image waits until the others leave room, and
//! an image too large for the whole budget fails alone, whatever `--jobs`
//! (results never depend on it).

use crate::Error;
use std::sync::{Condvar, Mutex, OnceLock};

/// The process budget when `SCRIBGEN_MEMORY_MIB` is not set.
pub const DEFAULT_BUDGET: u64 = 3 << 30;
/// Smallest and largest `SCRIBGEN_MEMORY_MIB`.
pub const MIN_BUDGET_MIB: u64 = 64;
/// Largest `SCRIBGEN_MEMORY_MIB` (1 TiB).
pub const MAX_BUDGET_MIB: u64 = 1 << 20;
/// Bytes per working-raster pixel of a drawing: target, canvas and the
/// optimiser's state, metrics. Measured: a 4096 × 4096 working raster
/// peaks at 1.89 GB (115 bytes a pixel) on 2 threads, before the target
/// kept its gradient (4 bytes a pixel more).
pub const BYTES_PER_WORKING_PX: u64 = 128;
/// Extra bytes per working pixel for each scoring replica beyond the
/// second thread (a canvas copy).
pub const BYTES_PER_REPLICA_PX: u64 = 16;
/// Bytes per working pixel of a supersampled rendering back onto the
/// working raster (`raster::svg_darkness`: 4 × 4 RGBA samples).
pub const BYTES_PER_RENDERED_PX: u64 = 64;
/// What the program itself takes, beyond its big buffers.
pub const BASE: u64 = 48 << 20;

/// The process's memory budget, bytes: `SCRIBGEN_MEMORY_MIB` MiB when set
/// to a value from [`MIN_BUDGET_MIB`] to [`MAX_BUDGET_MIB`], else
/// [`DEFAULT_BUDGET`] (a bad value is refused by [`check_env`]).
pub fn budget() -> u64 {
    static BUDGET: OnceLock<u64> = OnceLock::new();
    *BUDGET.get_or_init(|| match env_budget() {
        Some(Ok(bytes)) => bytes,
        _ => DEFAULT_BUDGET,
    })
}

fn env_budget() -> Option<Result<u64, Error>> {
    let text = std::env::var_os("SCRIBGEN_MEMORY_MIB")?;
    let text = text.to_string_lossy();
    Some(match text.trim().parse::<u64>() {
        Ok(mib) if (MIN_BUDGET_MIB..=MAX_BUDGET_MIB).contains(&mib) => Ok(mib << 20),
        _ => Err(Error::usage(format!(
            "SCRIBGEN_MEMORY_MIB={text} is out of range: use a whole number of MiB from {MIN_BUDGET_MIB} to {MAX_BUDGET_MIB}, or unset it"
        ))),
    })
}

/// Refuses a bad `SCRIBGEN_MEMORY_MIB` (a usage error, like a bad flag).
#[cfg(feature = "cli")]
pub fn check_env() -> Result<(), Error> {
    match env_budget() {
        Some(Err(e)) => Err(e),
        _ => Ok(()),
    }
}

/// MiB, rounded up, for messages.
pub fn mib(bytes: u64) -> u64 {
    bytes.div_ceil(1 << 20)
}

/// What a run will allocate: named parts, so a refusal can say what to
/// lower.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Estimate {
    parts: Vec<(String, u64)>,
}

impl Estimate {
    /// An empty estimate; [`Estimate::total`] still counts [`BASE`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `bytes` for `what` (e.g. "the decoded image").
    pub fn add(&mut self, what: impl Into<String>, bytes: u64) -> &mut Self {
        if bytes > 0 {
            self.parts.push((what.into(), bytes));
        }
        self
    }

    /// Bytes of all parts plus [`BASE`], saturating at `u64::MAX`.
    pub fn total(&self) -> u64 {
        self.parts
            .iter()
            .fold(BASE, |sum, p| sum.saturating_add(p.1))
    }

    /// The largest parts, largest first: "the decoded image: 812 MiB; …".
    pub fn describe(&self) -> String {
        let mut parts = self.parts.clone();
        parts.sort_by_key(|p| std::cmp::Reverse(p.1));
        parts
            .iter()
            .take(3)
            .map(|(what, bytes)| format!("{what}: {} MiB", mib(*bytes)))
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// Bytes in use by reservations, and a wake-up when some are released.
static USED: Mutex<u64> = Mutex::new(0);
static RELEASED: Condvar = Condvar::new();

/// Memory held against the budget until dropped.
#[derive(Debug)]
pub struct Reservation {
    bytes: u64,
}

impl Reservation {
    /// Bytes held against the budget.
    #[cfg(test)]
    fn bytes(&self) -> u64 {
        self.bytes
    }
}

impl Drop for Reservation {
    fn drop(&mut self) {
        let mut used = USED.lock().unwrap_or_else(|e| e.into_inner());
        *used = used.saturating_sub(self.bytes);
        RELEASED.notify_all();
    }
}

/// Reserves `estimate` from the process budget for `what` (e.g. "drawing
/// 'cat.jpg'"). An estimate larger than the whole budget is refused at once
/// (a runtime error naming the largest parts); otherwise, when other work
/// holds too much right now, this waits until it fits (with `wait`), or is
/// refused (without).
pub fn reserve(estimate: &Estimate, what: &str, wait: bool) -> Result<Reservation, Error> {
    let bytes = estimate.total();
    let limit = budget();
    let refuse = |free: u64| {
        Error::runtime(format!(
            "{what} needs about {} MiB of memory ({}), more than the {} MiB{} of scribgen's memory budget: lower --resolution, --png-size or --frames, or downscale the image",
            mib(bytes),
            estimate.describe(),
            mib(free),
            if free == limit { "" } else { " left" }
        ))
    };
    if bytes > limit {
        return Err(refuse(limit));
    }
    let mut used = USED.lock().unwrap_or_else(|e| e.into_inner());
    while *used + bytes > limit {
        if !wait {
            return Err(refuse(limit - *used));
        }
        used = RELEASED.wait(used).unwrap_or_else(|e| e.into_inner());
    }
    *used += bytes;
    Ok(Reservation { bytes })
}

/// Working-raster pixels of an image of `width × height` at `resolution`.
pub fn working_px(width: u32, height: u32, resolution: u32) -> u64 {
    let (w, h) = crate::target::working_size(width.max(1), height.max(1), resolution);
    u64::from(w) * u64::from(h)
}

/// The drawing's working memory on `threads` scoring threads.
pub fn drawing_bytes(working_px: u64, threads: usize) -> u64 {
    let replicas = threads.saturating_sub(2) as u64;
    working_px * (BYTES_PER_WORKING_PX + replicas * BYTES_PER_REPLICA_PX)
}

/// A PNG of `long_side` px a side at most: the RGBA raster and its
/// encoding.
#[cfg(feature = "cli")]
pub fn png_bytes(long_side: u32) -> u64 {
    pngs_bytes(1, long_side)
}

/// `count` PNGs rendered one after the other: one RGBA raster at a time
/// (4 B a pixel), and every encoding kept until the files are written (at
/// most 1 B a pixel each for a drawing on white).
#[cfg(feature = "cli")]
pub fn pngs_bytes(count: usize, long_side: u32) -> u64 {
    if count == 0 {
        return 0;
    }
    let px = u64::from(long_side) * u64::from(long_side);
    4 * px + count as u64 * px
}

/// The memory a drawing of the image behind `probe` takes with `config`:
/// the decoded image, the image shrunk for the target, the working raster
/// on the scoring threads, and measuring the smoothed drawing.
pub fn image_estimate(
    probe: &crate::read::image::Probe<'_>,
    config: &crate::config::Config,
) -> Estimate {
    let (w, h) = probe.dimensions();
    let mut estimate = Estimate::new();
    estimate.add("the decoded image", probe.decoded_bytes());
    // A layout that cannot be made is refused later, by the drawing.
    let resolution = config
        .working_resolution((w, h))
        .unwrap_or(config.target.resolution);
    let r = u64::from(resolution);
    let pixels = u64::from(w) * u64::from(h);
    let per_pixel = probe.decoded_bytes() / pixels.max(1);
    if u64::from(w.max(h)) > 2 * r {
        // image's resize goes through a float intermediate of the old
        // long side × the new short side (measured: a 40 000² gray PNG
        // peaks 330 MB above its decoded size).
        estimate.add(
            "the image shrunk for the target",
            u64::from(w.max(h)) * 2 * r * 16 + 4 * r * r * (per_pixel + 4),
        );
    }
    let working = working_px(w, h, resolution);
    estimate.add(
        "the working raster (--resolution)",
        drawing_bytes(working, crate::optimize::scoring_threads()),
    );
    if config.smooth != crate::vector::smooth::Smooth::None {
        // A canvas twice as fine to lay the curves on (40 B a working
        // pixel) and the second measure's rasters: measured 41 and 72 B a
        // working pixel above `--smooth none` on 2048² and 1024² rasters.
        estimate.add(
            "measuring the smoothed drawing",
            working * BYTES_PER_RENDERED_PX,
        );
    }
    estimate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reservations_add_up_and_are_released() {
        // Bytes too many for any budget are refused at once, naming parts.
        let mut huge = Estimate::new();
        huge.add("the decoded image", u64::MAX / 2);
        let e = reserve(&huge, "drawing 'x.png'", true).unwrap_err();
        assert!(e.message.contains("the decoded image"), "{e}");
        assert!(e.message.contains("drawing 'x.png' needs"), "{e}");
        let mut half = Estimate::new();
        half.add("half", budget() / 2);
        let a = reserve(&half, "a", false).unwrap();
        let b = reserve(&half, "b", false);
        // The base cost makes two halves too many.
        assert!(b.is_err());
        drop(a);
        let c = reserve(&half, "c", false).unwrap();
        assert_eq!(c.bytes(), half.total());
    }
}
