//! Running the points: each as a child process `capsule-constriction run ...` or
//! `capsule-constriction resume DIR` (so a crash of one run never takes the sweep down, and the
//! same command runs under Slurm), a bounded pool of them on this machine, or one point as a
//! Slurm array task. Every outcome goes into the manifest under its lock.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::manifest::{
    MANIFEST_FILE, Manifest, ManifestLock, PointRecord, Status, now_iso, update_point,
};
use super::plan::{Action, Plan, action_for};
use crate::error::DriverError;

/// File in each run directory that receives the child's standard output and error.
pub const CHILD_LOG: &str = "child.log";

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The `capsule-constriction` executable the children run.
    pub program: PathBuf,
    /// Children at a time (>= 1).
    pub jobs: usize,
    /// Show the progress bars (they hide themselves without a terminal; then one line per
    /// event goes to standard error).
    pub progress: bool,
}

/// A point that failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Point index.
    pub index: usize,
    /// Run directory (relative to the sweep directory).
    pub dir: String,
    /// Exit code (a signal `s` as `128 + s`), if the child ran.
    pub exit_code: Option<i32>,
    /// Last line of its output.
    pub last_line: String,
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct SweepReport {
    /// The manifest.
    pub manifest: PathBuf,
    /// Points in the sweep.
    pub points: usize,
    /// Points found finished (no child started).
    pub skipped: usize,
    /// Children started with `run`.
    pub started: usize,
    /// Children started with `resume`.
    pub resumed: usize,
    /// Points that finished in this sweep.
    pub done: usize,
    /// Points that failed in this sweep.
    pub failed: Vec<Failure>,
    /// Points left alone because another process holds their lock (`point.lock`).
    pub busy: Vec<usize>,
}

impl SweepReport {
    /// Children started (run or resume): zero when every point was already finished.
    pub fn children(&self) -> usize {
        self.started + self.resumed
    }
}

/// The command line of a point's child (without the program), for the action.
pub fn child_args(
    sweep_dir: &Path,
    fidelity: Option<&str>,
    rec: &PointRecord,
    action: Action,
) -> Vec<String> {
    let dir = sweep_dir.join(&rec.dir).display().to_string();
    match action {
        Action::Resume => vec!["resume".into(), dir, "--quiet".into()],
        Action::Run | Action::Skip => {
            let mut a = vec!["run".into(), rec.scene.clone()];
            if let Some(f) = fidelity {
                a.push("--fidelity".into());
                a.push(f.into());
            }
            for o in &rec.overrides {
                a.push("--set".into());
                a.push(o.clone());
            }
            a.extend(["--out".into(), dir, "--quiet".into()]);
            a
        }
    }
}

fn start_child(
    program: &Path,
    sweep_dir: &Path,
    fidelity: Option<&str>,
    rec: &PointRecord,
    action: Action,
    rayon_threads: Option<usize>,
    lock: PointLock,
) -> Result<Child, DriverError> {
    use std::io::Write as _;
    let dir = sweep_dir.join(&rec.dir);
    let log_path = dir.join(CHILD_LOG);
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .map_err(|e| DriverError::io(&log_path, e))?;
    let args = child_args(sweep_dir, fidelity, rec, action);
    let _ = writeln!(
        log,
        "== {} {} {}",
        now_iso(),
        program.display(),
        args.join(" ")
    );
    let err = log.try_clone().map_err(|e| DriverError::io(&log_path, e))?;
    let mut cmd = Command::new(program);
    // The locked file is the child's standard input (it never reads it): the lock lives as
    // long as the child, even if this process dies first.
    cmd.args(&args)
        .stdin(Stdio::from(lock.file))
        .stdout(Stdio::from(log))
        .stderr(Stdio::from(err));
    if let Some(n) = rayon_threads {
        cmd.env("RAYON_NUM_THREADS", n.to_string());
    }
    cmd.spawn().map_err(|e| DriverError::io(program, e))
}

/// File in each run directory whose exclusive lock marks the point as being worked on.
pub const POINT_LOCK: &str = "point.lock";

/// The exclusive lock of one point's run directory, held by whoever runs the point (and by its
/// child, which inherits the file).
struct PointLock {
    file: std::fs::File,
}

/// Takes the lock of the run directory `dir` (created if missing); `None` when another process
/// holds it (another sweep, a Slurm task, or an orphaned child still running the point).
fn lock_point(dir: &Path) -> Result<Option<PointLock>, DriverError> {
    std::fs::create_dir_all(dir).map_err(|e| DriverError::io(dir, e))?;
    let path = dir.join(POINT_LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&path)
        .map_err(|e| DriverError::io(&path, e))?;
    match file.try_lock() {
        Ok(()) => Ok(Some(PointLock { file })),
        Err(std::fs::TryLockError::WouldBlock) => Ok(None),
        Err(std::fs::TryLockError::Error(e)) => Err(DriverError::io(&path, e)),
    }
}

fn exit_code(st: &ExitStatus) -> Option<i32> {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt as _;
        if let Some(s) = st.signal() {
            return Some(128 + s);
        }
    }
    st.code()
}

/// Last non-empty line of a file (the last `error:` line when there is one).
fn last_line(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    lines
        .iter()
        .rev()
        .find(|l| l.starts_with("error:"))
        .or_else(|| lines.last())
        .map(|s| s.to_string())
        .unwrap_or_default()
}

/// Where a running child is, from the last row its run has written to `timeseries.csv`
/// (rows reach the file at each checkpoint): `phase t = .. x_c = ..`; else its log's last line.
fn progress_message(dir: &Path) -> String {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let from_series = || -> Option<String> {
        let mut f = std::fs::File::open(dir.join("timeseries.csv")).ok()?;
        let mut head = vec![0u8; 512];
        let n = f.read(&mut head).ok()?;
        let header = String::from_utf8_lossy(&head[..n])
            .lines()
            .next()?
            .to_string();
        let len = f.metadata().ok()?.len();
        f.seek(SeekFrom::Start(len.saturating_sub(2048))).ok()?;
        let mut tail = String::new();
        f.read_to_string(&mut tail).ok()?;
        let last = tail.lines().rev().find(|l| !l.trim().is_empty())?;
        let cols: Vec<&str> = header.split(',').collect();
        let vals: Vec<&str> = last.split(',').collect();
        if vals.len() != cols.len() || last == header {
            return None;
        }
        let get = |name: &str| cols.iter().position(|c| *c == name).map(|i| vals[i]);
        let num = |name: &str| get(name).and_then(|v| v.parse::<f64>().ok());
        Some(format!(
            "{} t = {:.3} x_c = {:.3}",
            get("phase")?,
            num("t")?,
            num("x_c")?
        ))
    };
    from_series().unwrap_or_else(|| last_line(&dir.join("run.log")))
}

/// Status after a child ended: done only with exit code 0 and a finished `summary.json`.
fn outcome(
    sweep_dir: &Path,
    rec: &PointRecord,
    st: &ExitStatus,
) -> (Status, Option<i32>, Option<String>) {
    let dir = sweep_dir.join(&rec.dir);
    let code = exit_code(st);
    if st.success() && action_for(&dir) == Action::Skip {
        return (Status::Done, code, None);
    }
    let mut line = last_line(&dir.join(CHILD_LOG));
    if st.success() {
        line = format!("exited 0 without a finished summary.json ({line})");
    }
    (Status::Failed, code, Some(line))
}

fn record_start(manifest: &Path, index: usize, action: Action) -> Result<(), DriverError> {
    update_point(manifest, index, |p| {
        p.status = Status::Running;
        p.action = Some(action);
        p.started = Some(now_iso());
        p.ended = None;
        p.exit_code = None;
        p.last_line = None;
        p.wall_seconds = None;
        p.attempts += 1;
    })
}

fn record_end(
    manifest: &Path,
    index: usize,
    (status, code, line): (Status, Option<i32>, Option<String>),
    wall: f64,
) -> Result<(), DriverError> {
    update_point(manifest, index, |p| {
        p.status = status;
        p.exit_code = code;
        p.last_line = line;
        p.ended = Some(now_iso());
        p.wall_seconds = Some(wall);
    })
}

/// Writes the sweep directory's manifest for `plan` (keeping the history of an earlier one),
/// under the lock. Returns its path.
pub fn write_manifest(plan: &Plan) -> Result<PathBuf, DriverError> {
    std::fs::create_dir_all(&plan.dir).map_err(|e| DriverError::io(&plan.dir, e))?;
    let path = plan.dir.join(MANIFEST_FILE);
    let _lock = ManifestLock::acquire(&plan.dir)?;
    let mut m = Manifest::from_plan(plan);
    if path.is_file()
        && let Ok(old) = Manifest::read(&path)
    {
        m.carry_over(&old);
    }
    m.write(&path)?;
    Ok(path)
}

struct Running {
    index: usize,
    child: Child,
    started: Instant,
    bar: ProgressBar,
    /// Elapsed time at which the bar's message is next refreshed (once a second).
    next_message: Duration,
}

/// Runs every point of `plan` that is not finished, `opts.jobs` children at a time; writes
/// and keeps updating `sweep.json`. A failed point is recorded and the others continue.
pub fn run_sweep(plan: &Plan, opts: &SweepOptions) -> Result<SweepReport, DriverError> {
    let manifest_path = write_manifest(plan)?;
    let manifest = Manifest::read(&manifest_path)?;
    let jobs = opts.jobs.max(1);
    // Each child gets cores / jobs rayon threads unless the user chose.
    let rayon_threads = std::env::var_os("RAYON_NUM_THREADS").is_none().then(|| {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        (cores / jobs).max(1)
    });
    let mut report = SweepReport {
        manifest: manifest_path.clone(),
        points: manifest.points.len(),
        ..SweepReport::default()
    };
    let mp = MultiProgress::with_draw_target(if opts.progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let overall = mp.add(ProgressBar::new(manifest.points.len() as u64));
    overall.set_style(
        ProgressStyle::with_template("[{elapsed_precise}] {bar:30} {pos}/{len} points {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let say = |s: String| {
        if overall.is_hidden() {
            eprintln!("{s}");
        } else {
            mp.println(s).ok();
        }
    };
    let mut queue = Vec::new();
    for rec in &manifest.points {
        match action_for(&plan.dir.join(&rec.dir)) {
            Action::Skip => {
                report.skipped += 1;
                overall.inc(1);
            }
            a => queue.push((rec.index, a)),
        }
    }
    if report.skipped > 0 {
        say(format!(
            "{} of {} points already finished: skipped",
            report.skipped, report.points
        ));
    }
    queue.reverse();
    let spinner = ProgressStyle::with_template("  {spinner} {prefix} [{elapsed}] {wide_msg}")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    let mut running: Vec<Running> = Vec::new();
    let fidelity = manifest.fidelity.as_deref();
    loop {
        while running.len() < jobs
            && let Some((index, action)) = queue.pop()
        {
            let rec = &manifest.points[index];
            let Some(lock) = lock_point(&plan.dir.join(&rec.dir))? else {
                say(format!(
                    "busy    {}: another process is running it",
                    rec.dir
                ));
                report.busy.push(index);
                overall.inc(1);
                continue;
            };
            // Decided again under the lock: another process may have finished it meanwhile.
            let action = match action_for(&plan.dir.join(&rec.dir)) {
                Action::Skip => {
                    report.skipped += 1;
                    overall.inc(1);
                    continue;
                }
                _ => action,
            };
            record_start(&manifest_path, index, action)?;
            match start_child(
                &opts.program,
                &plan.dir,
                fidelity,
                rec,
                action,
                rayon_threads,
                lock,
            ) {
                Ok(child) => {
                    match action {
                        Action::Resume => report.resumed += 1,
                        _ => report.started += 1,
                    }
                    let bar = mp.add(ProgressBar::new_spinner());
                    bar.set_style(spinner.clone());
                    bar.set_prefix(rec.dir.clone());
                    bar.enable_steady_tick(Duration::from_millis(200));
                    if bar.is_hidden() {
                        say(format!(
                            "{} {}",
                            if action == Action::Resume {
                                "resuming"
                            } else {
                                "starting"
                            },
                            rec.dir
                        ));
                    }
                    running.push(Running {
                        index,
                        child,
                        started: Instant::now(),
                        bar,
                        next_message: Duration::ZERO,
                    });
                }
                Err(e) => {
                    let line = e.to_string();
                    record_end(
                        &manifest_path,
                        index,
                        (Status::Failed, None, Some(line.clone())),
                        0.0,
                    )?;
                    say(format!("failed  {}: {line}", rec.dir));
                    report.failed.push(Failure {
                        index,
                        dir: rec.dir.clone(),
                        exit_code: None,
                        last_line: line,
                    });
                    overall.inc(1);
                }
            }
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
        let mut k = 0;
        while k < running.len() {
            let r = &mut running[k];
            let rec = &manifest.points[r.index];
            let status = r
                .child
                .try_wait()
                .map_err(|e| DriverError::io(&opts.program, e))?;
            let Some(st) = status else {
                // Still running: where it is, once a second.
                if !r.bar.is_hidden() && r.started.elapsed() >= r.next_message {
                    r.bar
                        .set_message(progress_message(&plan.dir.join(&rec.dir)));
                    r.next_message += Duration::from_secs(1);
                }
                k += 1;
                continue;
            };
            let wall = r.started.elapsed().as_secs_f64();
            let out = outcome(&plan.dir, rec, &st);
            let r = running.swap_remove(k);
            r.bar.finish_and_clear();
            mp.remove(&r.bar);
            overall.inc(1);
            if out.0 == Status::Done {
                report.done += 1;
                say(format!("done    {} ({wall:.1} s)", rec.dir));
            } else {
                let line = out.2.clone().unwrap_or_default();
                say(format!(
                    "failed  {} (exit code {}): {line}",
                    rec.dir,
                    out.1.map(|c| c.to_string()).unwrap_or_else(|| "?".into())
                ));
                report.failed.push(Failure {
                    index: r.index,
                    dir: rec.dir.clone(),
                    exit_code: out.1,
                    last_line: line,
                });
            }
            record_end(&manifest_path, r.index, out, wall)?;
            overall.set_message(format!("{} failed", report.failed.len()));
        }
    }
    overall.finish_and_clear();
    Ok(report)
}

/// Runs (or resumes, or skips) point `index` of the manifest at `manifest_path` exactly as the
/// local pool does: one Slurm array task. The environment (`RAYON_NUM_THREADS`) is passed on
/// unchanged.
pub fn run_task(
    manifest_path: &Path,
    index: usize,
    program: &Path,
) -> Result<SweepReport, DriverError> {
    let manifest = Manifest::read(manifest_path)?;
    let sweep_dir = manifest_path
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let Some(rec) = manifest.points.get(index) else {
        return Err(DriverError::Sweep {
            path: manifest_path.to_path_buf(),
            reason: format!(
                "no point {index} (the sweep has {} points: 0 ..= {})",
                manifest.points.len(),
                manifest.points.len().saturating_sub(1)
            ),
        });
    };
    let mut report = SweepReport {
        manifest: manifest_path.to_path_buf(),
        points: 1,
        ..SweepReport::default()
    };
    let Some(lock) = lock_point(&sweep_dir.join(&rec.dir))? else {
        report.busy.push(index);
        return Ok(report);
    };
    let action = action_for(&sweep_dir.join(&rec.dir));
    if action == Action::Skip {
        report.skipped = 1;
        update_point(manifest_path, index, |p| p.status = Status::Done)?;
        return Ok(report);
    }
    record_start(manifest_path, index, action)?;
    let t0 = Instant::now();
    let mut child = start_child(
        program,
        &sweep_dir,
        manifest.fidelity.as_deref(),
        rec,
        action,
        None,
        lock,
    )?;
    match action {
        Action::Resume => report.resumed = 1,
        _ => report.started = 1,
    }
    let st = child.wait().map_err(|e| DriverError::io(program, e))?;
    let out = outcome(&sweep_dir, rec, &st);
    if out.0 == Status::Done {
        report.done = 1;
    } else {
        report.failed.push(Failure {
            index,
            dir: rec.dir.clone(),
            exit_code: out.1,
            last_line: out.2.clone().unwrap_or_default(),
        });
    }
    record_end(manifest_path, index, out, t0.elapsed().as_secs_f64())?;
    Ok(report)
}
