//! `scribgen profiles [NAME]`.

use crate::Error;
use clap::Args;
use std::path::Path;

#[derive(Args, Debug)]
pub struct ProfilesArgs {
    /// A profile name or alias (or a profile TOML file) to show in full.
    pub name: Option<String>,
}

pub fn run(args: &ProfilesArgs) -> Result<(), Error> {
    use crate::profile::Profile;
    let describe = |p: &Profile| {
        let papers: Vec<String> = p
            .papers
            .iter()
            .map(|paper| {
                format!(
                    "{} ({}×{} mm)",
                    paper.name, paper.size_mm[0], paper.size_mm[1]
                )
            })
            .collect();
        format!(
            "{:<18} {:?}, {} pens — {}\n{:<18} papers: {}",
            p.name,
            p.language,
            p.pens,
            p.info,
            "",
            papers.join(", ")
        )
    };
    use std::fmt::Write as _;
    let mut out = String::new();
    match &args.name {
        None => {
            for name in crate::profile::builtin_names() {
                let _ = writeln!(out, "{}", describe(&Profile::builtin(name)?));
            }
        }
        Some(name) => {
            let profile = load_profile(name)?;
            let _ = writeln!(out, "{}", describe(&profile));
            let _ = writeln!(
                out,
                "unit {} mm, velocity {} mm/s, pen lift {} s",
                profile.unit_mm, profile.velocity.mm_s, profile.pen_lift_s
            );
            for paper in &profile.papers {
                let _ = writeln!(
                    out,
                    "  {:<10} aliases [{}]  x {}–{}  y {}–{}  origin {:?} mm  y {}{}{}",
                    paper.name,
                    paper.aliases.join(", "),
                    paper.x_range[0],
                    paper.x_range[1],
                    paper.y_range[0],
                    paper.y_range[1],
                    paper.origin_mm,
                    if paper.y_up { "up" } else { "down" },
                    if paper.rotate_180 {
                        ", rotated 180°"
                    } else {
                        ""
                    },
                    paper.ps.map(|n| format!(", PS{n}")).unwrap_or_default(),
                );
            }
        }
    }
    super::write_stdout(out.as_bytes())
}

/// A built-in profile by name or alias, or a profile TOML file by path.
pub fn load_profile(name: &str) -> Result<crate::profile::Profile, Error> {
    let path = Path::new(name);
    if name.ends_with(".toml") || path.is_file() {
        crate::profile::Profile::from_file(path)
    } else {
        crate::profile::Profile::builtin(name)
    }
}
