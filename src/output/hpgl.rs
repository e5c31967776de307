//! HP-GL for pen plotters (HP 7475A and kin, Roland DXY): `IN;`, the
//! paper's `PS`, the profile's `VS`, then per pen `SP n;` and for each stroke
//! `PU start; PD p1,p2,…;` (many pairs per `PD`, since plotter buffers are
//! small), a final `PU` to the park position and `SP0;` to put the pen away.
//! One command per line: plotters skip the line breaks, people can read it.
//!
//! Coordinates are whole plotter units. Relative output (`PR`) rounds every
//! point to the grid before differencing, so the pen never drifts; each pen's
//! first move and the park move are absolute (`PA`), so no relative move
//! depends on where a pen change or the last stroke left the pen.

use super::plot::{PlotOptions, Stroke, pen_slot, place};
use crate::Error;
use crate::document::Document;
use crate::profile::{Language, Paper, Profile};
use kurbo::Point;
use std::fmt::Write;

/// The document as an HP-GL program for `profile` on `paper`.
///
/// ```
/// use scribgen::{document, output, profile::Profile};
/// let doc = document::Document {
///     width_mm: 297.0,
///     height_mm: 210.0,
///     layers: vec![document::Layer {
///         pen: document::Pen { number: 2, color: "red".into(), width_mm: 0.5 },
///         paths: vec![document::polyline(&[(30.0, 30.0).into(), (100.0, 80.0).into()])],
///     }],
///     frame: kurbo::Affine::IDENTITY,
///     metadata: Vec::new(),
/// };
/// let profile = Profile::builtin("hp7475a").unwrap();
/// let paper = profile.paper("a4").unwrap();
/// let hpgl = output::hpgl::to_hpgl(&doc, &profile, paper, &Default::default()).unwrap();
/// assert!(hpgl.starts_with("IN;") && hpgl.contains("SP2;") && hpgl.ends_with("SP0;\n"));
/// ```
pub fn to_hpgl(
    doc: &Document,
    profile: &Profile,
    paper: &Paper,
    options: &PlotOptions,
) -> Result<String, Error> {
    if profile.language != Language::Hpgl {
        return Err(Error::usage(format!(
            "plotter profile '{}' speaks G-code, not HP-GL: write a .gcode file or choose an HP-GL profile",
            profile.name
        )));
    }
    let placed = place(doc, profile, paper, options, 1.0)?;
    let mut out = Program::new(options.relative);
    out.command("IN");
    if let Some(ps) = paper.ps {
        out.command(&format!("PS{ps}"));
    }
    if let Some(vs) = profile.velocity.vs {
        out.command(&format!("VS{vs}"));
    }
    if !options.relative {
        out.command("PA");
    }
    let mut slot = None;
    for Stroke { pen, points } in &placed.strokes {
        let wanted = pen_slot(*pen, profile);
        if slot != Some(wanted) {
            out.command(&format!("SP{wanted}"));
            out.lose_place();
            slot = Some(wanted);
        }
        out.pen_up_to(points[0]);
        out.pen_down_through(&points[1..]);
    }
    match placed.park {
        Some(park) => out.park(park),
        None => out.command("PU"),
    }
    out.command("SP0");
    Ok(out.text)
}

/// HP-GL text and where the pen is, for relative moves.
struct Program {
    text: String,
    relative: bool,
    /// The pen position, in units; `None` until an absolute move fixes it.
    at: Option<(i64, i64)>,
}

impl Program {
    fn new(relative: bool) -> Self {
        Self {
            text: String::new(),
            relative,
            at: None,
        }
    }

    fn command(&mut self, command: &str) {
        self.text.push_str(command);
        self.text.push_str(";\n");
    }

    /// Makes the next relative move absolute.
    fn lose_place(&mut self) {
        self.at = None;
    }

    fn pen_up_to(&mut self, p: Point) {
        let q = units(p);
        match (self.relative, self.at) {
            (true, Some(from)) => self.command(&format!("PU{},{}", q.0 - from.0, q.1 - from.1)),
            (true, None) => {
                self.command("PA");
                self.command(&format!("PU{},{}", q.0, q.1));
                self.command("PR");
            }
            (false, _) => self.command(&format!("PU{},{}", q.0, q.1)),
        }
        self.at = Some(q);
    }

    /// The last move, absolute: wherever the pen is, it goes to `p`.
    fn park(&mut self, p: Point) {
        if self.relative {
            self.command("PA");
        }
        let q = units(p);
        self.command(&format!("PU{},{}", q.0, q.1));
    }

    /// `PD` through `points`; with none, `PD;` marks a dot where the pen is.
    fn pen_down_through(&mut self, points: &[Point]) {
        let mut command = String::from("PD");
        for (i, &p) in points.iter().enumerate() {
            let q = units(p);
            let (x, y) = match (self.relative, self.at) {
                (true, Some(from)) => (q.0 - from.0, q.1 - from.1),
                _ => q,
            };
            if i > 0 {
                command.push(',');
            }
            let _ = write!(command, "{x},{y}");
            self.at = Some(q);
        }
        self.command(&command);
    }
}

/// A point already on the unit grid, as integers.
fn units(p: Point) -> (i64, i64) {
    (p.x.round() as i64, p.y.round() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::polyline;
    use crate::output::plot::PlotterFrame;
    use crate::output::plot::fixtures::{pen, random_drawing, tiny};
    use crate::read::hpgl::read_hpgl;
    use kurbo::Size;
    use rand::{RngExt, SeedableRng};

    fn hp7475a() -> Profile {
        Profile::builtin("hp7475a").unwrap()
    }

    fn relative() -> PlotOptions {
        PlotOptions {
            relative: true,
            flatten_mm: 1.0,
            ..PlotOptions::default()
        }
    }

    #[test]
    fn golden_absolute() {
        let hp = Profile::builtin("hp7550a").unwrap();
        let options = PlotOptions {
            flatten_mm: 1.0,
            ..PlotOptions::default()
        };
        let out = to_hpgl(&tiny(297.0, 210.0), &hp, hp.paper("a4").unwrap(), &options).unwrap();
        assert_eq!(out, include_str!("../../tests/golden/tiny-hp7550a-a4.hpgl"));
    }

    #[test]
    fn golden_relative() {
        let hp = Profile::builtin("hp7550a").unwrap();
        let out = to_hpgl(
            &tiny(297.0, 210.0),
            &hp,
            hp.paper("a4").unwrap(),
            &relative(),
        )
        .unwrap();
        assert_eq!(
            out,
            include_str!("../../tests/golden/tiny-hp7550a-a4-relative.hpgl")
        );
    }

    #[test]
    fn relative_output_lands_exactly_where_absolute_does() {
        let hp = hp7475a();
        let a3 = hp.paper("a3").unwrap();
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(7);
        let line: Vec<Point> = (0..500)
            .map(|_| Point::new(rng.random_range(20.0..400.0), rng.random_range(20.0..270.0)))
            .collect();
        let mut doc = tiny(420.0, 297.0);
        doc.layers[0].paths.push(polyline(&line));
        let absolute = PlotOptions {
            flatten_mm: 1.0,
            ..PlotOptions::default()
        };
        let a = read_hpgl(&to_hpgl(&doc, &hp, a3, &absolute).unwrap()).unwrap();
        let r = read_hpgl(&to_hpgl(&doc, &hp, a3, &relative()).unwrap()).unwrap();
        assert_eq!(a, r);
    }

    #[test]
    fn pens_wrap_at_the_profile_pen_count() {
        let hp = hp7475a();
        let mut doc = tiny(297.0, 210.0);
        doc.layers[1].pen = pen(7);
        let out = to_hpgl(&doc, &hp, hp.paper("a4").unwrap(), &PlotOptions::default()).unwrap();
        // Pen 7 on a 6-pen plotter is pen 1 again, which is already in hand.
        assert_eq!(out.matches("SP").count(), 2, "{out}");
        assert!(out.contains("SP1;") && out.ends_with("SP0;\n"));
        doc.layers[1].pen = pen(0);
        let e = to_hpgl(&doc, &hp, hp.paper("a4").unwrap(), &PlotOptions::default()).unwrap_err();
        assert!(e.message.contains("layer 2 has pen number 0"), "{e}");
    }

    #[test]
    fn header_and_park_follow_the_paper() {
        let hp = hp7475a();
        let out = to_hpgl(
            &tiny(420.0, 297.0),
            &hp,
            hp.paper("a3").unwrap(),
            &PlotOptions::default(),
        )
        .unwrap();
        assert!(out.starts_with("IN;\nPS0;\nVS20;\nPA;\nSP1;\n"), "{out}");
        assert!(out.ends_with("PU0,11040;\nSP0;\n"), "{out}");
        let a3 = hp.paper("a3").unwrap();
        let out = to_hpgl(&tiny(420.0, 297.0), &hp, a3, &relative()).unwrap();
        // Relative output parks absolute, whatever the pen's last move was.
        assert!(out.ends_with("\nPA;\nPU0,11040;\nSP0;\n"), "{out}");
        let hp7550 = Profile::builtin("hp7550a").unwrap();
        let out = to_hpgl(
            &tiny(297.0, 210.0),
            &hp7550,
            hp7550.paper("a4").unwrap(),
            &relative(),
        )
        .unwrap();
        // The 7550A's papers have no park position: the pen lifts where it is.
        assert!(out.ends_with("PU;\nSP0;\n"), "{out}");
    }

    #[test]
    fn gcode_profiles_are_refused() {
        let grbl = Profile::builtin("grbl-pen").unwrap();
        let e = to_hpgl(
            &tiny(300.0, 200.0),
            &grbl,
            grbl.paper("bed").unwrap(),
            &PlotOptions::default(),
        )
        .unwrap_err();
        assert!(e.message.contains("speaks G-code"), "{e}");
    }

    #[test]
    fn every_written_coordinate_lies_in_the_range() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(2024);
        let profiles: Vec<Profile> = crate::profile::builtin_names()
            .into_iter()
            .map(|n| Profile::builtin(n).unwrap())
            .filter(|p| p.language == Language::Hpgl)
            .collect();
        let (mut refused, mut fitted) = (0, 0);
        for case in 0..300 {
            let profile = &profiles[rng.random_range(0..profiles.len())];
            let paper = &profile.papers[rng.random_range(0..profile.papers.len())];
            let [w, h] = paper.size_mm;
            let (w, h) = if rng.random_bool(0.5) { (w, h) } else { (h, w) };
            let margin = rng.random_range(0.0..40.0);
            let options = PlotOptions {
                relative: rng.random_bool(0.5),
                flatten_mm: rng.random_range(0.05..1.0),
                fit_plottable: rng.random_bool(0.5),
            };
            let doc = random_drawing(&mut rng, w, h, margin);
            match to_hpgl(&doc, profile, paper, &options) {
                Ok(text) => {
                    if options.fit_plottable {
                        fitted += 1;
                    }
                    let plot = read_hpgl(&text).unwrap();
                    let reach = plot.reach.expect("the pen moves");
                    assert!(
                        reach.x0 >= paper.x_range[0]
                            && reach.x1 <= paper.x_range[1]
                            && reach.y0 >= paper.y_range[0]
                            && reach.y1 <= paper.y_range[1],
                        "case {case}: {} {} reaches {reach:?}",
                        profile.name,
                        paper.name
                    );
                    if !options.fit_plottable {
                        // Unfitted output is the drawing itself, to the grid.
                        let frame = PlotterFrame::new(profile, paper, Size::new(w, h));
                        let first = frame.plotter_to_mm() * plot.strokes[0].points[0];
                        let start = crate::document::first_point(&doc.layers[0].paths[0]).unwrap();
                        assert!(first.distance(start) <= profile.unit_mm, "case {case}");
                    }
                }
                Err(e) => {
                    assert!(!options.fit_plottable, "case {case}: fitting failed: {e}");
                    assert!(e.message.contains("--fit-plottable"), "{e}");
                    refused += 1;
                }
            }
        }
        assert!(
            refused > 20 && fitted > 20,
            "both outcomes exercised: {refused} refused, {fitted} fitted"
        );
    }
}
