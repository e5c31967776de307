//! The layout record of a plotter file: `FILE.scribgen.json` beside an
//! HP-GL file, so that `scribgen eval` can place it back on the image
//! without the draw flags. HP-GL has no comment a pen plotter ignores (an
//! HP 7475A lights its error lamp at an unknown instruction), so the record
//! is a sidecar: the SVG metadata's facts (working size, frame, resolution,
//! sigma, the config) plus the plotter, the page, the pen of each slot, and
//! a checksum of the file it belongs to, so a record left beside a file
//! written again (through stdout, say) is refused, not believed.

use crate::Error;
use crate::document::Document;
use crate::output::plot::pen_slot;
use crate::profile::{Paper, Profile};
use kurbo::Affine;
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// The record's path for the plotter file `path`: `plot.hpgl` →
/// `plot.hpgl.scribgen.json`.
pub fn path_for(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push(".scribgen.json");
    PathBuf::from(name)
}

/// One pen slot as the record keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct SlotPen {
    /// The plotter's pen slot (`SP n`).
    pub slot: u32,
    /// The pen's SVG colour.
    pub color: String,
    /// The pen's line width, mm.
    pub width_mm: f64,
}

/// What a record says.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The profile as draw was given it (a built-in name or a file path).
    pub profile: String,
    /// The name of the profile's paper the file was laid out on.
    pub paper: String,
    /// The page, mm.
    pub page_mm: (f64, f64),
    /// Working pixels → page mm.
    pub frame: Affine,
    /// The working raster, pixels.
    pub working_size: (u32, u32),
    /// Long side of the working raster, pixels.
    pub resolution: u32,
    /// Gaussian blur of the target, working pixels.
    pub sigma: f64,
    /// The target the drawing was made for (its style's, its pen's peak).
    pub target: crate::target::TargetParams,
    /// The pen in each slot the file uses.
    pub pens: Vec<SlotPen>,
    /// The FNV-1a 64 checksum of the file the record was written with.
    pub file_fnv1a64: String,
}

/// FNV-1a, 64 bits, as 16 hex digits: a checksum to tell a record's file
/// from another, not a defence against forgery.
pub fn fnv1a64(bytes: &[u8]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{hash:016x}")
}

/// The record of `doc` written as `file` (the plotter file's bytes) for
/// `profile` on `paper`; `profile_name` names the profile: a built-in's
/// name, which eval loads again, or a profile file's name and checksum
/// ([`crate::profile::PlotterChoice::recorded`]), which the user types.
pub fn to_json(
    doc: &Document,
    file: &[u8],
    profile_name: &str,
    profile: &Profile,
    paper: &Paper,
) -> String {
    let mut facts: Map<String, Value> = doc
        .metadata
        .iter()
        .map(|(k, v)| (k.clone(), Value::String(v.clone())))
        .collect();
    let mut pens: Vec<Value> = Vec::new();
    let mut seen = Vec::new();
    for layer in &doc.layers {
        let slot = pen_slot(layer.pen.number, profile);
        if !seen.contains(&slot) {
            seen.push(slot);
            pens.push(json!({
                "slot": slot,
                "color": layer.pen.color,
                "width_mm": layer.pen.width_mm,
            }));
        }
    }
    facts.insert("plotter_profile".into(), json!(profile_name));
    facts.insert("plotter_paper".into(), json!(paper.name));
    facts.insert("page_mm".into(), json!([doc.width_mm, doc.height_mm]));
    facts.insert("pens".into(), Value::Array(pens));
    facts.insert("file_fnv1a64".into(), json!(fnv1a64(file)));
    let mut text = serde_json::to_string_pretty(&Value::Object(facts)).expect("JSON");
    text.push('\n');
    text
}

/// Reads a record; `source` names it in messages.
pub fn parse(text: &str, source: &str) -> Result<Record, Error> {
    let bad = |what: &str| {
        Error::runtime(format!(
            "the layout record '{source}' {what}: delete it and give eval the draw flags, or draw again"
        ))
    };
    let meta: Map<String, Value> = match serde_json::from_str(text) {
        Ok(Value::Object(map)) => map,
        _ => return Err(bad("is not a JSON object")),
    };
    let text_of = |key: &str| {
        meta.get(key)
            .and_then(Value::as_str)
            .ok_or_else(|| bad(&format!("has no {key}")))
    };
    let (frame, working_size) =
        crate::read::svg::frame_from_metadata(&meta).map_err(|why| bad(&format!("has {why}")))?;
    let resolution = text_of("resolution")?
        .parse()
        .map_err(|_| bad("has a bad resolution"))?;
    let sigma = text_of("sigma")?
        .parse()
        .map_err(|_| bad("has a bad sigma"))?;
    let page: Vec<f64> = meta
        .get("page_mm")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    let [w, h] = page[..] else {
        return Err(bad("has no page_mm"));
    };
    let pens = meta
        .get("pens")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("has no pens"))?
        .iter()
        .map(|p| {
            Some(SlotPen {
                slot: u32::try_from(p.get("slot")?.as_u64()?).ok()?,
                color: p.get("color")?.as_str()?.to_string(),
                width_mm: p.get("width_mm")?.as_f64()?,
            })
        })
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| bad("has a pen without slot, color or width_mm"))?;
    Ok(Record {
        profile: text_of("plotter_profile")?.to_string(),
        paper: text_of("plotter_paper")?.to_string(),
        page_mm: (w, h),
        frame,
        working_size,
        resolution,
        sigma,
        target: crate::evaluate::target_params_from_metadata(
            &meta,
            &Default::default(),
            crate::evaluate::Explicit::default(),
        )?,
        pens,
        file_fnv1a64: text_of("file_fnv1a64")?.to_string(),
    })
}

impl Record {
    /// Refuses a record that was written with other bytes than `file`'s.
    pub fn check_belongs_to(
        &self,
        file: &[u8],
        file_name: &str,
        source: &str,
    ) -> Result<(), Error> {
        if fnv1a64(file) == self.file_fnv1a64 {
            Ok(())
        } else {
            Err(Error::usage(format!(
                "'{source}' is the layout record of another plot ('{file_name}' was written again since): \
                 delete it and give eval the draw flags, or draw again"
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::{Layer, Pen, polyline};

    #[test]
    fn a_record_reads_back_what_was_written() {
        let hp = Profile::builtin("hp7475a").unwrap();
        let a4 = hp.paper("a4").unwrap();
        let pen = |number: u32, color: &str, width_mm: f64| Pen {
            number,
            color: color.into(),
            width_mm,
        };
        let line = polyline(&[(20.0, 20.0).into(), (40.0, 30.0).into()]);
        let doc = Document {
            width_mm: 297.0,
            height_mm: 210.0,
            // Pen 7 wraps to slot 1 on six pens: slot 1 keeps pen 1's width.
            layers: [
                pen(1, "black", 0.3),
                pen(2, "#c02020", 0.5),
                pen(7, "red", 0.9),
            ]
            .into_iter()
            .map(|pen| Layer {
                pen,
                paths: vec![line.clone()],
            })
            .collect(),
            frame: Affine::new([0.75, 0.0, 0.0, 0.75, 52.0, 9.0]),
            metadata: vec![
                ("working_size".into(), "256x256".into()),
                ("frame".into(), "0.75 0 0 0.75 52 9".into()),
                ("resolution".into(), "256".into()),
                ("sigma".into(), "1".into()),
            ],
        };
        let text = to_json(&doc, b"IN;SP1;", "hp7475a", &hp, a4);
        let record = parse(&text, "r.json").unwrap();
        assert!(
            record
                .check_belongs_to(b"IN;SP1;", "p.hpgl", "r.json")
                .is_ok()
        );
        let err = record
            .check_belongs_to(b"IN;SP2;", "p.hpgl", "r.json")
            .unwrap_err();
        assert!(
            err.message.contains("layout record of another plot"),
            "{err}"
        );
        // FNV-1a 64 of "a" (the published test vector).
        assert_eq!(fnv1a64(b"a"), "af63dc4c8601ec8c");
        assert_eq!(record.profile, "hp7475a");
        assert_eq!(record.paper, "a4");
        assert_eq!(record.page_mm, (297.0, 210.0));
        assert_eq!(record.frame, doc.frame);
        assert_eq!(record.working_size, (256, 256));
        assert_eq!((record.resolution, record.sigma), (256, 1.0));
        assert_eq!(
            record.pens,
            vec![
                SlotPen {
                    slot: 1,
                    color: "black".into(),
                    width_mm: 0.3
                },
                SlotPen {
                    slot: 2,
                    color: "#c02020".into(),
                    width_mm: 0.5
                },
            ]
        );
        assert_eq!(
            path_for(Path::new("a/p.hpgl")),
            Path::new("a/p.hpgl.scribgen.json")
        );
        let err = parse("[1]", "r.json").unwrap_err();
        assert!(
            err.message.contains("'r.json' is not a JSON object"),
            "{err}"
        );
        let err = parse("{}", "r.json").unwrap_err();
        assert!(err.message.contains("has no frame"), "{err}");
    }
}
