//! Membrane cross-sections in the planes `z = 0`, `y = 0` and `x = x_c` at the positions of
//! `output.sections` (files `sections/section_*.csv` of a run), one figure per run.

use std::path::Path;

use super::{Group, RunData, Sink, slug};
use crate::error::DriverError;
use crate::output::SECTION_PLANES;
use crate::plot::{Mark, Panel, PanelFigure, Series};

/// One section file: the centroid position and the three closed curves.
#[derive(Clone, Debug)]
pub struct SectionFile {
    /// Centroid `x_c` when it was written.
    pub x_c: f64,
    /// Time.
    pub t: f64,
    /// Curves of the planes `z = 0`, `y = 0`, `x = x_c` (in-plane coordinates).
    pub curves: [Vec<(f64, f64)>; 3],
}

/// Parses a `section_*.csv` (`# t=..., x_c=...`, `plane,u,v`, points).
pub fn parse_section(text: &str) -> Option<SectionFile> {
    let mut lines = text.lines();
    let (t, x_c) = parse_comment(lines.next()?)?;
    if lines.next()?.trim() != "plane,u,v" {
        return None;
    }
    let mut curves: [Vec<(f64, f64)>; 3] = Default::default();
    for l in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 3 {
            continue;
        }
        let Some(k) = SECTION_PLANES.iter().position(|p| p.0 == f[0]) else {
            continue;
        };
        if let (Ok(u), Ok(v)) = (f[1].parse(), f[2].parse()) {
            curves[k].push((u, v));
        }
    }
    Some(SectionFile { x_c, t, curves })
}

/// `# t=..., x_c=...` (the first line of the section and flow-slice files).
pub fn parse_comment(line: &str) -> Option<(f64, f64)> {
    let body = line.trim().strip_prefix('#')?;
    let (mut t, mut x) = (None, None);
    for part in body.split(',') {
        let (k, v) = part.split_once('=')?;
        match k.trim() {
            "t" => t = v.trim().parse().ok(),
            "x_c" => x = v.trim().parse().ok(),
            _ => {}
        }
    }
    Some((t?, x?))
}

/// The section files of a run, by increasing `x_c`.
pub fn read_sections(dir: &Path) -> Vec<SectionFile> {
    let Ok(entries) = std::fs::read_dir(dir.join("sections")) else {
        return Vec::new();
    };
    let mut out: Vec<SectionFile> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with("section_") && n.ends_with(".csv")
        })
        .filter_map(|e| parse_section(&std::fs::read_to_string(e.path()).ok()?))
        .collect();
    out.sort_by(|a, b| a.x_c.total_cmp(&b.x_c));
    out
}

fn closed(c: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v = c.to_vec();
    if let Some(&p) = c.first() {
        v.push(p);
    }
    v
}

/// `membrane_sections_<g>_ca<Ca>.png` for each run of the group with section files.
pub fn figures(g: &Group, _cas: &[f64], sink: &mut Sink) -> Result<(), DriverError> {
    let (name, runs) = g;
    for r in runs {
        figure(name, r, sink)?;
    }
    Ok(())
}

fn figure(name: &str, r: &RunData, sink: &mut Sink) -> Result<(), DriverError> {
    let file = format!("membrane_sections_{}_{}", slug(name), r.tag);
    let secs = read_sections(&r.dir);
    if secs.is_empty() {
        sink.skip(
            &file,
            format!("no sections/section_*.csv in {}", r.dir.display()),
        );
        return Ok(());
    }
    let titles = ["plane z = 0", "plane y = 0", "plane x = x_c"];
    let panels: Vec<Panel> = (0..3)
        .map(|k| {
            let (_, u, v) = SECTION_PLANES[k];
            let mut p = Panel::new(titles[k], format!("{u} [a]"), format!("{v} [a]"));
            p.equal_aspect = true;
            for (j, s) in secs.iter().enumerate() {
                p.series.push(Series::new(
                    format!("x_c = {:.2}", s.x_c),
                    closed(&s.curves[k]),
                    Mark::Line,
                    j,
                ));
            }
            p
        })
        .collect();
    sink.write(
        &file,
        &PanelFigure {
            title: &format!("{name}, {}: membrane cross-sections", r.ca_label()),
            panels: &panels,
            cols: 3,
        },
    )
}
