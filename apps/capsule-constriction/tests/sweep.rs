//! Sweeps: grid expansion, validation before anything runs, the child-process pool, skip and
//! resume, failures, the merged CSV and the Slurm script. Every run is unbounded shear at
//! `p = 4` to `t = 0.5` (tens of milliseconds each).

use std::path::{Path, PathBuf};
use std::process::Command;

use capsule_constriction::DriverError;
use capsule_constriction::physics::build_model;
use capsule_constriction::run::{RunOptions, run_scene};
use capsule_constriction::scene::{SceneSource, load_scene};
use capsule_constriction::sweep::{
    Action, Manifest, POINT_LOCK, Plan, SlurmOptions, Status, SweepOptions, SweepSpec, collect,
    emit_slurm, run_sweep, run_task,
};

const BIN: &str = env!("CARGO_BIN_EXE_capsule-constriction");

/// The fixed keys of every test sweep: a run of a few tens of milliseconds.
const TINY: &str = "scene = \"shear\"\n[set]\nresolution.sh_degree = 4\nprotocol.t_end = 0.5\n\
                    output.dt = 0.1\noutput.plots = false\n";

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cc-sweep-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `TINY` + `extra` as `DIR/NAME.toml`.
fn sweep_file(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("{TINY}{extra}")).unwrap();
    p
}

fn plan(file: &Path, out: &Path) -> Result<Plan, DriverError> {
    Plan::new(SweepSpec::read(file)?, out)
}

fn opts(program: &str) -> SweepOptions {
    SweepOptions {
        program: PathBuf::from(program),
        jobs: 2,
        progress: false,
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn grid_is_the_product_of_a_list_and_a_log_range() {
    let d = tmpdir("grid");
    let f = sweep_file(
        &d,
        "grid",
        "[vary]\nflow.ca = [0.05, 0.1]\n\
         \"membrane.skalak_c\" = { from = 0.1, to = 10.0, steps = 5, spacing = \"log\" }\n\
         resolution.dealias = { from = 1, to = 3, steps = 3 }\n",
    );
    let spec = SweepSpec::read(&f).unwrap();
    let pts = spec.points();
    assert_eq!(pts.len(), 2 * 5 * 3);
    // Log spacing: 0.1 * 100^(k/4) = 10^(k/2 - 1); each value from one exp/ln pair, so within a
    // few ulps (4 eps |v|: ln, the weighted sum and exp each round once).
    let c: Vec<f64> = (0..5)
        .map(|k| match &pts[3 * k].varied[1].1 {
            toml::Value::Float(v) => *v,
            other => panic!("{other}"),
        })
        .collect();
    for (k, v) in c.iter().enumerate() {
        let want = 10f64.powf(k as f64 / 2.0 - 1.0);
        assert!(
            (v - want).abs() <= 4.0 * f64::EPSILON * want,
            "k = {k}: {v} vs {want}"
        );
    }
    // Axes in key order, the last fastest: flow.ca, membrane.skalak_c, resolution.dealias.
    let keys: Vec<&str> = pts[0].varied.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(keys, ["flow.ca", "membrane.skalak_c", "resolution.dealias"]);
    // An integer linear range stays integer (an integer key accepts it).
    let dealias: Vec<_> = pts[..3].iter().map(|p| p.varied[2].1.clone()).collect();
    assert_eq!(dealias, [1, 2, 3].map(toml::Value::Integer));
    assert_eq!(pts[15].varied[0].1, toml::Value::Float(0.1));
    assert_eq!(pts[14].varied[0].1, toml::Value::Float(0.05));
    // Every point resolves (dealias 1..=3 and positive C are valid) and names its directory.
    let p = plan(&f, &d.join("out")).unwrap();
    assert_eq!(
        p.points[4].dir,
        "0004-flow.ca=0.05_membrane.skalak_c=0.316228_resolution.dealias=2"
    );
    assert_eq!(p.points[4].resolved.membrane.skalak_c, c[1]);
    assert!(!d.join("out").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_bad_key_or_value_fails_the_sweep_before_anything_runs() {
    let d = tmpdir("bad");
    let out = d.join("out");
    let f = sweep_file(&d, "badkey", "[vary]\nflow.caa = [0.1]\n");
    match plan(&f, &out).unwrap_err() {
        DriverError::SweepPoint { index, error, .. } => {
            assert_eq!(index, 0);
            assert!(
                matches!(*error, DriverError::UnknownKey { ref key, ref suggestion }
                    if key == "flow.caa" && suggestion.as_deref() == Some("flow.ca")),
                "{error}"
            );
        }
        other => panic!("{other}"),
    }
    // Point 1 is bad, point 0 good: nothing runs, nothing is written, through the CLI too.
    let f = sweep_file(&d, "badvalue", "[vary]\nflow.ca = [0.1, -0.2]\n");
    let o = Command::new(BIN)
        .args(["sweep", f.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sweep point 1") && err.contains("invalid value for `flow.ca`: -0.2"),
        "{err}"
    );
    assert!(!out.exists(), "the sweep directory was created");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn two_points_run_then_a_rerun_starts_no_child() {
    let d = tmpdir("two");
    let out = d.join("out");
    let f = sweep_file(&d, "two", "[vary]\nflow.ca = [0.05, 0.1]\n");
    let p = plan(&f, &out).unwrap();
    let rep = run_sweep(&p, &opts(BIN)).unwrap();
    assert_eq!((rep.started, rep.resumed, rep.done), (2, 0, 2), "{rep:?}");
    assert!(rep.failed.is_empty(), "{:?}", rep.failed);
    for (pt, ca) in p.points.iter().zip([0.05, 0.1]) {
        let s = summary(&out.join(&pt.dir));
        assert_eq!(s["finished"], true);
        // The child ran the point's scene: the theory value D = (25/12) Ca of its summary.
        let d_theory = s["shear"]["taylor_d_theory"].as_f64().unwrap();
        assert!(
            (d_theory - 25.0 / 12.0 * ca).abs() <= 4.0 * f64::EPSILON,
            "{d_theory}"
        );
    }
    // Rerun with a program that does not exist: any child start would fail the point.
    let p = plan(&f, &out).unwrap();
    assert_eq!(p.actions(), [Action::Skip, Action::Skip]);
    let rep = run_sweep(&p, &opts("/nonexistent/capsule-constriction")).unwrap();
    assert_eq!((rep.children(), rep.skipped), (0, 2), "{rep:?}");
    assert!(rep.failed.is_empty());
    let m = Manifest::read(&out.join("sweep.json")).unwrap();
    assert!(
        m.points
            .iter()
            .all(|p| p.status == Status::Done && p.attempts == 1)
    );
    // A changed fixed key no longer matches the finished runs: refused before anything runs.
    let f2 = d.join("two.toml");
    let text = std::fs::read_to_string(&f2)
        .unwrap()
        .replace("t_end = 0.5", "t_end = 0.6");
    std::fs::write(&f2, text).unwrap();
    match plan(&f2, &out).unwrap_err() {
        DriverError::Sweep { reason, .. } => assert!(reason.contains("protocol.t_end"), "{reason}"),
        other => panic!("{other}"),
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_interrupted_point_is_resumed_and_ends_as_an_uninterrupted_run() {
    let d = tmpdir("resume");
    let out = d.join("out");
    let f = sweep_file(&d, "resume", "[vary]\nflow.ca = [0.1]\n");
    let p = plan(&f, &out).unwrap();
    let pt = &p.points[0];
    // The same scene as `run` builds it; interrupted after 2 rows (checkpoint kept), the
    // summary removed as a killed process would leave it.
    let src = SceneSource::from_arg(&pt.scene).unwrap();
    let scene = load_scene(&src, None, &pt.overrides).unwrap();
    let run_opts = |dir: PathBuf, stop| RunOptions {
        out_dir: dir,
        progress: false,
        verbose: false,
        stop_after_rows: stop,
    };
    let pdir = out.join(&pt.dir);
    run_scene(
        &scene,
        build_model(&scene).unwrap(),
        &run_opts(pdir.clone(), Some(2)),
    )
    .unwrap();
    std::fs::remove_file(pdir.join("summary.json")).unwrap();
    assert_eq!(p.actions(), [Action::Resume]);
    // Reference: the same scene uninterrupted.
    let refdir = d.join("reference");
    run_scene(
        &scene,
        build_model(&scene).unwrap(),
        &run_opts(refdir.clone(), None),
    )
    .unwrap();

    let rep = run_sweep(&p, &opts(BIN)).unwrap();
    assert_eq!((rep.started, rep.resumed, rep.done), (0, 1, 1), "{rep:?}");
    let log = std::fs::read_to_string(pdir.join("run.log")).unwrap();
    assert!(log.contains("resuming scene"), "{log}");
    // Checkpoints restart bit for bit: the resumed time series equals the uninterrupted one.
    let a = std::fs::read_to_string(pdir.join("timeseries.csv")).unwrap();
    let b = std::fs::read_to_string(refdir.join("timeseries.csv")).unwrap();
    assert_eq!(a, b);
    assert!(a.lines().count() >= 6, "{a}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failing_point_is_recorded_and_the_sweep_exits_non_zero() {
    let d = tmpdir("fail");
    let out = d.join("out");
    // rtol = 1e-14 with dt_min = 1e-3 is a valid scene whose first step cannot meet the
    // tolerance: the run stops as unstable (exit code 3) while the other point finishes.
    let f = sweep_file(
        &d,
        "fail",
        "resolution.dt_min = 1e-3\nresolution.dt_initial = 1e-3\n\
         [vary]\nresolution.rtol = [1e-4, 1e-14]\n",
    );
    let o = Command::new(BIN)
        .args([
            "sweep",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    let so = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{so}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let m = Manifest::read(&out.join("sweep.json")).unwrap();
    assert_eq!(m.points[0].status, Status::Done);
    let bad = &m.points[1];
    assert_eq!(bad.status, Status::Failed);
    assert_eq!(bad.exit_code, Some(3));
    let line = bad.last_line.as_deref().unwrap_or("");
    assert!(line.starts_with("error: run went unstable"), "{line}");
    assert!(so.contains("1 done, 1 failed"), "{so}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_point_locked_by_another_process_is_left_alone() {
    let d = tmpdir("busy");
    let out = d.join("out");
    let f = sweep_file(&d, "busy", "[vary]\nflow.ca = [0.1]\n");
    let p = plan(&f, &out).unwrap();
    let pdir = out.join(&p.points[0].dir);
    std::fs::create_dir_all(&pdir).unwrap();
    // Another runner of the point (a second sweep, a Slurm task, an orphaned child) holds it.
    let held = std::fs::File::create(pdir.join(POINT_LOCK)).unwrap();
    held.lock().unwrap();
    let rep = run_sweep(&p, &opts(BIN)).unwrap();
    assert_eq!((rep.children(), rep.busy.clone()), (0, vec![0]), "{rep:?}");
    assert!(!pdir.join("scene.toml").exists());
    drop(held);
    let rep = run_sweep(&p, &opts(BIN)).unwrap();
    assert_eq!((rep.started, rep.done), (1, 1), "{rep:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Cell `col` of `row` as f64 (empty: NaN).
fn num(t: &capsule_constriction::sweep::Table, row: usize, col: &str) -> f64 {
    let c = t
        .column(col)
        .unwrap_or_else(|| panic!("no column {col}: {:?}", t.header));
    t.rows[row][c].parse().unwrap_or(f64::NAN)
}

#[test]
fn collect_has_one_row_per_run_with_the_summary_values() {
    let d = tmpdir("collect");
    let out = d.join("out");
    let f = sweep_file(&d, "collect", "[vary]\nflow.ca = [0.05, 0.2]\n");
    let p = plan(&f, &out).unwrap();
    let rep = run_sweep(&p, &opts(BIN)).unwrap();
    assert_eq!(rep.done, 2);
    let t = collect(&out).unwrap();
    assert_eq!(t.rows.len(), 2);
    assert_eq!(&t.header[..4], ["dir", "index", "status", "flow.ca"]);
    // Every scalar leaf once; summary columns sorted after the fixed ones.
    let tail = &t.header[4..];
    assert!(tail.windows(2).all(|w| w[0] < w[1]), "{tail:?}");
    for (row, pt) in p.points.iter().enumerate() {
        let s = summary(&out.join(&pt.dir));
        assert_eq!(t.rows[row][0], pt.dir);
        assert_eq!(t.rows[row][2], "done");
        assert_eq!(num(&t, row, "flow.ca"), [0.05, 0.2][row]);
        // Floats are written in their shortest round-trip form: equal bit for bit.
        for (col, v) in [
            ("shear.taylor_d", &s["shear"]["taylor_d"]),
            ("shear.incl_deg", &s["shear"]["incl_deg"]),
            ("volume_drift_max", &s["volume_drift_max"]),
            ("cost.steps", &s["cost"]["steps"]),
            ("t_final", &s["t_final"]),
        ] {
            assert_eq!(num(&t, row, col), v.as_f64().unwrap(), "{col}");
        }
        // A `null` summary object gives no value (empty cells or no column at all).
        assert!(t.column("steady.area").is_none());
    }
    // The CSV text parses back to the same table.
    let csv_text = t.to_csv();
    let mut rd = csv::Reader::from_reader(csv_text.as_bytes());
    assert_eq!(rd.headers().unwrap().len(), t.header.len());
    assert_eq!(rd.records().count(), 2);

    // Without a manifest: a tree of run directories; the varied keys come from scene.toml.
    let tree = d.join("tree");
    for (i, pt) in p.points.iter().enumerate() {
        let dst = tree.join(format!("group{i}")).join("run");
        std::fs::create_dir_all(&dst).unwrap();
        for file in ["summary.json", "scene.toml"] {
            std::fs::copy(out.join(&pt.dir).join(file), dst.join(file)).unwrap();
        }
    }
    let t2 = collect(&tree).unwrap();
    assert_eq!(&t2.header[..2], ["dir", "flow.ca"], "{:?}", t2.header);
    assert_eq!(t2.rows.len(), 2);
    assert_eq!(t2.rows[1][0], "group1/run");
    assert_eq!(num(&t2, 1, "flow.ca"), 0.2);
    assert_eq!(num(&t2, 1, "shear.taylor_d"), num(&t, 1, "shear.taylor_d"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_sbatch_script_is_a_job_array_of_sweep_tasks() {
    let d = tmpdir("slurm");
    let out = d.join("out");
    let f = sweep_file(&d, "arr", "[vary]\nflow.ca = [0.05, 0.1, 0.2]\n");
    let p = plan(&f, &out).unwrap();
    let so = SlurmOptions {
        cpus_per_task: 1,
        time: "00:05:00".into(),
        partition: None,
        max_running: Some(2),
    };
    let script = emit_slurm(&p, Path::new(BIN), &so).unwrap();
    let text = std::fs::read_to_string(&script).unwrap();
    let abs = std::path::absolute(&out).unwrap();
    for want in [
        "#!/bin/bash\n".to_string(),
        "#SBATCH --array=0-2%2\n".into(),
        "#SBATCH --cpus-per-task=1\n".into(),
        "#SBATCH --time=00:05:00\n".into(),
        format!("#SBATCH --output={}/logs/task-%A_%a.out\n", abs.display()),
        format!(
            "exec {BIN} sweep-task {}/sweep.json \"$SLURM_ARRAY_TASK_ID\"\n",
            abs.display()
        ),
    ] {
        assert!(text.contains(&want), "missing {want:?} in\n{text}");
    }
    assert!(abs.join("logs").is_dir());
    // Nothing ran; task 1 then runs exactly point 1.
    let m = Manifest::read(&abs.join("sweep.json")).unwrap();
    assert!(m.points.iter().all(|q| q.status == Status::Pending));
    let rep = run_task(&abs.join("sweep.json"), 1, Path::new(BIN)).unwrap();
    assert_eq!((rep.started, rep.done), (1, 1));
    let m = Manifest::read(&abs.join("sweep.json")).unwrap();
    let st: Vec<Status> = m.points.iter().map(|q| q.status).collect();
    assert_eq!(st, [Status::Pending, Status::Done, Status::Pending]);
    assert_eq!(summary(&abs.join(&m.points[1].dir))["finished"], true);
    assert!(run_task(&abs.join("sweep.json"), 3, Path::new(BIN)).is_err());
    let _ = std::fs::remove_dir_all(&d);
}

/// Installs and starts a single-node Slurm (root, apt) and runs a three-point sweep through
/// `sbatch --wait`: `cargo test --profile ci -p capsule-constriction --test sweep -- --ignored`.
#[test]
#[ignore = "installs Debian's slurm-wlm and munge and starts their daemons (root)"]
fn slurm_local_script_runs_a_sweep_through_sbatch() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new("bash")
        .arg(root.join("scripts/slurm-local.sh"))
        .env("CAPSULE_BIN", BIN)
        .output()
        .unwrap();
    let so = String::from_utf8_lossy(&o.stdout);
    println!("{so}{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success());
    assert!(so.contains("OK: 3 points ran as Slurm array tasks"), "{so}");
}

/// The study's sweep files in `scenes/` resolve (every point validated, nothing written) with
/// the grids docs/results/study describes.
#[test]
fn the_study_sweep_files_resolve() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let d = tmpdir("study-files");
    for (file, n, first, last) in [
        (
            "study-passages.toml",
            36,
            "0000-S4_flow.ca=0.05",
            "0035-D6_flow.ca=0.6",
        ),
        (
            "study-steady.toml",
            12,
            "0000-channel_flow.ca=0.05",
            "0011-duct_flow.ca=0.6",
        ),
        (
            "study-lagged.toml",
            4,
            "0000-flow.ca=0.3_resolution.global_every=2",
            "0003-flow.ca=0.6_resolution.global_every=4",
        ),
        (
            "study-lagged-linear.toml",
            4,
            "0000-flow.ca=0.3_resolution.global_every=2",
            "0003-flow.ca=0.6_resolution.global_every=4",
        ),
        (
            "study-lagged-step.toml",
            3,
            "0000-flow.ca=0.3",
            "0002-flow.ca=0.05",
        ),
    ] {
        let out = d.join(file);
        let p = plan(&scenes.join(file), &out).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(p.points.len(), n, "{file}");
        assert_eq!(p.points[0].dir, first, "{file}");
        assert_eq!(p.points[n - 1].dir, last, "{file}");
        assert!(!out.exists(), "planning writes nothing");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_reader_closing_the_pipe_ends_the_listing_quietly() {
    // `capsule-constriction sweep FILE --dry-run | head`: the read end closes before (or
    // while) the listing is written. Before the command output went through `outln!`, the
    // write's `BrokenPipe` made `println!` panic ("failed printing to stdout"); now the process
    // ends with status 141 (a shell's status for a process SIGPIPE ended), or 0 when the whole
    // listing fitted into the pipe before the reader went away.
    use std::process::{Command, Stdio};
    let d = tmpdir("pipe");
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join("big.toml");
    // 400 points: a listing far larger than a pipe's buffer.
    let values: Vec<String> = (1..=400).map(|i| format!("{}", 0.001 * i as f64)).collect();
    std::fs::write(
        &f,
        format!("{TINY}[vary]\nflow.ca = [{}]\n", values.join(", ")),
    )
    .unwrap();
    // The listing (`println!` sites) and the resolved scene (`check`, a `print!` site).
    for args in [
        vec!["sweep", f.to_str().unwrap(), "--dry-run"],
        vec!["check", "S4", "--keys"],
    ] {
        let mut child = Command::new(BIN)
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let code = out.status.code();
        assert!(
            code == Some(141) || code == Some(0),
            "{args:?}: {code:?}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
