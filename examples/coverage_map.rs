//! What the coverage measures count as not drawn, as a picture: a drawing's
//! ink in grey, the subject's pixels it reaches in green and the ones it
//! misses in red, on the working raster scaled three times.
//!
//! ```sh
//! cargo run --release --example coverage_map -- PHOTO OUT.png [subject|edges] [paper|PRESET.toml]
//! ```
//!
//! `subject` (the default) maps coverage's subject, the top 15 % of |LoG|;
//! `edges` maps edge coverage's, the top 15 % of the gradient at twice the
//! LoG's σ. The drawing is made at the defaults, in the paper style, or
//! from a preset. QUALITY.md shows the maps that made edge coverage
//! necessary: what the default misses on the flower and the kingfisher is
//! the veins inside the cup and the feathers of the breast, not an outline.

use image::{Rgb, RgbImage};
use scribgen::Config;
use scribgen::evaluate::metrics;
use std::path::Path;

/// Each working pixel becomes a square this many pixels across.
const SCALE: u32 = 3;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: coverage_map PHOTO OUT.png [subject|edges] [paper|PRESET.toml]";
    let (photo, out) = match (args.first(), args.get(1)) {
        (Some(photo), Some(out)) => (photo, out),
        _ => panic!("{usage}"),
    };
    let config = match args.get(3).map(String::as_str) {
        None => Config::contour(),
        Some("paper") => Config::paper(),
        Some(preset) => Config::from_file(Path::new(preset), None).expect("a readable preset"),
    };
    let image = image::open(photo).expect("a readable photo");
    let drawing = scribgen::draw(&image, &config, &mut |_| {}).expect("a drawable photo");
    let target = &drawing.target;
    let subject = match args.get(2).map(String::as_str) {
        None | Some("subject") => metrics::subject_pixels(target),
        Some("edges") => metrics::edge_pixels(target),
        Some(other) => panic!("{other}: not subject or edges; {usage}"),
    };
    let (w, h) = (target.width(), target.height());
    let missed = metrics::missed(&subject, &drawing.darkness, w, h);
    let map = RgbImage::from_fn(w as u32 * SCALE, h as u32 * SCALE, |x, y| {
        let i = (y / SCALE) as usize * w + (x / SCALE) as usize;
        let paper = ((1.0 - drawing.darkness[i].clamp(0.0, 1.0)) * 255.0) as u8;
        if missed[i] {
            Rgb([255, 0, 0])
        } else if subject[i] {
            Rgb([paper / 2 + 60, 200, paper / 2 + 60])
        } else {
            Rgb([paper; 3])
        }
    });
    map.save(out).expect("a writable OUT.png");
    let total = subject.iter().filter(|&&s| s).count();
    let not_drawn = missed.iter().filter(|&&m| m).count();
    println!(
        "{} of {} pixels missed: coverage {:.3}",
        not_drawn,
        total,
        1.0 - not_drawn as f64 / total.max(1) as f64
    );
}
