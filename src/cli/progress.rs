//! Progress on stderr for long runs, drawn by indicatif.

use crate::optimize;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::Instant;

/// A progress bar on stderr with the ETA and the current PSNR, drawn only
/// when asked to (stderr is a terminal and not `--quiet`). indicatif draws
/// and rate-limits it; the ETA is scribgen's, which waits until it means
/// something (indicatif's own reads the setup before the first generation
/// as the rate).
pub struct Progress {
    bar: ProgressBar,
    /// The first generation seen and when: the rate is measured from there,
    /// not from the setup before it.
    first: Option<(usize, Instant)>,
}

/// Generations and seconds of progress before an estimate means anything.
const ETA_MIN_FRACTION: f64 = 0.02;
const ETA_MIN_SECONDS: f64 = 0.3;

/// The seconds left, from `done` of `total` generations after `elapsed`
/// seconds of running, of which `since_first` generations were measured:
/// `None` until at least 2 % of the run and 0.3 s are behind.
fn eta_s(since_first: usize, remaining: usize, total: usize, elapsed: f64) -> Option<f64> {
    let enough = since_first as f64 >= ETA_MIN_FRACTION * total as f64
        && since_first > 0
        && elapsed >= ETA_MIN_SECONDS;
    enough.then(|| elapsed / since_first as f64 * remaining as f64)
}

impl Progress {
    /// A bar of `total` generations, drawn only when `enabled`.
    pub fn new(total: usize, enabled: bool) -> Self {
        let target = if enabled {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let bar = ProgressBar::with_draw_target(Some(total as u64), target).with_style(
            ProgressStyle::with_template("[{bar:30}] {pos}/{len} · {msg}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        Self { bar, first: None }
    }

    /// Shows generation `s`.
    pub fn update(&mut self, s: &optimize::GenerationStats) {
        if self.bar.is_hidden() {
            return;
        }
        let now = Instant::now();
        let (first, since) = *self.first.get_or_insert((s.generation, now));
        let total = self.bar.length().unwrap_or(0) as usize;
        let done = s.generation + 1;
        let eta = eta_s(
            s.generation.saturating_sub(first),
            total.saturating_sub(done),
            total,
            (now - since).as_secs_f64(),
        )
        .map(|t| format!(" · ETA {t:.1} s"))
        .unwrap_or_default();
        self.bar.set_message(format!("PSNR {:.2} dB{eta}", s.psnr));
        self.bar.set_position(done as u64);
    }

    /// Clears the bar, leaving the line for the summary.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No estimate from the first generation (its time is mostly setup);
    /// a rate-based one after 2 % of the run and 0.3 s.
    #[test]
    fn the_eta_waits_until_it_means_something() {
        // The case: 0.74 s of setup before generation 1 of 2000
        // used to read as 1480 s.
        assert_eq!(eta_s(0, 1999, 2000, 0.0), None);
        assert_eq!(eta_s(1, 1998, 2000, 0.001), None);
        assert_eq!(eta_s(39, 1960, 2000, 1.0), None, "under 2 %");
        assert_eq!(eta_s(400, 1599, 2000, 0.1), None, "under 0.3 s");
        let t = eta_s(400, 1600, 2000, 0.4).unwrap();
        assert!((t - 1.6).abs() < 1e-9, "{t}");
    }
}
