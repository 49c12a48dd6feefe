//! PNG plots of the main curves (plotters, bitmap backend, the shipped DejaVu Sans font), and
//! the panel figures of `capsule-constriction figures` (PNG and SVG from one drawing code).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

use crate::error::DriverError;
use crate::output::Row;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TTF shipped with the crate; failure would be a build defect.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve: label and `(x, y)` points.
pub type Curve = (String, Vec<(f64, f64)>);

/// Draws `curves` into a PNG at `path` (one [`Panel`], a legend when there are several curves).
pub fn line_plot(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    curves: &[Curve],
) -> Result<(), DriverError> {
    let mut panel = Panel::new("", xlabel, ylabel);
    for (k, (label, pts)) in curves.iter().enumerate() {
        let label = if curves.len() > 1 {
            label.clone()
        } else {
            String::new()
        };
        panel
            .series
            .push(Series::new(label, pts.clone(), Mark::Line, k));
    }
    if !panel.has_data() {
        return Ok(());
    }
    let text = path.as_os_str().to_string_lossy();
    let stem = PathBuf::from(text.strip_suffix(".png").unwrap_or(&text));
    let fig = PanelFigure {
        title,
        panels: &[panel],
        cols: 1,
    };
    render(&stem, &fig, false).map(|_| ())
}

/// The standard plots of a run: area, perimeter, Taylor parameter, velocity and tensions against
/// `x_c` (or against `t` for shear scenes and hold-only runs). Returns the written file names.
pub fn standard_plots(
    dir: &Path,
    name: &str,
    rows: &[Row],
    shear: bool,
) -> Result<Vec<String>, DriverError> {
    let against_t = shear
        || rows
            .iter()
            .all(|r| r.phase != crate::output::Phase::Release);
    let sel: Vec<&Row> = if against_t {
        rows.iter().collect()
    } else {
        rows.iter()
            .filter(|r| r.phase == crate::output::Phase::Release)
            .collect()
    };
    let xv = |r: &Row| if against_t { r.t } else { r.x_c };
    let xl = if against_t { "t" } else { "x_c" };
    let series = |f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
        sel.iter().map(|r| (xv(r), f(r))).collect()
    };
    let mut out = Vec::new();
    let mut plot =
        |file: &str, title: &str, yl: &str, curves: Vec<Curve>| -> Result<(), DriverError> {
            line_plot(
                &dir.join(file),
                &format!("{name}: {title}"),
                xl,
                yl,
                &curves,
            )?;
            out.push(file.to_string());
            Ok(())
        };
    if against_t {
        plot(
            "area.png",
            "surface area",
            "A / A_R",
            vec![("A/A_R".into(), series(&|r| r.area_ratio_ref))],
        )?;
    } else {
        plot(
            "area.png",
            "surface area",
            "A / A_0",
            vec![("A/A_0".into(), series(&|r| r.area_ratio_ss))],
        )?;
    }
    plot(
        "perimeter.png",
        "z = 0 section perimeter",
        "P",
        vec![("P".into(), series(&|r| r.perimeter_xy))],
    )?;
    let mut taylor = vec![("theta (bounding box)".to_string(), series(&|r| r.taylor_xy))];
    if shear {
        taylor.push(("D (inertia ellipsoid)".into(), series(&|r| r.taylor_d)));
    }
    plot("taylor.png", "Taylor parameter", "theta, D", taylor)?;
    plot(
        "velocity.png",
        "capsule velocity",
        "V_cap, phi_V",
        vec![
            ("V_cap".into(), series(&|r| r.v_cap)),
            ("phi_V".into(), series(&|r| r.phi_v)),
        ],
    )?;
    plot(
        "tensions.png",
        "principal tensions",
        "tau / Gs",
        vec![
            ("tau_maj".into(), series(&|r| r.tau_maj)),
            ("tau_iso".into(), series(&|r| r.tau_iso)),
        ],
    )?;
    Ok(out)
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Solid line.
    Line,
    /// Dashed line (fits, references).
    Dashed,
    /// Markers only.
    Points,
    /// Solid line with markers.
    LinePoints,
}

/// One series of a panel: legend label (empty: none), points, mark and colour index.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label; empty for no legend entry.
    pub label: String,
    /// `(x, y)` points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Index into the palette (series of one run share it).
    pub color: usize,
}

impl Series {
    /// A series.
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        mark: Mark,
        color: usize,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            mark,
            color,
        }
    }
}

/// One panel: title, axis labels (symbols and units) and series.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// Label of the horizontal axis.
    pub xlabel: String,
    /// Label of the vertical axis.
    pub ylabel: String,
    /// The series.
    pub series: Vec<Series>,
    /// Same scale on both axes (shapes).
    pub equal_aspect: bool,
}

impl Panel {
    /// A panel without series.
    pub fn new(
        title: impl Into<String>,
        xlabel: impl Into<String>,
        ylabel: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            xlabel: xlabel.into(),
            ylabel: ylabel.into(),
            ..Default::default()
        }
    }

    /// Whether any series has a finite point.
    pub fn has_data(&self) -> bool {
        self.series
            .iter()
            .any(|s| s.points.iter().any(|(x, y)| x.is_finite() && y.is_finite()))
    }
}

/// Palette of the overlaid series (colour-blind-friendly order of Wong 2011, Nature Methods
/// 8:441, then black).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

/// Something drawable on any plotters backend (PNG and SVG share the drawing code).
pub trait Figure {
    /// Pixel size.
    fn size(&self) -> (u32, u32);
    /// Draws onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Panels on a grid of `cols` columns.
pub struct PanelFigure<'a> {
    /// Title over the figure.
    pub title: &'a str,
    /// The panels, row by row.
    pub panels: &'a [Panel],
    /// Columns of the grid.
    pub cols: usize,
}

fn range_of(pts: impl Iterator<Item = (f64, f64)>) -> Option<[f64; 4]> {
    let mut r = [f64::MAX, f64::MIN, f64::MAX, f64::MIN];
    let mut any = false;
    for (x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        any = true;
        r = [r[0].min(x), r[1].max(x), r[2].min(y), r[3].max(y)];
    }
    any.then_some(r)
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.05 * lo.abs().max(1e-3)
    };
    (lo - pad, hi + pad)
}

/// The corner of the panel (the quarter of its range) holding the fewest points, for the legend.
fn legend_corner(p: &Panel, [x0, x1, y0, y1]: [f64; 4]) -> SeriesLabelPosition {
    let mut count = [0usize; 4];
    for (x, y) in p.series.iter().flat_map(|s| s.points.iter()) {
        let (u, v) = ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
        if !(u.is_finite() && v.is_finite()) {
            continue;
        }
        let right = u > 0.5;
        let upper = v > 0.5;
        count[usize::from(right) + 2 * usize::from(upper)] += 1;
    }
    // Preference on ties: upper right, upper left, lower right, lower left.
    let order = [
        (3, SeriesLabelPosition::UpperRight),
        (2, SeriesLabelPosition::UpperLeft),
        (1, SeriesLabelPosition::LowerRight),
        (0, SeriesLabelPosition::LowerLeft),
    ];
    order
        .into_iter()
        .min_by_key(|(k, _)| count[*k])
        .map(|(_, pos)| pos)
        .unwrap_or(SeriesLabelPosition::UpperRight)
}

/// Draws one panel into `area`.
pub fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let Some(r) = range_of(p.series.iter().flat_map(|s| s.points.iter().copied())) else {
        return Ok(());
    };
    let (mut x0, mut x1) = padded(r[0], r[1]);
    let (mut y0, mut y1) = padded(r[2], r[3]);
    if p.equal_aspect {
        let (w, h) = area.dim_in_pixel();
        let (pw, ph) = ((w as f64 - 90.0).max(1.0), (h as f64 - 80.0).max(1.0));
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
        (y0, y1) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.xlabel)
        .y_desc(&p.ylabel)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    for s in &p.series {
        let color = PALETTE[s.color % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let anno = match s.mark {
            Mark::Line | Mark::LinePoints => chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(e)?,
            Mark::Dashed => chart
                .draw_series(DashedLineSeries::new(
                    pts.clone(),
                    6,
                    4,
                    color.stroke_width(2),
                ))
                .map_err(e)?,
            Mark::Points => chart
                .draw_series(pts.iter().map(|&q| Circle::new(q, 4, color.filled())))
                .map_err(e)?,
        };
        if !s.label.is_empty() {
            let w = if s.mark == Mark::Points { 6 } else { 2 };
            anno.label(s.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(w))
            });
        }
        if s.mark == Mark::LinePoints {
            chart
                .draw_series(pts.iter().map(|&q| Circle::new(q, 3, color.filled())))
                .map_err(e)?;
        }
    }
    if p.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(legend_corner(p, [x0, x1, y0, y1]))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

impl Figure for PanelFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        if self.panels.len() <= 1 {
            return (900, 600);
        }
        (560 * cols as u32, 60 + 420 * rows as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let root = root.titled(self.title, ("sans-serif", 22)).map_err(e)?;
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let areas = root.split_evenly((rows, cols));
        for (p, a) in self.panels.iter().zip(areas.iter()) {
            draw_panel(a, p)?;
        }
        Ok(())
    }
}

/// Writes `fig` to `STEM.png` (and `STEM.svg` with `svg`), atomically; returns the files.
pub fn render(stem: &Path, fig: &impl Figure, svg: bool) -> Result<Vec<PathBuf>, DriverError> {
    register_font();
    let err = |path: &Path, m: String| DriverError::Plot {
        path: path.display().to_string(),
        message: m,
    };
    // Appended, not `with_extension`: stems may contain dots (`..._ca0.3`).
    let with = |ext: &str| {
        let mut s = stem.as_os_str().to_owned();
        s.push(ext);
        PathBuf::from(s)
    };
    let mut out = Vec::new();
    let png = with(".png");
    // The bitmap backend picks the format from the extension, hence `NAME.tmp.png`.
    let tmp = with(".tmp.png");
    {
        let root = BitMapBackend::new(&tmp, fig.size()).into_drawing_area();
        fig.draw(&root).map_err(|m| err(&png, m))?;
        root.present().map_err(|m| err(&png, m.to_string()))?;
    }
    std::fs::rename(&tmp, &png).map_err(|e| DriverError::io(&png, e))?;
    out.push(png);
    if svg {
        let path = with(".svg");
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, fig.size()).into_drawing_area();
            fig.draw(&root).map_err(|m| err(&path, m))?;
            root.present().map_err(|m| err(&path, m.to_string()))?;
        }
        crate::output::write_atomic(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}
