//! A small G-code interpreter for pen plotters: what the machine would draw
//! from a file, as pen strokes in its units (millimetres), so that `eval`
//! can score a G-code plot as it scores an HP-GL one.
//!
//! A G-code pen plotter has no pen command of its own: the profile says
//! which lines lift and lower the pen (a servo's `M3 S30` and `M3 S0`, a
//! Z move), and this reader follows them. It knows absolute millimetre
//! moves (`G0`/`G1` with `X`/`Y`, modal as on the machine), `G21` and
//! `G90`, skips dwells, feeds and other codes, reads comments (`;` to the
//! end of the line, `(…)`) only for scribgen's own pen changes (`M0 ; put
//! in pen N`), and refuses inches (`G20`) and relative moves (`G91`) by
//! line number rather than reading them wrong.

use super::hpgl::{MAX_COORDINATE, MAX_POINTS, MAX_STROKES, Plot};
use crate::Error;
use crate::output::plot::Stroke;
use crate::profile::Gcode;
use kurbo::{Point, Rect};

/// Interprets `text` with the pen commands of `gcode`; a program this
/// reader cannot follow is a runtime error naming the line.
pub fn read_gcode(text: &str, gcode: &Gcode) -> Result<Plot, Error> {
    // The first line of each pen command is the pen's move; the rest (a
    // dwell while a servo turns) is not needed to tell them apart.
    let first = |lines: &str| lines.lines().next().map(code_of).unwrap_or_default();
    let (up, down) = (first(&gcode.pen_up), first(&gcode.pen_down));
    if up.is_empty() || up == down {
        return Err(Error::runtime(
            "cannot read G-code with this profile: its pen_up and pen_down commands are empty or the same",
        ));
    }
    let mut state = State::default();
    for (index, line) in text.lines().enumerate() {
        let number = index + 1;
        let code = code_of(line);
        if let Some(pen) = pen_change(line) {
            state.finish();
            state.pen = pen;
            if state.down {
                // A pen change with the pen down: go on from here.
                state.stroke.extend(state.at);
            }
        }
        // `%` marks the start and end of a program on some controllers.
        if code.is_empty() || code == "%" {
            continue;
        }
        if code == up {
            state.lift();
            continue;
        }
        if code == down {
            state.lower();
            continue;
        }
        state
            .command(&code)
            .map_err(|why| Error::runtime(format!("cannot read G-code: line {number}: {why}")))?;
        if state.points > MAX_POINTS || state.plot.strokes.len() > MAX_STROKES {
            return Err(Error::runtime(format!(
                "cannot read G-code: line {number}: more than {MAX_POINTS} points or {MAX_STROKES} strokes, far beyond any scribgen plot"
            )));
        }
    }
    state.finish();
    Ok(state.plot)
}

/// The line without its comments, in upper case with single spaces, for
/// comparing with the profile's pen commands and for reading its words.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut in_parens = false;
    for c in line.chars() {
        match c {
            ';' if !in_parens => break,
            '(' => in_parens = true,
            ')' => in_parens = false,
            c if !in_parens => out.push(c.to_ascii_uppercase()),
            _ => {}
        }
    }
    out.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The pen a comment of scribgen's writer asks for: `M0 ; put in pen 2 …`
/// (a pen change) or `; pens: …; start with pen 2` (the first pen).
fn pen_change(line: &str) -> Option<u32> {
    let comment = line.split_once(';')?.1;
    let after = comment
        .split_once("put in pen ")
        .or_else(|| comment.split_once("start with pen "))?
        .1;
    let digits: String = after.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// Where the machine is and what it has drawn so far.
struct State {
    plot: Plot,
    at: Option<Point>,
    down: bool,
    pen: u32,
    /// The stroke being drawn (while the pen is down).
    stroke: Vec<Point>,
    points: usize,
}

impl Default for State {
    fn default() -> Self {
        Self {
            plot: Plot {
                strokes: Vec::new(),
                reach: None,
            },
            at: None,
            down: false,
            pen: 1,
            stroke: Vec::new(),
            points: 0,
        }
    }
}

impl State {
    fn lift(&mut self) {
        self.finish();
        self.down = false;
    }

    fn lower(&mut self) {
        self.down = true;
        self.stroke.clear();
        self.stroke.extend(self.at);
        self.reach_to(self.at);
    }

    /// Ends the stroke being drawn, if any (a single point is a dot).
    fn finish(&mut self) {
        if !self.stroke.is_empty() {
            self.points += self.stroke.len();
            self.plot.strokes.push(Stroke {
                pen: self.pen,
                points: std::mem::take(&mut self.stroke),
            });
        }
    }

    fn reach_to(&mut self, p: Option<Point>) {
        if let Some(p) = p {
            let dot = Rect::from_points(p, p);
            self.plot.reach = Some(self.plot.reach.map_or(dot, |r| r.union(dot)));
        }
    }

    /// One line's words: `G0 X10 Y20 F3000`.
    fn command(&mut self, code: &str) -> Result<(), String> {
        let mut motion = false;
        let (mut x, mut y) = (None, None);
        for word in code.split(' ').flat_map(split_words) {
            let (letter, value) = word?;
            match (letter, value) {
                ('G', 0.0 | 1.0) => motion = true,
                ('G', 20.0) => {
                    return Err(
                        "inches (G20) are not read: scribgen writes millimetres (G21)".into(),
                    );
                }
                ('G', 91.0) => {
                    return Err(
                        "relative moves (G91) are not read: scribgen writes absolute ones (G90)"
                            .into(),
                    );
                }
                ('X', v) => x = Some(v),
                ('Y', v) => y = Some(v),
                _ => {}
            }
        }
        if !(motion || x.is_some() || y.is_some()) {
            return Ok(());
        }
        let from = self.at.unwrap_or(Point::ZERO);
        let to = Point::new(x.unwrap_or(from.x), y.unwrap_or(from.y));
        self.at = Some(to);
        self.reach_to(self.at);
        if self.down && self.stroke.last() != Some(&to) {
            self.stroke.push(to);
        }
        Ok(())
    }
}

/// The words of one space-separated token (`G1`, `X10.5Y3` without a
/// space): each a letter and a finite number within ±[`MAX_COORDINATE`].
fn split_words(token: &str) -> Vec<Result<(char, f64), String>> {
    let mut words = Vec::new();
    let mut chars = token.char_indices().peekable();
    while let Some((start, letter)) = chars.next() {
        if !letter.is_ascii_alphabetic() {
            words.push(Err(format!("'{token}' is not a G-code word")));
            break;
        }
        let mut end = start + 1;
        while let Some(&(i, c)) = chars.peek() {
            if c.is_ascii_alphabetic() {
                break;
            }
            end = i + c.len_utf8();
            chars.next();
        }
        let text = &token[start + 1..end];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() && v.abs() <= MAX_COORDINATE => words.push(Ok((letter, v))),
            _ => {
                words.push(Err(format!(
                    "'{token}': '{text}' is not a number G-code takes"
                )));
                break;
            }
        }
    }
    words
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::gcode::to_gcode;
    use crate::output::plot::PlotOptions;
    use crate::output::plot::fixtures::{pen, tiny};
    use crate::profile::Profile;

    fn grbl() -> Profile {
        Profile::builtin("grbl-pen").unwrap()
    }

    #[test]
    fn reads_back_the_strokes_the_writer_wrote() {
        let profile = grbl();
        let paper = profile.paper("a5").unwrap().clone();
        let mut doc = tiny(148.0, 105.0);
        doc.layers.push(crate::document::Layer {
            pen: pen(2),
            paths: vec![crate::document::polyline(&[
                Point::new(20.0, 20.0),
                Point::new(40.0, 30.0),
            ])],
        });
        let text = to_gcode(&doc, &profile, &paper, &PlotOptions::default()).unwrap();
        let plot = read_gcode(&text, profile.gcode.as_ref().unwrap()).unwrap();
        let placed =
            crate::output::plot::place(&doc, &profile, &paper, &PlotOptions::default(), 1000.0)
                .unwrap();
        assert_eq!(plot.strokes.len(), placed.strokes.len(), "{text}");
        for (read, written) in plot.strokes.iter().zip(&placed.strokes) {
            assert_eq!(read.pen, written.pen);
            assert_eq!(read.points.len(), written.points.len());
            for (a, b) in read.points.iter().zip(&written.points) {
                assert!(a.distance(*b) < 1e-9, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn refuses_what_it_cannot_follow_by_line() {
        let g = grbl();
        let g = g.gcode.as_ref().unwrap();
        for (text, needle) in [
            ("G21\nG20\n", "line 2: inches"),
            ("G90\nG91\nG1 X1\n", "line 2: relative"),
            ("G1 X99999999999\n", "line 1"),
            ("G1 X#5\n", "line 1"),
        ] {
            let e = read_gcode(text, g).unwrap_err();
            assert!(e.message.contains(needle), "{text:?}: {e}");
        }
        // Comments and unknown codes are skipped; modal moves keep X or Y.
        let plot = read_gcode(
            "%\nG0 X1 Y1 (start)\nM3 S0 ; down\nG1 X5\nG1 Y5 F100\nM3 S30\nM5\n%\n",
            g,
        )
        .unwrap();
        assert_eq!(
            plot.strokes[0].points,
            vec![
                Point::new(1.0, 1.0),
                Point::new(5.0, 1.0),
                Point::new(5.0, 5.0)
            ]
        );
    }
}
