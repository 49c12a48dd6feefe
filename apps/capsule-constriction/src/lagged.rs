//! The split plan's lagged global part (`resolution.global_every > 1`, docs/method.md, Time
//! stepping): how it is carried between refreshes (`resolution.global_lag`) and how it is saved
//! in a model's state (checkpoints), so that a resumed run continues bit for bit.
//!
//! `hold` reuses the last solve's velocity at each surface point (a zeroth-order hold in time:
//! its error grows like the lag window). `linear` extrapolates point by point from the last two
//! solves, `v(t) = v1 + (t - t1) (v1 - v0) / (t1 - t0)` (first-order hold: the error grows like
//! the window squared). Both follow the surface points (material points), not fixed positions:
//! the global part moves with the capsule.

use ggem_stokes::{GlobalSolver, SplitInfo, SplitPlan, SplitSurface};

use crate::error::DriverError;
use crate::scene::GlobalLagKind;

/// When the global part is solved (`resolution.global_every = k`, `resolution.global_lag`):
/// at every stage (`k = 1` with `hold`: no lag), or only at the first stage of every `k`-th
/// step (any `k > 1`; and `k = 1` with `linear`: once per step, extrapolated through the
/// step's other stages).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RefreshRule {
    every: u64,
    every_stage: bool,
    lag: GlobalLagKind,
}

impl RefreshRule {
    /// The rule of a scene's `global_every` and `global_lag`.
    pub fn new(every: u32, lag: GlobalLagKind) -> Self {
        RefreshRule {
            every: u64::from(every.max(1)),
            every_stage: every <= 1 && lag == GlobalLagKind::Hold,
            lag,
        }
    }

    /// The rule of a scene's resolution (`global_every`, `global_lag`).
    pub fn of(r: &crate::scene::ResolutionConfig) -> Self {
        RefreshRule::new(r.global_every, r.global_lag)
    }

    /// A few words: when the global part is solved (the `presets` listing).
    pub fn summary(&self) -> String {
        match (self.every_stage, self.every) {
            (true, _) => "global part solved at every stage".into(),
            (false, 1) => "global part solved once per step (extrapolated)".into(),
            (false, k) => format!("global part solved every {k} steps"),
        }
    }

    /// One log line: when the global part is solved and what it is between solves.
    pub fn describe(&self) -> String {
        let (between, name) = match self.lag {
            GlobalLagKind::Hold => ("held", "hold"),
            GlobalLagKind::Linear => ("extrapolated linearly from the last two solves", "linear"),
        };
        match (self.every_stage, self.every) {
            (true, _) => "global part: solved at every stage (no lag)".into(),
            (false, 1) => format!(
                "global part: solved at the first stage of every step, {between} through its \
                 other stages (resolution.global_every = 1, global_lag = {name})"
            ),
            (false, k) => format!(
                "global part: solved at the first stage of every {k}-th step, {between} in \
                 between (resolution.global_every = {k}, global_lag = {name})"
            ),
        }
    }

    /// The rule the models carry the global part by between solves: the scene's
    /// `global_lag`, except under "every stage", where the only evaluations without a solve are
    /// the output rows' and sections' (at times inside the last step): those take `linear`,
    /// the last two stage solves (the step's last two stages) extrapolated to the row's time,
    /// an error second order in the step. Held, a row would get the global part of the step's
    /// end, an error first order in the step: `V_cap(0)` 0.19 % above the capsule's actual
    /// `dx_c/dt` on the standard S4 passage at `Ca = 0.3` (docs/performance.md, "The lagged
    /// global part"). The trajectory is the same either way: every stage solves.
    pub fn model_lag(&self) -> GlobalLagKind {
        if self.every_stage {
            GlobalLagKind::Linear
        } else {
            self.lag
        }
    }

    /// Whether the step after `accepted` accepted steps recomputes its first stage with a
    /// fresh global solve (instead of reusing the last step's final stage).
    pub fn at_step(&self, accepted: u64) -> bool {
        !self.every_stage && accepted.is_multiple_of(self.every)
    }

    /// Whether an evaluation solves: every one under "every stage", else the first stage of a
    /// step that [`RefreshRule::at_step`] refreshes (`first`).
    pub fn at_eval(&self, first: bool) -> bool {
        self.every_stage || first
    }
}

/// Linear extrapolation in time through `(t0, v0)` and `(t1, v1)`, evaluated at `t`, into
/// `out` (element by element; `v1` held when `t1 <= t0`).
pub fn extrapolate_linear(
    t: f64,
    (t0, v0): (f64, &[f64]),
    (t1, v1): (f64, &[f64]),
    out: &mut [f64],
) {
    let c = if t1 > t0 { (t - t1) / (t1 - t0) } else { 0.0 };
    for ((o, a), b) in out.iter_mut().zip(v0).zip(v1) {
        *o = b + c * (b - a);
    }
}

/// The last solves of a lagged quantity (at most two, oldest first: time and values) and its
/// value between them under a [`GlobalLagKind`].
#[derive(Clone, Debug, Default)]
pub struct SolveHistory {
    solves: Vec<(f64, Vec<f64>)>,
}

impl SolveHistory {
    /// Records a solve at `t`; a second solve at the same time replaces the first (a rejected
    /// step's first stage).
    pub fn record(&mut self, t: f64, v: &[f64]) {
        match self.solves.last_mut() {
            Some((tl, vl)) if *tl == t => vl.copy_from_slice(v),
            _ => {
                if self.solves.len() == 2 {
                    self.solves.remove(0);
                }
                self.solves.push((t, v.to_vec()));
            }
        }
    }

    /// The lagged value at `t` into `out`: the last solve under `hold` (and under `linear` with
    /// a single solve), else the linear extrapolation of the last two. `false` before any solve.
    pub fn value_at(&self, t: f64, kind: GlobalLagKind, out: &mut [f64]) -> bool {
        match (self.solves.as_slice(), kind) {
            ([], _) => false,
            ([(t0, v0), (t1, v1)], GlobalLagKind::Linear) => {
                extrapolate_linear(t, (*t0, v0), (*t1, v1), out);
                true
            }
            ([.., (_, last)], _) => {
                out.copy_from_slice(last);
                true
            }
        }
    }

    /// Number of solves kept (0, 1 or 2).
    pub fn len(&self) -> usize {
        self.solves.len()
    }

    /// Whether no solve is kept.
    pub fn is_empty(&self) -> bool {
        self.solves.is_empty()
    }

    /// The kept solves, oldest first.
    pub fn solves(&self) -> impl DoubleEndedIterator<Item = (f64, &[f64])> {
        self.solves.iter().map(|(t, v)| (*t, v.as_slice()))
    }

    /// Forgets every solve.
    pub fn clear(&mut self) {
        self.solves.clear();
    }
}

/// The global part of a split plan between refreshes: held or extrapolated.
#[derive(Clone, Debug)]
pub struct GlobalLag {
    kind: GlobalLagKind,
    /// The last solves of the global part at the surface points (`linear` only; under `hold`
    /// the plan keeps its last solve itself).
    history: SolveHistory,
    buf: Vec<[f64; 3]>,
}

impl GlobalLag {
    /// A lag rule without any solve yet.
    pub fn new(kind: GlobalLagKind) -> Self {
        GlobalLag {
            kind,
            history: SolveHistory::default(),
            buf: Vec::new(),
        }
    }

    /// [`SplitPlan::velocity_into`] at time `t` under this rule: without `refresh` and with two
    /// earlier solves, `linear` first replaces the plan's global part by its extrapolation to
    /// `t`; a solve is recorded ([`SolveHistory::record`]).
    pub fn velocity_into<G: GlobalSolver>(
        &mut self,
        plan: &mut SplitPlan<G>,
        surface: SplitSurface<'_>,
        t: f64,
        refresh: bool,
        out: &mut [[f64; 3]],
    ) -> Result<SplitInfo, DriverError> {
        let linear = self.kind == GlobalLagKind::Linear;
        if linear && !refresh && self.history.len() == 2 && plan.smooth_velocity().is_some() {
            self.buf.resize(out.len(), [0.0; 3]);
            self.history
                .value_at(t, self.kind, self.buf.as_flattened_mut());
            plan.set_smooth_velocity(&self.buf)?;
        }
        let info = plan.velocity_into(surface, refresh, out)?;
        if linear
            && info.global_solved
            && let Some(v) = plan.smooth_velocity()
        {
            self.history.record(t, v.as_flattened());
        }
        Ok(info)
    }

    /// Appends what the next steps need to `state`: the plan's lagged global part (`3 n`
    /// values) under `hold`; under `linear` the last solve and its time, then the one before
    /// and its time (`3 n + 1` or `6 n + 2` values; the plan's own part may be an
    /// extrapolation, the solves are what continue the run).
    pub fn save<G: GlobalSolver>(&self, plan: &SplitPlan<G>, state: &mut Vec<f64>) {
        if self.kind == GlobalLagKind::Hold || self.history.is_empty() {
            save_smooth(plan, state);
            return;
        }
        for (t, v) in self.history.solves().rev() {
            state.extend_from_slice(v);
            state.push(t);
        }
    }

    /// Restores what [`GlobalLag::save`] wrote (anything else forgets the global part: the next
    /// evaluation solves).
    pub fn restore<G: GlobalSolver>(
        &mut self,
        plan: &mut SplitPlan<G>,
        s: &[f64],
    ) -> Result<(), DriverError> {
        self.history.clear();
        let n3 = 3 * plan.single_layer().grid_len();
        if self.kind == GlobalLagKind::Hold || s.len() == n3 || s.is_empty() {
            return restore_smooth(plan, s);
        }
        if s.len() != n3 + 1 && s.len() != 2 * n3 + 2 {
            plan.invalidate_global();
            return Ok(());
        }
        for rec in s.chunks_exact(n3 + 1).rev() {
            self.history.record(rec[n3], &rec[..n3]);
        }
        plan.set_smooth_velocity(&points(&s[..n3]))?;
        Ok(())
    }
}

/// Flattened `[x0, y0, z0, ...]` as points.
fn points(s: &[f64]) -> Vec<[f64; 3]> {
    s.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// Appends the plan's lagged smooth velocity (`3 n` values), when it has one, to `state`.
pub fn save_smooth<G: GlobalSolver>(plan: &SplitPlan<G>, state: &mut Vec<f64>) {
    if let Some(smooth) = plan.smooth_velocity() {
        state.extend(smooth.iter().flatten());
    }
}

/// Restores a saved lagged smooth velocity (`3 n` values), or forgets it (anything else).
pub fn restore_smooth<G: GlobalSolver>(
    plan: &mut SplitPlan<G>,
    s: &[f64],
) -> Result<(), DriverError> {
    if s.len() == 3 * plan.single_layer().grid_len() {
        plan.set_smooth_velocity(&points(s))?;
    } else {
        plan.invalidate_global();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refresh_rule_lags_across_stages_except_at_one_with_hold() {
        let exact = RefreshRule::new(1, GlobalLagKind::Hold);
        assert!(!exact.at_step(0) && exact.at_eval(false));
        let per_step = RefreshRule::new(1, GlobalLagKind::Linear);
        assert!(per_step.at_step(0) && per_step.at_step(7) && !per_step.at_eval(false));
        let three = RefreshRule::new(3, GlobalLagKind::Hold);
        assert!(three.at_step(6) && !three.at_step(7) && !three.at_eval(false));
        assert!(three.at_eval(true));
    }

    #[test]
    fn history_holds_or_extrapolates_and_replaces_a_repeated_time() {
        let mut h = SolveHistory::default();
        let mut out = [0.0];
        assert!(!h.value_at(1.0, GlobalLagKind::Hold, &mut out));
        h.record(0.0, &[1.0]);
        // One solve: both rules hold it.
        assert!(h.value_at(0.5, GlobalLagKind::Linear, &mut out) && out == [1.0]);
        h.record(1.0, &[5.0]);
        h.record(1.0, &[3.0]); // the same time again: replaces, does not shift
        assert_eq!(h.len(), 2);
        assert!(h.value_at(1.5, GlobalLagKind::Hold, &mut out) && out == [3.0]);
        assert!(h.value_at(1.5, GlobalLagKind::Linear, &mut out) && out == [4.0]);
        h.record(2.0, &[0.0]); // a third: the oldest goes
        let kept: Vec<f64> = h.solves().map(|(t, _)| t).collect();
        assert_eq!(kept, [1.0, 2.0]);
    }

    #[test]
    fn linear_extrapolation_is_exact_on_lines_and_holds_on_a_single_time() {
        // v(t) = 2 - 3 t and 0.5 + t, sampled at t = 1 and 1.5, extrapolated to 2.25.
        let v0 = [2.0 - 3.0, 1.5];
        let v1 = [2.0 - 4.5, 2.0];
        let mut out = [0.0; 2];
        extrapolate_linear(2.25, (1.0, &v0), (1.5, &v1), &mut out);
        assert!((out[0] - (2.0 - 6.75)).abs() < 1e-14 && (out[1] - 2.75).abs() < 1e-14);
        extrapolate_linear(2.25, (1.5, &v0), (1.5, &v1), &mut out);
        assert_eq!(out, v1);
    }
}
