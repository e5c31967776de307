//! Colour separation (`--colour separate`): each pen shades its own share of
//! the photo's colours, the layers plotted light to dark, and the colour
//! measure that says how near the drawing's colours are to the photo's.

mod common;

use common::{data, load, refused, scratch_dir, scribgen};
use scribgen::{ColourMode, Config, PenSpec};

const CMYK: &str = "cyan:0.5,magenta:0.5,yellow:0.5,black:0.3";

fn separated(points: usize) -> Config {
    Config {
        points,
        colour: ColourMode::Separate,
        pens: PenSpec::parse_list(CMYK).unwrap(),
        ..Config::default()
    }
}

#[test]
fn a_separated_drawing_has_the_photos_colours_and_one_pen_does_not() {
    let photo = load("coffee.png");
    let colour = scribgen::draw(&photo, &separated(1000), &mut |_| {}).unwrap();
    let mono = Config {
        points: 1000,
        ..Config::default()
    };
    let black = scribgen::draw(&photo, &mono, &mut |_| {}).unwrap();
    let measured = |d: &scribgen::Drawing| {
        let q = d.written_quality();
        (q.colour.unwrap(), q.paper_colour.unwrap())
    };
    let ((separated, paper), (one_pen, same_paper)) = (measured(&colour), measured(&black));
    assert_eq!(paper, same_paper, "blank paper is blank paper");
    assert!(
        separated < 0.5 * paper && separated < 0.8 * one_pen,
        "separated {separated:.2}, one black pen {one_pen:.2}, blank paper {paper:.2}"
    );
}

#[test]
fn each_pen_shades_its_share_light_to_dark_and_the_darkest_draws_the_features() {
    let photo = load("coffee.png");
    let drawing = scribgen::draw(&photo, &separated(600), &mut |_| {}).unwrap();
    let layers: Vec<(u32, &str)> = drawing
        .document
        .layers
        .iter()
        .map(|l| (l.pen.number, l.pen.color.as_str()))
        .collect();
    assert_eq!(
        layers,
        [(1, "yellow"), (2, "cyan"), (3, "magenta"), (4, "black")]
    );
    // Every pen has a share of this photo's colours to shade.
    for (k, shading) in drawing.shading.iter().enumerate() {
        assert!(!shading.is_empty(), "layer {k} shades nothing");
    }
    let points: Vec<usize> = drawing.runs.iter().map(|r| r.points.len()).collect();
    assert_eq!(points, [0, 0, 0, 600]);
}

#[test]
fn greys_black_can_make_are_drawn_by_the_black_pen_alone() {
    // Black, a mid grey and white in thirds: the coloured pens may help
    // black make the black (a rich black), never the grey.
    let (w, h) = (180, 120);
    let photo = image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(w, h, |x, _| {
        image::Luma([[0, 160, 255][(3 * x / w) as usize]])
    }));
    let drawing = scribgen::draw(&photo, &separated(300), &mut |_| {}).unwrap();
    let width = drawing.target.width() as f64;
    for (k, shading) in drawing.shading.iter().enumerate().take(3) {
        let past_black = shading
            .iter()
            .flatten()
            .filter(|p| p.x > 0.36 * width)
            .count();
        assert_eq!(past_black, 0, "pen {k} shades the grey");
    }
    let black = &drawing.shading[3];
    let grey = |p: &&kurbo::Point| (0.36 * width..0.63 * width).contains(&p.x);
    assert!(
        black.iter().flatten().filter(grey).count() > 100,
        "black shades the grey"
    );
}

#[test]
fn every_layer_reaches_svg_hpgl_and_gcode_with_its_pen_and_the_same_bytes_on_any_threads() {
    let dir = scratch_dir("colour-outputs");
    let photo = data("coffee.png");
    let run = |threads: &str, stem: &str| {
        let outs: Vec<String> = ["svg", "hpgl", "gcode"]
            .iter()
            .map(|ext| dir.join(format!("{stem}.{ext}")).display().to_string())
            .collect();
        let mut args = vec!["draw", photo.to_str().unwrap(), "--points", "300"];
        args.extend(["--colour", "separate", "--pens", CMYK, "--threads", threads]);
        for out in &outs {
            args.extend(["-o", out.as_str()]);
        }
        let (code, _, err) = scribgen(&args);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("unused"), "every pen has its layer: {err}");
        assert!(
            err.contains("note: the pens are plotted light to dark, one layer each: 1 yellow 0.5 mm, 2 cyan 0.5 mm, 3 magenta 0.5 mm, 4 black 0.3 mm"),
            "{err}"
        );
        assert!(
            err.contains(" · colour ΔE "),
            "the summary says how near: {err}"
        );
        outs.iter()
            .map(|o| std::fs::read_to_string(o).unwrap())
            .collect::<Vec<_>>()
    };
    let one = run("1", "one");
    let two = run("2", "two");
    assert_eq!(one, two, "same bytes on one thread and two");
    let [svg, hpgl, gcode] = &one[..] else {
        unreachable!()
    };
    for (n, colour) in ["yellow", "cyan", "magenta", "black"].iter().enumerate() {
        let label = format!("inkscape:label=\"{} {colour}\"", n + 1);
        assert!(svg.contains(&label), "no layer {label}");
        assert!(hpgl.contains(&format!("SP{};", n + 1)), "no SP{}", n + 1);
    }
    // Translucent inks: crossing colours multiply, in every renderer.
    assert_eq!(svg.matches("mix-blend-mode:multiply").count(), 4);
    for (n, colour) in [
        (2, "cyan 0.5 mm"),
        (3, "magenta 0.5 mm"),
        (4, "black 0.3 mm"),
    ] {
        let pause = format!("M0 ; put in pen {n} {colour}, then resume");
        assert!(gcode.contains(&pause), "no {pause}");
    }
}

#[test]
fn a_separation_needs_pens_and_the_tone_style() {
    let dir = scratch_dir("colour-refusals");
    let photo = data("coffee.png");
    let photo = photo.to_str().unwrap();
    let out = dir.join("x.svg").display().to_string();
    refused(
        &dir,
        &["draw", photo, "-o", &out, "--colour", "separate"],
        2,
        "--colour separate shares the photo among 2 to 8 pens, not 0",
    );
    refused(
        &dir,
        &[
            "draw", photo, "-o", &out, "--colour", "separate", "--pens", CMYK, "--style", "contour",
        ],
        2,
        "use the tone style",
    );
}
