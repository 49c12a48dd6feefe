//! Flow speed and streamlines in the plane `z = 0` around the capsule at the throat, from the
//! flow slices of a run: `flow/slice_z0_<n>.csv`, a `# t=..., x_c=...` line, the header
//! `x,y,z,u,v,w`, then the nodes of a regular `x-y` grid (any order). The slice whose `x_c` is
//! closest to the throat centre `x = 0` is drawn: speed `|u|` in colour, streamlines of the
//! in-plane velocity `(u, v)` (second-order Runge-Kutta on the bilinear interpolant, seeded
//! along the inflow edge), and the membrane's `z = 0` section when one was written within
//! 0.1 a of that `x_c`.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::membrane::{parse_comment, read_sections};
use super::{Group, RunData, Sink, slug};
use crate::error::DriverError;
use crate::plot::Figure;

/// A flow slice on a regular grid.
#[derive(Clone, Debug)]
pub struct Slice {
    /// Time.
    pub t: f64,
    /// Centroid `x_c`.
    pub x_c: f64,
    /// Grid coordinates (increasing).
    pub xs: Vec<f64>,
    /// Grid coordinates (increasing).
    pub ys: Vec<f64>,
    /// In-plane velocity `(u, v)` and speed `|(u, v, w)|` at `(xs[i], ys[j])`, index
    /// `j * nx + i`.
    pub uvs: Vec<[f64; 3]>,
}

fn distinct(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    // Nodes closer than 1e-9 of the extent are the same grid line (written coordinates).
    let tol = 1e-9 * (v.last().copied().unwrap_or(0.0) - v.first().copied().unwrap_or(0.0));
    v.dedup_by(|a, b| (*a - *b).abs() <= tol);
    v
}

/// Parses a slice file; `None` when it is not a complete regular grid.
pub fn parse_slice(text: &str) -> Option<Slice> {
    let mut lines = text.lines();
    let (t, x_c) = parse_comment(lines.next()?)?;
    let header: Vec<&str> = lines.next()?.split(',').map(str::trim).collect();
    if header != ["x", "y", "z", "u", "v", "w"] {
        return None;
    }
    let mut pts = Vec::new();
    for l in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<f64> = l
            .split(',')
            .map(|s| s.trim().parse().unwrap_or(f64::NAN))
            .collect();
        if f.len() == 6 {
            pts.push(f);
        }
    }
    let xs = distinct(pts.iter().map(|p| p[0]).collect());
    let ys = distinct(pts.iter().map(|p| p[1]).collect());
    let (nx, ny) = (xs.len(), ys.len());
    if nx < 2 || ny < 2 || nx * ny != pts.len() {
        return None;
    }
    let find = |v: &[f64], q: f64| {
        v.iter()
            .enumerate()
            .min_by(|a, b| (a.1 - q).abs().total_cmp(&(b.1 - q).abs()))
            .map(|(i, _)| i)
    };
    let mut uvs = vec![[f64::NAN; 3]; nx * ny];
    for p in &pts {
        let (i, j) = (find(&xs, p[0])?, find(&ys, p[1])?);
        uvs[j * nx + i] = [p[3], p[4], (p[3] * p[3] + p[4] * p[4] + p[5] * p[5]).sqrt()];
    }
    Some(Slice {
        t,
        x_c,
        xs,
        ys,
        uvs,
    })
}

impl Slice {
    /// Bilinear interpolation of `(u, v)` at `(x, y)`; `None` outside the grid.
    pub fn velocity(&self, x: f64, y: f64) -> Option<[f64; 2]> {
        let cell = |v: &[f64], q: f64| -> Option<(usize, f64)> {
            if q < v[0] || q > v[v.len() - 1] {
                return None;
            }
            let i = v.partition_point(|a| *a <= q).clamp(1, v.len() - 1) - 1;
            Some((i, (q - v[i]) / (v[i + 1] - v[i])))
        };
        let (i, fx) = cell(&self.xs, x)?;
        let (j, fy) = cell(&self.ys, y)?;
        let nx = self.xs.len();
        let at = |i: usize, j: usize| self.uvs[j * nx + i];
        let mut out = [0.0; 2];
        for (k, o) in out.iter_mut().enumerate() {
            *o = (1.0 - fx) * (1.0 - fy) * at(i, j)[k]
                + fx * (1.0 - fy) * at(i + 1, j)[k]
                + (1.0 - fx) * fy * at(i, j + 1)[k]
                + fx * fy * at(i + 1, j + 1)[k];
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// A streamline from `(x, y)`: midpoint steps of length `ds` along `(u, v)/|(u, v)|`,
    /// at most `n` points, until it leaves the grid or the flow stagnates.
    pub fn streamline(&self, x: f64, y: f64, ds: f64, n: usize) -> Vec<(f64, f64)> {
        let dir = |x: f64, y: f64| -> Option<[f64; 2]> {
            let v = self.velocity(x, y)?;
            let s = (v[0] * v[0] + v[1] * v[1]).sqrt();
            (s > 1e-12).then(|| [v[0] / s, v[1] / s])
        };
        let mut p = (x, y);
        let mut out = vec![p];
        for _ in 0..n {
            let Some(d1) = dir(p.0, p.1) else { break };
            let mid = (p.0 + 0.5 * ds * d1[0], p.1 + 0.5 * ds * d1[1]);
            let Some(d2) = dir(mid.0, mid.1) else { break };
            p = (p.0 + ds * d2[0], p.1 + ds * d2[1]);
            out.push(p);
        }
        out
    }
}

/// The slice files of a run.
pub fn read_slices(dir: &Path) -> Vec<Slice> {
    let Ok(entries) = std::fs::read_dir(dir.join("flow")) else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with("slice_z0_") && n.ends_with(".csv")
        })
        .filter_map(|e| parse_slice(&std::fs::read_to_string(e.path()).ok()?))
        .collect()
}

/// Heat map of the speed with streamlines and the membrane outline.
pub struct FlowFigure<'a> {
    /// Title.
    pub title: String,
    /// The slice.
    pub slice: &'a Slice,
    /// Membrane `z = 0` section (closed by the drawing), possibly empty.
    pub outline: Vec<(f64, f64)>,
}

/// Blue-to-yellow colour ramp for `s` in `[0, 1]` (viridis end points and midpoint).
fn ramp(s: f64) -> RGBColor {
    let s = s.clamp(0.0, 1.0);
    let stops = [
        (68.0, 1.0, 84.0),
        (33.0, 145.0, 140.0),
        (253.0, 231.0, 37.0),
    ];
    let (a, b, f) = if s < 0.5 {
        (stops[0], stops[1], 2.0 * s)
    } else {
        (stops[1], stops[2], 2.0 * s - 1.0)
    };
    let m = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

impl Figure for FlowFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let s = self.slice;
        let (w, h) = (
            s.xs[s.xs.len() - 1] - s.xs[0],
            s.ys[s.ys.len() - 1] - s.ys[0],
        );
        let width = 1000u32;
        let plot_h = (900.0 * h / w).clamp(200.0, 900.0);
        (width, plot_h as u32 + 110)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let s = self.slice;
        root.fill(&WHITE).map_err(e)?;
        let (x0, x1) = (s.xs[0], s.xs[s.xs.len() - 1]);
        let (y0, y1) = (s.ys[0], s.ys[s.ys.len() - 1]);
        let smax = s
            .uvs
            .iter()
            .map(|v| v[2])
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            .max(1e-300);
        let caption = format!(
            "{} (colour: speed |u| from 0, dark, to {smax:.3} U, light)",
            self.title
        );
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [a]")
            .y_desc("y [a]")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(e)?;
        let nx = s.xs.len();
        // Cells centred on the nodes (half cells at the edges).
        let edge = |v: &[f64], i: usize| -> (f64, f64) {
            let lo = if i == 0 {
                v[0]
            } else {
                0.5 * (v[i - 1] + v[i])
            };
            let hi = if i + 1 == v.len() {
                v[i]
            } else {
                0.5 * (v[i] + v[i + 1])
            };
            (lo, hi)
        };
        chart
            .draw_series((0..s.ys.len()).flat_map(|j| {
                (0..nx).filter_map(move |i| {
                    let sp = s.uvs[j * nx + i][2];
                    sp.is_finite().then(|| {
                        let (xa, xb) = edge(&s.xs, i);
                        let (ya, yb) = edge(&s.ys, j);
                        Rectangle::new([(xa, ya), (xb, yb)], ramp(sp / smax).filled())
                    })
                })
            }))
            .map_err(e)?;
        let ds = 0.25 * (s.xs[1] - s.xs[0]).abs().max((s.ys[1] - s.ys[0]).abs());
        let n_lines = 15;
        for k in 0..n_lines {
            let y = y0 + (y1 - y0) * (k as f64 + 0.5) / n_lines as f64;
            let line = s.streamline(x0, y, ds, 20 * (nx + s.ys.len()));
            chart
                .draw_series(LineSeries::new(line, WHITE.mix(0.9).stroke_width(1)))
                .map_err(e)?;
        }
        if !self.outline.is_empty() {
            let mut c = self.outline.clone();
            c.push(c[0]);
            chart
                .draw_series(LineSeries::new(c, BLACK.stroke_width(2)))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// `streamlines_<g>_ca<Ca>.png` for each run with a flow slice.
pub fn figures(g: &Group, sink: &mut Sink) -> Result<(), DriverError> {
    let (name, runs) = g;
    for r in runs {
        figure(name, r, sink)?;
    }
    Ok(())
}

fn figure(name: &str, r: &RunData, sink: &mut Sink) -> Result<(), DriverError> {
    let file = format!("streamlines_{}_{}", slug(name), r.tag);
    let slices = read_slices(&r.dir);
    let Some(slice) = slices
        .iter()
        .min_by(|a, b| a.x_c.abs().total_cmp(&b.x_c.abs()))
    else {
        sink.skip(
            &file,
            format!("no flow/slice_z0_*.csv in {}", r.dir.display()),
        );
        return Ok(());
    };
    let outline = read_sections(&r.dir)
        .into_iter()
        .filter(|s| (s.x_c - slice.x_c).abs() <= 0.1)
        .min_by(|a, b| {
            (a.x_c - slice.x_c)
                .abs()
                .total_cmp(&(b.x_c - slice.x_c).abs())
        })
        .map(|s| s.curves[0].clone())
        .unwrap_or_default();
    sink.write(
        &file,
        &FlowFigure {
            title: format!(
                "{name}, {}: flow speed and streamlines in z = 0 (t = {:.2}, x_c = {:.2})",
                r.ca_label(),
                slice.t,
                slice.x_c
            ),
            slice,
            outline,
        },
    )
}
