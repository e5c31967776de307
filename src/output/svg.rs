//! Plotter-friendly SVG: page size in mm with a mm viewBox, one Inkscape
//! layer per pen (stroke colour and width on the group, which is where vpype
//! and the AxiDraw extension read them), one `<path>` per pen-down stroke with
//! compact relative path data, and the run's facts in `<metadata>`.

use crate::document::Document;
use kurbo::{BezPath, PathEl, Point};
use svg::Node;
use svg::node::element::{Element, Group, Path};

/// Path coordinates are written in hundredths of a millimetre.
const GRID: f64 = 100.0;

/// The document as an SVG file.
pub fn to_svg(doc: &Document) -> String {
    let mut out = svg_document(doc).to_string();
    out.push('\n');
    out
}

/// The document as an SVG tree, for writers that add to it (previews).
pub fn svg_document(doc: &Document) -> svg::Document {
    let mut root = svg::Document::new()
        .set(
            "xmlns:inkscape",
            "http://www.inkscape.org/namespaces/inkscape",
        )
        .set("width", format!("{}mm", number(doc.width_mm)))
        .set("height", format!("{}mm", number(doc.height_mm)))
        .set(
            "viewBox",
            format!("0 0 {} {}", number(doc.width_mm), number(doc.height_mm)),
        );
    let mut metadata = Element::new("metadata");
    metadata.assign("id", "scribgen");
    let facts: serde_json::Map<String, serde_json::Value> = doc
        .metadata
        .iter()
        .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
        .collect();
    metadata.append(svg::node::Text::new(
        serde_json::Value::Object(facts).to_string(),
    ));
    root.append(metadata);
    // Felt-tip inks are translucent: where two colours cross, the eye sees
    // both, as multiplied light, not the later one over the earlier.
    let multiply = doc.colour_count() > 1;
    for (i, layer) in doc.layers.iter().enumerate() {
        let mut group = Group::new()
            .set("id", format!("layer{}", i + 1))
            .set("inkscape:groupmode", "layer")
            .set(
                "inkscape:label",
                format!("{} {}", layer.pen.number, layer.pen.color),
            )
            .set("fill", "none")
            .set("stroke", layer.pen.color.as_str())
            .set("stroke-width", number(layer.pen.width_mm))
            .set("stroke-linecap", "round")
            .set("stroke-linejoin", "round");
        if multiply {
            group = group.set("style", "mix-blend-mode:multiply");
        }
        for path in &layer.paths {
            group.append(Path::new().set("d", path_data(path)));
        }
        root.append(group);
    }
    root
}

/// Compact path data: an absolute move, then relative commands on a
/// 0.01 mm grid (rounded before differencing, so errors never add up),
/// repeated command letters and needless separators left out.
pub fn path_data(path: &BezPath) -> String {
    let mut out = PathWriter::default();
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => out.absolute('M', p),
            PathEl::LineTo(p) => out.relative('l', &[p]),
            PathEl::QuadTo(a, p) => out.relative('q', &[a, p]),
            PathEl::CurveTo(a, b, p) => out.relative('c', &[a, b, p]),
            PathEl::ClosePath => out.close(),
        }
    }
    out.text
}

#[derive(Default)]
struct PathWriter {
    text: String,
    /// The current point on the grid.
    at: (i64, i64),
    /// The start of the current subpath on the grid.
    start: (i64, i64),
    command: Option<char>,
}

impl PathWriter {
    fn absolute(&mut self, command: char, p: Point) {
        let q = snap(p);
        self.command(command);
        self.pair(q);
        self.at = q;
        self.start = q;
        // After a move, further pairs would be line-tos: force a letter.
        self.command = None;
    }

    fn relative(&mut self, command: char, points: &[Point]) {
        self.command(command);
        let origin = self.at;
        for &p in points {
            let q = snap(p);
            // Saturating: absurd coordinates give absurd data, never a panic.
            self.pair((q.0.saturating_sub(origin.0), q.1.saturating_sub(origin.1)));
            self.at = q;
        }
    }

    fn close(&mut self) {
        self.text.push('z');
        self.command = None;
        self.at = self.start;
    }

    fn command(&mut self, command: char) {
        if self.command != Some(command) {
            self.text.push(command);
            self.command = Some(command);
        }
    }

    fn pair(&mut self, (x, y): (i64, i64)) {
        self.value(x);
        self.value(y);
    }

    fn value(&mut self, hundredths: i64) {
        let token = hundredths_to_string(hundredths);
        let joins_without_space = match self.text.chars().last() {
            None => true,
            Some(c) if c.is_ascii_alphabetic() => true,
            Some(_) => {
                token.starts_with('-') || (token.starts_with('.') && self.last_number_has_point())
            }
        };
        if !joins_without_space {
            self.text.push(' ');
        }
        self.text.push_str(&token);
    }

    fn last_number_has_point(&self) -> bool {
        let tail = self
            .text
            .rsplit(|c: char| c == ' ' || c == '-' || c.is_ascii_alphabetic())
            .next()
            .unwrap_or("");
        tail.contains('.')
    }
}

fn snap(p: Point) -> (i64, i64) {
    ((p.x * GRID).round() as i64, (p.y * GRID).round() as i64)
}

/// `-125` → `-1.25`, `50` → `.5`, `300` → `3`.
fn hundredths_to_string(v: i64) -> String {
    let sign = if v < 0 { "-" } else { "" };
    let (whole, frac) = (v.unsigned_abs() / 100, v.unsigned_abs() % 100);
    let whole = if whole == 0 && frac != 0 {
        String::new()
    } else {
        whole.to_string()
    };
    let frac = match frac {
        0 => String::new(),
        f if f % 10 == 0 => format!(".{}", f / 10),
        f => format!(".{f:02}"),
    };
    format!("{sign}{whole}{frac}")
}

/// A plain number for attributes: at most 4 decimals, no trailing zeros.
pub fn number(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_compact() {
        assert_eq!(hundredths_to_string(-125), "-1.25");
        assert_eq!(hundredths_to_string(50), ".5");
        assert_eq!(hundredths_to_string(-5), "-.05");
        assert_eq!(hundredths_to_string(300), "3");
        assert_eq!(hundredths_to_string(0), "0");
        assert_eq!(number(0.30000001), "0.3");
        assert_eq!(number(210.0), "210");
    }

    #[test]
    fn path_data_is_relative_and_parses_back() {
        let pts = [
            Point::new(10.0, 20.0),
            Point::new(10.5, 19.75),
            Point::new(11.0, 19.5),
            Point::new(9.333, 21.0),
        ];
        let d = path_data(&crate::document::polyline(&pts));
        assert_eq!(d, "M10 20l.5-.25.5-.25-1.67 1.5");
        let parsed = BezPath::from_svg(&d).expect("valid path data");
        let ends: Vec<Point> = parsed
            .elements()
            .iter()
            .filter_map(|e| e.end_point())
            .collect();
        assert_eq!(ends.len(), 4);
        for (a, b) in ends.iter().zip(&pts) {
            assert!(a.distance(*b) <= 0.01, "{a:?} vs {b:?}");
        }
    }
}
