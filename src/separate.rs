//! Colour separation: how much of the paper each pen should cover so that
//! the pens' inks, laid together on white paper, look like the photo's
//! colours from a step back.
//!
//! The ink model is subtractive, as felt tips on paper are: a pen covering
//! a share `x` of a spot passes `1 − x (1 − ink)` of the light in each
//! channel (linear RGB, `ink` its reflectance where it lies), and pens laid
//! over one another multiply, as their lines cross at random. So a spot's
//! colour is `Π_k (1 − x_k (1 − ink_k))`, per channel.
//!
//! Per pixel the coverages solve a small bounded least squares: the error
//! of every channel relative to the photo's, plus [`INK_COST`] per unit of
//! coverage, so that of two equal mixtures the one with less ink wins:
//! black takes the darkness three coloured pens would share. The model is
//! linear in any one pen's coverage with the others fixed, so coordinate
//! descent takes exact steps ([`descend`]); it starts four ways and the
//! eye's measure, CIEDE2000, chooses among the results ([`solve`]). Each
//! pen covers at most what its meander can lay ([`MOST_COVERAGE`]), and
//! the meander is asked for what makes it lay the share ([`asked_for`]).
//! Written here because no crate solves this model: colour crates convert
//! and compare colours (`lab` and `empfindung` do that here), and a
//! general optimiser would hide a three-line closed form behind its setup.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How the pens share the photo.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ColourMode {
    /// One drawing of the photo's light and dark: the first pen shades
    /// the tone, and every layer's line draws the features.
    #[default]
    Mono,
    /// The photo's colours separated among the pens (2 to 8, the tone
    /// style): each pen shades its own share of the paper, the layers
    /// plotted light to dark, each drawn knowing what the lighter ones
    /// laid; the features go to the darkest.
    Separate,
}

impl ColourMode {
    /// Whether this is the default, [`ColourMode::Mono`] (left out of
    /// presets and metadata, so that those drawings keep their bytes).
    pub fn is_mono(&self) -> bool {
        *self == Self::Mono
    }
}

/// Most pens a separation shares the photo among: a plotter's carousel.
pub const MAX_SEPARATED_PENS: usize = 8;

/// A colour in linear RGB, each channel 0 (no light) to 1 (paper white).
pub type Rgb = [f32; 3];

/// The cost of covering the whole paper with one pen, against the squared
/// relative error of the colour: small, so that it only decides between
/// mixtures that look alike (grey from black, not from cyan, magenta and
/// yellow together).
const INK_COST: f32 = 0.01;

/// What a channel's relative error is relative to at least: a channel
/// with no light at all would weigh without bound.
const DARKEST: f32 = 0.05;

/// What the meander ([`crate::shade`]) lays for the share of the paper it
/// is asked to cover, measured on flat patches (the same for any pen
/// width; `shade`'s tests check the table): as asked up to 0.4, less
/// above, where its loops overlap.
const RESPONSE: [(f32, f32); 11] = [
    (0.0, 0.0),
    (0.09, 0.055),
    (0.18, 0.177),
    (0.27, 0.266),
    (0.36, 0.354),
    (0.45, 0.430),
    (0.54, 0.504),
    (0.63, 0.575),
    (0.72, 0.646),
    (0.81, 0.707),
    (0.90, 0.765),
];

/// The most of the paper one pen's meander covers (asked for 0.9, the
/// tone style's black): the separation's bound on every pen.
pub const MOST_COVERAGE: f32 = RESPONSE[RESPONSE.len() - 1].1;

/// The least share a pen shades: sparser, its meander is a few loose
/// loops across the paper (on a face, "magenta squiggles"), not a colour.
/// The tone's floor of a grey ([`crate::target`]). [`solve`] leaves a pen
/// out where it would lay less and makes the colour with the others.
pub const SHADED_FLOOR: f32 = 0.15;

/// The share of the paper to ask a pen's meander to cover so that it lays
/// `share` ([`RESPONSE`], interpolated).
pub fn asked_for(share: f32) -> f32 {
    if share <= 0.0 {
        return 0.0;
    }
    let share = share.min(MOST_COVERAGE);
    let above = RESPONSE
        .iter()
        .position(|&(_, laid)| laid >= share)
        .unwrap_or(RESPONSE.len() - 1)
        .max(1);
    let ((a0, l0), (a1, l1)) = (RESPONSE[above - 1], RESPONSE[above]);
    a0 + (a1 - a0) * (share - l0) / (l1 - l0)
}

/// Sweeps of coordinate descent over the pens: the coverages settle
/// within 0.01 in about four on the test patches.
const SWEEPS: usize = 8;

/// sRGB's transfer function, one channel 0..=1 to linear light.
pub fn to_linear(encoded: f32) -> f32 {
    if encoded <= 0.04045 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light to sRGB's encoding, one channel 0..=1.
pub fn to_encoded(linear: f32) -> f32 {
    let l = linear.clamp(0.0, 1.0);
    if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// The linear reflectance of a pen's ink: its colour as written (a CSS
/// name or hex, [`crate::document::is_color`]); black for anything else.
pub fn ink_of(colour: &str) -> Rgb {
    match colour.parse::<svgtypes::Color>() {
        Ok(c) => [c.red, c.green, c.blue].map(|v| to_linear(f32::from(v) / 255.0)),
        Err(_) => [0.0; 3],
    }
}

/// The photo's colours through the tone style's curve ([`crate::target::Tone`]),
/// as its grey is: the luminance's levels stretched
/// ([`crate::target::stretch`]; every channel alike, so hues stay) and
/// the darkness of each channel raised to `gamma`, which lightens the
/// mid-tones. Judges preferred the mono drawing's light grounds and clean
/// white to the photo's own tones laid in full (QUALITY.md, round 33).
pub fn toned(photo: &[Rgb], gamma: f32) -> Vec<Rgb> {
    let encoded: Vec<Rgb> = photo.iter().map(|c| c.map(to_encoded)).collect();
    let luma: Vec<f32> = encoded
        .iter()
        .map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])
        .collect();
    let (low, range) = crate::target::stretch(&luma);
    encoded
        .iter()
        .map(|c| {
            c.map(|v| {
                let dark = 1.0 - ((v - low) / range).clamp(0.0, 1.0);
                to_linear(1.0 - dark.powf(gamma))
            })
        })
        .collect()
}

/// The luminance of a linear colour (Rec. 709 weights).
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The colour that pens of reflectance `inks` laid at `coverage` (one
/// share of the paper per pen) show on white paper.
pub fn mixed(inks: &[Rgb], coverage: impl IntoIterator<Item = f32>) -> Rgb {
    let mut out = [1.0f32; 3];
    for (ink, x) in inks.iter().zip(coverage) {
        for c in 0..3 {
            out[c] *= 1.0 - x * (1.0 - ink[c]);
        }
    }
    out
}

/// How much of the paper each pen should cover at every pixel of `photo`
/// (linear RGB over white), each coverage at most `most`: one plane per pen
/// of `inks`, in their order. A pen whose `laid` plane is given has laid it
/// already (what a drawn layer covers, as the eye reads it): it is kept as
/// it is, and the others make up for what it did or did not do.
pub fn separate(photo: &[Rgb], inks: &[Rgb], laid: &[Option<&[f32]>], most: f32) -> Vec<Vec<f32>> {
    assert_eq!(inks.len(), laid.len(), "one laid plane or none per pen");
    let n = inks.len();
    let solved: Vec<Vec<f32>> = photo
        .par_iter()
        .enumerate()
        .map(|(i, &colour)| {
            let mut x: Vec<f32> = laid.iter().map(|l| l.map_or(0.0, |l| l[i])).collect();
            let free: Vec<bool> = laid.iter().map(Option::is_none).collect();
            solve(colour, inks, &free, most, &mut x);
            x
        })
        .collect();
    (0..n)
        .map(|k| solved.iter().map(|x| x[k]).collect())
        .collect()
}

/// The best coverages for one pixel of colour `want`: coordinate descent
/// ([`descend`]) from four starts, the pens taken darkest first and
/// lightest first, each with and without the lightness bound, and the one
/// whose colour the eye finds nearest the photo's kept (CIEDE2000, plus
/// [`INK_DELTA_E`] per unit of coverage, so that of two mixtures that look
/// alike the one with less ink wins). The error is not convex in the
/// coverages together: black alone can darken a red's green and blue, and
/// taken first it would; the coloured pens alone can make a grey, and
/// taken first they would; and least squares in light is not what the eye
/// sees, so the eye's measure chooses.
fn solve(want: Rgb, inks: &[Rgb], free: &[bool], most: f32, x: &mut [f32]) {
    let mut free = free.to_vec();
    let start = x.to_vec();
    loop {
        x.copy_from_slice(&start);
        solve_free(want, inks, &free, most, x);
        // A pen under the floor is left out, and the others solved again
        // without it (each time one pen fewer: at most once per pen).
        let sparse: Vec<usize> = (0..inks.len())
            .filter(|&k| free[k] && x[k] > 0.0 && x[k] < SHADED_FLOOR)
            .collect();
        if sparse.is_empty() {
            return;
        }
        for k in sparse {
            free[k] = false;
        }
    }
}

/// [`solve`] for the pens that are `free`, the others fixed as `x` has
/// them.
fn solve_free(want: Rgb, inks: &[Rgb], free: &[bool], most: f32, x: &mut [f32]) {
    let weight = want.map(|w| 1.0 / (w + DARKEST).powi(2));
    let mut order: Vec<usize> = (0..inks.len()).filter(|&k| free[k]).collect();
    order.sort_by(|&a, &b| luminance(inks[a]).total_cmp(&luminance(inks[b])));
    let seen = lab_of(want);
    let judged = |x: &[f32]| {
        delta_e(lab_of(mixed(inks, x.iter().copied())), seen)
            + f64::from(INK_DELTA_E * x.iter().sum::<f32>())
    };
    let start = x.to_vec();
    let mut best: Option<(f64, Vec<f32>)> = None;
    for reversed in [false, true] {
        if reversed {
            order.reverse();
        }
        for bounded in [true, false] {
            let mut tried = start.clone();
            descend(want, weight, inks, &order, most, bounded, &mut tried);
            let score = judged(&tried);
            if best.as_ref().is_none_or(|(b, _)| score < *b) {
                best = Some((score, tried));
            }
        }
    }
    if let Some((_, tried)) = best {
        x.copy_from_slice(&tried);
    }
}

/// What a unit of coverage costs when [`solve`] chooses between mixtures,
/// in CIEDE2000 units: a difference the eye barely sees.
const INK_DELTA_E: f32 = 0.5;

/// A linear RGB colour in CIELAB (D65), through 8-bit sRGB.
pub(crate) fn lab_of(colour: Rgb) -> lab::Lab {
    let encoded = colour.map(|v| (to_encoded(v) * 255.0).round() as u8);
    lab::Lab::from_rgb(&encoded)
}

/// The CIEDE2000 difference of two colours.
pub(crate) fn delta_e(a: lab::Lab, b: lab::Lab) -> f64 {
    f64::from(empfindung::cie00::diff(a, b))
}

/// Coordinate descent: each pen of `order` in turn set to its best with
/// the others fixed, [`SWEEPS`] times; `bounded`, no pen darkens the
/// colour's lightest channel past the photo's.
///
/// With the others fixed the colour is `P (1 − x b)` per channel (`P` the
/// light the other pens pass, `b = 1 − ink`), linear in `x`: the weighted
/// error `Σ w (P − P b x − want)²` plus `INK_COST · x` is least at
/// `x = (Σ w P b (P − want) − INK_COST / 2) / Σ w (P b)²`, clamped.
fn descend(
    want: Rgb,
    weight: Rgb,
    inks: &[Rgb],
    order: &[usize],
    most: f32,
    bounded: bool,
    x: &mut [f32],
) {
    let lightest = (0..3)
        .max_by(|&a, &b| want[a].total_cmp(&want[b]))
        .unwrap_or(0);
    for _ in 0..SWEEPS {
        for &k in order {
            let mut others = [1.0f32; 3];
            for (j, ink) in inks.iter().enumerate() {
                if j != k {
                    for c in 0..3 {
                        others[c] *= 1.0 - x[j] * (1.0 - ink[c]);
                    }
                }
            }
            let (mut num, mut den) = (0.0f32, 0.0f32);
            for c in 0..3 {
                let pb = others[c] * (1.0 - inks[k][c]);
                num += weight[c] * pb * (others[c] - want[c]);
                den += weight[c] * pb * pb;
            }
            // Bounded, no pen darkens the colour's lightest channel past
            // the photo's: its lightness and hue are kept, and where the
            // pens cannot reach a saturated colour (an orange's blue),
            // black does not dirty it to make up the difference.
            let lid = (1.0 - inks[k][lightest]).max(0.0);
            let bound = if bounded && lid > 1e-6 {
                ((1.0 - want[lightest] / others[lightest].max(1e-6)) / lid).clamp(0.0, most)
            } else {
                most
            };
            x[k] = if den > 1e-9 {
                ((num - INK_COST / 2.0) / den).clamp(0.0, bound)
            } else {
                0.0
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CMYK: [&str; 4] = ["cyan", "magenta", "yellow", "black"];

    fn coverage_of(colour: &str) -> Vec<f32> {
        let inks: Vec<Rgb> = CMYK.iter().map(|c| ink_of(c)).collect();
        let photo = [ink_of(colour)];
        separate(&photo, &inks, &[None; 4], 1.0)
            .into_iter()
            .map(|plane| plane[0])
            .collect()
    }

    #[test]
    fn each_patch_asks_for_the_pens_that_make_its_colour() {
        let [c, m, y, k] = coverage_of("cyan")[..] else {
            unreachable!()
        };
        assert!(
            c > 0.95 && m < 0.02 && y < 0.02 && k < 0.02,
            "cyan {c} {m} {y} {k}"
        );
        let [c, m, y, k] = coverage_of("#808080")[..] else {
            unreachable!()
        };
        // sRGB 128 is 0.216 of the light: black covers 0.78 of the paper.
        assert!(
            (k - 0.784).abs() < 0.02 && c.max(m).max(y) < 0.02,
            "grey {c} {m} {y} {k}"
        );
        let [c, m, y, k] = coverage_of("white")[..] else {
            unreachable!()
        };
        assert!(c + m + y + k < 1e-6, "white {c} {m} {y} {k}");
        let [c, m, y, k] = coverage_of("red")[..] else {
            unreachable!()
        };
        assert!(
            m > 0.95 && y > 0.95 && c < 0.02 && k < 0.02,
            "red {c} {m} {y} {k}"
        );
    }

    #[test]
    fn the_mixture_of_the_coverages_is_the_colour_asked_for() {
        let inks: Vec<Rgb> = CMYK.iter().map(|c| ink_of(c)).collect();
        for colour in ["#3080c0", "#c08040", "#20a050", "#606060"] {
            let want = ink_of(colour);
            let x: Vec<f32> = separate(&[want], &inks, &[None; 4], 1.0)
                .into_iter()
                .map(|p| p[0])
                .collect();
            let got = mixed(&inks, x.iter().copied());
            for c in 0..3 {
                let error = (got[c] - want[c]).abs() / (want[c] + DARKEST);
                assert!(
                    error < 0.1,
                    "{colour} channel {c}: {got:?} for {want:?} ({x:?})"
                );
            }
        }
    }

    #[test]
    fn a_laid_pen_is_kept_and_the_others_make_up_for_it() {
        let inks: Vec<Rgb> = CMYK.iter().map(|c| ink_of(c)).collect();
        let green = [ink_of("#00a000")];
        let free = separate(&green, &inks, &[None; 4], 1.0);
        // Cyan laid only half of what green asks: yellow cannot make up
        // for it, the same cyan plane comes back, and yellow stays.
        let half = [free[0][0] / 2.0];
        let seen = separate(&green, &inks, &[Some(&half), None, None, None], 1.0);
        assert_eq!(seen[0], half);
        assert!(seen[2][0] > 0.9, "yellow {}", seen[2][0]);
        // Cyan laid too much on a light cyan: more ink of any other pen
        // would only darken it further.
        let light_cyan = [ink_of("#80ffff")];
        let most = [1.0];
        let seen = separate(&light_cyan, &inks, &[Some(&most), None, None, None], 1.0);
        assert!(seen[1..].iter().all(|p| p[0] < 0.02), "{seen:?}");
    }

    #[test]
    fn no_pen_shades_less_than_the_floor() {
        let inks: Vec<Rgb> = CMYK.iter().map(|c| ink_of(c)).collect();
        // A pale cream asks for a little of several pens: only the ones
        // that reach the floor shade it.
        let x = separate(&[ink_of("#f0e0d0")], &inks, &[None; 4], 1.0);
        assert!(x.iter().any(|p| p[0] > 0.0), "{x:?}");
        for plane in &x {
            assert!(plane[0] == 0.0 || plane[0] >= SHADED_FLOOR, "{x:?}");
        }
    }

    #[test]
    fn no_pen_covers_more_than_it_may() {
        let inks: Vec<Rgb> = CMYK.iter().map(|c| ink_of(c)).collect();
        let x = separate(&[[0.0; 3]], &inks, &[None; 4], 0.7);
        assert!(x.iter().all(|p| p[0] <= 0.7), "{x:?}");
        assert!((x[3][0] - 0.7).abs() < 1e-6, "black takes the black: {x:?}");
    }
}
