//! The target: where the drawing wants ink, from the Laplacian of Gaussian
//! (LoG) of the input image.
//!
//! Pipeline: grayscale (alpha composited over white) → resize so the long side
//! is `resolution` px → Gaussian blur (σ = `sigma` px) → 5-point Laplacian →
//! magnitude `M` (what the quality measures call the subject's edges) → an
//! edge strength, [`Edges`]: `M` itself (the paper's target), or the LoG's
//! zero crossings at `contour_sigma` (one line along each edge; with
//! `colour`, also those of two colour-opponent channels) weighted by a
//! coarser gradient, weakened where dense texture surrounds them, and
//! blurred a little (the contour style's) → demand
//! `T = peak · clamp((s − lo) / (hi − lo), 0, 1)`, where `hi` is a high
//! percentile of the non-zero strengths (so the result does not depend on
//! image contrast), `lo` a fraction of it (so faint texture wants no ink),
//! and `peak` the darkness one pass of the pen lays (so demand met is used
//! up as it is drawn, instead of keeping the line on one spot). The tone
//! style also maps the photo's darkness through a tone curve ([`Tone`]) to
//! the share of the paper a shading line should cover
//! ([`Target::tone`]), which the `shade` module draws as a meander.

use image::{DynamicImage, GrayImage, ImageBuffer, Luma, Rgba32FImage, imageops};

/// How the target is computed. In a preset every field may be left out
/// (it keeps its default); the ranges are checked by
/// [`crate::check_target_params`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetParams {
    /// Long side of the working raster in pixels.
    pub resolution: u32,
    /// When set, the working raster grows with the page and the pen past
    /// `resolution` (its least): a pixel is at most this many pen widths
    /// across (see [`crate::Config::tone`]), at most
    /// [`crate::MAX_GROWN_RESOLUTION`] px; and the features grow with it,
    /// the points by the ratio of the areas, `contour_sigma` and
    /// `contour_spread` by the ratio of the sides (the contours found as
    /// large in mm). Left out of metadata while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pixel_pens: Option<f64>,
    /// Standard deviation of the Gaussian blur, in working pixels.
    pub sigma: f64,
    /// Percentile of the non-zero LoG magnitudes that maps to full ink.
    pub high_percentile: f64,
    /// Magnitudes below this fraction of the high percentile want no ink.
    pub low_fraction: f64,
    /// The darkness full demand asks for, in (0, 1]; `None`: what one pass
    /// of the pen lays (its width in working pixels, at most 1), decided by
    /// [`crate::draw`] (1 where no pen is known).
    pub peak: Option<f64>,
    /// What wants ink: the LoG magnitude or its zero crossings.
    pub edges: Edges,
    /// Blur of the zero crossings' LoG, working pixels.
    pub contour_sigma: f64,
    /// How much a contour's demand follows the image's gradient at twice
    /// `contour_sigma` (an exponent; 0: not at all): edges that hold at a
    /// coarser scale (a silhouette) rank above fine texture (fur, grass).
    pub structure: f64,
    /// Blur of the zero-crossing lines themselves, working pixels: how far
    /// beside a contour a stroke still meets some demand.
    pub contour_spread: f64,
    /// Surround inhibition (after Grigorescu, Petkov and Westenberg 2003):
    /// a contour loses this many times the contour map's average around
    /// it (a Gaussian of σ = 4 × `contour_sigma`), so that edges amid dense
    /// texture (grass, foliage, fur) fade while an outline against calm
    /// ground keeps nearly all of its strength; 0: none. The surround
    /// includes the line itself (a straight line is about 7 % of its own
    /// at the default σ, more at a smaller one), so a strong inhibition
    /// erases thin lines too. Only the contour target uses it.
    pub inhibition: f64,
    /// Weight of the colour contours: the zero crossings of two opponent
    /// channels (red − green, yellow − blue), each weighted by its own
    /// coarser gradient, join the luminance's where they are stronger, so
    /// that an outline between colours of one brightness is drawn; 0: none.
    /// Only the contour target uses it; a grey photo draws the same at any
    /// weight.
    pub colour: f64,
    /// How much faster the surround inhibition fades the contours where
    /// the photo looks like its own border (the ground, for most photos
    /// frame a subject: a dog on grass, a man before the sky; after the
    /// boundary prior of Wei, Wen, Zhu and Sun 2012): a contour loses
    /// `inhibition` × (1 + `ground` × G) times its surround, G its
    /// colour's share of the border over its share of the photo, at most
    /// 1; 0: none. The demand is
    /// normalised afterwards, so the subject keeps more of it than the
    /// ground but loses some too, and the drawing has less ink (QUALITY.md,
    /// round 21). Only with the inhibition; left out of metadata while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub ground: f64,
    /// The photo's light and dark as ink demand ([`Tone`]): where the
    /// photo is dark the line's density follows it, the contours drawn
    /// over it; `None`: contours alone (the contour style). Left out of
    /// metadata while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tone: Option<Tone>,
}

/// How the photo's darkness becomes the shading's density: the tone
/// curve. The luminance is first blurred a little (the eye reads tone over
/// a few pen widths, not a pixel) and stretched so that the photo's 2nd
/// percentile is 0 and its 97th is 1 (a grey, low-contrast photo is shaded
/// from white to black as its own range allows, as a hatching tool's
/// levels are chosen per photo). A pixel of stretched luminance `L` then
/// asks for the share of the paper under ink
/// `min(1, darkness · density · clamp((white − L) / (white − black), 0, 1)^gamma)`,
/// less beside the contours ([`Tone::halo`]) and on the ground
/// ([`Tone::ground`]), none below a tenth. The shading draws it as a
/// meander whose spacing sets the grey (the `shade` module); the contours'
/// demand stays their own.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tone {
    /// The share of the paper under ink where the photo is black, in
    /// (0, 1] (1: solid).
    pub darkness: f64,
    /// Stretched luminance at or above which the paper stays white, in
    /// (0, 1].
    pub white: f64,
    /// Stretched luminance at or below which the photo is black, below
    /// `white`.
    pub black: f64,
    /// Exponent of the curve between them: above 1 keeps the mid-tones
    /// lighter, below 1 darker.
    pub gamma: f64,
    /// How much of the tone gives way right beside a strong contour, in
    /// \[0, 1\] (artists leave a light halo so that the line reads): 0 none,
    /// 1 all of it.
    pub halo: f64,
    /// The user's setting for a lighter or denser drawing (`--density`):
    /// the tone's share of the paper under ink is `density` times the
    /// curve's, each pixel at most solid (so above 1 the mid-tones darken
    /// most). The shading's length follows, about as its square root: a
    /// meander twice as dense is twice as long per area, on a finer grid.
    pub density: f64,
    /// Grey levels the tone is drawn in besides white (as a hatching
    /// tool's): each region of the photo is shaded evenly, its edge
    /// crisp; 0: as many as the photo has.
    pub levels: u32,
    /// How much lighter the tone is where the photo looks like its own
    /// border ([`TargetParams::ground`]'s likelihood G): the tone is
    /// `1 − ground × G` of the curve's, so that a subject stands out from
    /// grass or a wall; 0: none.
    pub ground: f64,
}

impl Default for Tone {
    /// The tone style's curve (QUALITY.md, round 29): black nine tenths
    /// under ink (the meander's loops overlap, so it lays about 0.7), the
    /// mid-tones lighter than the photo's (gamma 1.8: a photo dark all
    /// over, a biplane above clouds, was a heavy mass at 1.5), no halo and
    /// no lighter ground. Blind panels preferred the photo's own light and
    /// dark: the ground shaded as it is frames a light subject (white drums
    /// on dark grass, the panda's white fur), and a halo beside every
    /// contour emptied the tone of anything with dense contours (a
    /// kingfisher's feathers).
    fn default() -> Self {
        Self {
            darkness: 0.9,
            white: 1.0,
            black: 0.0,
            gamma: 1.8,
            halo: 0.0,
            density: 1.0,
            levels: 0,
            ground: 0.0,
        }
    }
}

/// Whether a setting is off, so that it is left out of the metadata and
/// drawings made without it keep their bytes.
fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

/// The border whose colours are the ground ([`TargetParams::ground`]),
/// as a fraction of the raster's short side.
const BORDER_FRACTION: f32 = 0.05;

/// Bins per channel of the colour histograms that compare the border
/// with the whole photo: coarse enough that grass is one colour.
const GROUND_BINS: usize = 8;

/// Blur of the colours before they are binned, and of the likelihood
/// after, working pixels: a blade of grass is the ground's colour, not
/// its own.
const GROUND_BLUR: f64 = 2.0;

/// The surround of [`TargetParams::inhibition`], in units of
/// `contour_sigma`: wide enough to hold a patch of texture, narrow enough
/// that a subject's outline is not inhibited by its far side.
const SURROUND_PER_CONTOUR_SIGMA: f64 = 4.0;

/// What the demand is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Edges {
    /// The LoG magnitude itself (the paper's target). Every edge shows as
    /// two ridges, one either side of it, each a few pixels wide.
    Log,
    /// The LoG's zero crossings (Marr and Hildreth 1980), weighted by the
    /// LoG's slope across them: one line a pixel wide along every edge.
    Contours,
}

impl Default for TargetParams {
    /// The contour style's target.
    fn default() -> Self {
        Self::contours()
    }
}

impl TargetParams {
    /// The contour style's target: the zero crossings of a LoG at σ = 1.5 px
    /// (one line along each edge; at σ = 1 fur and grass crowd out the
    /// outlines, at σ = 2 thin features go), spread by a blur of 0.65 px so
    /// that a stroke a pixel off still meets some demand (wider, and the
    /// line hatches the gap between the two edges of a thin object such as
    /// a tripod's leg), with the outlines between colours of one
    /// brightness too (a tan dog on green grass: the blind panels of
    /// QUALITY.md, rounds 12 and 13), each line weakened by the average of
    /// the contours around it (so grass and foliage want less ink than an
    /// outline: round 11), the strongest tenth full, below 35 % of it
    /// none.
    pub fn contours() -> Self {
        Self {
            resolution: 256,
            pixel_pens: None,
            sigma: 1.0,
            high_percentile: 0.9,
            low_fraction: 0.35,
            peak: None,
            edges: Edges::Contours,
            contour_sigma: 1.5,
            structure: 0.5,
            contour_spread: 0.65,
            inhibition: 1.0,
            colour: 1.0,
            ground: 0.0,
            tone: None,
        }
    }

    /// The paper's target: the LoG magnitude at σ = 1 px, the strongest
    /// tenth full, below a fifth of it none.
    pub fn log() -> Self {
        Self {
            resolution: 256,
            pixel_pens: None,
            sigma: 1.0,
            high_percentile: 0.9,
            low_fraction: 0.2,
            peak: None,
            edges: Edges::Log,
            contour_sigma: 1.5,
            structure: 0.0,
            contour_spread: 0.65,
            inhibition: 0.0,
            colour: 0.0,
            ground: 0.0,
            tone: None,
        }
    }
}

/// Ink demand on the working raster.
#[derive(Clone, Debug)]
pub struct Target {
    width: usize,
    height: usize,
    /// Ink demand per pixel, 0..=255.
    demand: Vec<u8>,
    /// LoG magnitude per pixel (the metrics' edge strength).
    magnitude: Vec<f32>,
    /// The image's gradient magnitude at twice `sigma` per pixel: the
    /// subject's edges as the eye sees them (see
    /// [`crate::evaluate::metrics::edge_coverage`]).
    gradient: Vec<f32>,
    /// The photo's darkness (1 − luminance, over white) per pixel: what
    /// the tone measure compares the drawing's darkness with
    /// ([`crate::evaluate::metrics::tone`]).
    photo_darkness: Vec<f32>,
    /// The photo's colour in linear RGB over white per pixel: what colour
    /// separation ([`crate::separate`]) and the colour measure
    /// ([`crate::evaluate::metrics::Quality::colour`]) read.
    photo_colour: Vec<crate::separate::Rgb>,
    /// The share of the paper the shading's line should cover per pixel
    /// ([`Tone`]), when the target has tone.
    tone: Option<Vec<f32>>,
    /// The darkness full demand asks for.
    peak: f64,
}

impl Target {
    /// Computes the target of `image`.
    pub fn from_image(image: &DynamicImage, params: &TargetParams) -> Self {
        // Shrink large photos in their own pixel type first, so a
        // 100-megapixel input never becomes a 1.6 GB float buffer.
        let limit = params.resolution.saturating_mul(2);
        let shrunk;
        let image = if image.width().max(image.height()) > limit {
            shrunk = image.resize(limit, limit, imageops::FilterType::Triangle);
            &shrunk
        } else {
            image
        };
        // One float copy of the pixels for the luminance and the colour
        // contours both (a second cost its page faults), kept only when
        // the colour contours will read it.
        let rgba = image.to_rgba32f();
        let gray = grayscale_over_white(&rgba);
        let (w, h) = working_size(gray.width(), gray.height(), params.resolution);
        let photo_colour = colour_over_white(&imageops::resize(
            &rgba,
            w,
            h,
            imageops::FilterType::Triangle,
        ));
        let wants_colour = params.edges == Edges::Contours && params.colour > 0.0;
        let rgba = (wants_colour && image.color().has_color()).then_some(rgba);
        let resized = imageops::resize(&gray, w, h, imageops::FilterType::Triangle);
        let blur = |sigma: f64| {
            if sigma > 0.0 {
                imageops::blur(&resized, sigma as f32)
            } else {
                resized.clone()
            }
        };
        // The measures' LoG and the contour map are independent: on two
        // threads when there are two.
        let ((magnitude, gradient), contours) = rayon::join(
            || -> (Vec<f32>, Vec<f32>) {
                let magnitude = laplacian(&blur(params.sigma))
                    .iter()
                    .map(|l| l.abs())
                    .collect();
                (magnitude, gradient_magnitude(&blur(params.sigma * 2.0)))
            },
            || match params.edges {
                Edges::Log => None,
                Edges::Contours => Some(contour_strength(&blur, rgba.as_ref(), params, w, h)),
            },
        );
        let strength = contours.unwrap_or_else(|| magnitude.clone());
        let peak = params.peak.unwrap_or(1.0);
        let demand = normalise(&strength, params, peak);
        let tone = params.tone.as_ref().map(|tone| {
            let ground = (tone.ground > 0.0).then(|| ground_likelihood(&blur, rgba.as_ref(), w, h));
            tone_coverage(
                &demand,
                &median_of_nine(&resized),
                ground.as_deref(),
                tone,
                peak,
            )
        });
        Self {
            width: w as usize,
            height: h as usize,
            demand,
            magnitude,
            gradient,
            photo_darkness: resized.iter().map(|l| 1.0 - l).collect(),
            photo_colour,
            tone,
            peak,
        }
    }

    /// A target with the given demand; its magnitude, gradient and photo
    /// darkness are the demand itself. For tests and synthetic targets.
    pub fn from_demand(width: usize, height: usize, demand: Vec<u8>) -> Self {
        assert_eq!(demand.len(), width * height, "demand must cover the raster");
        let magnitude: Vec<f32> = demand.iter().map(|&d| d as f32 / 255.0).collect();
        Self {
            width,
            height,
            demand,
            gradient: magnitude.clone(),
            photo_darkness: magnitude.clone(),
            photo_colour: magnitude
                .iter()
                .map(|&m| [crate::separate::to_linear(1.0 - m); 3])
                .collect(),
            magnitude,
            tone: None,
            peak: 1.0,
        }
    }

    /// Width of the working raster, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the working raster, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Ink demand per pixel, 0..=255, row-major.
    pub fn demand(&self) -> &[u8] {
        &self.demand
    }

    /// Demand in \[0, 1\] per pixel.
    pub fn demand_unit(&self) -> Vec<f32> {
        self.demand.iter().map(|&d| d as f32 / 255.0).collect()
    }

    /// The darkness full demand asks for.
    pub fn peak(&self) -> f64 {
        self.peak
    }

    /// LoG magnitude per pixel, row-major.
    pub fn magnitude(&self) -> &[f32] {
        &self.magnitude
    }

    /// The image's gradient magnitude at twice the measures' σ, per pixel,
    /// row-major.
    pub fn gradient(&self) -> &[f32] {
        &self.gradient
    }

    /// The photo's darkness, 1 − luminance (transparency over white), per
    /// pixel, row-major.
    pub fn photo_darkness(&self) -> &[f32] {
        &self.photo_darkness
    }

    /// The photo's colour in linear RGB (transparency over white) per
    /// pixel, row-major.
    pub fn photo_colour(&self) -> &[crate::separate::Rgb] {
        &self.photo_colour
    }

    /// The share of the paper the shading's line should cover, per pixel,
    /// row-major, when the target has tone ([`Tone`]).
    pub fn tone(&self) -> Option<&[f32]> {
        self.tone.as_deref()
    }

    /// True when no pixel wants ink for an edge (a flat image): there is
    /// nothing to draw. Tone alone is not a picture: a flat grey image or
    /// a single pixel would be shaded edge to edge.
    pub fn is_blank(&self) -> bool {
        self.demand.iter().all(|&d| d == 0)
    }

    /// The demand as an 8-bit image, black = full ink, for inspection.
    pub fn to_image(&self) -> GrayImage {
        GrayImage::from_fn(self.width as u32, self.height as u32, |x, y| {
            Luma([255 - self.demand[y as usize * self.width + x as usize]])
        })
    }
}

/// The working raster size: the long side becomes `resolution`, aspect kept,
/// no side below one pixel.
pub fn working_size(width: u32, height: u32, resolution: u32) -> (u32, u32) {
    let long = width.max(height).max(1) as f64;
    let scale = resolution as f64 / long;
    let w = ((width as f64 * scale).round() as u32).max(1);
    let h = ((height as f64 * scale).round() as u32).max(1);
    (w, h)
}

/// Luminance in \[0, 1\] with transparency composited over white paper.
fn grayscale_over_white(rgba: &Rgba32FImage) -> ImageBuffer<Luma<f32>, Vec<f32>> {
    ImageBuffer::from_fn(rgba.width(), rgba.height(), |x, y| {
        let [r, g, b, a] = rgba.get_pixel(x, y).0;
        let luma = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        Luma([a * luma + (1.0 - a)])
    })
}

/// The linear RGB of each pixel of `rgba` (sRGB-encoded) over white.
fn colour_over_white(rgba: &Rgba32FImage) -> Vec<crate::separate::Rgb> {
    rgba.pixels()
        .map(|p| {
            let [r, g, b, a] = p.0;
            [r, g, b].map(|v| crate::separate::to_linear(a * v.clamp(0.0, 1.0) + (1.0 - a)))
        })
        .collect()
}

/// The pixel at (x, y), the nearest edge pixel outside the image.
fn edge_replicated(img: &ImageBuffer<Luma<f32>, Vec<f32>>) -> impl Fn(i64, i64) -> f32 + '_ {
    let (w, h) = (img.width() as i64, img.height() as i64);
    move |x, y| {
        img.get_pixel(x.clamp(0, w - 1) as u32, y.clamp(0, h - 1) as u32)
            .0[0]
    }
}

/// ∇²I with the 5-point stencil, edges replicated.
fn laplacian(img: &ImageBuffer<Luma<f32>, Vec<f32>>) -> Vec<f32> {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let at = edge_replicated(img);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let lap = at(x - 1, y) + at(x + 1, y) + at(x, y - 1) + at(x, y + 1) - 4.0 * at(x, y);
            out.push(lap);
        }
    }
    out
}

/// The contour map: the LoG's zero crossings at `contour_sigma`, weighted
/// by the gradient at twice that scale to the power `structure`, and where
/// stronger `params.colour` times those of the colour-opponent channels of
/// `rgba` (the photo's pixels; `None`: no colour contours), then weakened
/// by `inhibition` times their surround, blurred by `contour_spread`.
/// `blur(σ)` is the working image blurred by σ.
fn contour_strength(
    blur: &(dyn Fn(f64) -> ImageBuffer<Luma<f32>, Vec<f32>> + Sync),
    rgba: Option<&Rgba32FImage>,
    params: &TargetParams,
    w: u32,
    h: u32,
) -> Vec<f32> {
    let (mut lines, colour_lines) = rayon::join(
        || structured_lines(blur, params, w),
        || rgba.and_then(|rgba| colour_contours(rgba, params, w, h)),
    );
    if let Some(colour_lines) = colour_lines {
        let k = params.colour as f32;
        for (l, c) in lines.iter_mut().zip(colour_lines) {
            *l = l.max(k * c);
        }
    }
    if params.inhibition > 0.0 {
        // The contours' average around a pixel says how much texture it
        // sits in: high amid grass, low beside an outline on calm ground.
        // (The blur repeats the edge pixels outward, so a contour along
        // the raster's very edge fills half of its own surround and fades
        // more than one inside.)
        let sigma = SURROUND_PER_CONTOUR_SIGMA * params.contour_sigma;
        let surround = blurred(lines.clone(), w, h, sigma);
        let k = params.inhibition as f32;
        if params.ground > 0.0 {
            // Texture on ground like the border's fades faster.
            let ground = ground_likelihood(blur, rgba, w, h);
            let boost = params.ground as f32;
            for ((l, s), g) in lines.iter_mut().zip(&surround).zip(&ground) {
                *l = (*l - k * (1.0 + boost * g) * s).max(0.0);
            }
        } else {
            for (l, s) in lines.iter_mut().zip(&surround) {
                *l = (*l - k * s).max(0.0);
            }
        }
    }
    if params.contour_spread > 0.0 {
        blurred(lines, w, h, params.contour_spread)
    } else {
        lines
    }
}

/// Per working pixel, how likely its colour is the ground's: that
/// colour's share of the raster's border over its share of the whole
/// photo, at most 1, then blurred by [`GROUND_BLUR`]. A colour is the
/// luminance and the two opponent channels of `rgba` (luminance alone on
/// a grey photo or with the colour contours off, when there is no
/// `rgba`), blurred by [`GROUND_BLUR`] and binned. A subject's colours
/// seldom reach the border; grass and sky do.
fn ground_likelihood(
    blur: &(dyn Fn(f64) -> ImageBuffer<Luma<f32>, Vec<f32>> + Sync),
    rgba: Option<&Rgba32FImage>,
    w: u32,
    h: u32,
) -> Vec<f32> {
    let luminance = blur(GROUND_BLUR).into_raw();
    let opponents = rgba.map(|rgba| {
        let small = imageops::resize(rgba, w, h, imageops::FilterType::Triangle);
        let plane = |opponent: fn([f32; 4]) -> f32| {
            let values = small.pixels().map(|p| opponent(p.0)).collect();
            blurred(values, w, h, GROUND_BLUR)
        };
        (
            plane(|[r, g, _, a]| a * (r - g)),
            plane(|[r, g, b, a]| a * ((r + g) / 2.0 - b)),
        )
    });
    // Luminance spans [0, 1], the opponent channels [-1, 1] but seldom
    // leave [-0.5, 0.5].
    let bin = |v: f32, lo: f32, hi: f32| {
        (((v - lo) / (hi - lo) * GROUND_BINS as f32).max(0.0) as usize).min(GROUND_BINS - 1)
    };
    let colours: Vec<usize> = (0..luminance.len())
        .map(|i| {
            let (rg, yb) = opponents.as_ref().map_or((0.0, 0.0), |(a, b)| (a[i], b[i]));
            (bin(luminance[i], 0.0, 1.0) * GROUND_BINS + bin(rg, -0.5, 0.5)) * GROUND_BINS
                + bin(yb, -0.5, 0.5)
        })
        .collect();
    let strip = ((w.min(h) as f32 * BORDER_FRACTION).ceil() as u32).max(1);
    let in_border = |i: usize| {
        let (x, y) = (i as u32 % w, i as u32 / w);
        x < strip || y < strip || x + strip >= w || y + strip >= h
    };
    let mut everywhere = vec![0u32; GROUND_BINS.pow(3)];
    let mut border = vec![0u32; GROUND_BINS.pow(3)];
    for (i, &c) in colours.iter().enumerate() {
        everywhere[c] += 1;
        if in_border(i) {
            border[c] += 1;
        }
    }
    let border_share = colours.len() as f32 / border.iter().sum::<u32>().max(1) as f32;
    let likelihood = colours
        .iter()
        .map(|&c| (border[c] as f32 * border_share / everywhere[c] as f32).min(1.0))
        .collect();
    blurred(likelihood, w, h, GROUND_BLUR)
}

/// The zero crossings of the LoG of the image `blur(σ)` blurs, at
/// `contour_sigma`, times `(g / max g)^structure` for its gradient `g` at
/// twice that scale: edges that hold at a coarser scale rank above fine
/// texture.
fn structured_lines(
    blur: &(dyn Fn(f64) -> ImageBuffer<Luma<f32>, Vec<f32>> + Sync),
    params: &TargetParams,
    w: u32,
) -> Vec<f32> {
    let (mut lines, coarse) = rayon::join(
        || zero_crossings(&laplacian(&blur(params.contour_sigma)), w as usize),
        || (params.structure > 0.0).then(|| gradient_magnitude(&blur(params.contour_sigma * 2.0))),
    );
    if let Some(coarse) = coarse {
        let top = coarse.iter().copied().fold(1e-6f32, f32::max);
        for (l, g) in lines.iter_mut().zip(&coarse) {
            *l *= (g / top).powf(params.structure as f32);
        }
    }
    lines
}

/// The zero crossings of two opponent channels of `rgba`, red − green and
/// yellow − blue (0 on grey, and so on the white paper under transparency),
/// at `contour_sigma` on the working raster, each weighted by its own
/// coarser gradient as the luminance's are ([`structured_lines`]), the
/// stronger of the two: the outlines between colours of one brightness,
/// which luminance misses. A channel that is zero everywhere (both are in
/// an RGB file of a grey photo) has no zero crossings and is skipped (up
/// to half of the target's time); `None` when both are.
fn colour_contours(rgba: &Rgba32FImage, params: &TargetParams, w: u32, h: u32) -> Option<Vec<f32>> {
    let channel = |opponent: fn([f32; 4]) -> f32| {
        let plane =
            ImageBuffer::<Luma<f32>, Vec<f32>>::from_fn(rgba.width(), rgba.height(), |x, y| {
                Luma([opponent(rgba.get_pixel(x, y).0)])
            });
        if plane.iter().all(|&v| v == 0.0) {
            return None;
        }
        let plane = imageops::resize(&plane, w, h, imageops::FilterType::Triangle);
        Some(structured_lines(
            &|sigma| imageops::blur(&plane, sigma as f32),
            params,
            w,
        ))
    };
    let (red_green, yellow_blue) = rayon::join(
        || channel(|[r, g, _, a]| a * (r - g)),
        || channel(|[r, g, b, a]| a * ((r + g) / 2.0 - b)),
    );
    match (red_green, yellow_blue) {
        (Some(a), Some(b)) => Some(a.iter().zip(&b).map(|(a, b)| a.max(*b)).collect()),
        (one, other) => one.or(other),
    }
}

/// `values` (row-major, `w` × `h`) blurred by a Gaussian of `sigma` px.
fn blurred(values: Vec<f32>, w: u32, h: u32, sigma: f64) -> Vec<f32> {
    let image =
        ImageBuffer::<Luma<f32>, Vec<f32>>::from_raw(w, h, values).expect("one value per pixel");
    imageops::blur(&image, sigma as f32).into_raw()
}

/// Each pixel's median with its eight neighbours, edges replicated: the
/// luminance the shading follows. A line a pixel wide (a hair, a blade of
/// grass) is the contours' to draw, not the shading's, and the median
/// drops it; a silhouette's edge it keeps sharp, so the shading reaches
/// the contour. A Gaussian blur of 1 px before it (round 29) left a
/// lighter band a millimetre wide inside every dark edge (QUALITY.md,
/// round 30).
fn median_of_nine(img: &ImageBuffer<Luma<f32>, Vec<f32>>) -> ImageBuffer<Luma<f32>, Vec<f32>> {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let at = |x: i64, y: i64| img.get_pixel(x.clamp(0, w - 1) as u32, y.clamp(0, h - 1) as u32)[0];
    ImageBuffer::from_fn(w as u32, h as u32, |x, y| {
        let (x, y) = (i64::from(x), i64::from(y));
        let mut nine = [0f32; 9];
        for (k, v) in nine.iter_mut().enumerate() {
            *v = at(x + k as i64 % 3 - 1, y + k as i64 / 3 - 1);
        }
        nine.sort_by(f32::total_cmp);
        Luma([nine[4]])
    })
}

/// |∇I| by central differences, edges replicated.
fn gradient_magnitude(img: &ImageBuffer<Luma<f32>, Vec<f32>>) -> Vec<f32> {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let at = edge_replicated(img);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let gx = at(x + 1, y) - at(x - 1, y);
            let gy = at(x, y + 1) - at(x, y - 1);
            out.push(gx.hypot(gy) / 2.0);
        }
    }
    out
}

/// The zero crossings of `lap` (row-major, `w` wide): where it changes sign
/// between a pixel and its right, lower or diagonal neighbour, the pixel of
/// the pair nearer zero is marked with the slope `|a − b|` across the
/// crossing (the larger where several cross there); others are 0.
fn zero_crossings(lap: &[f32], w: usize) -> Vec<f32> {
    let h = lap.len() / w.max(1);
    let mut out = vec![0.0f32; lap.len()];
    for y in 0..h {
        for x in 0..w {
            let a = lap[y * w + x];
            for (dx, dy) in [(1i64, 0i64), (0, 1), (1, 1), (-1, 1)] {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let q = ny as usize * w + nx as usize;
                let b = lap[q];
                if a * b < 0.0 {
                    let at = if a.abs() <= b.abs() { y * w + x } else { q };
                    out[at] = out[at].max((a - b).abs());
                }
            }
        }
    }
    out
}

/// The share of the paper the shading should cover per pixel, from the
/// working luminance `luminance` (through [`median_of_nine`]) through the
/// tone curve ([`Tone`]), lightened by [`Tone::halo`] where a contour is
/// near (the contour demand `demand` blurred by [`HALO_SIGMA`], relative
/// to `peak`) and by [`Tone::ground`] on the ground.
fn tone_coverage(
    demand: &[u8],
    luminance: &ImageBuffer<Luma<f32>, Vec<f32>>,
    ground: Option<&[f32]>,
    tone: &Tone,
    peak: f64,
) -> Vec<f32> {
    let (w, h) = luminance.dimensions();
    let near_contour = blurred(
        demand.iter().map(|&d| d as f32 / 255.0).collect(),
        w,
        h,
        HALO_SIGMA,
    );
    let values: Vec<f32> = luminance.iter().copied().collect();
    let (low, range) = stretch(&values);
    let span = (tone.white - tone.black).max(1e-6) as f32;
    let halo_gain = (1.0 / peak.max(1e-6)) as f32 * HALO_GAIN;
    values
        .iter()
        .zip(&near_contour)
        .enumerate()
        .map(|(i, (&l, &near))| {
            let stretched = (l - low) / range;
            let ground = ground.map_or(0.0, |g| g[i]) * tone.ground as f32;
            let dark = ((tone.white as f32 - stretched) / span).clamp(0.0, 1.0);
            let dark = match tone.levels {
                0 => dark,
                n => (dark * n as f32).ceil() / n as f32,
            };
            let halo = 1.0 - tone.halo as f32 * (near * halo_gain).min(1.0);
            let curve = dark.powf(tone.gamma as f32) * (tone.darkness * tone.density) as f32;
            let wanted = curve.min(1.0) * halo * (1.0 - ground);
            // A tenth of the paper or less is not shaded: a meander that
            // sparse is a few loose squiggles on white, not a grey.
            if wanted < TONE_FLOOR { 0.0 } else { wanted }
        })
        .collect()
}

/// The least share of the paper the shading covers.
const TONE_FLOOR: f32 = 0.15;

/// The luminance that the tone curve's stretch maps to black, and the
/// range mapped to black through white ([`Tone`]): the photo's
/// [`STRETCH_LOW`] to [`STRETCH_HIGH`] percentiles, widened about their
/// middle to at least [`MIN_STRETCH`] and kept within 0 to 1, so that a
/// flat or nearly flat photo keeps its own grey (a white page stays white,
/// a grey one grey) instead of being stretched to black and white.
pub(crate) fn stretch(luminance: &[f32]) -> (f32, f32) {
    let low = crate::evaluate::metrics::percentile(luminance, STRETCH_LOW);
    let high = crate::evaluate::metrics::percentile(luminance, STRETCH_HIGH);
    // A blur can overshoot 0 and 1 by a rounding error: the range never
    // exceeds them.
    let range = (high - low).clamp(MIN_STRETCH, 1.0);
    let low = ((low + high - range) / 2.0).clamp(0.0, 1.0 - range);
    (low, range)
}

/// The luminance percentiles stretched to black and white: the darkest
/// and lightest few per cent (a specular glint, a black pupil) are
/// clipped, as an artist choosing levels would.
const STRETCH_LOW: f64 = 0.02;
const STRETCH_HIGH: f64 = 0.97;

/// The narrowest luminance range stretched to black through white.
const MIN_STRETCH: f32 = 0.5;

/// How far beside a contour its halo reaches ([`Tone::halo`]), working
/// pixels.
const HALO_SIGMA: f64 = 1.5;

/// How near a contour must be for the full halo: the contour demand's
/// blur, relative to its peak, at which the halo is whole (a lone line of
/// full strength blurred by [`HALO_SIGMA`] is about a quarter of its peak
/// on itself).
const HALO_GAIN: f32 = 4.0;

/// Maps edge strengths to demand 0..=255: strengths at or above the `high`
/// percentile of the non-zero ones ask for `peak`, those at or below
/// `low_fraction` of it for nothing, those between in proportion.
fn normalise(strength: &[f32], params: &TargetParams, peak: f64) -> Vec<u8> {
    let nonzero: Vec<f32> = strength.iter().copied().filter(|&m| m > 1e-6).collect();
    if nonzero.is_empty() {
        return vec![0; strength.len()];
    }
    let hi = crate::evaluate::metrics::percentile(&nonzero, params.high_percentile);
    let lo = hi * params.low_fraction as f32;
    let span = (hi - lo).max(1e-6);
    strength
        .iter()
        .map(|&m| (((m - lo) / span).clamp(0.0, 1.0) * peak as f32 * 255.0).round() as u8)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stretch_widens_a_narrow_range_and_stays_within_black_and_white() {
        // Black and white, each overshot by a rounding error (a blur's):
        // stretched as they are.
        let full: Vec<f32> = (0..100)
            .map(|i| if i < 50 { -1e-7 } else { 1.000001 })
            .collect();
        assert_eq!(stretch(&full), (0.0, 1.0));
        // A flat grey keeps its grey: 0.4 stays 0.4 of the way to white.
        let (low, range) = stretch(&[0.4; 50]);
        assert!(((0.4 - low) / range - 0.5).abs() < 1e-6, "{low} {range}");
        // A white page stays white.
        let (low, range) = stretch(&[1.0; 50]);
        assert!(((1.0 - low) / range - 1.0).abs() < 1e-6, "{low} {range}");
        // A low-contrast photo is stretched to at least half the range.
        let dull: Vec<f32> = (0..=100).map(|i| 0.3 + 0.3 * i as f32 / 100.0).collect();
        let (_, range) = stretch(&dull);
        assert!((range - 0.5).abs() < 1e-6, "{range}");
    }

    #[test]
    fn working_size_keeps_aspect() {
        assert_eq!(working_size(512, 512, 256), (256, 256));
        assert_eq!(working_size(451, 300, 256), (256, 170));
        assert_eq!(working_size(1, 1000, 256), (1, 256));
    }

    #[test]
    fn a_black_square_on_white_wants_ink_on_its_outline_only() {
        let img = GrayImage::from_fn(64, 64, |x, y| {
            let inside = (16..48).contains(&x) && (16..48).contains(&y);
            Luma([if inside { 0 } else { 255 }])
        });
        let params = TargetParams {
            resolution: 64,
            ..TargetParams::default()
        };
        let t = Target::from_image(&DynamicImage::ImageLuma8(img), &params);
        let at = |x: usize, y: usize| t.demand()[y * t.width() + x];
        assert!(at(16, 32) > 128 || at(15, 32) > 128, "edge wants ink");
        assert_eq!(at(32, 32), 0, "flat interior wants none");
        assert_eq!(at(2, 2), 0, "flat background wants none");
    }

    #[test]
    fn the_shading_reaches_a_dark_edge_and_skips_a_hairline() {
        // A black square, and a black line a pixel wide, on white.
        let img = GrayImage::from_fn(64, 64, |x, y| {
            let square = (16..48).contains(&x) && (16..48).contains(&y);
            Luma([if square || x == 56 { 0 } else { 255 }])
        });
        let params = TargetParams {
            resolution: 64,
            tone: Some(Tone::default()),
            ..TargetParams::default()
        };
        let t = Target::from_image(&DynamicImage::ImageLuma8(img), &params);
        let tone = t.tone().expect("tone asked for");
        let at = |x: usize, y: usize| tone[y * t.width() + x];
        // The square's edge pixel is as dark as its middle (a 1 px blur
        // left it half as dark, the next one in 0.8 of 0.9, and shaded
        // the hairline at 0.17).
        assert_eq!(at(16, 32), at(32, 32));
        assert!(at(32, 32) > 0.8, "{}", at(32, 32));
        assert_eq!(at(15, 32), 0.0, "white beside the edge");
        assert_eq!(at(56, 32), 0.0, "the hairline is the contours' to draw");
    }

    /// Dense texture (the right half: blobs of random grey) against one
    /// outline on calm ground (the left half: a dark square on white).
    fn outline_beside_texture() -> DynamicImage {
        DynamicImage::ImageLuma8(GrayImage::from_fn(128, 64, |x, y| {
            let value = if x < 64 {
                let inside = (16..48).contains(&x) && (16..48).contains(&y);
                if inside { 40 } else { 230 }
            } else {
                // A hash of the 3 px cell: texture at about the contours' scale.
                let cell = (x / 3) * 7919 + (y / 3) * 104_729;
                90 + (cell.wrapping_mul(2_654_435_761) >> 13) % 120
            };
            Luma([value as u8])
        }))
    }

    /// The demand on the outline's half and on the texture's.
    fn demand_by_half(params: &TargetParams) -> (f64, f64) {
        let t = Target::from_image(&outline_beside_texture(), params);
        let (mut outline, mut texture) = (0.0, 0.0);
        for (i, &d) in t.demand().iter().enumerate() {
            // Columns 56..72 are the seam between the halves: neither.
            match i % t.width() {
                0..56 => outline += d as f64,
                72.. => texture += d as f64,
                _ => {}
            }
        }
        (outline, texture)
    }

    #[test]
    fn surround_inhibition_takes_demand_from_texture_not_from_an_outline() {
        let with = |inhibition| TargetParams {
            resolution: 128,
            inhibition,
            ..TargetParams::default()
        };
        let (outline_0, texture_0) = demand_by_half(&with(0.0));
        let (outline, texture) = demand_by_half(&with(TargetParams::default().inhibition));
        // Without inhibition the texture wants more ink than the outline
        // (1.28 times); with the default's, 0.48 times, the outline's
        // demand the same (0.2 % apart; held to 5 %).
        assert!(texture_0 > outline_0, "{texture_0} vs {outline_0}");
        assert!(
            texture / outline < 0.5 * texture_0 / outline_0,
            "texture {texture} against outline {outline}; without: {texture_0} against {outline_0}"
        );
        assert!((outline - outline_0).abs() < 0.05 * outline_0);
        assert!(texture > 0.0, "the texture is weakened, not erased");
    }

    /// Texture at about the contours' scale: a hash of the 3 px cell, 0..60.
    fn grain(x: u32, y: u32) -> u8 {
        let cell = (x / 3) * 7919 + (y / 3) * 104_729;
        ((cell.wrapping_mul(2_654_435_761) >> 13) % 60) as u8
    }

    /// Whether `(x, y)` of a 128 × 128 photo is in its central square.
    fn in_square(x: u32, y: u32) -> bool {
        (32..96).contains(&x) && (32..96).contains(&y)
    }

    /// The demand of `image` (128 × 128) at ground prior `ground` inside its
    /// central square (6 px in from its edge) and on the ground around it
    /// (10 px out and beyond).
    fn subject_and_ground(image: &DynamicImage, ground: f64) -> (f64, f64) {
        let params = TargetParams {
            resolution: 128,
            ground,
            ..TargetParams::default()
        };
        let t = Target::from_image(image, &params);
        let (mut subject, mut ground) = (0.0, 0.0);
        for (i, &d) in t.demand().iter().enumerate() {
            let (x, y) = ((i % 128) as i64, (i / 128) as i64);
            // Distance outside the square (negative inside).
            match (32 - x).max(x - 95).max(32 - y).max(y - 95) {
                ..=-6 => subject += d as f64,
                10.. => ground += d as f64,
                _ => {}
            }
        }
        (subject, ground)
    }

    #[test]
    fn the_ground_prior_fades_texture_like_the_border_not_a_subject_unlike_it() {
        // A dark textured square on light texture that fills the border,
        // as a dog stands on grass: the same texture, in colours the
        // border has and in colours it has not.
        let image = DynamicImage::ImageLuma8(GrayImage::from_fn(128, 128, |x, y| {
            let base = if in_square(x, y) { 10 } else { 170 };
            Luma([base + grain(x, y)])
        }));
        let (subject_0, ground_0) = subject_and_ground(&image, 0.0);
        let (subject, ground) = subject_and_ground(&image, 1.0);
        // The ground's texture keeps 0.35 of its demand; the subject's
        // 0.62, for the strongest tenth it is normalised to is now more
        // of the subject's own (its share of the two: 0.17 → 0.26). A
        // prior of 1 everywhere fades the subject's faster than the
        // ground's (0.34 and 0.52); none changes neither.
        assert!(
            ground < 0.5 * ground_0,
            "the ground's texture: {ground} with the prior, {ground_0} without"
        );
        assert!(
            ground / subject < 0.7 * ground_0 / subject_0,
            "ground against subject: {ground} / {subject} with the prior, {ground_0} / {subject_0} without"
        );
    }

    #[test]
    fn the_ground_prior_tells_a_subject_from_its_ground_by_colour_alone() {
        // A tan square on green texture of the same brightness: only the
        // opponent channels tell them apart.
        let image = DynamicImage::ImageRgb8(image::RgbImage::from_fn(128, 128, |x, y| {
            let g = grain(x, y);
            if in_square(x, y) {
                image::Rgb([150 + g, 110 + g, 60 + g])
            } else {
                image::Rgb([60 + g, 140 + g, 60 + g])
            }
        }));
        let share = |ground| {
            let (subject, ground) = subject_and_ground(&image, ground);
            ground / subject
        };
        // The ground's share against the subject's falls from 3.7 to 2.6;
        // with the luminance alone (no opponent channels) it rises to 4.4,
        // as both look like the border.
        let (without, with) = (share(0.0), share(1.0));
        assert!(
            with < 0.85 * without,
            "ground against subject: {with:.2} with the prior, {without:.2} without"
        );
    }

    /// The demand in `columns` of `image`'s target at its own width and
    /// colour weight `colour`, summed over every row: the ink a vertical
    /// seam there asks for.
    fn seam_demand(image: &DynamicImage, colour: f64, columns: std::ops::Range<usize>) -> u32 {
        let params = TargetParams {
            resolution: image.width(),
            colour,
            ..TargetParams::default()
        };
        let t = Target::from_image(image, &params);
        let w = t.width();
        (0..t.height())
            .flat_map(|y| columns.clone().map(move |x| y * w + x))
            .map(|i| t.demand()[i] as u32)
            .sum()
    }

    #[test]
    fn colour_contours_draw_an_outline_between_colours_of_one_brightness() {
        // Red and green of (nearly) one luminance meet at x = 48; a black
        // square in the red gives the luminance a strong edge beside it.
        let image = DynamicImage::ImageRgb8(image::RgbImage::from_fn(96, 64, |x, y| {
            let square = (8..24).contains(&x) && (20..44).contains(&y);
            image::Rgb(match (square, x < 48) {
                (true, _) => [0, 0, 0],
                (false, true) => [255, 77, 77],
                (false, false) => [51, 140, 51],
            })
        }));
        let seam = |colour| seam_demand(&image, colour, 46..50);
        assert_eq!(seam(0.0), 0, "luminance alone does not see the seam");
        assert!(
            seam(1.0) > 64 * 128,
            "colour contours draw it: {}",
            seam(1.0)
        );
    }

    #[test]
    fn a_grey_photo_wants_the_same_ink_at_any_colour_weight() {
        // Grey in three pixel types (one with transparency, which the
        // colour channels weigh by as the luminance is composited), and a
        // seam between yellow and blue of one luminance that only the
        // yellow-blue channel sees.
        let grey = |x: u32, y: u32| {
            let disc = (x as i32 - 40).pow(2) + (y as i32 - 30).pow(2) < 300;
            if disc { 40 } else { (x * 2 + y) as u8 }
        };
        let images = [
            DynamicImage::ImageLuma8(GrayImage::from_fn(80, 60, |x, y| Luma([grey(x, y)]))),
            DynamicImage::ImageRgb8(image::RgbImage::from_fn(80, 60, |x, y| {
                image::Rgb([grey(x, y); 3])
            })),
            DynamicImage::ImageRgba8(image::RgbaImage::from_fn(80, 60, |x, y| {
                let g = grey(x, y);
                image::Rgba([g, g, g, (255 - x * 3) as u8])
            })),
        ];
        let demand = |image: &DynamicImage, colour| {
            let params = TargetParams {
                resolution: 80,
                colour,
                ..TargetParams::default()
            };
            Target::from_image(image, &params).demand().to_vec()
        };
        for image in &images {
            assert_eq!(
                demand(image, 0.0),
                demand(image, 1.0),
                "{:?}",
                image.color()
            );
        }
        // Yellow and blue of (nearly) one luminance and of one red − green
        // meet at x = 40; a black square in the yellow gives the luminance
        // a strong edge beside it.
        let yellow_blue = DynamicImage::ImageRgb8(image::RgbImage::from_fn(80, 60, |x, y| {
            let square = (8..20).contains(&x) && (20..40).contains(&y);
            image::Rgb(match (square, x < 40) {
                (true, _) => [0, 0, 0],
                (false, true) => [150, 150, 40],
                (false, false) => [133, 133, 255],
            })
        }));
        let seam = |colour| seam_demand(&yellow_blue, colour, 38..42);
        assert_eq!(seam(0.0), 0, "luminance alone does not see the seam");
        assert!(
            seam(1.0) > 60 * 128,
            "the yellow-blue channel does: {}",
            seam(1.0)
        );
    }

    #[test]
    fn flat_and_transparent_images_are_blank() {
        let flat = DynamicImage::ImageLuma8(GrayImage::from_pixel(40, 30, Luma([90])));
        assert!(Target::from_image(&flat, &TargetParams::default()).is_blank());
        let clear = DynamicImage::ImageRgba8(image::RgbaImage::from_pixel(
            40,
            30,
            image::Rgba([0, 0, 0, 0]),
        ));
        assert!(Target::from_image(&clear, &TargetParams::default()).is_blank());
    }
}
