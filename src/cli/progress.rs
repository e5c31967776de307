//! Progress on stderr for long runs.

use crate::optimize;
use std::time::Instant;

/// A progress bar on stderr with ETA and the current PSNR, drawn at most
/// every 100 ms and only when stderr is a terminal.
pub struct Progress {
    total: usize,
    enabled: bool,
    /// The first generation seen and when: the rate is measured from there,
    /// not from the setup before it.
    first: Option<(usize, Instant)>,
    last_draw: Option<Instant>,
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
    pub fn new(total: usize, enabled: bool) -> Self {
        Self {
            total,
            enabled,
            first: None,
            last_draw: None,
        }
    }

    pub fn update(&mut self, s: &optimize::GenerationStats) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        let (first, since) = *self.first.get_or_insert((s.generation, now));
        if self
            .last_draw
            .is_some_and(|t| now - t < std::time::Duration::from_millis(100))
        {
            return;
        }
        self.last_draw = Some(now);
        let done = s.generation + 1;
        let fraction = done as f64 / self.total.max(1) as f64;
        let eta = eta_s(
            s.generation.saturating_sub(first),
            self.total.saturating_sub(done),
            self.total,
            (now - since).as_secs_f64(),
        )
        .map(|t| format!(" · ETA {t:.1} s"))
        .unwrap_or_default();
        let filled = ((fraction * 30.0) as usize).min(30);
        log_text!(
            "\r[{}{}] {done}/{} · PSNR {:.2} dB{eta}      ",
            "=".repeat(filled),
            " ".repeat(30 - filled),
            self.total,
            s.psnr
        );
    }

    pub fn finish(&self) {
        if self.enabled && self.last_draw.is_some() {
            log_text!("\r{}\r", " ".repeat(72));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No estimate from the first generation (its time is mostly setup);
    /// a rate-based one after 2 % of the run and 0.3 s.
    #[test]
    fn the_eta_waits_until_it_means_something() {
        // The issue's case: 0.74 s of setup before generation 1 of 2000
        // used to read as 1480 s.
        assert_eq!(eta_s(0, 1999, 2000, 0.0), None);
        assert_eq!(eta_s(1, 1998, 2000, 0.001), None);
        assert_eq!(eta_s(39, 1960, 2000, 1.0), None, "under 2 %");
        assert_eq!(eta_s(400, 1599, 2000, 0.1), None, "under 0.3 s");
        let t = eta_s(400, 1600, 2000, 0.4).unwrap();
        assert!((t - 1.6).abs() < 1e-9, "{t}");
    }
}
