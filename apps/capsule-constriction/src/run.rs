//! The run loop: protocol phases, output rows, snapshots, checkpoints, plots and the summary.
//!
//! Everything that determines the future of a run lives in [`Checkpoint`] (scene, integrator
//! state with its first-same-as-last derivative, positions, the model's lagged state, the rows
//! written so far, the protocol bookkeeping), written with exact float round trip (`serde_json`
//! `float_roundtrip`), and the model's solver state too large for JSON (the stored solves a
//! constriction's Krylov solve starts from) in a binary file beside it, so `resume` continues
//! bit for bit (docs/outputs.md).

use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::DriverError;
use crate::integrate::{DenseOutput, StepFailure, StepperConfig, StepperState};
use crate::model::VelocityModel;
use crate::output::{self, Phase, Row};
use crate::scene::{FlowKind, Scene, scene_to_toml};
use crate::summary::{self, Cost, Peak, ShearSummary, Steady, Summary};
use crate::surface::{self, GridShape};

/// Version tag of the checkpoint format.
pub const CHECKPOINT_VERSION: u32 = 1;

/// Everything needed to continue a run bit for bit.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Checkpoint {
    /// Format version.
    pub version: u32,
    /// The resolved scene.
    pub scene: Scene,
    /// Integrator state.
    pub stepper: StepperState,
    /// Integrated state: grid positions or their SH coefficients, as the model defines.
    pub state: Vec<f64>,
    /// The model's lagged state.
    pub model_state: Vec<f64>,
    /// Rows written so far.
    pub rows: Vec<Row>,
    /// Current phase.
    pub phase: Phase,
    /// Index of the next output row.
    pub next_row: u64,
    /// Steady state (end of hold), when reached.
    pub steady: Option<Steady>,
    /// Capsule velocity at release.
    pub v_release: Option<f64>,
    /// Initial area and volume.
    pub initial: [f64; 2],
    /// VTK snapshots so far `(t, file)`.
    pub snapshots: Vec<(f64, String)>,
    /// Flow slices so far `(t, file)` (`output.flow_slices`).
    #[serde(default)]
    pub flow_slices: Vec<(f64, String)>,
    /// Whether the slice at the throat passage (`x_c >= 0`) was written.
    #[serde(default)]
    pub throat_slice: bool,
    /// Wall seconds spent before this checkpoint.
    pub wall_seconds: f64,
    /// Whether the run has ended.
    pub finished: bool,
    /// Why it ended.
    pub stop_reason: String,
    /// Bookkeeping of the rows by centroid position (release phase; `None` before it).
    #[serde(default)]
    pub x_rows: Option<XRows>,
    /// The capsule at the cross-sections crossed so far (`summary.json`'s `at_sections`).
    #[serde(default)]
    pub at_sections: Vec<crate::summary::AtSection>,
    /// The model's solver state ([`VelocityModel::save_solver_state`]) beside the checkpoint,
    /// when the model keeps one and the run has not finished.
    #[serde(default)]
    pub solver_state: Option<SolverStateFile>,
}

/// A binary file of solver state in the run directory, and what identifies its content.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SolverStateFile {
    /// File name in the run directory.
    pub file: String,
    /// Its length in bytes.
    pub bytes: u64,
    /// FNV-1a 64-bit hash of its bytes, hexadecimal.
    pub fnv1a: String,
}

/// The two names the solver state alternates between: the file the last checkpoint refers to
/// stays intact while the next one is written.
const SOLVER_STATE_FILES: [&str; 2] = ["checkpoint-solver-0.bin", "checkpoint-solver-1.bin"];

/// FNV-1a, 64 bits: identifies the solver state file a checkpoint was written with.
fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Writes the model's solver state for a checkpoint (the file the previous checkpoint refers
/// to is left alone), or removes both files when there is none to keep (`keep = false`: the run
/// finished).
fn save_solver_state(
    dir: &Path,
    previous: Option<&SolverStateFile>,
    model: &dyn VelocityModel,
    keep: bool,
) -> Result<Option<SolverStateFile>, DriverError> {
    let bytes = if keep {
        model.save_solver_state()
    } else {
        None
    };
    let Some(bytes) = bytes else {
        for f in SOLVER_STATE_FILES {
            let _ = std::fs::remove_file(dir.join(f));
        }
        return Ok(None);
    };
    let file = match previous {
        Some(p) if p.file == SOLVER_STATE_FILES[0] => SOLVER_STATE_FILES[1],
        _ => SOLVER_STATE_FILES[0],
    };
    output::write_atomic(&dir.join(file), &bytes)?;
    Ok(Some(SolverStateFile {
        file: file.to_string(),
        bytes: bytes.len() as u64,
        fnv1a: fnv1a(&bytes),
    }))
}

/// What a resume without its solver state means (log lines of [`load_solver_state`]).
const COLD_RESUME: &str = "the first global solve starts cold, so the run agrees with an \
                           uninterrupted one to the solve tolerance, not bit for bit";

/// Gives the model the solver state its checkpoint refers to; a missing or altered file is not
/// an error (the run continues from a cold solve, to the solve tolerance): returns the log line
/// that says which.
fn load_solver_state(dir: &Path, ck: &Checkpoint, model: &mut dyn VelocityModel) -> String {
    let Some(f) = &ck.solver_state else {
        return String::new();
    };
    let path = dir.join(&f.file);
    let p = path.display();
    match std::fs::read(&path) {
        Ok(b) if b.len() as u64 == f.bytes && fnv1a(&b) == f.fnv1a => {
            match model.load_solver_state(&b) {
                Ok(()) => format!(
                    "solver state restored from {} ({:.1} MB)",
                    f.file,
                    b.len() as f64 / 1e6
                ),
                Err(e) => format!("solver state {p} refused ({e}): {COLD_RESUME}"),
            }
        }
        Ok(_) => format!(
            "solver state {p} does not match the checkpoint (length or hash): {COLD_RESUME}"
        ),
        Err(e) => format!("solver state {p} unreadable ({e}): {COLD_RESUME}"),
    }
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Show a progress bar (it hides itself without a terminal anyway).
    pub progress: bool,
    /// Echo log lines on stderr.
    pub verbose: bool,
    /// Stop (with a checkpoint) after this many output rows: simulates an interruption.
    pub stop_after_rows: Option<u64>,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Output directory.
    pub out_dir: PathBuf,
    /// The summary as written.
    pub summary: Summary,
    /// Plot files written.
    pub plots: Vec<String>,
}

struct Log {
    file: Option<std::fs::File>,
    verbose: bool,
    bar: Option<ProgressBar>,
}

impl Log {
    fn line(&mut self, s: &str) {
        if let Some(f) = &mut self.file {
            let _ = writeln!(f, "{s}");
        }
        if self.verbose {
            match &self.bar {
                Some(b) if !b.is_hidden() => b.suspend(|| eprintln!("{s}")),
                _ => eprintln!("{s}"),
            }
        }
    }
}

/// The capsule's initial positions for a scene.
pub fn initial_positions(scene: &Scene) -> (GridShape, Vec<f64>) {
    let shape = GridShape::for_degree(scene.resolution.sh_degree as usize);
    let c = [scene.capsule.x, scene.capsule.y, scene.capsule.z];
    (shape, shape.sphere(scene.capsule.radius, c))
}

fn weighted_mean_x(w: &[f64], u: &[f64]) -> f64 {
    let (mut s, mut sw) = (0.0, 0.0);
    for (k, wk) in w.iter().enumerate() {
        s += wk * u[3 * k];
        sw += wk;
    }
    s / sw
}

/// Starts a run of `scene` with `model` in `opts.out_dir`.
pub fn run_scene(
    scene: &Scene,
    model: Box<dyn VelocityModel>,
    opts: &RunOptions,
) -> Result<RunReport, DriverError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| DriverError::io(&opts.out_dir, e))?;
    output::write_atomic(
        &opts.out_dir.join("scene.toml"),
        scene_to_toml(scene).as_bytes(),
    )?;
    if scene.geometry.kind != crate::scene::GeometryKind::Unbounded {
        let channel = crate::physics::build_channel(scene)?;
        let nx = (16.0 * channel.length).ceil() as usize;
        let nz = (4.0 * channel.depth).ceil() as usize;
        output::write_atomic(
            &opts.out_dir.join("walls.vtp"),
            crate::display::walls_vtp_text(&channel, nx, nz, 16).as_bytes(),
        )?;
    }
    if !scene.geometry.profile.is_empty() {
        // The tabulated walls beside the results, for the record (the run reads the named file).
        let src = std::path::Path::new(&scene.geometry.profile);
        let bytes = std::fs::read(src).map_err(|e| DriverError::io(src, e))?;
        output::write_atomic(&opts.out_dir.join("walls.csv"), &bytes)?;
    }
    let (shape, x) = initial_positions(scene);
    let m = surface::mesh_measures(shape, &x);
    let mut model = model;
    let mut state = vec![0.0; model.state_len(shape.len())];
    model.to_state(&x, &mut state)?;
    // Reference values with the same (spectral, when available) measures as the rows.
    let zero = vec![0.0; x.len()];
    let initial = match model.spectral_diagnostics(&x, &zero)? {
        Some(sd) => [sd.area, sd.volume],
        None => [m.area, m.volume],
    };
    let r = &scene.resolution;
    let phase = match (scene.flow.kind, scene.protocol.hold) {
        (FlowKind::Shear, _) => Phase::Shear,
        (_, true) => Phase::Hold,
        (_, false) => Phase::Release,
    };
    let ck = Checkpoint {
        version: CHECKPOINT_VERSION,
        scene: scene.clone(),
        stepper: StepperState::new(0.0, r.dt_initial),
        state,
        model_state: model.save_state(),
        rows: Vec::new(),
        phase,
        next_row: 0,
        steady: None,
        v_release: None,
        initial,
        snapshots: Vec::new(),
        flow_slices: Vec::new(),
        throat_slice: false,
        wall_seconds: 0.0,
        finished: false,
        stop_reason: String::new(),
        x_rows: None,
        at_sections: Vec::new(),
        solver_state: None,
    };
    let _ = std::fs::remove_file(opts.out_dir.join("run.log"));
    drive(ck, model, opts, false)
}

/// Reads the checkpoint of a run directory.
pub fn read_checkpoint(dir: &Path) -> Result<Checkpoint, DriverError> {
    let path = dir.join("checkpoint.json");
    let text = std::fs::read_to_string(&path).map_err(|e| DriverError::io(&path, e))?;
    let ck: Checkpoint = serde_json::from_str(&text).map_err(|e| DriverError::Checkpoint {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    if ck.version != CHECKPOINT_VERSION {
        return Err(DriverError::Checkpoint {
            path,
            reason: format!(
                "format version {} (this build reads {CHECKPOINT_VERSION})",
                ck.version
            ),
        });
    }
    Ok(ck)
}

/// Continues the run in `opts.out_dir` from its checkpoint with `model` (built from the
/// checkpoint's scene).
pub fn resume_run(
    ck: Checkpoint,
    mut model: Box<dyn VelocityModel>,
    opts: &RunOptions,
) -> Result<RunReport, DriverError> {
    model.load_state(&ck.model_state)?;
    drive(ck, model, opts, true)
}

fn drive(
    mut ck: Checkpoint,
    mut model: Box<dyn VelocityModel>,
    opts: &RunOptions,
    resumed: bool,
) -> Result<RunReport, DriverError> {
    let dir = opts.out_dir.clone();
    let scene = ck.scene.clone();
    let started = Instant::now();
    let wall_before = ck.wall_seconds;
    let bar = if opts.progress {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut log = Log {
        file: std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(dir.join("run.log"))
            .ok(),
        verbose: opts.verbose,
        bar: bar.clone(),
    };
    log.line(&format!(
        "{} scene `{}` (fidelity {}) in {}",
        if resumed { "resuming" } else { "starting" },
        scene.name,
        scene.fidelity.name(),
        dir.display()
    ));
    for l in model.describe() {
        log.line(&format!("model: {l}"));
    }
    if resumed {
        let said = load_solver_state(&dir, &ck, &mut *model);
        if !said.is_empty() {
            log.line(&said);
        }
    }
    let r = &scene.resolution;
    let shape = GridShape::for_degree(r.sh_degree as usize);
    let n = 3 * shape.len();
    let ns = model.state_len(shape.len());
    if ck.state.len() != ns {
        return Err(DriverError::Checkpoint {
            path: dir.join("checkpoint.json"),
            reason: format!("{} state entries, scene needs {ns}", ck.state.len()),
        });
    }
    let cfg = StepperConfig {
        tol: r.rtol,
        dt_min: r.dt_min,
        dt_max: r.dt_max,
        norm_scale: model.error_scale(),
    };
    let refresh_rule = crate::lagged::RefreshRule::of(r);
    let mut stepper = crate::imex::Integrator::for_scene(&scene, cfg, ns)?;
    log.line(&stepper.describe());
    if model.has_global_part() {
        log.line(&refresh_rule.describe());
    }
    let mut hold_frame = crate::hold::HoldFrame::new(shape.n_lat - 1)?;
    let mut xbuf = vec![0.0; n];
    let shear = scene.flow.kind == FlowKind::Shear;
    let dt_out = scene.output.dt;
    let x_end = scene.protocol.x_end;
    let x0 = scene.capsule.x;
    let mut ubuf = vec![0.0; n];
    let rows_per_unit = (1.0 / dt_out).round() as usize;
    let ckpt_path = dir.join("checkpoint.json");
    let save = |ck: &mut Checkpoint, model: &dyn VelocityModel| -> Result<(), DriverError> {
        ck.model_state = model.save_state();
        ck.solver_state = save_solver_state(&dir, ck.solver_state.as_ref(), model, !ck.finished)?;
        ck.wall_seconds = wall_before + started.elapsed().as_secs_f64();
        let text = serde_json::to_string(ck).map_err(|e| DriverError::Checkpoint {
            path: ckpt_path.clone(),
            reason: e.to_string(),
        })?;
        output::write_atomic(&ckpt_path, text.as_bytes())
    };
    let write_series = |ck: &Checkpoint| -> Result<(), DriverError> {
        output::write_atomic(
            &dir.join("timeseries.csv"),
            output::timeseries_csv(&ck.rows, shear).as_bytes(),
        )
    };

    let mut rows_this_session = 0u64;
    // Positions of the cross-sections, in the order the capsule reaches them.
    let mut section_x = scene.output.sections.clone();
    section_x.sort_by(f64::total_cmp);
    section_x.dedup();
    let dx_out = scene.output.dx;
    let mut gbuf = vec![0.0; n];
    let mut sbuf = vec![0.0; ns];
    // Centroid x of the current state during the release phase (`None` until known).
    let mut x_now: Option<f64> = None;
    // Wall seconds of this session spent on the outputs (rows, sections) and on locating the
    // crossings, for the log.
    let (mut out_seconds, mut cross_seconds) = (0.0f64, 0.0f64);
    while !ck.finished {
        // After the release the rows follow x_c (the dense output), before it the time.
        let by_x = ck.phase == Phase::Release && !ck.rows.is_empty();
        let t_row = ck.next_row as f64 * dt_out;
        let mut requests: Vec<Request> = Vec::new();
        if !by_x && ck.stepper.t >= t_row {
            model.to_grid(&ck.state, &mut xbuf)?;
            requests.push(Request {
                t: ck.stepper.t,
                grid: xbuf.clone(),
                row: true,
                section: None,
            });
        } else {
            if by_x && ck.x_rows.is_none() {
                // Entering the release: the next row is at the first multiple of dx beyond the
                // current centroid, the next section the first position beyond it.
                let x = centroid_x(&mut *model, shape, &ck.state, &mut xbuf)?;
                ck.x_rows = Some(XRows {
                    next: (x / dx_out).floor() as i64 + 1,
                    next_section: section_x.iter().filter(|&&s| s <= x).count(),
                });
                x_now = Some(x);
            }
            for e in model.drain_events() {
                log.line(&format!("t = {:.4}: {e}", ck.stepper.t));
            }
            // ---- one step towards t_row (hold), or freely up to t_end (release)
            let t_limit = if by_x {
                scene.protocol.t_end.max(ck.stepper.t)
            } else {
                t_row
            };
            let hold = ck.phase == Phase::Hold;
            let refresh_k1 = refresh_rule.at_step(ck.stepper.accepted);
            let mut rhs =
                |t: f64, s: &[f64], out: &mut [f64], first: bool| -> Result<(), DriverError> {
                    let refresh = refresh_rule.at_eval(first);
                    model.to_grid(s, &mut xbuf)?;
                    model.velocity(t, &xbuf, &mut ubuf, refresh)?;
                    if hold {
                        // The streamwise velocity of the volume centroid (crate::hold).
                        hold_frame.hold_streamwise(&xbuf, &mut ubuf)?;
                    }
                    model.to_state(&ubuf, out)
                };
            let res = stepper
                .step(
                    &mut ck.stepper,
                    &mut ck.state,
                    t_limit,
                    &mut rhs,
                    refresh_k1,
                )
                .map_err(|e| state_failure(&ck, e, &ckpt_path))?;
            if let Err(StepFailure::StepTooSmall { t, h, cause }) = res {
                write_series(&ck)?;
                return Err(DriverError::Unstable {
                    t,
                    step: ck.stepper.accepted,
                    what: format!(
                        "the step size fell to {h:.3e} < resolution.dt_min = {} ({cause})",
                        cfg.dt_min
                    ),
                    checkpoint: ckpt_path.display().to_string(),
                    advice: "lower resolution.sh_degree or raise flow.ca (explicit stepping is \
                             limited by the stiffest membrane mode), raise resolution.dealias, or \
                             resume from the checkpoint with a smaller resolution.rtol"
                        .into(),
                });
            }
            if by_x {
                let started_cross = Instant::now();
                // ---- rows and sections at the crossings of this step (dense output)
                let x0_step = match x_now {
                    Some(x) => x,
                    None => {
                        // Resumed: the step's start is not stored; its interpolant gives it.
                        let d = stepper
                            .dense(&ck.state)
                            .ok_or_else(|| unstable(&ck, "no dense output".into(), &ckpt_path))?;
                        d.state_at_into(d.span().0, &mut sbuf);
                        centroid_x(&mut *model, shape, &sbuf, &mut gbuf)?
                    }
                };
                let x1 = centroid_x(&mut *model, shape, &ck.state, &mut xbuf)?;
                let Some(xr) = ck.x_rows.as_mut() else {
                    return Err(unstable(&ck, "lost the row bookkeeping".into(), &ckpt_path));
                };
                let dense = stepper.dense(&ck.state);
                loop {
                    let x_row = xr.next as f64 * dx_out;
                    let x_sec = section_x.get(xr.next_section).copied();
                    let target = x_sec.map_or(x_row, |s| s.min(x_row));
                    if target > x1 {
                        break;
                    }
                    let Some(d) = dense.as_ref() else { break };
                    let t = crossing(
                        d,
                        x0_step - target,
                        x1 - target,
                        target,
                        &mut *model,
                        shape,
                        &mut sbuf,
                        &mut gbuf,
                    )?;
                    d.state_at_into(t, &mut sbuf);
                    model.to_grid(&sbuf, &mut gbuf)?;
                    let row = target == x_row;
                    let section = (x_sec == Some(target)).then_some(target);
                    if row {
                        xr.next += 1;
                    }
                    if section.is_some() {
                        xr.next_section += 1;
                    }
                    requests.push(Request {
                        t,
                        grid: gbuf.clone(),
                        row,
                        section,
                    });
                }
                x_now = Some(x1);
                cross_seconds += started_cross.elapsed().as_secs_f64();
                if ck.stepper.t >= scene.protocol.t_end {
                    model.to_grid(&ck.state, &mut xbuf)?;
                    requests.push(Request {
                        t: ck.stepper.t,
                        grid: xbuf.clone(),
                        row: true,
                        section: None,
                    });
                }
            }
        }

        let mut save_now = false;
        let mut stop_now = false;
        let started_out = Instant::now();
        for req in requests {
            if ck.finished {
                break;
            }
            let y = &req.grid;
            if let Some(xs) = req.section {
                let files = write_sections(&dir, &mut *model, shape, y, req.t, xs, &mut ubuf)?;
                log.line(&format!(
                    "cross-sections at x_c = {xs} (t = {:.4}): {files}",
                    req.t
                ));
            }
            if !req.row && req.section.is_none() {
                continue;
            }
            // ---- the row's diagnostics at req.t (also a section's record between rows)
            let (row, mem) = compute_row(&ck, &mut *model, shape, req.t, y, &mut ubuf)
                .map_err(|e| state_failure(&ck, e, &ckpt_path))?;
            if req.row && !(row.area.is_finite() && row.volume.is_finite() && row.x_c.is_finite()) {
                return Err(unstable(&ck, "non-finite geometry".into(), &ckpt_path));
            }
            if let Some(xs) = req.section {
                let projected = crate::projection::project_xy_from_grid(shape.n_lat - 1, y)?;
                ck.at_sections.push(crate::summary::AtSection {
                    x: xs,
                    row: row.clone(),
                    projected,
                });
            }
            if !req.row {
                continue;
            }
            // ---- output row at req.t
            ck.rows.push(row.clone());
            ck.next_row += 1;
            rows_this_session += 1;

            // ---- protocol
            match ck.phase {
                Phase::Hold => {
                    let k = ck.rows.len() - 1;
                    let t_hold = row.t;
                    let steady_now = k >= rows_per_unit
                        && (row.area - ck.rows[k - rows_per_unit].area).abs()
                            < scene.protocol.hold_tol;
                    let timeout = t_hold >= scene.protocol.hold_max_time;
                    if steady_now || timeout {
                        if timeout && !steady_now {
                            log.line(&format!(
                                "warning: hold did not reach |A(t+1)-A(t)| < {} by t = {t_hold}; \
                                 using the current shape",
                                scene.protocol.hold_tol
                            ));
                        }
                        ck.steady = Some(Steady {
                            t_steady: t_hold,
                            area: row.area,
                            area_ratio_ref: row.area_ratio_ref,
                            v_cap: row.v_cap,
                            phi_v: row.phi_v,
                            tau_iso: row.tau_iso,
                            tau_maj: row.tau_maj,
                            taylor_xy: row.taylor_xy,
                            perimeter_xy: row.perimeter_xy,
                            converged: steady_now,
                            projected: Some(crate::projection::project_xy_from_grid(
                                shape.n_lat - 1,
                                y,
                            )?),
                        });
                        // A_0 is known now: every row so far is re-expressed against it.
                        for r in ck.rows.iter_mut() {
                            r.area_ratio_ss = r.area / row.area;
                        }
                        log.line(&format!(
                            "steady state at t = {t_hold:.3}: A/A_R = {:.5}, V_cap = {:.5}",
                            row.area_ratio_ref, row.v_cap
                        ));
                        if scene.protocol.release {
                            ck.phase = Phase::Release;
                            ck.v_release = Some(row.v_cap);
                            // The derivative changes (no hold correction): drop the reuse.
                            ck.stepper.fsal = None;
                            log.line(&format!("release at t = {t_hold:.3}, x_c = {:.3}", row.x_c));
                        } else {
                            ck.finished = true;
                            ck.stop_reason = "steady state reached (hold only)".into();
                        }
                    }
                }
                Phase::Release => {
                    // 1e-9: rows by x_c sit on their multiple of dx only to the root finder's
                    // 1e-12, possibly just below an x_end that is one of them.
                    if row.x_c >= x_end - 1e-9 {
                        ck.finished = true;
                        ck.stop_reason = format!("centroid reached x_end = {x_end}");
                    }
                }
                Phase::Shear => {}
            }
            if !ck.finished && row.t >= scene.protocol.t_end {
                ck.finished = true;
                ck.stop_reason = if shear {
                    format!("t_end = {} reached", scene.protocol.t_end)
                } else {
                    format!(
                        "t_end = {} reached before the end condition (x_c = {:.3}, x_end = {x_end})",
                        scene.protocol.t_end, row.x_c
                    )
                };
                if !shear {
                    log.line(&format!("warning: {}", ck.stop_reason));
                }
            }

            // ---- snapshots
            let ve = scene.output.vtk_every as u64;
            let snapshot = ve > 0 && ((ck.next_row - 1).is_multiple_of(ve) || ck.finished);
            if snapshot {
                let file = format!("membrane_{:05}.vtp", ck.next_row - 1);
                let txt = display_vtp(&scene, shape, y, &ubuf, &mem)?;
                output::write_atomic(&dir.join(&file), txt.as_bytes())?;
                ck.snapshots.push((row.t, file));
                let walls: &[&str] = if dir.join("walls.vtp").exists() {
                    &["walls.vtp"]
                } else {
                    &[]
                };
                output::write_atomic(
                    &dir.join("membrane.pvd"),
                    output::pvd_text_with(&ck.snapshots, walls).as_bytes(),
                )?;
            }
            // A flow slice with each snapshot and at the throat passage: one slice per row.
            let throat = ck.phase == Phase::Release && !ck.throat_slice && row.x_c >= 0.0;
            if scene.output.flow_slices && (snapshot || throat) {
                ck.throat_slice |= throat;
                flow_slice(
                    &mut ck,
                    &mut *model,
                    &scene,
                    y,
                    row.t,
                    row.x_c,
                    &dir,
                    &mut log,
                )?;
            }
            if let Some(b) = &bar {
                let frac = match ck.phase {
                    Phase::Shear => row.t / scene.protocol.t_end,
                    Phase::Hold => 0.2 * (row.t / scene.protocol.hold_max_time).min(1.0),
                    Phase::Release => 0.2 + 0.8 * ((row.x_c - x0) / (x_end - x0)).clamp(0.0, 1.0),
                };
                b.set_position((1000.0 * frac.clamp(0.0, 1.0)) as u64);
                b.set_message(format!(
                    "{:?} t={:.2} x_c={:.3} A/A0={:.4} dt={:.1e}",
                    ck.phase, row.t, row.x_c, row.area_ratio_ss, ck.stepper.h
                ));
            }
            let ce = scene.output.checkpoint_every as u64;
            let stop = opts.stop_after_rows == Some(rows_this_session);
            stop_now |= stop;
            save_now |= ck.finished || stop || (ce > 0 && (ck.next_row - 1).is_multiple_of(ce));
        }
        out_seconds += started_out.elapsed().as_secs_f64();
        // ---- checkpoints: only between steps (every crossing of the step is written), where
        // the stored state determines the future.
        if save_now {
            write_series(&ck)?;
            save(&mut ck, &*model)?;
        }
        if stop_now && !ck.finished {
            log.line(&format!(
                "stopped after {rows_this_session} rows (checkpoint kept)"
            ));
            break;
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let summary = make_summary(
        &ck,
        &*model,
        x0,
        wall_before + started.elapsed().as_secs_f64(),
    );
    output::write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&summary)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let mut plots = Vec::new();
    if ck.finished && scene.output.plots {
        plots = crate::plot::standard_plots(&dir, &scene.name, &ck.rows, shear)?;
    }
    log.line(&format!(
        "outputs of this session: {rows_this_session} rows, {out_seconds:.1} s (rows, snapshots, \
         sections), {cross_seconds:.1} s locating the rows by x_c"
    ));
    log.line(&format!(
        "{}: t = {:.3}, {} steps ({} rejected), {} velocity evaluations, {:.1} s",
        if ck.finished { "finished" } else { "stopped" },
        ck.stepper.t,
        ck.stepper.accepted,
        ck.stepper.rejected,
        ck.stepper.evaluations,
        summary.cost.wall_seconds
    ));
    Ok(RunReport {
        out_dir: dir,
        summary,
        plots,
    })
}

/// The membrane snapshot at the display degree `output.vtk_degree` (docs/outputs.md).
fn display_vtp(
    scene: &Scene,
    shape: GridShape,
    x: &[f64],
    u: &[f64],
    mem: &crate::model::MembraneData,
) -> Result<String, DriverError> {
    let p = scene.resolution.sh_degree as usize;
    let q = (scene.output.vtk_degree as usize).max(p);
    if q == p {
        return Ok(output::vtp_text(shape, x, u, &mem.tau1, &mem.tau2));
    }
    let [x0, x1, x2] = crate::display::components(x);
    let [u0, u1, u2] = crate::display::components(u);
    let f = crate::display::upsample(p, q, &[&x0, &x1, &x2, &u0, &u1, &u2, &mem.tau1, &mem.tau2])?;
    Ok(output::vtp_text(
        GridShape::for_degree(q),
        &crate::display::interleave(&f[0..3]),
        &crate::display::interleave(&f[3..6]),
        &f[6],
        &f[7],
    ))
}

/// A flow slice in the plane `z = z_c` around the capsule at grid positions `x`, as CSV and
/// VTK (collected in `flow.pvd`); a model that cannot evaluate its flow off the membrane writes
/// nothing and logs why once.
#[allow(clippy::too_many_arguments)]
fn flow_slice(
    ck: &mut Checkpoint,
    model: &mut dyn VelocityModel,
    scene: &Scene,
    x: &[f64],
    t: f64,
    x_c: f64,
    dir: &Path,
    log: &mut Log,
) -> Result<(), DriverError> {
    if scene.geometry.kind == crate::scene::GeometryKind::Unbounded {
        return Ok(());
    }
    let channel = crate::physics::build_channel(scene)?;
    let n = x.len() / 3;
    let z_c = x.iter().skip(2).step_by(3).sum::<f64>() / n as f64;
    let o = &scene.output;
    let (mut slice, inside) =
        crate::display::FlowSlice::grid(&channel, t, x_c, z_c, o.flow_half_length, o.flow_spacing);
    let targets: Vec<[f64; 3]> = inside.iter().map(|&i| slice.points[i]).collect();
    let mut vel = vec![[0.0; 3]; targets.len()];
    if !model.flow_at(x, &targets, &mut vel)? {
        if ck.flow_slices.is_empty() {
            log.line("flow slices: this model does not evaluate its flow off the membrane");
        }
        return Ok(());
    }
    for (&i, v) in inside.iter().zip(&vel) {
        slice.velocity[i] = *v;
    }
    std::fs::create_dir_all(dir.join("flow")).map_err(|e| DriverError::io(dir.join("flow"), e))?;
    let k = ck.flow_slices.len();
    let stem = format!("flow/slice_z0_{k:05}");
    output::write_atomic(
        &dir.join(format!("{stem}.csv")),
        slice.csv_text().as_bytes(),
    )?;
    output::write_atomic(
        &dir.join(format!("{stem}.vts")),
        slice.vts_text().as_bytes(),
    )?;
    ck.flow_slices.push((t, format!("{stem}.vts")));
    output::write_atomic(
        &dir.join("flow.pvd"),
        output::pvd_text(&ck.flow_slices).as_bytes(),
    )?;
    log.line(&format!(
        "flow slice {stem}.csv at t = {t:.3}, x_c = {x_c:.3} ({} points in the fluid)",
        targets.len()
    ));
    Ok(())
}

/// Where the next rows by centroid position go (release phase).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct XRows {
    /// Index `k` of the next row, at `x_c = k output.dx`.
    pub next: i64,
    /// Index of the next cross-section in the sorted `output.sections`.
    pub next_section: usize,
}

/// One output at a time inside (or at the end of) the last step.
struct Request {
    t: f64,
    /// Grid positions there.
    grid: Vec<f64>,
    /// Write a time-series row.
    row: bool,
    /// Write the cross-sections of this position.
    section: Option<f64>,
}

/// Volume centroid `x` of `state`, with the same measure as the rows' `x_c`.
fn centroid_x(
    model: &mut dyn VelocityModel,
    shape: GridShape,
    state: &[f64],
    grid: &mut [f64],
) -> Result<f64, DriverError> {
    model.to_grid(state, grid)?;
    Ok(match model.centroid(grid)? {
        Some(c) => c[0],
        None => surface::mesh_measures(shape, grid).centroid[0],
    })
}

/// Time inside the step `d` at which the centroid of the interpolated state reaches `target`:
/// the root of `x_c(y(t)) - target`, bracketed by `g0 < 0 <= g1` at the step's ends, by the
/// Illinois method (superlinear; a few iterations for the nearly linear `x_c(t)` of a step).
#[allow(clippy::too_many_arguments)]
fn crossing<D: DenseOutput>(
    d: &D,
    g0: f64,
    g1: f64,
    target: f64,
    model: &mut dyn VelocityModel,
    shape: GridShape,
    sbuf: &mut [f64],
    gbuf: &mut [f64],
) -> Result<f64, DriverError> {
    let (mut a, mut b) = d.span();
    let (mut fa, mut fb) = (g0, g1);
    // No bracket (a non-finite or non-negative start): the end that is on or past target.
    if fb == 0.0 || fa.is_nan() || fa >= 0.0 {
        return Ok(if fa >= 0.0 { a } else { b });
    }
    let mut side = 0;
    let mut t = b;
    // 1e-12 a in x_c: far below the row spacing and the centroid's own accuracy, a few ulps of
    // the positions (|x| <= ~20).
    for _ in 0..60 {
        t = (a * fb - b * fa) / (fb - fa);
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        d.state_at_into(t, sbuf);
        let g = centroid_x(model, shape, sbuf, gbuf)? - target;
        if g.abs() <= 1e-12 || (b - a) <= 1e-15 * b.abs().max(1.0) {
            break;
        }
        if g < 0.0 {
            a = t;
            fa = g;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = t;
            fb = g;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    Ok(t)
}

/// The diagnostics of one row at time `t` and grid positions `y` (the velocity is evaluated
/// there, reusing the model's long-range part); `ubuf` receives the velocity.
fn compute_row(
    ck: &Checkpoint,
    model: &mut dyn VelocityModel,
    shape: GridShape,
    t: f64,
    y: &[f64],
    ubuf: &mut [f64],
) -> Result<(Row, crate::model::MembraneData), DriverError> {
    let scene = &ck.scene;
    let shear = scene.flow.kind == FlowKind::Shear;
    let m = surface::mesh_measures(shape, y);
    model.velocity(t, y, ubuf, false)?;
    let mem = model.membrane(y)?;
    let spec = model.spectral_diagnostics(y, ubuf)?;
    let mut v_cap = weighted_mean_x(&m.point_area, ubuf);
    let mut area = mem.area.unwrap_or(m.area);
    let mut volume = mem.volume.unwrap_or(m.volume);
    let mut centroid = m.centroid;
    let (mut td, mut incl) = if shear {
        surface::inertia_taylor_xy(&m)
    } else {
        (f64::NAN, f64::NAN)
    };
    let sec0 = surface::section_z(shape, y, m.centroid[2]);
    let mut sec = (sec0.perimeter, sec0.area, sec0.taylor);
    if let Some(sd) = &spec {
        v_cap = sd.centroid_velocity[0];
        area = sd.area;
        volume = sd.volume;
        centroid = sd.centroid;
        if shear {
            td = sd.taylor_d;
            incl = sd.incl_deg;
        }
        if let Some(s) = sd.section {
            sec = s;
        }
    }
    let (mut tau_maj, mut tau_iso) = (f64::MIN, f64::MIN);
    for (a, b) in mem.tau1.iter().zip(&mem.tau2) {
        tau_maj = tau_maj.max(a.max(*b));
        tau_iso = tau_iso.max(0.5 * (a + b));
    }
    if let Some([m, i]) = mem.surface_tension_max {
        (tau_maj, tau_iso) = (m, i);
    }
    // Max/min radius on the continuous z = z_c section; the node-sampled estimate is
    // the fallback of models without spectral geometry.
    let tdr = match (&spec, shear) {
        (_, false) => f64::NAN,
        (Some(sd), true) => sd.taylor_d_radius,
        (None, true) => surface::radius_taylor_xy(shape, y, centroid),
    };
    let a_ref = 4.0 * std::f64::consts::PI * scene.capsule.radius.powi(2);
    let a0 = ck.steady.as_ref().map(|s| s.area).unwrap_or(ck.initial[0]);
    let row = Row {
        t,
        phase: ck.phase,
        x_c: centroid[0],
        y_c: centroid[1],
        z_c: centroid[2],
        v_cap,
        v_cap_rel: ck.v_release.map(|v| v_cap / v).unwrap_or(1.0),
        phi_v: model
            .mean_flow_velocity(centroid[0])
            .map(|vf| v_cap / vf)
            .unwrap_or(f64::NAN),
        area,
        area_ratio_ref: area / a_ref,
        area_ratio_ss: area / a0,
        volume,
        taylor_xy: sec.2,
        perimeter_xy: sec.0,
        area_xy: sec.1,
        eps_wall: model.wall_distance(y).unwrap_or(f64::NAN),
        tau_maj,
        tau_iso,
        energy_shear: mem.energy_shear,
        energy_bending: mem.energy_bending,
        taylor_d: td,
        incl_deg: incl,
        taylor_d_radius: tdr,
        steps: ck.stepper.accepted,
        dt: ck.stepper.h,
    };
    Ok((row, mem))
}

/// File stem of the cross-section outputs at position `xs`: `x-1.50`, `x0.00`, ...
pub fn section_stem(xs: f64) -> String {
    format!("x{xs:.2}")
}

/// Writes `sections/section_<stem>.csv` (the membrane's sections with the planes `z = 0`,
/// `y = 0`, `x = x_c`) and `sections/membrane_<stem>.vtp` for grid positions `y` at time `t`;
/// returns what was written.
fn write_sections(
    dir: &Path,
    model: &mut dyn VelocityModel,
    shape: GridShape,
    y: &[f64],
    t: f64,
    xs: f64,
    ubuf: &mut [f64],
) -> Result<String, DriverError> {
    let sdir = dir.join("sections");
    std::fs::create_dir_all(&sdir).map_err(|e| DriverError::io(&sdir, e))?;
    let stem = section_stem(xs);
    let x_c = match model.centroid(y)? {
        Some(c) => c,
        None => surface::mesh_measures(shape, y).centroid,
    };
    let mut written = Vec::new();
    if let Some(curves) = model.plane_sections(y, x_c[0])? {
        let file = format!("section_{stem}.csv");
        let txt = output::sections_csv(t, x_c[0], &curves);
        output::write_atomic(&sdir.join(&file), txt.as_bytes())?;
        written.push(file);
    }
    model.velocity(t, y, ubuf, false)?;
    let mem = model.membrane(y)?;
    let file = format!("membrane_{stem}.vtp");
    let txt = output::vtp_text(shape, y, ubuf, &mem.tau1, &mem.tau2);
    output::write_atomic(&sdir.join(&file), txt.as_bytes())?;
    written.push(file);
    Ok(written.join(", "))
}

fn unstable(ck: &Checkpoint, what: String, path: &Path) -> DriverError {
    DriverError::Unstable {
        t: ck.stepper.t,
        step: ck.stepper.accepted,
        what,
        checkpoint: path.display().to_string(),
        advice: "lower resolution.rtol or resolution.dt_max".into(),
    }
}

/// A library's refusal of the evolving state (a membrane that folded, left the channel or lost
/// its volume: a non-finite value, a point outside the walls, a degenerate surface) once the run
/// has taken steps: the run went unstable, and says so with the checkpoint and advice. Before
/// the first accepted step the same error is the scene's (nothing has evolved yet) and is
/// returned as it is.
fn state_failure(ck: &Checkpoint, e: DriverError, path: &Path) -> DriverError {
    let library = matches!(
        e,
        DriverError::Ggem(_)
            | DriverError::Channel(_)
            | DriverError::Membrane(_)
            | DriverError::Diagnostics(_)
            | DriverError::Geometry(_)
    );
    if !(library && ck.stepper.accepted > 0) {
        return e;
    }
    DriverError::Unstable {
        t: ck.stepper.t,
        step: ck.stepper.accepted,
        what: e.to_string(),
        checkpoint: path.display().to_string(),
        advice: "the membrane folded, touched a wall or lost its volume: lower flow.ca or raise \
                 the fidelity (resolution.sh_degree); or resume from the checkpoint with a \
                 smaller resolution.rtol or resolution.dt_max"
            .into(),
    }
}

fn make_summary(ck: &Checkpoint, model: &dyn VelocityModel, x0: f64, wall: f64) -> Summary {
    let rows = &ck.rows;
    let scene = &ck.scene;
    let v0 = ck.initial[1];
    let volume_drift_max = rows
        .iter()
        .map(|r| (r.volume / v0 - 1.0).abs())
        .fold(0.0, f64::max);
    // Prominence 1e-3 of A/A_0 and 1e-3 a of P: above the output noise of a converged run
    // and above the release transient (S4 draft, Ca = 0.3: P rises 1.8e-4 right after the
    // release, which 1e-4 counted as the first maximum); the constriction's maxima are
    // 0.07-0.2 (A/A_0) and ~1 (P) high.
    let ap = summary::peaks(rows, |r| r.area_ratio_ss, 1e-3);
    let pp = summary::peaks(rows, |r| r.perimeter_xy, 1e-3);
    let pick = |v: &[Peak], i: usize| v.get(i).cloned();
    let retention = summary::retention_time(rows, x0.min(-x0), -x0.min(-x0));
    let shear = if scene.flow.kind == FlowKind::Shear && rows.len() >= 3 {
        let (d, dd) = summary::tail_mean(rows, 0.1, |r| r.taylor_d);
        let (inc, _) = summary::tail_mean(rows, 0.1, |r| r.incl_deg);
        let (dr, _) = summary::tail_mean(rows, 0.1, |r| r.taylor_d_radius);
        // One-sided slope over the first output interval (O(dt) accurate).
        let slope = (rows[1].taylor_d - rows[0].taylor_d) / (rows[1].t - rows[0].t);
        Some(ShearSummary {
            taylor_d: d,
            incl_deg: inc,
            taylor_d_radius: dr,
            taylor_d_drift: dd,
            initial_slope: slope / scene.flow.shear_rate,
            taylor_d_theory: 25.0 / 12.0 * scene.flow.ca,
        })
    } else {
        None
    };
    let st = &ck.stepper;
    Summary {
        scene: scene.name.clone(),
        fidelity: scene.fidelity.name().into(),
        model: model.describe(),
        finished: ck.finished,
        stop_reason: if ck.finished {
            ck.stop_reason.clone()
        } else {
            "interrupted (resume with `capsule-constriction resume DIR`)".into()
        },
        t_final: st.t,
        x_final: rows.last().map(|r| r.x_c).unwrap_or(f64::NAN),
        volume_drift_max,
        steady: ck.steady.clone(),
        area_peak1: pick(&ap, 0),
        area_peak2: pick(&ap, 1),
        perimeter_peak1: pick(&pp, 0),
        perimeter_peak2: pick(&pp, 1),
        retention_time: retention,
        relaxation: summary::relaxation(rows, ap.get(1)),
        shear,
        at_sections: ck.at_sections.clone(),
        cost: Cost {
            wall_seconds: wall,
            steps: st.accepted,
            rejected_steps: st.rejected,
            solver_calls: st.evaluations,
            global_solves: model.global_solves(),
            dt_min_used: st.h_min_used,
            dt_max_used: st.h_max_used,
        },
    }
}

/// One full time step of a scene, repeatable: for benches and stiffness measurements.
///
/// Holds the scene's model, the scene's integrator (`resolution.integrator`) with a *fixed* step size `h`
/// (`dt_min = dt_max = h`, tolerance so loose that every step is accepted) and the state.
pub struct StepHarness {
    model: Box<dyn VelocityModel>,
    stepper: crate::imex::Integrator,
    st: StepperState,
    state: Vec<f64>,
    xbuf: Vec<f64>,
    ubuf: Vec<f64>,
    refresh: crate::lagged::RefreshRule,
}

impl StepHarness {
    /// Model and initial state of `scene`, stepping with fixed `h`.
    pub fn new(
        scene: &Scene,
        mut model: Box<dyn VelocityModel>,
        h: f64,
    ) -> Result<Self, DriverError> {
        let (shape, x) = initial_positions(scene);
        let mut state = vec![0.0; model.state_len(shape.len())];
        model.to_state(&x, &mut state)?;
        let cfg = StepperConfig {
            tol: 1e300,
            dt_min: h,
            dt_max: h,
            norm_scale: 1.0,
        };
        Ok(StepHarness {
            stepper: crate::imex::Integrator::for_scene(scene, cfg, state.len())?,
            st: StepperState::new(0.0, h),
            state,
            xbuf: vec![0.0; x.len()],
            ubuf: vec![0.0; x.len()],
            refresh: crate::lagged::RefreshRule::of(&scene.resolution),
            model,
        })
    }

    /// One step of size `h` (three velocity evaluations with first-same-as-last reuse).
    /// Returns the largest absolute state entry (growing without bound = unstable).
    pub fn step(&mut self) -> Result<f64, DriverError> {
        let rule = self.refresh;
        let refresh_k1 = rule.at_step(self.st.accepted);
        let (model, xbuf, ubuf) = (&mut self.model, &mut self.xbuf, &mut self.ubuf);
        let mut rhs =
            |t: f64, s: &[f64], out: &mut [f64], first: bool| -> Result<(), DriverError> {
                model.to_grid(s, xbuf)?;
                model.velocity(t, xbuf, ubuf, rule.at_eval(first))?;
                model.to_state(ubuf, out)
            };
        let t_limit = self.st.t + 1e300;
        match self
            .stepper
            .step(&mut self.st, &mut self.state, t_limit, &mut rhs, refresh_k1)?
        {
            Ok(_) => {}
            Err(StepFailure::StepTooSmall { t, cause, .. }) => {
                return Err(DriverError::Unstable {
                    t,
                    step: self.st.accepted,
                    what: cause,
                    checkpoint: String::new(),
                    advice: "smaller step".into(),
                });
            }
        }
        Ok(self.state.iter().fold(0.0, |m, v| m.max(v.abs())))
    }

    /// Grid positions of the current state.
    pub fn positions(&mut self) -> Result<Vec<f64>, DriverError> {
        let mut x = vec![0.0; self.xbuf.len()];
        self.model.to_grid(&self.state, &mut x)?;
        Ok(x)
    }

    /// Time reached.
    pub fn time(&self) -> f64 {
        self.st.t
    }
}
