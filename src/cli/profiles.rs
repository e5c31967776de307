//! `scribgen profiles [NAME]`.

use crate::Error;
use clap::Args;

/// The flags of `scribgen profiles`.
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
            "{:<18} {}, {} pen{} — {}\n{:<18} papers: {}",
            p.name,
            super::plotter::language_name(p.language),
            p.pens,
            if p.pens == 1 { "" } else { "s" },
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
            let profile = crate::profile::Profile::load(name)?;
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
