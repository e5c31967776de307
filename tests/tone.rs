//! The tone style (issue 28): light and dark by the density of the line,
//! and the measures that say so (tone, blots).

mod common;

use common::load;
use scribgen::Config;
use scribgen::evaluate::metrics;

/// A `w` × `h` raster from `f(x, y)`.
fn raster(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Vec<f32> {
    (0..w * h).map(|i| f(i % w, i / w)).collect()
}

#[test]
fn the_tone_measure_is_high_for_shading_that_follows_the_photo_and_low_for_outlines() {
    let (w, h) = (128, 96);
    // A grey ramp, drawn as a ramp of ink (half as dark): it follows.
    let ramp = raster(w, h, |x, _| x as f32 / w as f32);
    let half = raster(w, h, |x, _| 0.5 * x as f32 / w as f32);
    assert!(metrics::tone(&half, &ramp, w, h) > 0.95);
    // Drawn backwards, it is the opposite of the photo.
    let backwards = raster(w, h, |x, _| 1.0 - x as f32 / w as f32);
    assert!(metrics::tone(&backwards, &ramp, w, h) < -0.95);
    // A black disc on white: a filled disc follows it, its outline alone
    // does not (the ink sits on the edge, half outside the dark).
    let r = |x: usize, y: usize| (x as f32 - 64.0).hypot(y as f32 - 48.0);
    let disc = raster(w, h, |x, y| if r(x, y) < 30.0 { 1.0 } else { 0.0 });
    let filled = raster(w, h, |x, y| if r(x, y) < 30.0 { 0.4 } else { 0.0 });
    let outline = raster(w, h, |x, y| {
        if (r(x, y) - 30.0).abs() < 1.0 {
            0.4
        } else {
            0.0
        }
    });
    let (filled, outline) = (
        metrics::tone(&filled, &disc, w, h),
        metrics::tone(&outline, &disc, w, h),
    );
    assert!(filled > 0.95, "filled disc: {filled:.3}");
    assert!(outline < 0.5, "outline: {outline:.3}");
    // Nothing drawn follows nothing.
    assert_eq!(metrics::tone(&vec![0.0; w * h], &disc, w, h), 0.0);
}

#[test]
fn blots_count_dark_cells_only_where_the_photo_is_light() {
    let (w, h) = (64, 64);
    let spot = |x: usize, y: usize| (28..36).contains(&x) && (28..36).contains(&y);
    let ink = raster(w, h, |x, y| if spot(x, y) { 1.0 } else { 0.1 });
    // On a light photo the solid spot is a blot; on a dark one it is tone.
    let light = metrics::tone_blurred(&vec![0.1; w * h], w, h);
    let dark = metrics::tone_blurred(&vec![0.9; w * h], w, h);
    let on_light = metrics::blots(&ink, &light, w, h, 1);
    // The spot holds 64 of the 467 units of ink.
    assert!((on_light - 64.0 / 467.2).abs() < 0.01, "{on_light:.3}");
    assert_eq!(metrics::blots(&ink, &dark, w, h, 1), 0.0);
}

fn tone_drawing(image: &image::DynamicImage, density: f64) -> scribgen::Drawing {
    let mut config = Config::tone();
    config.target.tone.as_mut().unwrap().density = density;
    scribgen::draw(image, &config, &mut |_| {}).unwrap()
}

#[test]
fn the_tone_style_draws_the_dark_masses_that_the_contour_style_leaves_blank() {
    let panda = load("panda.jpg");
    let tone = tone_drawing(&panda, 1.0);
    let contour = scribgen::draw(&panda, &Config::contour(), &mut |_| {}).unwrap();
    let (t, c) = (tone.written_quality(), contour.written_quality());
    assert!(t.tone >= 0.85, "tone style: tone {:.3}", t.tone);
    assert!(c.tone < 0.3, "contour style: tone {:.3}", c.tone);
    // The features stay drawn, and no ink piles on the light fur.
    assert!(t.edge_coverage >= c.edge_coverage - 0.03);
    assert!(t.blots <= 0.05, "blots {:.3}", t.blots);
    // The black fur is shaded: most of the ink is the meander's.
    assert!(!tone.shading[0].is_empty());
    assert!(tone.document.pen_down_mm() > 3.0 * contour.document.pen_down_mm());
}

#[test]
fn ink_grows_with_the_density_setting() {
    let camera = load("camera.png");
    let ink: Vec<f64> = [0.5, 1.0, 2.0]
        .iter()
        .map(|&d| tone_drawing(&camera, d).document.pen_down_mm())
        .collect();
    assert!(
        ink[0] * 1.2 < ink[1] && ink[1] * 1.2 < ink[2],
        "pen-down mm at density 0.5, 1, 2: {ink:?}"
    );
}

#[test]
fn small_bright_spots_on_a_dark_ground_get_no_blot() {
    // A night sky: dark, with a few small bright stars, each ringed by a
    // contour the line must draw without piling ink on the star.
    let stars = [(20, 30), (70, 20), (110, 60), (40, 90), (90, 100)];
    let sky = image::GrayImage::from_fn(128, 128, |x, y| {
        let star = stars
            .iter()
            .any(|&(sx, sy)| (x as i32 - sx).pow(2) + (y as i32 - sy).pow(2) <= 4);
        image::Luma([if star { 255 } else { 40 }])
    });
    let d = tone_drawing(&image::DynamicImage::ImageLuma8(sky), 1.0);
    let q = d.written_quality();
    assert!(q.blots <= 0.05, "blots {:.3}", q.blots);
    // The sky is shaded and the stars stay light: the ink over each star
    // is well under the sky's.
    let (w, h) = (d.target.width(), d.target.height());
    let scale = w as f64 / 128.0;
    let sky_ink = d.darkness.iter().sum::<f32>() / (w * h) as f32;
    assert!(sky_ink > 0.3, "sky {sky_ink:.2}");
    for (sx, sy) in stars {
        let (cx, cy) = ((sx as f64 * scale) as usize, (sy as f64 * scale) as usize);
        let around: Vec<f32> = (cy - 1..=cy + 1)
            .flat_map(|y| (cx - 1..=cx + 1).map(move |x| (x, y)))
            .map(|(x, y)| d.darkness[y * w + x])
            .collect();
        let star_ink = around.iter().sum::<f32>() / around.len() as f32;
        assert!(
            star_ink < sky_ink / 2.0,
            "star at {sx},{sy}: {star_ink:.2}, sky {sky_ink:.2}"
        );
    }
}

#[test]
fn the_shading_lifts_the_pen_between_regions_and_follows_the_pen() {
    let image = load("chelsea.png");
    let draw = |pen_width_mm: f64| {
        let config = Config {
            pen_width_mm,
            ..Config::tone()
        };
        scribgen::draw(&image, &config, &mut |_| {}).unwrap()
    };
    let (thin, wide) = (draw(0.3), draw(0.6));
    // Inside a stroke of the meander no step is longer than a few of its
    // spacings, far below the pen-up jump.
    let jump = Config::tone().max_jump_mm.unwrap() / thin.layout.mm_per_px();
    let longest = thin.shading[0]
        .iter()
        .flat_map(|s| s.windows(2).map(|w| w[0].distance(w[1])))
        .fold(0.0, f64::max);
    assert!(longest < jump / 2.0, "longest step {longest:.2} px");
    // A pen twice as wide covers the same share of paper with about half
    // the line.
    let length = |d: &scribgen::Drawing| -> f64 {
        d.shading[0]
            .iter()
            .flat_map(|s| s.windows(2).map(|w| w[0].distance(w[1])))
            .sum()
    };
    let ratio = length(&thin) / length(&wide);
    assert!(
        (1.6..2.5).contains(&ratio),
        "thin / wide shading {ratio:.2}"
    );
}

#[test]
fn a_tone_drawing_is_the_same_bytes_on_every_run() {
    let image = load("horse.png");
    let config = Config {
        points: 2000,
        ..Config::tone()
    };
    let svg = || {
        let d = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
        scribgen::output::svg::to_svg(&d.document)
    };
    assert_eq!(svg(), svg());
}

/// The signed turn of each stroke from the one before, for the strokes
/// of `points` shorter than `jump` (the pen down).
fn turns(points: &[kurbo::Point], jump: f64) -> Vec<f64> {
    points
        .windows(3)
        .filter(|w| w[0].distance(w[1]) <= jump && w[1].distance(w[2]) <= jump)
        .map(|w| {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            a.cross(b).atan2(a.dot(b))
        })
        .collect()
}

#[test]
fn the_curl_coils_the_line_in_loops() {
    // Without the curl the line wanders, turning left and right about as
    // often; with it, it keeps turning one way, and by about 50° a stroke.
    // Short strokes and no lookahead, as the optimiser's shading of rounds
    // 24 to 27 drew them.
    let image = load("panda.jpg");
    let run = |curl: f64| {
        let config = Config {
            curl,
            points: 4000,
            lookahead: 0.0,
            max_step_mm: Some(2.5),
            ..Config::contour()
        };
        let d = scribgen::draw(&image, &config, &mut |_| {}).unwrap();
        let jump = config.max_jump_mm.unwrap() / d.layout.mm_per_px();
        turns(&d.runs[0].points, jump)
    };
    let same_way = |t: &[f64]| {
        let kept = t.windows(2).filter(|w| w[0] * w[1] > 0.0).count();
        kept as f64 / (t.len() - 1) as f64
    };
    let (wander, coil) = (run(0.0), run(1.0));
    // On the contour demand (the tone style's shading is the meander's
    // now) the effect is smaller than on the optimiser's old shading
    // (+0.2), but clear.
    assert!(
        same_way(&coil) > same_way(&wander) + 0.08,
        "turns kept in one sense: {:.2} with the curl, {:.2} without",
        same_way(&coil),
        same_way(&wander)
    );
    let median = |t: &[f64]| {
        let mut a: Vec<f64> = t.iter().map(|x| x.abs()).collect();
        a.sort_by(f64::total_cmp);
        a[a.len() / 2]
    };
    assert!(
        (median(&coil) - 0.87).abs() < 0.35,
        "median turn {:.2}",
        median(&coil)
    );
}

#[test]
fn the_tone_preset_spells_out_the_tone_style() {
    let preset = Config::from_file(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/presets/tone.toml"
        )),
        None,
    )
    .unwrap();
    assert_eq!(preset, Config::tone());
}

#[test]
fn the_contour_and_paper_styles_keep_their_bytes() {
    // The SVGs of camera at each style's defaults, as drawn before the
    // tone style existed (checked against that build's binary when it
    // was added): every setting the tone style brought is left out of
    // the metadata while off, and none changes a drawing without it. On
    // the image's own page, the default page then (A4 since issue 30).
    use sha2::Digest;
    let camera = load("camera.png");
    let on_image_page = |config: Config| Config {
        page: Some(scribgen::PageSize::Image),
        ..config
    };
    for (config, expected) in [
        (
            on_image_page(Config::contour()),
            "e770116f5a57b50c057d2cf7e8f9575871c6a4d6880bd8514aab7c0005686034",
        ),
        (
            on_image_page(Config::paper()),
            "62c0c5da59ff1aabfda53da8cd7a8386238b2cfdf3f8687fd1a4fba9a1b92c4e",
        ),
    ] {
        let d = scribgen::draw(&camera, &config, &mut |_| {}).unwrap();
        let svg = scribgen::output::svg::to_svg(&d.document);
        let digest = sha2::Sha256::digest(svg.as_bytes());
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(hex, expected, "{:?} style", config.style);
    }
}

#[test]
fn a_one_line_tone_drawing_reaches_the_whole_picture() {
    // --max-jump 0: the pen never lifts, so where short strokes only
    // crawl over white paper the line reaches out with a long one; before,
    // it stalled with the astronaut's head undrawn (tone 0.53).
    let config = Config {
        max_jump_mm: None,
        ..Config::tone()
    };
    let d = scribgen::draw(&load("astronaut.png"), &config, &mut |_| {}).unwrap();
    assert_eq!(d.document.path_count(), 1);
    let q = d.written_quality();
    assert!(q.tone > 0.8, "tone {:.3}", q.tone);
}
