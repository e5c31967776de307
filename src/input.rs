//! Reading input images safely: decoding limits that take a 100-megapixel
//! photo but refuse a decompression bomb before it allocates, EXIF
//! orientation applied, and one clear message for every failure.

use crate::Error;
use image::{DynamicImage, ImageDecoder, ImageReader, Limits};
use std::io::{BufRead, Cursor, Seek};
use std::path::Path;

/// Largest accepted width or height, pixels.
pub const MAX_SIDE: u32 = 40_000;
/// Largest decoded size, bytes (a 100-megapixel 16-bit RGBA photo is 800 MB).
pub const MAX_ALLOC: u64 = 2 << 30;

/// Reads and decodes the image at `path`.
pub fn open(path: &Path) -> Result<DynamicImage, Error> {
    let name = path.display().to_string();
    if path.is_dir() {
        return Err(Error::runtime(format!(
            "cannot read '{name}': it is a folder, not an image"
        )));
    }
    let file = std::fs::File::open(path)
        .map_err(|e| Error::runtime(format!("cannot read '{name}': {e}")))?;
    decode_from(std::io::BufReader::new(file), &name)
}

/// Decodes an image held in memory (e.g. read from stdin); `name` is used in
/// messages.
pub fn decode(bytes: &[u8], name: &str) -> Result<DynamicImage, Error> {
    decode_from(Cursor::new(bytes), name)
}

fn decode_from<R: BufRead + Seek>(reader: R, name: &str) -> Result<DynamicImage, Error> {
    let mut reader = ImageReader::new(reader)
        .with_guessed_format()
        .map_err(|e| Error::runtime(format!("cannot read '{name}': {e}")))?;
    if reader.format().is_none() {
        return Err(Error::runtime(format!(
            "cannot decode '{name}': not a PNG, JPEG or GIF image"
        )));
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(MAX_ALLOC);
    // image 0.25 checks `max_alloc` only in `ImageReader::decode`; with a
    // decoder of our own (for EXIF orientation) the budget is reserved here.
    let mut budget = limits.clone();
    reader.limits(limits);
    let failed = |e: image::ImageError| match e {
        image::ImageError::Limits(_) => Error::runtime(format!(
            "'{name}' is too large to decode: scribgen takes up to {MAX_SIDE} px a side and {} MiB decoded; downscale it first",
            MAX_ALLOC >> 20
        )),
        e => Error::runtime(format!(
            "cannot decode '{name}': {} (is the file complete and a PNG, JPEG or GIF?)",
            one_line(&e.to_string())
        )),
    };
    let mut decoder = reader.into_decoder().map_err(failed)?;
    budget.reserve(decoder.total_bytes()).map_err(failed)?;
    let orientation = decoder.orientation().map_err(failed)?;
    let mut image = DynamicImage::from_decoder(decoder).map_err(failed)?;
    image.apply_orientation(orientation);
    if image.width() == 0 || image.height() == 0 {
        return Err(Error::runtime(format!("'{name}' has no pixels")));
    }
    Ok(image)
}

/// A decoder's message on one line (some end in a newline).
pub(crate) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(img: DynamicImage) -> Vec<u8> {
        let mut bytes = Vec::new();
        img.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)
            .unwrap();
        bytes
    }

    #[test]
    fn decodes_gray_alpha_and_sixteen_bit_images() {
        let gray = DynamicImage::ImageLumaA8(image::GrayAlphaImage::from_pixel(
            3,
            2,
            image::LumaA([9, 200]),
        ));
        assert_eq!(decode(&png(gray), "g").unwrap().width(), 3);
        let deep = DynamicImage::ImageRgba16(image::ImageBuffer::from_pixel(
            2,
            5,
            image::Rgba([1u16, 2, 3, 65535]),
        ));
        assert_eq!(decode(&png(deep), "d").unwrap().height(), 5);
    }

    #[test]
    fn refuses_a_decompression_bomb_quickly() {
        // A valid PNG header declaring 100 000 × 100 000 pixels.
        let mut bytes = png(DynamicImage::ImageLuma8(image::GrayImage::new(1, 1)));
        bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes());
        bytes[20..24].copy_from_slice(&100_000u32.to_be_bytes());
        let crc = crc32(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        let err = decode(&bytes, "bomb.png").unwrap_err();
        assert!(err.message.contains("too large"), "{}", err.message);
    }

    /// The PNG chunk checksum (CRC-32/ISO-HDLC), to forge a valid header.
    fn crc32(data: &[u8]) -> u32 {
        let mut crc = 0xFFFF_FFFFu32;
        for &b in data {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    #[test]
    fn garbage_is_a_clear_error() {
        let err = decode(b"hello, not an image", "x.png").unwrap_err();
        assert!(
            err.message.contains("not a PNG, JPEG or GIF"),
            "{}",
            err.message
        );
    }
}
