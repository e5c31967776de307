//! A small HP-GL interpreter: what a plotter would draw from a file, as pen
//! strokes in plotter units, and those strokes back on the page as a
//! [`Document`], so a written file can be rendered and compared with the
//! drawing it came from (by `scribgen eval` and the tests).
//!
//! It knows the commands pen plotting uses (`IN DF PS VS SP PU PD PA PR`),
//! skips labels (`LB…ETX`) and other commands up to their `;`, and reports a
//! malformed file with the byte offset of the problem instead of guessing.

use crate::Error;
use crate::document::{Document, Layer, Pen, polyline};
use crate::output::plot::{PlotterFrame, Stroke};
use kurbo::{Affine, Point, Rect};

/// What an HP-GL program draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Plot {
    /// Pen-down strokes in plotting order; `pen` is the selected pen (0
    /// before any `SP`).
    pub strokes: Vec<Stroke>,
    /// The box around every position the pen was sent to, up or down
    /// (`None` when it never moved or went down).
    pub reach: Option<Rect>,
}

/// The largest number an HP-GL/2 command may carry (2^30).
pub const MAX_COORDINATE: f64 = 1_073_741_824.0;

/// Most points (pen positions while drawing) a program may draw, far
/// beyond any scribgen plot (a 50 000-point drawing flattened at the
/// default 0.1 mm has a few hundred thousand). Each point costs about 250
/// bytes on its way through `eval` (measured: 3 M points, 759 MB), so this
/// bounds it near 250 MB.
pub const MAX_POINTS: usize = 1_000_000;
/// Most pen-down strokes a program may draw: each becomes a path to render,
/// about 1 KB each through the SVG renderer (measured: 200 000 strokes,
/// 211 MB peak for `eval`).
pub const MAX_STROKES: usize = 200_000;

/// ETX, the default label terminator.
const ETX: u8 = 0x03;
/// ESC, which starts device-control sequences.
const ESC: u8 = 0x1b;

/// Interprets `text`; a malformed program is a runtime error naming the byte
/// offset. Device-control sequences (`ESC.(`, `ESC.I81;;17:`, PCL's `ESC E`
/// and `ESC%-1B`), common in real 7475A files, are accepted and ignored,
/// and `DT` changes the label terminator as plotters do.
pub fn read_hpgl(text: &str) -> Result<Plot, Error> {
    let mut parser = Parser {
        bytes: text.as_bytes(),
        pos: 0,
        terminator: ETX,
    };
    let mut pen = PenState::default();
    while let Some(start) = parser.next_command_start() {
        if parser.peek() == Some(ESC) {
            parser.skip_escape(start)?;
            continue;
        }
        let mnemonic = parser.mnemonic(start)?;
        match &mnemonic {
            b"LB" => parser.skip_label(start)?,
            b"DT" => parser.label_terminator(),
            b"IN" | b"DF" | b"PS" | b"VS" | b"SP" | b"PU" | b"PD" | b"PA" | b"PR" => {
                let params = parser.numbers(start)?;
                pen.apply(&mnemonic, &params)
                    .map_err(|problem| malformed(start, &problem))?;
                if pen.points > MAX_POINTS || pen.strokes.len() > MAX_STROKES {
                    return Err(Error::runtime(format!(
                        "the HP-GL file draws more than {MAX_POINTS} points or {MAX_STROKES} strokes, more than scribgen reads: is it a plot?"
                    )));
                }
            }
            _ => parser.skip_to_terminator(),
        }
    }
    pen.lift();
    Ok(Plot {
        strokes: pen.strokes,
        reach: pen.reach,
    })
}

/// `strokes` on the page through `frame`'s inverse, one layer per pen in
/// order of first use. HP-GL carries no colours or widths: every pen is
/// drawn black at `pen_width_mm`, which is what coverage comparisons need.
/// The document's raster frame is the identity (1 px = 1 mm).
pub fn to_document(strokes: &[Stroke], frame: &PlotterFrame, pen_width_mm: f64) -> Document {
    let to_mm = frame.plotter_to_mm();
    let mut layers: Vec<Layer> = Vec::new();
    for stroke in strokes {
        let mut points: Vec<Point> = stroke.points.iter().map(|&p| to_mm * p).collect();
        if points.len() == 1 {
            // A dot: a zero-length segment, drawn by the round cap.
            points.push(points[0]);
        }
        let index = match layers.iter().position(|l| l.pen.number == stroke.pen) {
            Some(i) => i,
            None => {
                layers.push(Layer {
                    pen: Pen {
                        number: stroke.pen,
                        color: "black".into(),
                        width_mm: pen_width_mm,
                    },
                    paths: Vec::new(),
                });
                layers.len() - 1
            }
        };
        layers[index].paths.push(polyline(&points));
    }
    Document {
        width_mm: frame.page_mm.width,
        height_mm: frame.page_mm.height,
        layers,
        frame: Affine::IDENTITY,
        metadata: Vec::new(),
    }
}

fn malformed(offset: usize, problem: &str) -> Error {
    Error::runtime(format!(
        "malformed HP-GL at byte {offset}: {problem}; the file is damaged or not HP-GL"
    ))
}

/// The plotter's state while interpreting.
#[derive(Default)]
struct PenState {
    at: Point,
    down: bool,
    relative: bool,
    pen: u32,
    /// The stroke being drawn while the pen is down.
    current: Vec<Point>,
    strokes: Vec<Stroke>,
    reach: Option<Rect>,
    /// Points drawn so far, over all strokes.
    points: usize,
}

impl PenState {
    fn apply(&mut self, mnemonic: &[u8; 2], params: &[f64]) -> Result<(), String> {
        let name = String::from_utf8_lossy(mnemonic);
        match mnemonic {
            b"IN" => {
                self.lift();
                self.relative = false;
            }
            b"DF" => self.relative = false,
            b"SP" => {
                self.lift();
                self.pen = match params {
                    [] => 0,
                    [n] if n.fract() == 0.0 && (0.0..=255.0).contains(n) => *n as u32,
                    [n] => return Err(format!("SP{n} is not a pen number (0 to 255)")),
                    _ => return Err("SP takes one pen number".into()),
                };
            }
            b"PU" => {
                self.lift();
                self.moves(&name, params)?;
            }
            b"PD" => {
                if !self.down {
                    self.down = true;
                    self.current = vec![self.at];
                    self.reach(self.at);
                }
                self.moves(&name, params)?;
            }
            b"PA" => {
                self.relative = false;
                self.moves(&name, params)?;
            }
            b"PR" => {
                self.relative = true;
                self.moves(&name, params)?;
            }
            // PS and VS change nothing that is drawn.
            _ => {}
        }
        Ok(())
    }

    /// Moves through coordinate pairs, drawing when the pen is down.
    fn moves(&mut self, name: &str, params: &[f64]) -> Result<(), String> {
        if !params.len().is_multiple_of(2) {
            return Err(format!(
                "{name} has {} numbers; coordinates come in x,y pairs",
                params.len()
            ));
        }
        for pair in params.chunks_exact(2) {
            let p = Point::new(pair[0], pair[1]);
            self.at = if self.relative {
                self.at + p.to_vec2()
            } else {
                p
            };
            self.reach(self.at);
            if self.down {
                self.current.push(self.at);
                self.points += 1;
            }
        }
        Ok(())
    }

    fn reach(&mut self, p: Point) {
        let dot = Rect::from_points(p, p);
        self.reach = Some(self.reach.map_or(dot, |r| r.union_pt(p)));
    }

    /// Lifts the pen, ending the stroke being drawn.
    fn lift(&mut self) {
        if self.down {
            let mut points = std::mem::take(&mut self.current);
            // Kept exactly sized: a stroke costs its points, not the slack.
            points.shrink_to_fit();
            self.points += 1;
            self.strokes.push(Stroke {
                pen: self.pen,
                points,
            });
        }
        self.down = false;
    }
}

struct Parser<'a> {
    bytes: &'a [u8],
    pos: usize,
    /// The byte that ends a label (`DT` changes it).
    terminator: u8,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }

    /// Skips separators; the offset of the next command, if any.
    fn next_command_start(&mut self) -> Option<usize> {
        while let Some(b) = self.peek() {
            if b.is_ascii_whitespace() || b == b';' {
                self.pos += 1;
            } else {
                return Some(self.pos);
            }
        }
        None
    }

    /// The two letters of the command at `start`, upper-cased.
    fn mnemonic(&mut self, start: usize) -> Result<[u8; 2], Error> {
        let letter = |b: Option<u8>| b.filter(u8::is_ascii_alphabetic);
        let Some(first) = letter(self.peek()) else {
            return Err(malformed(
                start,
                &format!(
                    "expected a two-letter command, found {}",
                    describe(self.peek())
                ),
            ));
        };
        self.pos += 1;
        let Some(second) = letter(self.peek()) else {
            return Err(malformed(
                start,
                &format!(
                    "command '{}' has one letter, then {}",
                    first as char,
                    describe(self.peek())
                ),
            ));
        };
        self.pos += 1;
        Ok([first.to_ascii_uppercase(), second.to_ascii_uppercase()])
    }

    /// Numeric parameters, up to a `;` (consumed), the next command or the
    /// end, separated by commas or spaces.
    fn numbers(&mut self, start: usize) -> Result<Vec<f64>, Error> {
        let mut values = Vec::new();
        loop {
            match self.peek() {
                None => return Ok(values),
                Some(b';') => {
                    self.pos += 1;
                    return Ok(values);
                }
                Some(b) if b.is_ascii_alphabetic() => return Ok(values),
                Some(b) if b == b',' || b.is_ascii_whitespace() => self.pos += 1,
                Some(_) => values.push(self.number(start)?),
            }
        }
    }

    /// `[+-]digits[.digits]`, `.digits` allowed, within ±[`MAX_COORDINATE`].
    fn number(&mut self, command: usize) -> Result<f64, Error> {
        let begin = self.pos;
        if matches!(self.peek(), Some(b'+' | b'-')) {
            self.pos += 1;
        }
        let digits = |p: &mut Self| {
            let from = p.pos;
            while p.peek().is_some_and(|b| b.is_ascii_digit()) {
                p.pos += 1;
            }
            p.pos - from
        };
        let mut count = digits(self);
        if self.peek() == Some(b'.') {
            self.pos += 1;
            count += digits(self);
        }
        let text = std::str::from_utf8(&self.bytes[begin..self.pos]).unwrap_or("");
        match text.parse::<f64>() {
            // HP-GL/2 coordinates lie within ±2^30 plotter units.
            Ok(v) if count > 0 && v.abs() <= MAX_COORDINATE => Ok(v),
            _ => Err(malformed(
                begin,
                &format!(
                    "expected a number in the command at byte {command}, found {}",
                    describe(self.bytes.get(begin).copied())
                ),
            )),
        }
    }

    /// Skips a label's text, which ends at the label terminator (ETX, byte
    /// 3, unless `DT` chose another).
    fn skip_label(&mut self, start: usize) -> Result<(), Error> {
        let terminator = self.terminator;
        match self.bytes[self.pos..].iter().position(|&b| b == terminator) {
            Some(end) => {
                self.pos += end + 1;
                Ok(())
            }
            None if terminator == ETX => {
                Err(malformed(start, "label (LB) without its ETX terminator"))
            }
            None => Err(malformed(
                start,
                &format!(
                    "label (LB) without its terminator {} (set by DT)",
                    describe(Some(terminator))
                ),
            )),
        }
    }

    /// `DT t;`: the byte after `DT` becomes the label terminator; `DT;` or
    /// `DT` at the end restores ETX.
    fn label_terminator(&mut self) {
        match self.peek() {
            None | Some(b';') => self.terminator = ETX,
            Some(t) => {
                self.terminator = t;
                self.pos += 1;
            }
        }
        if self.peek() == Some(b';') {
            self.pos += 1;
        }
    }

    /// Skips a device-control sequence starting at ESC: HP's `ESC . c`
    /// with optional numeric parameters ended by `:` (`ESC.(`, `ESC.@;0:`,
    /// `ESC.I81;;17:`), PCL's `ESC E` and `ESC % [-]digits A|B`.
    fn skip_escape(&mut self, start: usize) -> Result<(), Error> {
        self.pos += 1;
        match self.peek() {
            Some(b'.') => {
                self.pos += 1;
                if self.peek().is_none() {
                    return Err(malformed(
                        start,
                        "device-control sequence ESC . without its command",
                    ));
                }
                self.pos += 1;
                let params = self.pos;
                let mut end = params;
                while self
                    .bytes
                    .get(end)
                    .is_some_and(|b| b.is_ascii_digit() || matches!(b, b';' | b' ' | b'-' | b'+'))
                {
                    end += 1;
                }
                if self.bytes.get(end) == Some(&b':') {
                    self.pos = end + 1;
                }
                Ok(())
            }
            Some(b'E') => {
                self.pos += 1;
                Ok(())
            }
            Some(b'%') => {
                self.pos += 1;
                if matches!(self.peek(), Some(b'-' | b'+')) {
                    self.pos += 1;
                }
                while self.peek().is_some_and(|b| b.is_ascii_digit()) {
                    self.pos += 1;
                }
                match self.peek() {
                    Some(b'A' | b'B') => {
                        self.pos += 1;
                        Ok(())
                    }
                    other => Err(malformed(
                        start,
                        &format!("escape sequence ESC % ended by {}", describe(other)),
                    )),
                }
            }
            other => Err(malformed(
                start,
                &format!("unknown escape sequence: ESC then {}", describe(other)),
            )),
        }
    }

    /// Skips an unknown command's parameters, up to and including its `;`
    /// or up to the end of the line.
    fn skip_to_terminator(&mut self) {
        while let Some(b) = self.peek() {
            self.pos += 1;
            if b == b';' || b == b'\n' {
                return;
            }
        }
    }
}

fn describe(b: Option<u8>) -> String {
    match b {
        None => "the end of the file".into(),
        Some(b) if b.is_ascii_graphic() => format!("'{}'", b as char),
        Some(b) => format!("byte 0x{b:02x}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::polyline;
    use crate::evaluate::metrics::{mse, psnr_from_mse};
    use crate::evaluate::raster::svg_darkness;
    use crate::output::hpgl::to_hpgl;
    use crate::output::plot::PlotOptions;
    use crate::profile::{Language, Paper, Profile, builtin_names};
    use kurbo::{BezPath, Size};

    fn stroke(pen: u32, points: &[(f64, f64)]) -> Stroke {
        Stroke {
            pen,
            points: points.iter().map(|&(x, y)| Point::new(x, y)).collect(),
        }
    }

    #[test]
    fn interprets_absolute_and_relative_moves() {
        let plot =
            read_hpgl("IN;SP2;PU10,10;PD20,10,20,20;PR;PU5,0;PD0,5 5,5;PA;PU0,0;SP0;").unwrap();
        assert_eq!(
            plot.strokes,
            vec![
                stroke(2, &[(10.0, 10.0), (20.0, 10.0), (20.0, 20.0)]),
                stroke(2, &[(25.0, 20.0), (25.0, 25.0), (30.0, 30.0)]),
            ]
        );
        assert_eq!(plot.reach, Some(Rect::new(0.0, 0.0, 30.0, 30.0)));
    }

    #[test]
    fn tolerates_case_missing_terminators_labels_and_unknown_commands() {
        let text = "in;df;ps4;vs20;sp1;IW0,0,100,100;LBhello;PD\x03PU1,1PD2,2;XX;PD3,3;PU;";
        let plot = read_hpgl(text).unwrap();
        assert_eq!(
            plot.strokes,
            vec![stroke(1, &[(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)])]
        );
    }

    #[test]
    fn device_control_and_label_terminators_are_accepted() {
        let text = "\x1b.(\x1b.I81;;17:\x1b.N;19:\x1b.@;0:IN;DT*;LBhello;world*SP1;PU1,1;\
                    PD2,2;\x1b.)\x1bE\x1b%-1BDT;LBdone\x03PD3,3;PU;\x1b.Y";
        let plot = read_hpgl(text).unwrap();
        assert_eq!(
            plot.strokes,
            vec![stroke(1, &[(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)])]
        );
        for (bad, expected) in [
            ("DT*;LBno end", "without its terminator '*' (set by DT)"),
            ("\x1bQ", "unknown escape sequence"),
            ("\x1b%12Z", "ESC % ended by 'Z'"),
            ("\x1b.", "without its command"),
        ] {
            let e = read_hpgl(bad).unwrap_err();
            assert!(e.message.contains(expected), "{bad:?}: {e}");
        }
    }

    #[test]
    fn points_and_strokes_are_bounded() {
        let many = "PD1,1,".to_string() + &"2,2,".repeat(MAX_POINTS) + "3,3;";
        let e = read_hpgl(&many).unwrap_err();
        assert!(e.message.contains("more than 1000000 points"), "{e}");
        let strokes = "PD;PU;".repeat(MAX_STROKES + 1);
        assert!(read_hpgl(&strokes).is_err());
        let fine = "PD;PU;".repeat(1000);
        assert_eq!(read_hpgl(&fine).unwrap().strokes.len(), 1000);
    }

    #[test]
    fn a_pen_down_without_moves_is_a_dot() {
        let plot = read_hpgl("SP1;PU5,5;PD;PU;PD1.5,-2;").unwrap();
        assert_eq!(
            plot.strokes,
            vec![
                stroke(1, &[(5.0, 5.0)]),
                stroke(1, &[(5.0, 5.0), (1.5, -2.0)])
            ]
        );
        let frame = PlotterFrame {
            mm_to_plotter: Affine::scale(2.0),
            page_mm: Size::new(10.0, 10.0),
        };
        let doc = to_document(&plot.strokes[..1], &frame, 0.4);
        let dot = &doc.layers[0].paths[0];
        assert_eq!(
            dot,
            &polyline(&[Point::new(2.5, 2.5), Point::new(2.5, 2.5)])
        );
    }

    #[test]
    fn malformed_programs_name_the_byte_offset() {
        let cases = [
            ("PU0,0;PD1,2,3;", "byte 6: PD has 3 numbers"),
            (
                "PU0,0;P",
                "byte 6: command 'P' has one letter, then the end of the file",
            ),
            (
                "PU0,0;12",
                "byte 6: expected a two-letter command, found '1'",
            ),
            (
                "PU0,0;PDx1;",
                "byte 8: command 'x' has one letter, then '1'",
            ),
            (
                "IN;PU1,#;",
                "byte 7: expected a number in the command at byte 3, found '#'",
            ),
            ("IN;PU1,-;", "byte 7: expected a number"),
            ("SP1.5;", "byte 0: SP1.5 is not a pen number"),
            ("LBno end", "byte 0: label (LB) without its ETX terminator"),
            ("PU1\u{e9};", "found byte 0xc3"),
        ];
        for (text, expected) in cases {
            let e = read_hpgl(text).unwrap_err();
            assert_eq!(e.kind, crate::ErrorKind::Runtime);
            assert!(e.message.contains(expected), "{text:?}: {e}");
        }
        let huge = format!("PU{},0;", "9".repeat(400));
        assert!(
            read_hpgl(&huge)
                .unwrap_err()
                .message
                .contains("expected a number")
        );
    }

    #[test]
    fn layers_follow_pens_in_order_of_first_use() {
        let strokes = [
            stroke(3, &[(0.0, 0.0), (1.0, 0.0)]),
            stroke(1, &[(0.0, 1.0), (1.0, 1.0)]),
            stroke(3, &[(0.0, 2.0), (1.0, 2.0)]),
        ];
        let frame = PlotterFrame {
            mm_to_plotter: Affine::IDENTITY,
            page_mm: Size::new(5.0, 4.0),
        };
        let doc = to_document(&strokes, &frame, 0.3);
        assert_eq!((doc.width_mm, doc.height_mm), (5.0, 4.0));
        let pens: Vec<u32> = doc.layers.iter().map(|l| l.pen.number).collect();
        assert_eq!(pens, [3, 1]);
        assert_eq!(doc.layers[0].paths.len(), 2);
    }

    /// The page rendered at `PX_PER_MM`, as ink coverage.
    fn darkness(doc: &Document) -> Vec<f32> {
        const PX_PER_MM: f64 = 2.0;
        let w = (doc.width_mm * PX_PER_MM).round() as u32;
        let h = (doc.height_mm * PX_PER_MM).round() as u32;
        let svg = crate::output::svg::to_svg(doc);
        svg_darkness(&svg, w, h, Affine::scale(1.0 / PX_PER_MM)).unwrap()
    }

    /// A zigzag, a frame and a cubic in two pens, inside the part of the
    /// page the paper's range reaches (less 5 mm).
    fn drawing(profile: &Profile, paper: &Paper, page: Size) -> Document {
        let frame = PlotterFrame::new(profile, paper, page);
        let area = frame
            .plottable_mm(paper)
            .intersect(Rect::from_origin_size(Point::ZERO, page))
            .inset(-5.0);
        let at =
            |u: f64, v: f64| Point::new(area.x0 + u * area.width(), area.y0 + v * area.height());
        let zigzag: Vec<Point> = (0..=12)
            .map(|i| at(i as f64 / 12.0, if i % 2 == 0 { 0.1 } else { 0.45 }))
            .collect();
        let outline = [
            at(0.0, 0.6),
            at(0.7, 0.6),
            at(0.7, 1.0),
            at(0.0, 1.0),
            at(0.0, 0.6),
        ];
        let mut cubic = BezPath::new();
        cubic.move_to(at(0.75, 1.0));
        cubic.curve_to(at(1.2, 0.8), at(0.5, 0.7), at(1.0, 0.5));
        let mut doc = to_document(&[], &frame, 0.6);
        doc.layers = vec![
            Layer {
                pen: Pen {
                    number: 1,
                    color: "black".into(),
                    width_mm: 0.6,
                },
                paths: vec![polyline(&zigzag), polyline(&outline)],
            },
            Layer {
                pen: Pen {
                    number: 2,
                    color: "red".into(),
                    width_mm: 0.6,
                },
                paths: vec![cubic],
            },
        ];
        doc
    }

    fn psnr(a: &Document, b: &Document) -> f64 {
        psnr_from_mse(mse(&darkness(a), &darkness(b)))
    }

    #[test]
    fn written_hpgl_renders_like_the_drawing() {
        let mut cases = 0;
        for name in builtin_names() {
            let profile = Profile::builtin(name).unwrap();
            if profile.language != Language::Hpgl {
                continue;
            }
            for paper in &profile.papers {
                let [w, h] = paper.size_mm;
                for page in [Size::new(w.max(h), w.min(h)), Size::new(w.min(h), w.max(h))] {
                    let doc = drawing(&profile, paper, page);
                    let frame = PlotterFrame::new(&profile, paper, page);
                    for relative in [false, true] {
                        let options = PlotOptions {
                            relative,
                            ..PlotOptions::default()
                        };
                        let text = to_hpgl(&doc, &profile, paper, &options).unwrap();
                        let plot = read_hpgl(&text).unwrap();
                        let back = to_document(&plot.strokes, &frame, 0.6);
                        let db = psnr(&doc, &back);
                        assert!(
                            db >= 25.0,
                            "{name} {} {page:?} relative={relative}: {db:.1} dB",
                            paper.name
                        );
                        cases += 1;
                    }
                }
            }
        }
        assert_eq!(cases, 4 * (4 + 1 + 4 + 4 + 2));
    }

    #[test]
    fn a_mirrored_reading_fails_the_comparison() {
        // The threshold means something: reading with the y axis the wrong
        // way round mirrors the drawing, and the comparison sees it.
        let profile = Profile::builtin("hp7475a").unwrap();
        let paper = profile.paper("a4").unwrap();
        let page = Size::new(297.0, 210.0);
        let doc = drawing(&profile, paper, page);
        let plot =
            read_hpgl(&to_hpgl(&doc, &profile, paper, &PlotOptions::default()).unwrap()).unwrap();
        let mut wrong = paper.clone();
        wrong.y_up = false;
        let back = to_document(
            &plot.strokes,
            &PlotterFrame::new(&profile, &wrong, page),
            0.6,
        );
        let db = psnr(&doc, &back);
        assert!(db < 25.0, "{db:.1} dB");
    }
}
