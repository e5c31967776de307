//! Reading input images safely: decoding limits that take a 100-megapixel
//! photo but refuse a decompression bomb before it allocates, EXIF
//! orientation applied, and one clear message for every failure.

use crate::Error;
use image::metadata::Orientation;
use image::{DynamicImage, ImageDecoder, ImageReader, Limits};
use std::io::{BufRead, Cursor, Read, Seek, SeekFrom};
use std::path::Path;

/// Largest accepted width or height, pixels.
pub const MAX_SIDE: u32 = 40_000;
/// Most pixels an image may have (Pillow's decompression-bomb bound, twice
/// its 89.5-megapixel warning): a 200-byte header can claim gigapixels,
/// and decoding them costs seconds and gigabytes whatever the file's size.
/// No drawing needs more: the working raster is at most
/// [`crate::MAX_RESOLUTION`] px a side.
pub const MAX_PIXELS: u64 = 179_000_000;
/// Largest decoded size, bytes, a copy made by the EXIF rotation included
/// (a 100-megapixel 16-bit RGBA photo is 800 MB). The process's memory
/// budget bounds it further with everything else a run holds.
pub const MAX_ALLOC: u64 = 2 << 30;

/// The formats read, for messages.
pub const FORMATS: &str = "PNG, JPEG, GIF, TIFF, WebP or BMP";

/// Reads and decodes the image at `path`.
pub fn open(path: &Path) -> Result<DynamicImage, Error> {
    probe_file(path)?.decode()
}

/// Decodes an image held in memory (e.g. read from stdin); `name` is used in
/// messages.
pub fn decode(bytes: &[u8], name: &str) -> Result<DynamicImage, Error> {
    probe_bytes(bytes, name)?.decode()
}

/// An image whose header has been read but whose pixels have not: its size
/// and what decoding it will take are known before anything large is
/// allocated, so the caller can reserve that memory first (against the
/// process's memory budget).
pub struct Probe<'a> {
    decoder: Box<dyn ImageDecoder + 'a>,
    orientation: Orientation,
    name: String,
}

/// Opens the image at `path` and reads its header.
pub fn probe_file(path: &Path) -> Result<Probe<'static>, Error> {
    let name = path.display().to_string();
    if path.is_dir() {
        return Err(Error::runtime(format!(
            "cannot read '{name}': it is a folder, not an image"
        )));
    }
    let file = std::fs::File::open(path)
        .map_err(|e| Error::io(format!("cannot read '{name}': {e}"), path, e))?;
    probe_from(std::io::BufReader::new(file), &name)
}

/// Reads the header of an image held in memory.
pub fn probe_bytes<'a>(bytes: &'a [u8], name: &str) -> Result<Probe<'a>, Error> {
    probe_from(Cursor::new(bytes), name)
}

fn limits() -> Limits {
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(MAX_ALLOC);
    limits
}

fn failed(name: &str) -> impl Fn(image::ImageError) -> Error + '_ {
    move |e| match e {
        image::ImageError::Limits(_) => too_large(name),
        e => Error::decode(format!(
            "cannot decode '{name}': {} (is the file complete and a {FORMATS} image?)",
            one_line(&e.to_string())
        )),
    }
}

fn too_large(name: &str) -> Error {
    Error::decode(format!(
        "'{name}' is too large to decode: scribgen takes up to {MAX_SIDE} px a side and {} MiB decoded (with any copy its EXIF rotation makes); downscale it first",
        MAX_ALLOC >> 20
    ))
}

fn probe_from<'a, R: BufRead + Seek + 'a>(reader: R, name: &str) -> Result<Probe<'a>, Error> {
    let mut reader = ImageReader::new(reader)
        .with_guessed_format()
        .map_err(|e| Error::runtime(format!("cannot read '{name}': {e}")))?;
    if reader.format().is_none() {
        return Err(Error::decode(format!(
            "cannot decode '{name}': not a {FORMATS} image"
        )));
    }
    // Two ways a small file fools its decoder, caught before it decodes:
    // the PNG decoder inflates a colour profile (iCCP) up to the whole
    // decode limit and drops the error, so a small file can cost
    // gigabytes; the JPEG decoder draws a cut-off file with grey where its
    // end was (a PNG's checksums refuse one).
    type Check<R> = fn(&mut R) -> std::io::Result<bool>;
    let check: Option<(Check<R>, String)> = match reader.format() {
        Some(image::ImageFormat::Png) => Some((
            png_profile_within_bound,
            format!(
                "cannot decode '{name}': its colour profile (iCCP chunk) inflates past {} MiB, a decompression bomb: remove the profile (it is not needed to draw)",
                MAX_PROFILE >> 20
            ),
        )),
        Some(image::ImageFormat::Jpeg) => Some((
            jpeg_is_complete,
            format!(
                "cannot decode '{name}': the JPEG stops before its end (is the file complete?)"
            ),
        )),
        _ => None,
    };
    if let (Some((sound, why)), Some(format)) = (check, reader.format()) {
        let mut inner = reader.into_inner();
        if !sound(&mut inner).map_err(|e| Error::runtime(format!("cannot read '{name}': {e}")))? {
            return Err(Error::decode(why));
        }
        reader = ImageReader::with_format(inner, format);
    }
    reader.limits(limits());
    let broken = format!(
        "cannot decode '{name}': the image decoder failed on its header (is the file complete?)"
    );
    let (decoder, orientation) = crate::limits::no_panic(&broken, || {
        let mut decoder: Box<dyn ImageDecoder + 'a> =
            Box::new(reader.into_decoder().map_err(failed(name))?);
        let orientation = decoder.orientation().map_err(failed(name))?;
        Ok((decoder, orientation))
    })?;
    let probe = Probe {
        decoder,
        orientation,
        name: name.to_string(),
    };
    let (width, height) = probe.decoder.dimensions();
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_PIXELS {
        return Err(Error::decode(format!(
            "'{name}' is too large to decode: {width} × {height} px ({} megapixels), more than the {} scribgen takes; downscale it first (a drawing uses at most {} px a side)",
            pixels / 1_000_000,
            MAX_PIXELS / 1_000_000,
            crate::MAX_RESOLUTION
        )));
    }
    // image 0.25 checks `max_alloc` only in `ImageReader::decode`; with a
    // decoder of our own (for EXIF orientation) the budget is checked here,
    // the rotation's copy included.
    if probe.decoded_bytes() > MAX_ALLOC {
        return Err(too_large(name));
    }
    Ok(probe)
}

/// The largest colour profile a PNG may carry once inflated, bytes (real
/// ICC profiles are a few hundred kB at most).
const MAX_PROFILE: usize = 16 << 20;

/// Whether the colour profile (iCCP chunk) of the PNG `reader` holds, if
/// it has one, inflates to at most [`MAX_PROFILE`] bytes. Only the chunks
/// before the image data are read (iCCP must come before them); a file too
/// broken to tell is left to the decoder's own errors. The reader is left
/// at its start.
fn png_profile_within_bound<R: Read + Seek>(reader: &mut R) -> std::io::Result<bool> {
    let mut within = true;
    reader.seek(SeekFrom::Start(8))?;
    loop {
        let mut header = [0u8; 8];
        if reader.read_exact(&mut header).is_err() {
            break;
        }
        let length = u32::from_be_bytes([header[0], header[1], header[2], header[3]]);
        match &header[4..] {
            b"IDAT" | b"IEND" => break,
            // A compressed profile larger than the bound is no real one
            // (and is not read into memory to find out).
            b"iCCP" if length as usize > MAX_PROFILE => {
                within = false;
                break;
            }
            b"iCCP" => {
                let mut data = Vec::new();
                reader
                    .by_ref()
                    .take(u64::from(length))
                    .read_to_end(&mut data)?;
                // A keyword of 1 to 79 bytes, its NUL, the method byte.
                let start = data
                    .iter()
                    .position(|&b| b == 0)
                    .map_or(data.len(), |n| n + 2);
                within = !matches!(
                    fdeflate::decompress_to_vec_bounded(
                        data.get(start..).unwrap_or(&[]),
                        MAX_PROFILE
                    ),
                    Err(fdeflate::BoundedDecompressionError::OutputTooLarge { .. })
                );
                break;
            }
            _ => {
                reader.seek(SeekFrom::Current(i64::from(length) + 4))?;
            }
        }
    }
    reader.seek(SeekFrom::Start(0))?;
    Ok(within)
}

/// Whether the JPEG `reader` holds ends its last scan with the end-of-image
/// marker (FF D9): a file cut anywhere after its header has none after its
/// last start-of-scan (FF DA). Scan data escape every FF byte, so a marker
/// is never data; an EXIF thumbnail's own markers come before the main
/// image's scans, and data a camera appends after the end is allowed.
/// Read through once in blocks (no copy of the file); the reader is left
/// at its start.
fn jpeg_is_complete<R: Read + Seek>(reader: &mut R) -> std::io::Result<bool> {
    reader.seek(SeekFrom::Start(0))?;
    let (mut scanned, mut ended, mut after_ff) = (false, false, false);
    let mut block = [0u8; 64 * 1024];
    loop {
        let n = match reader.read(&mut block) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        for &byte in &block[..n] {
            if after_ff {
                match byte {
                    0xDA => (scanned, ended) = (true, false),
                    0xD9 if scanned => ended = true,
                    _ => {}
                }
            }
            after_ff = byte == 0xFF;
        }
    }
    reader.seek(SeekFrom::Start(0))?;
    Ok(scanned && ended)
}

impl Probe<'_> {
    /// Width and height once the EXIF orientation is applied.
    pub fn dimensions(&self) -> (u32, u32) {
        let (w, h) = self.decoder.dimensions();
        if self.copies() { (h, w) } else { (w, h) }
    }

    /// Whether applying the orientation makes a second image (a quarter
    /// turn; flips and half turns are done in place).
    fn copies(&self) -> bool {
        matches!(
            self.orientation,
            Orientation::Rotate90
                | Orientation::Rotate270
                | Orientation::Rotate90FlipH
                | Orientation::Rotate270FlipH
        )
    }

    /// Bytes decoding takes at its peak: the pixels, twice when the
    /// orientation copies them.
    pub fn decoded_bytes(&self) -> u64 {
        let bytes = self.decoder.total_bytes();
        if self.copies() {
            bytes.saturating_mul(2)
        } else {
            bytes
        }
    }

    /// Decodes the pixels and applies the EXIF orientation.
    pub fn decode(self) -> Result<DynamicImage, Error> {
        let Probe {
            decoder,
            orientation,
            name,
        } = self;
        let mut image = crate::limits::no_panic(
            &format!(
                "cannot decode '{name}': the image decoder failed on it (is the file complete?)"
            ),
            || DynamicImage::from_decoder(decoder).map_err(failed(&name)),
        )?;
        image.apply_orientation(orientation);
        if image.width() == 0 || image.height() == 0 {
            return Err(Error::runtime(format!("'{name}' has no pixels")));
        }
        Ok(image)
    }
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

    /// A PNG chunk: length, type, data, CRC.
    fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        let crc = crc32(&out[4..]);
        out.extend_from_slice(&crc.to_be_bytes());
        out
    }

    /// The header of a `side × side` 16-bit RGBA PNG (8 bytes a pixel)
    /// with EXIF orientation `orientation`, and no pixels.
    fn png_header(side: u32, orientation: u16) -> Vec<u8> {
        let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
        let mut ihdr = side.to_be_bytes().to_vec();
        ihdr.extend_from_slice(&side.to_be_bytes());
        ihdr.extend_from_slice(&[16, 6, 0, 0, 0]);
        bytes.extend(chunk(b"IHDR", &ihdr));
        let mut exif = b"MM\0*\0\0\0\x08\0\x01\x01\x12\0\x03\0\0\0\x01".to_vec();
        exif.extend_from_slice(&orientation.to_be_bytes());
        exif.extend_from_slice(&[0, 0, 0, 0, 0, 0]);
        bytes.extend(chunk(b"eXIf", &exif));
        bytes.extend(chunk(b"IDAT", &[]));
        bytes.extend(chunk(b"IEND", &[]));
        bytes
    }

    #[test]
    fn the_copy_an_exif_rotation_makes_counts_against_the_decode_budget() {
        // 12 000² 16-bit RGBA is 1.15 GB: within the budget unrotated,
        // twice that with a quarter turn, which must be refused before
        // decoding.
        let (turned, upright, small) = (
            png_header(12_000, 6),
            png_header(12_000, 1),
            png_header(300, 6),
        );
        let e = probe_bytes(&turned, "turned.png").err().expect("refused");
        assert!(e.message.contains("too large to decode"), "{e}");
        let upright = probe_bytes(&upright, "upright.png").unwrap();
        assert_eq!(upright.decoded_bytes(), 12_000 * 12_000 * 8);
        let small = probe_bytes(&small, "small.png").unwrap();
        assert_eq!(small.decoded_bytes(), 2 * 300 * 300 * 8);
        assert_eq!(small.dimensions(), (300, 300));
    }

    #[test]
    fn tiff_webp_and_bmp_are_read() {
        let img = DynamicImage::ImageRgb8(image::RgbImage::from_fn(9, 7, |x, y| {
            image::Rgb([(x * 20) as u8, (y * 30) as u8, 99])
        }));
        for format in [
            image::ImageFormat::Tiff,
            image::ImageFormat::WebP,
            image::ImageFormat::Bmp,
        ] {
            let mut bytes = Vec::new();
            img.write_to(&mut Cursor::new(&mut bytes), format).unwrap();
            let back = decode(&bytes, "x").unwrap();
            assert_eq!((back.width(), back.height()), (9, 7), "{format:?}");
        }
    }

    #[test]
    fn garbage_is_a_clear_error() {
        let err = decode(b"hello, not an image", "x.png").unwrap_err();
        assert!(
            err.message
                .contains("not a PNG, JPEG, GIF, TIFF, WebP or BMP"),
            "{}",
            err.message
        );
    }
}
