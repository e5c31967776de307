//! The drawing process as an animation (the paper's supplementary video):
//! frames of the growing scribble, as APNG (lossless, so the last frame is
//! exactly the final PNG) or GIF (palette-quantised, widely supported).

use crate::Error;
use image::RgbaImage;
use image::codecs::gif::{GifEncoder, Repeat};

/// Most frames an animation may have, to bound time and file size.
pub const MAX_FRAMES: usize = 500;

/// Animation container, by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimationFormat {
    /// Animated PNG (`.apng`, `.png`).
    Apng,
    /// GIF (`.gif`).
    Gif,
}

impl AnimationFormat {
    /// `.gif` → GIF; `.apng` or `.png` → APNG.
    pub fn from_path(path: &std::path::Path) -> Result<Self, Error> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("gif") => Ok(Self::Gif),
            Some("apng" | "png") => Ok(Self::Apng),
            _ => Err(Error::usage(format!(
                "--animate '{}': use a .gif, .apng or .png file",
                path.display()
            ))),
        }
    }
}

/// The generation after which each of `frames` frames is taken, evenly
/// spaced, the last one at the end of the run.
pub fn frame_generations(generations: usize, frames: usize) -> Vec<usize> {
    let frames = frames.clamp(1, generations.max(1));
    (1..=frames)
        .map(|k| (k * generations).div_ceil(frames).max(1) - 1)
        .collect()
}

/// Most pixels of all frames together (frames × width × height): 2^28,
/// e.g. 40 frames at 2560², 500 at 724², 100 at 1638², and about 10 s of
/// rendering and quantising. Frames are encoded as they are rendered, so
/// only one is held at a time.
pub const MAX_PIXELS: u64 = 1 << 28;

/// Refuses, before any work, an animation of `frames` frames of at most
/// `long_side` px a side whose pixels exceed [`MAX_PIXELS`].
pub fn check_size(frames: usize, long_side: u32) -> Result<(), Error> {
    let px = frames as u64 * u64::from(long_side) * u64::from(long_side);
    if px > MAX_PIXELS {
        return Err(Error::usage(format!(
            "--animate with {frames} frames of up to {long_side} × {long_side} px is {} megapixels, more than the {} scribgen renders: lower --frames or --png-size",
            px / 1_000_000,
            MAX_PIXELS / 1_000_000
        )));
    }
    Ok(())
}

/// Encodes opaque RGBA frames shown `delay_ms` each (the last one held 2 s).
pub fn encode(
    frames: &[RgbaImage],
    format: AnimationFormat,
    delay_ms: u16,
) -> Result<Vec<u8>, Error> {
    encode_streaming(frames.len(), format, delay_ms, &mut |i| {
        Ok(frames[i].clone())
    })
}

/// Encodes `count` frames made one at a time by `frame(i)` (all of one
/// size), so that only one is held at a time.
pub fn encode_streaming(
    count: usize,
    format: AnimationFormat,
    delay_ms: u16,
    frame: &mut dyn FnMut(usize) -> Result<RgbaImage, Error>,
) -> Result<Vec<u8>, Error> {
    if count == 0 {
        return Err(Error::usage("an animation needs at least one frame"));
    }
    let first = frame(0)?;
    let (w, h) = first.dimensions();
    let mut pending = Some(first);
    let mut next = |i: usize| -> Result<RgbaImage, Error> {
        let image = match pending.take() {
            Some(image) => image,
            None => frame(i)?,
        };
        if image.dimensions() != (w, h) {
            return Err(Error::runtime("animation frames differ in size"));
        }
        Ok(image)
    };
    let frames_len = count;
    let mut bytes = Vec::new();
    let fail =
        |e: &dyn std::fmt::Display| Error::runtime(format!("cannot encode the animation: {e}"));
    match format {
        AnimationFormat::Apng => {
            let mut encoder = png::Encoder::new(&mut bytes, w, h);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            encoder
                .set_animated(frames_len as u32, 0)
                .map_err(|e| fail(&e))?;
            let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
            for i in 0..frames_len {
                let frame = next(i)?;
                let delay = if i + 1 == frames_len { 2000 } else { delay_ms };
                writer.set_frame_delay(delay, 1000).map_err(|e| fail(&e))?;
                writer
                    .write_image_data(frame.as_raw())
                    .map_err(|e| fail(&e))?;
            }
            writer.finish().map_err(|e| fail(&e))?;
        }
        AnimationFormat::Gif => {
            let mut encoder = GifEncoder::new_with_speed(&mut bytes, 10);
            encoder.set_repeat(Repeat::Infinite).map_err(|e| fail(&e))?;
            for i in 0..frames_len {
                let frame = next(i)?;
                let delay = if i + 1 == frames_len {
                    2000
                } else {
                    delay_ms as u32
                };
                let frame = image::Frame::from_parts(
                    frame,
                    0,
                    0,
                    image::Delay::from_numer_denom_ms(delay, 1),
                );
                encoder.encode_frame(frame).map_err(|e| fail(&e))?;
            }
        }
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_evenly_spaced_and_end_at_the_last_generation() {
        assert_eq!(frame_generations(2000, 4), vec![499, 999, 1499, 1999]);
        assert_eq!(frame_generations(3, 10), vec![0, 1, 2]);
        assert_eq!(frame_generations(10, 1), vec![9]);
    }

    #[test]
    fn apng_keeps_every_frame_losslessly() {
        let frames: Vec<RgbaImage> = (0..3)
            .map(|k| {
                RgbaImage::from_fn(8, 6, |x, y| {
                    image::Rgba([(x * 30) as u8, (y * 40) as u8, k * 80, 255])
                })
            })
            .collect();
        let bytes = encode(&frames, AnimationFormat::Apng, 100).unwrap();
        let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(&bytes)).unwrap();
        use image::AnimationDecoder;
        let decoded: Vec<image::Frame> = decoder
            .apng()
            .unwrap()
            .into_frames()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(decoded.len(), 3);
        assert_eq!(decoded[2].buffer(), &frames[2]);
        let gif = encode(&frames, AnimationFormat::Gif, 100).unwrap();
        let decoded = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(&gif))
            .unwrap()
            .into_frames()
            .count();
        assert_eq!(decoded, 3);
    }
}
