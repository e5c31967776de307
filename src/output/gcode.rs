//! G-code for GRBL-style pen plotters: `G21` (mm) and `G90` (absolute), the
//! profile's header, then for each stroke a `G0` travel, the profile's
//! pen-down lines, `G1` moves at the drawing feed, and its pen-up lines; a
//! final `G0` to the park position and the footer. The pen is lifted before
//! the first move, since a machine may start with it down.
//!
//! GRBL moves `G0` at its own rapid rate but keeps the `F` word as the feed
//! for later `G1`s, so the travel feed rides on each `G0` (for firmwares that
//! honour it) and the drawing feed is restated on each stroke's first `G1`.
//! A G-code pen plotter holds one pen (the profile's pen-up and pen-down
//! lines move it), so wherever the plot changes pen, `M0` pauses it with a
//! comment naming the pen to put in; the header lists the pens when there are
//! several.
//!
//! Coordinates are written on a 0.001 mm grid, inside the bed range only.

use super::plot::{PlotOptions, Stroke, place};
use super::svg::number;
use crate::Error;
use crate::document::Document;
use crate::profile::{Gcode, Language, Paper, Profile};
use kurbo::Point;

/// Grid steps per millimetre.
const STEPS_PER_MM: f64 = 1000.0;

/// The placeholders header and footer templates may use.
pub const PLACEHOLDERS: [&str; 4] = ["profile", "paper", "width_mm", "height_mm"];

/// The document as a G-code program for `profile` on `paper`.
pub fn to_gcode(
    doc: &Document,
    profile: &Profile,
    paper: &Paper,
    options: &PlotOptions,
) -> Result<String, Error> {
    let gcode = match (profile.language, &profile.gcode) {
        (Language::Gcode, Some(gcode)) => gcode,
        _ => {
            return Err(Error::usage(format!(
                "plotter profile '{}' does not speak G-code: write an .hpgl file or choose a G-code profile",
                profile.name
            )));
        }
    };
    if options.relative {
        return Err(Error::usage(
            "relative coordinates are for HP-GL: G-code is written absolute (G90), drop --relative",
        ));
    }
    // The sheet as the profile describes it (a portrait page on a
    // landscape bed is turned onto it).
    // A name is untrusted text (a profile file's): never a line of its
    // own, so that it cannot become a command.
    let values = [
        on_one_line(&profile.name),
        on_one_line(&paper.name),
        number(paper.size_mm[0]),
        number(paper.size_mm[1]),
    ];
    let header = expand(&gcode.header, "header", profile, &values)?;
    let footer = expand(&gcode.footer, "footer", profile, &values)?;
    let placed = place(doc, profile, paper, options, STEPS_PER_MM)?;

    let mut out = Program::default();
    out.lines("G21\nG90");
    out.lines(&header);
    let mut pens: Vec<u32> = placed.strokes.iter().map(|s| s.pen).collect();
    pens.sort_unstable();
    pens.dedup();
    if pens.len() > 1 {
        let list: Vec<String> = pens.iter().map(|&n| describe_pen(doc, n)).collect();
        out.lines(&format!(
            "; pens: {}; start with pen {}",
            list.join(", "),
            placed.strokes[0].pen
        ));
    }
    out.lines(&gcode.pen_up);
    let mut current = None;
    for Stroke { pen, points } in &placed.strokes {
        if current.is_some_and(|c| c != *pen) {
            out.lines(&format!(
                "M0 ; put in pen {}, then resume",
                describe_pen(doc, *pen)
            ));
        }
        current = Some(*pen);
        out.travel(points[0], gcode);
        out.lines(&gcode.pen_down);
        for (i, &p) in points[1..].iter().enumerate() {
            let feed = if i == 0 {
                format!(" F{}", number(gcode.feed_draw))
            } else {
                String::new()
            };
            out.lines(&format!("G1 {}{feed}", xy(p)));
        }
        out.lines(&gcode.pen_up);
    }
    if let Some(park) = placed.park {
        out.travel(park, gcode);
    }
    out.lines(&footer);
    Ok(out.text)
}

/// `text` with every control character (a line break, a carriage return)
/// made a space.
fn on_one_line(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// `template` with each `{name}` replaced by its value (in the order of
/// [`PLACEHOLDERS`]); an unknown or unclosed placeholder is a usage error
/// naming the profile field.
fn expand(
    template: &str,
    field: &str,
    profile: &Profile,
    values: &[String],
) -> Result<String, Error> {
    let bad = |what: String| {
        Error::usage(format!(
            "plotter profile '{}': gcode.{field} {what}: use {}",
            profile.name,
            PLACEHOLDERS.map(|p| format!("{{{p}}}")).join(", ")
        ))
    };
    let mut out = String::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        let close = after
            .find('}')
            .ok_or_else(|| bad(format!("has an unclosed '{{' in '{template}'")))?;
        let name = &after[..close];
        let index = PLACEHOLDERS
            .iter()
            .position(|p| *p == name)
            .ok_or_else(|| bad(format!("uses {{{name}}}, which is not a placeholder")))?;
        out.push_str(&values[index]);
        rest = &after[close + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

#[derive(Default)]
struct Program {
    text: String,
}

impl Program {
    /// Appends `lines` (one or more, `\n`-separated), each trimmed and
    /// ended; blank lines are left out.
    fn lines(&mut self, lines: &str) {
        for line in lines.lines().map(str::trim).filter(|l| !l.is_empty()) {
            self.text.push_str(line);
            self.text.push('\n');
        }
    }

    fn travel(&mut self, p: Point, gcode: &Gcode) {
        self.lines(&format!("G0 {} F{}", xy(p), number(gcode.feed_travel)));
    }
}

/// Pen `number` as the document has it: `2 #c02020 0.5 mm`.
fn describe_pen(doc: &Document, number: u32) -> String {
    match doc.layers.iter().find(|l| l.pen.number == number) {
        Some(layer) => format!(
            "{number} {} {} mm",
            layer.pen.color,
            number_mm(layer.pen.width_mm)
        ),
        None => number.to_string(),
    }
}

/// A width for people: at most two decimals.
fn number_mm(mm: f64) -> String {
    number((mm * 100.0).round() / 100.0)
}

fn xy(p: Point) -> String {
    format!("X{} Y{}", number(p.x), number(p.y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::Pen;
    use crate::output::plot::fixtures::{pen, random_drawing, tiny};
    use rand::{RngExt, SeedableRng};

    fn grbl() -> Profile {
        Profile::builtin("grbl-pen").unwrap()
    }

    fn coarse() -> PlotOptions {
        PlotOptions {
            flatten_mm: 1.0,
            ..PlotOptions::default()
        }
    }

    #[test]
    fn golden_gcode() {
        let grbl = grbl();
        let out = to_gcode(
            &tiny(148.0, 105.0),
            &grbl,
            grbl.paper("a6").unwrap(),
            &coarse(),
        )
        .unwrap();
        assert_eq!(
            out,
            include_str!("../../tests/golden/tiny-grbl-pen-a6.gcode")
        );
    }

    /// Every X/Y value of every G0/G1 line.
    fn coordinates(text: &str) -> Vec<(f64, f64)> {
        text.lines()
            .filter(|l| l.starts_with("G0 ") || l.starts_with("G1 "))
            .map(|l| {
                let word = |axis: char| {
                    l.split(' ')
                        .find_map(|w| w.strip_prefix(axis))
                        .and_then(|v| v.parse::<f64>().ok())
                        .unwrap_or_else(|| panic!("no {axis} in {l}"))
                };
                (word('X'), word('Y'))
            })
            .collect()
    }

    #[test]
    fn every_written_coordinate_lies_on_the_bed() {
        let grbl = grbl();
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(99);
        let (mut refused, mut written) = (0, 0);
        for case in 0..200 {
            let paper = &grbl.papers[rng.random_range(0..grbl.papers.len())];
            let [w, h] = paper.size_mm;
            let (w, h) = if rng.random_bool(0.5) { (w, h) } else { (h, w) };
            // Negative margins draw past the page edge, beyond the bed.
            let margin = rng.random_range(-10.0..10.0);
            let doc = random_drawing(&mut rng, w, h, margin);
            let options = PlotOptions {
                fit_plottable: rng.random_bool(0.5),
                ..PlotOptions::default()
            };
            match to_gcode(&doc, &grbl, paper, &options) {
                Ok(text) => {
                    written += 1;
                    for (x, y) in coordinates(&text) {
                        assert!(
                            (paper.x_range[0]..=paper.x_range[1]).contains(&x)
                                && (paper.y_range[0]..=paper.y_range[1]).contains(&y),
                            "case {case}: {} ({x}, {y})",
                            paper.name
                        );
                    }
                }
                Err(e) => {
                    assert!(!options.fit_plottable, "case {case}: {e}");
                    assert!(e.message.contains("--fit-plottable"), "{e}");
                    refused += 1;
                }
            }
        }
        assert!(
            refused > 10 && written > 10,
            "{refused} refused, {written} written"
        );
    }

    #[test]
    fn out_of_bed_is_refused_and_fitting_fits() {
        let grbl = grbl();
        let a6 = grbl.paper("a6").unwrap();
        // A page larger than the paper, drawn to its corners.
        let mut doc = tiny(200.0, 120.0);
        doc.layers[0].paths.push(crate::document::polyline(&[
            Point::new(0.0, 0.0),
            Point::new(200.0, 120.0),
        ]));
        let e = to_gcode(&doc, &grbl, a6, &coarse()).unwrap_err();
        // x reaches 200 on a 148 mm range; y reaches 120 on a 105 mm one.
        assert!(e.message.contains("52.00 mm past the right edge"), "{e}");
        assert!(e.message.contains("15.00 mm past the bottom edge"), "{e}");
        let fit = PlotOptions {
            fit_plottable: true,
            ..coarse()
        };
        let text = to_gcode(&doc, &grbl, a6, &fit).unwrap();
        let coords = coordinates(&text);
        assert!(coords.iter().any(|&(x, _)| x == 148.0) && coords.iter().any(|&(x, _)| x == 0.0));
        assert!(
            coords
                .iter()
                .all(|&(x, y)| (0.0..=148.0).contains(&x) && (0.0..=105.0).contains(&y))
        );
    }

    /// A G-code machine holds one pen: every change of pen pauses the plot,
    /// whatever the profile's pen count, naming the pen to put in.
    #[test]
    fn pen_changes_pause_wherever_the_pen_changes() {
        for pens in [1, 2] {
            let mut profile = grbl();
            profile.pens = pens;
            let mut doc = tiny(148.0, 105.0);
            doc.layers[1].pen = Pen {
                number: 3,
                color: "#c02020".into(),
                width_mm: 0.5,
            };
            let out = to_gcode(&doc, &profile, profile.paper("a6").unwrap(), &coarse()).unwrap();
            assert_eq!(out.matches("\nM0").count(), 1, "{out}");
            assert!(
                out.contains("M0 ; put in pen 3 #c02020 0.5 mm, then resume"),
                "{out}"
            );
            assert!(
                out.contains("; pens: 1 black 0.3 mm, 3 #c02020 0.5 mm; start with pen 1"),
                "{out}"
            );
            // The pause comes after the last stroke of pen 1 is lifted and
            // before the first travel of pen 3.
            let m0 = out.find("M0").unwrap();
            let before = &out[..m0];
            assert!(before.trim_end().ends_with("G4 P0.15"), "{out}");
            assert!(
                out[m0..].lines().nth(1).unwrap().starts_with("G0 "),
                "{out}"
            );
        }
        // One pen throughout: no pause, no pen list.
        let mut doc = tiny(148.0, 105.0);
        doc.layers[1].pen = pen(1);
        let out = to_gcode(&doc, &grbl(), grbl().paper("a6").unwrap(), &coarse()).unwrap();
        assert!(!out.contains("M0") && !out.contains("; pens:"), "{out}");
    }

    /// The header names the bed as the profile describes it, even when a
    /// portrait page is turned onto it.
    #[test]
    fn the_header_names_the_bed_not_the_turned_page() {
        let grbl = grbl();
        let out = to_gcode(
            &tiny(200.0, 300.0),
            &grbl,
            grbl.paper("bed").unwrap(),
            &coarse(),
        )
        .unwrap();
        assert!(
            out.contains("; grbl-pen, paper bed (300 x 200 mm)"),
            "{out}"
        );
    }

    /// Issue 29.18: a name holding a line break became a G-code line of
    /// its own (`G0 X9999 Y9999`, off the bed).
    #[test]
    fn a_name_never_becomes_a_line_of_its_own() {
        let mut hostile = grbl();
        hostile.name = "grbl\nG0 X9999 Y9999\r".into();
        let out = to_gcode(
            &tiny(148.0, 105.0),
            &hostile,
            hostile.paper("a6").unwrap(),
            &coarse(),
        )
        .unwrap();
        assert!(
            !out.lines()
                .any(|line| line.trim_start().starts_with("G0 X9999")),
            "{out}"
        );
        assert!(out.contains("; grbl G0 X9999 Y9999 , paper"), "{out}");
    }

    #[test]
    fn templates_name_bad_placeholders() {
        let mut bad = grbl();
        bad.gcode.as_mut().unwrap().footer = "; done with {pen}".into();
        let e = to_gcode(
            &tiny(148.0, 105.0),
            &bad,
            bad.paper("a6").unwrap(),
            &coarse(),
        )
        .unwrap_err();
        assert!(
            e.message.contains("gcode.footer uses {pen}, which is not a placeholder: use {profile}, {paper}, {width_mm}, {height_mm}"),
            "{e}"
        );
        bad.gcode.as_mut().unwrap().header = "; {paper".into();
        let e = to_gcode(
            &tiny(148.0, 105.0),
            &bad,
            bad.paper("a6").unwrap(),
            &coarse(),
        )
        .unwrap_err();
        assert!(
            e.message.contains("gcode.header has an unclosed '{'"),
            "{e}"
        );
    }

    #[test]
    fn wrong_language_and_relative_are_refused() {
        let hp = Profile::builtin("hp7475a").unwrap();
        let e = to_gcode(&tiny(297.0, 210.0), &hp, hp.paper("a4").unwrap(), &coarse()).unwrap_err();
        assert!(e.message.contains("does not speak G-code"), "{e}");
        let grbl = grbl();
        let relative = PlotOptions {
            relative: true,
            ..coarse()
        };
        let e = to_gcode(
            &tiny(148.0, 105.0),
            &grbl,
            grbl.paper("a6").unwrap(),
            &relative,
        )
        .unwrap_err();
        assert!(e.message.contains("drop --relative"), "{e}");
    }
}
