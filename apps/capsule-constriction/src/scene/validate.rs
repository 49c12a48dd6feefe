//! Validation of a resolved scene: every range of docs/errors.md, each error naming the key, the
//! value and the allowed range.

use super::kinds::{FlowKind, GeometryKind};
use super::resolved::Scene;
use crate::error::DriverError;

impl Scene {
    /// Checks every range of docs/errors.md on a resolved scene.
    pub fn validate(&self) -> Result<(), DriverError> {
        let g = &self.geometry;
        let pos = |key: &str, v: f64| -> Result<(), DriverError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DriverError::invalid(key, v, "a finite number > 0"))
            }
        };
        pos("flow.ca", self.flow.ca)?;
        pos("flow.mean_velocity", self.flow.mean_velocity)?;
        pos("flow.shear_rate", self.flow.shear_rate)?;
        pos("capsule.radius", self.capsule.radius)?;
        pos("geometry.length", g.length)?;
        pos("geometry.depth", g.depth)?;
        pos("geometry.height", g.height)?;
        let non_negative = |key: &str, v: f64, note: &str| -> Result<(), DriverError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(DriverError::invalid(
                    key,
                    v,
                    format!("a finite number >= 0{note}"),
                ))
            }
        };
        if !(self.membrane.skalak_c.is_finite() && self.membrane.skalak_c > 0.0) {
            return Err(DriverError::invalid(
                "membrane.skalak_c",
                self.membrane.skalak_c,
                "a finite number > 0 (C = 1 in the reference study)",
            ));
        }
        non_negative("membrane.cb", self.membrane.cb, " (0 switches bending off)")?;
        let rr = self.membrane.reference_radius;
        if !(rr.is_finite() && rr > 0.0 && rr <= self.capsule.radius) {
            return Err(DriverError::invalid(
                "membrane.reference_radius",
                rr,
                format!("(0, capsule.radius = {}]", self.capsule.radius),
            ));
        }
        let r = &self.resolution;
        let p = r.sh_degree;
        if !(4..=64).contains(&p) {
            return Err(DriverError::invalid("resolution.sh_degree", p, "4 ..= 64"));
        }
        let d = r.dealias;
        if !(1..=3).contains(&d) {
            return Err(DriverError::invalid("resolution.dealias", d, "1 ..= 3"));
        }
        pos("resolution.alpha", r.alpha)?;
        pos("resolution.cutoff", r.cutoff)?;
        for (key, v) in [
            ("resolution.global_nx", r.global_nx),
            ("resolution.global_ny", r.global_ny),
            ("resolution.global_nz", r.global_nz),
        ] {
            if !(4..=1024).contains(&v) {
                return Err(DriverError::invalid(key, v, "4 ..= 1024"));
            }
        }
        let tol = r.rtol;
        if !(tol.is_finite() && tol > 0.0 && tol <= 0.1) {
            return Err(DriverError::invalid("resolution.rtol", tol, "(0, 0.1]"));
        }
        let (dt0, dtmin, dtmax) = (r.dt_initial, r.dt_min, r.dt_max);
        pos("resolution.dt_min", dtmin)?;
        if !(dtmax.is_finite() && dtmax > dtmin) {
            return Err(DriverError::invalid(
                "resolution.dt_max",
                dtmax,
                format!("finite and > resolution.dt_min = {dtmin}"),
            ));
        }
        if !(dt0.is_finite() && dt0 >= dtmin && dt0 <= dtmax) {
            return Err(DriverError::invalid(
                "resolution.dt_initial",
                dt0,
                format!("[dt_min, dt_max] = [{dtmin}, {dtmax}]"),
            ));
        }
        let ge = r.global_every;
        if !(1..=100).contains(&ge) {
            return Err(DriverError::invalid(
                "resolution.global_every",
                ge,
                "1 ..= 100",
            ));
        }
        non_negative(
            "resolution.preconditioner_memory_gb",
            r.preconditioner_memory_gb,
            " (0: always the flat preconditioner)",
        )?;
        non_negative("resolution.wall_skip_distance", r.wall_skip_distance, "")?;
        pos("protocol.hold_tol", self.protocol.hold_tol)?;
        pos("protocol.hold_max_time", self.protocol.hold_max_time)?;
        pos("protocol.t_end", self.protocol.t_end)?;
        pos("output.dt", self.output.dt)?;
        let o = &self.output;
        if !(1..=128).contains(&o.vtk_degree) {
            return Err(DriverError::invalid(
                "output.vtk_degree",
                o.vtk_degree,
                "1 ..= 128",
            ));
        }
        if !(o.flow_spacing.is_finite() && o.flow_spacing >= 0.01) {
            return Err(DriverError::invalid(
                "output.flow_spacing",
                o.flow_spacing,
                "a finite number >= 0.01",
            ));
        }
        if !(o.flow_half_length.is_finite()
            && o.flow_half_length > 0.0
            && o.flow_half_length <= 0.5 * g.length.max(1.0))
        {
            return Err(DriverError::invalid(
                "output.flow_half_length",
                o.flow_half_length,
                format!("(0, geometry.length / 2 = {}]", 0.5 * g.length),
            ));
        }
        pos("output.dx", self.output.dx)?;
        if let Some(v) = self.output.sections.iter().find(|v| !v.is_finite()) {
            return Err(DriverError::invalid(
                "output.sections",
                v,
                "a list of finite positions x_c",
            ));
        }

        // Flow and domain must agree.
        match (self.flow.kind, g.kind == GeometryKind::Unbounded) {
            (FlowKind::Shear, true) | (FlowKind::Channel, false) => {}
            (FlowKind::Shear, false) => {
                return Err(DriverError::invalid(
                    "flow.kind",
                    "shear",
                    "`shear` needs geometry.kind = \"unbounded\"",
                ));
            }
            (FlowKind::Channel, true) => {
                return Err(DriverError::invalid(
                    "flow.kind",
                    "channel",
                    "`channel` needs geometry.kind = channel, duct or constriction",
                ));
            }
        }
        let (x, y, z) = (self.capsule.x, self.capsule.y, self.capsule.z);
        for (key, v) in [("capsule.x", x), ("capsule.y", y), ("capsule.z", z)] {
            if !v.is_finite() {
                return Err(DriverError::invalid(key, v, "a finite number"));
            }
        }
        if g.kind == GeometryKind::Unbounded {
            return Ok(());
        }
        let a = self.capsule.radius;
        if 2.0 * a >= g.height {
            return Err(DriverError::invalid(
                "capsule.radius",
                a,
                format!("< geometry.height / 2 = {}", 0.5 * g.height),
            ));
        }
        if matches!(g.kind, GeometryKind::Constriction | GeometryKind::Step) {
            if !(g.gap > 0.0 && g.gap <= g.height) {
                return Err(DriverError::invalid(
                    "geometry.gap",
                    g.gap,
                    format!(
                        "(0, geometry.height = {}]: the constriction must fit in the channel",
                        g.height
                    ),
                ));
            }
            if !(g.constriction_length > 0.0 && g.constriction_length < g.length) {
                return Err(DriverError::invalid(
                    "geometry.constriction_length",
                    g.constriction_length,
                    format!("(0, geometry.length = {})", g.length),
                ));
            }
            if !(g.yb == 0.0 || g.yb == 0.5 * g.height) {
                return Err(DriverError::invalid(
                    "geometry.yb",
                    g.yb,
                    format!(
                        "0 (symmetric) or geometry.height / 2 = {} (asymmetric)",
                        0.5 * g.height
                    ),
                ));
            }
            if g.kind == GeometryKind::Constriction
                && (g.exponent == 0 || g.exponent % 2 == 1 || g.exponent > 200)
            {
                return Err(DriverError::invalid(
                    "geometry.exponent",
                    g.exponent,
                    "an even integer in 2 ..= 200",
                ));
            }
        }
        if g.side_walls() && 2.0 * (z.abs() + a) >= g.depth {
            return Err(DriverError::invalid(
                "capsule.z",
                z,
                format!(
                    "|z| + radius < geometry.depth / 2 = {}: the capsule must be inside the duct",
                    0.5 * g.depth
                ),
            ));
        }
        if !(-0.5 * g.length..0.5 * g.length).contains(&x) {
            return Err(DriverError::invalid(
                "capsule.x",
                x,
                format!("[-L/2, L/2) = [{}, {})", -0.5 * g.length, 0.5 * g.length),
            ));
        }
        if g.kind == GeometryKind::Tabulated && g.profile.is_empty() {
            return Err(DriverError::invalid(
                "geometry.profile",
                "\"\"",
                "a CSV file with columns x,y_bottom,y_top (geometry.kind = \"tabulated\")",
            ));
        }
        // Builds (and so validates) the walls: the rounded step's corner radius, the table.
        let channel = g.channel()?;
        // The whole sphere must clear both walls: sample the walls over its x extent.
        for k in 0..=64 {
            let s = -1.0 + 2.0 * k as f64 / 64.0;
            let xs = x + a * s;
            let half = a * (1.0 - s * s).max(0.0).sqrt();
            let (bot, top) = (channel.bottom_at(xs)[0], channel.top_at(xs)[0]);
            if y + half >= top || y - half <= bot {
                return Err(DriverError::invalid(
                    "capsule.y",
                    y,
                    format!(
                        "the capsule (centre x = {x}, y = {y}, radius {a}) must be inside the \
                         channel: at x = {xs:.3} the walls are y = {bot:.3} .. {top:.3}"
                    ),
                ));
            }
        }
        let xe = self.protocol.x_end;
        if self.protocol.release && !(xe.is_finite() && xe > x && xe < x + g.length) {
            return Err(DriverError::invalid(
                "protocol.x_end",
                xe,
                format!("(capsule.x, capsule.x + L) = ({x}, {})", x + g.length),
            ));
        }
        Ok(())
    }
}
