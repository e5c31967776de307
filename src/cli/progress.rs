//! Progress on stderr for long runs.

use crate::optimize;
use std::time::Instant;

/// A progress bar on stderr with ETA and the current PSNR, drawn at most
/// every 100 ms and only when stderr is a terminal.
pub struct Progress {
    total: usize,
    enabled: bool,
    started: Instant,
    last_draw: Option<Instant>,
}

impl Progress {
    pub fn new(total: usize, enabled: bool) -> Self {
        Self {
            total,
            enabled,
            started: Instant::now(),
            last_draw: None,
        }
    }

    pub fn update(&mut self, s: &optimize::GenerationStats) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        if self
            .last_draw
            .is_some_and(|t| now - t < std::time::Duration::from_millis(100))
        {
            return;
        }
        self.last_draw = Some(now);
        let done = s.generation + 1;
        let fraction = done as f64 / self.total.max(1) as f64;
        let elapsed = self.started.elapsed().as_secs_f64();
        let eta = if fraction > 0.0 {
            elapsed * (1.0 - fraction) / fraction
        } else {
            0.0
        };
        let filled = (fraction * 30.0) as usize;
        eprint!(
            "\r[{}{}] {done}/{} · PSNR {:.2} dB · ETA {eta:.1} s ",
            "=".repeat(filled),
            " ".repeat(30 - filled),
            self.total,
            s.psnr
        );
    }

    pub fn finish(&self) {
        if self.enabled && self.last_draw.is_some() {
            eprint!("\r{}\r", " ".repeat(72));
        }
    }
}
