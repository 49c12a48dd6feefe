//! The walls of a scene as a `channel-geometry` channel: the study's `sin^d` family, the rounded
//! step, a tabulated profile read from CSV, straight channel and duct (docs/model.md, Geometry).
//!
//! A tabulated profile is a CSV file named by `geometry.profile` with the header
//! `x,y_bottom,y_top` (lines starting with `#` are comments) and one row per sample, `x`
//! increasing strictly over at most one period `L = geometry.length`. Without a final row at
//! `x_0 + L` the table is closed periodically with the first row. The walls are the periodic
//! cubic splines through the samples ([`channel_geometry::TabulatedWall`]). A relative path is
//! relative to the scene file's directory (the current directory for a preset with `--set`).

use std::path::Path;

use channel_geometry::spec::{ConstrictionParams, StepParams, StraightParams, TabulatedParams};
use channel_geometry::{Channel, Spanwise};

use super::kinds::GeometryKind;
use super::sections::GeometryConfig;
use crate::error::DriverError;

/// A wall table as read from CSV (one period, closed).
#[derive(Clone, Debug, PartialEq)]
pub struct WallTable {
    /// Sample positions, strictly increasing, `x.last = x.first + L`.
    pub x: Vec<f64>,
    /// Bottom wall heights.
    pub bottom: Vec<f64>,
    /// Top wall heights.
    pub top: Vec<f64>,
}

impl WallTable {
    /// Reads `path` and closes the table over the period `length`. Errors name the key
    /// `geometry.profile`, the file and the line.
    pub fn read(path: &Path, length: f64) -> Result<WallTable, DriverError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            DriverError::invalid(
                "geometry.profile",
                path.display(),
                format!("a readable CSV file with columns x,y_bottom,y_top ({e})"),
            )
        })?;
        Self::parse(&text, length).map_err(|why| {
            DriverError::invalid(
                "geometry.profile",
                path.display(),
                format!("a CSV with the header x,y_bottom,y_top and numeric rows: {why}"),
            )
        })
    }

    /// Parses the CSV text (see the module docs).
    pub fn parse(text: &str, length: f64) -> Result<WallTable, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hl, header) = lines.next().ok_or("the file has no header")?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names != ["x", "y_bottom", "y_top"] {
            return Err(format!("line {hl}: header is `{header}`"));
        }
        let mut t = WallTable {
            x: Vec::new(),
            bottom: Vec::new(),
            top: Vec::new(),
        };
        for (n, line) in lines {
            let v: Vec<&str> = line.split(',').map(str::trim).collect();
            if v.len() != 3 {
                return Err(format!("line {n} has {} fields, not 3", v.len()));
            }
            let mut row = [0.0; 3];
            for (k, s) in v.iter().enumerate() {
                row[k] = s
                    .parse::<f64>()
                    .ok()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| {
                        format!("line {n}: `{s}` ({}) is not a finite number", names[k])
                    })?;
            }
            t.x.push(row[0]);
            t.bottom.push(row[1]);
            t.top.push(row[2]);
        }
        let (Some(&first), Some(&last)) = (t.x.first(), t.x.last()) else {
            return Err("no data rows".into());
        };
        let span = last - first;
        let tol = channel_geometry::profile::TABLE_PERIODIC_RTOL * length;
        if span > length + tol {
            return Err(format!(
                "the rows span {span} in x, more than the period geometry.length = {length}"
            ));
        }
        if span < length - tol {
            t.x.push(first + length);
            t.bottom.push(t.bottom[0]);
            t.top.push(t.top[0]);
        }
        Ok(t)
    }

    /// `[x_first, x_last]` of the samples where the gap is narrower than the widest gap by more
    /// than 1e-3 of the gap range: the constriction. `None` for a table of constant gap.
    pub fn narrow_extent(&self) -> Option<(f64, f64)> {
        let gaps: Vec<f64> = self
            .top
            .iter()
            .zip(&self.bottom)
            .map(|(t, b)| t - b)
            .collect();
        let (lo, hi) = gaps
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &g| {
                (a.min(g), b.max(g))
            });
        if hi - lo <= 0.0 || hi.is_nan() || lo.is_nan() {
            return None;
        }
        let cut = hi - 1e-3 * (hi - lo);
        let mut idx = gaps
            .iter()
            .enumerate()
            .filter(|(_, g)| **g < cut)
            .map(|(i, _)| i);
        let a = idx.next()?;
        let b = idx.next_back().unwrap_or(a);
        Some((self.x[a], self.x[b]))
    }
}

impl GeometryConfig {
    /// Whether the walls narrow somewhere (the `sin^d` family, the rounded step, a table).
    pub fn constricted(&self) -> bool {
        matches!(
            self.kind,
            GeometryKind::Constriction | GeometryKind::Step | GeometryKind::Tabulated
        )
    }

    /// `[x_start, x_end]` of the constriction: `+-l/2` for the analytic kinds, the narrowed
    /// samples of a table ([`WallTable::narrow_extent`]; `None` when the file cannot be read,
    /// which validation reports); `None` for straight walls.
    pub fn constriction_extent(&self) -> Option<(f64, f64)> {
        match self.kind {
            GeometryKind::Constriction | GeometryKind::Step => {
                let h = 0.5 * self.constriction_length;
                Some((-h, h))
            }
            GeometryKind::Tabulated => WallTable::read(Path::new(&self.profile), self.length)
                .ok()?
                .narrow_extent(),
            _ => None,
        }
    }

    /// The `channel-geometry` channel of these walls (validated by the geometry crate).
    pub fn channel(&self) -> Result<Channel, DriverError> {
        let span = if self.side_walls() {
            Spanwise::Walls
        } else {
            Spanwise::Periodic
        };
        let ch = match self.kind {
            GeometryKind::Constriction => ConstrictionParams {
                length: self.length,
                depth: self.depth,
                constriction_length: self.constriction_length,
                gap: self.gap,
                yb: self.yb,
                exponent: self.exponent as f64,
                height: self.height,
                spanwise: span,
            }
            .build(),
            GeometryKind::Step => self.step_params(span).build(),
            GeometryKind::Tabulated => {
                let t = WallTable::read(Path::new(&self.profile), self.length)?;
                TabulatedParams {
                    length: self.length,
                    depth: self.depth,
                    spanwise: span,
                    x: t.x,
                    top: t.top,
                    bottom: t.bottom,
                }
                .build()
            }
            _ => StraightParams {
                length: self.length,
                depth: self.depth,
                height: self.height,
            }
            .build(span),
        };
        ch.map_err(|e| self.geometry_error(e))
    }

    pub(super) fn step_params(&self, spanwise: Spanwise) -> StepParams {
        StepParams {
            length: self.length,
            depth: self.depth,
            constriction_length: self.constriction_length,
            gap: self.gap,
            yb: self.yb,
            corner_radius: self.corner_radius,
            height: self.height,
            spanwise,
        }
    }

    /// A geometry-crate error as the scene key it concerns.
    fn geometry_error(&self, e: channel_geometry::GeometryError) -> DriverError {
        use channel_geometry::GeometryError as G;
        match &e {
            G::CornerRadiusTooSmall { .. } | G::CornerRadiusTooLarge { .. } => {
                DriverError::invalid("geometry.corner_radius", self.corner_radius, e.to_string())
            }
            G::TableTooShort { .. }
            | G::TableNotMonotone { .. }
            | G::TableSpan { .. }
            | G::TableNotPeriodic { .. }
            | G::NonFiniteValue { .. }
            | G::WallsCross { .. }
                if self.kind == GeometryKind::Tabulated =>
            {
                DriverError::invalid("geometry.profile", &self.profile, e.to_string())
            }
            _ => DriverError::Geometry(e),
        }
    }
}
