//! Per-generation statistics as JSON or CSV, for plotting convergence
//! elsewhere.

use crate::optimize::GenerationStats;

/// A JSON array with one object per generation.
pub fn to_json(stats: &[GenerationStats]) -> String {
    let mut out = serde_json::to_string_pretty(stats).expect("stats serialise");
    out.push('\n');
    out
}

/// CSV with a header row: generation, mse, psnr, evaluations, x, y.
pub fn to_csv(stats: &[GenerationStats]) -> String {
    let mut out = String::from("generation,mse,psnr,evaluations,x,y\n");
    for s in stats {
        out.push_str(&format!(
            "{},{:.9},{:.6},{},{:.4},{:.4}\n",
            s.generation, s.mse, s.psnr, s.evaluations, s.x, s.y
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<GenerationStats> {
        (0..3)
            .map(|g| GenerationStats {
                generation: g,
                mse: 0.1 / (g + 1) as f64,
                psnr: 10.0 + g as f64,
                evaluations: 100 * (g as u64 + 1),
                x: 1.5,
                y: 2.25,
            })
            .collect()
    }

    #[test]
    fn csv_has_a_header_and_a_row_per_generation() {
        let csv = to_csv(&sample());
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "generation,mse,psnr,evaluations,x,y");
        assert_eq!(lines.len(), 4);
        assert!(lines[3].starts_with("2,0.033333333,12.000000,300,"));
    }

    #[test]
    fn json_round_trips() {
        let v: serde_json::Value = serde_json::from_str(&to_json(&sample())).unwrap();
        assert_eq!(v.as_array().unwrap().len(), 3);
        assert_eq!(v[2]["evaluations"], 300);
    }
}
