//! Command-line driver: `run`, `presets`, `check`, `figures`, `resume`, `sweep`, `sweep-task`,
//! `collect`, `lut`, `invert` (see `--help`).

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

use capsule_constriction::DriverError;
use capsule_constriction::lut::invert::Observables;
use capsule_constriction::model::{AffineFlow, VelocityModel};
use capsule_constriction::physics::build_model;
use capsule_constriction::run::{RunOptions, read_checkpoint, resume_run, run_scene};
use capsule_constriction::scene::{
    Fidelity, SCENE_PRESETS, Scene, SceneSource, load_scene, scene_keys, scene_to_toml,
};
use capsule_constriction::sweep::{
    MANIFEST_FILE, Plan, SlurmOptions, SweepOptions, SweepReport, SweepSpec, child_args, collect,
    emit_slurm, run_sweep, run_task, sbatch_text,
};

/// `print!` for the command's output, except that a reader who closes the pipe early
/// (`capsule-constriction sweep --dry-run | head`) ends the process quietly with the status a
/// shell reports for a process that SIGPIPE ended (128 + 13), where `print!` panics (Rust
/// ignores SIGPIPE, so the write returns `BrokenPipe`).
macro_rules! out {
    ($($arg:tt)*) => {
        out_write(format_args!($($arg)*))
    };
}

/// [`out!`] with a newline, for `println!`.
macro_rules! outln {
    ($($arg:tt)*) => {
        out_write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// The write of [`out!`] and [`outln!`].
fn out_write(args: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(141);
        }
        panic!("failed printing to stdout: {e}");
    }
}

/// Elastic capsule carried by Stokes flow through a constricted microchannel.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The Slurm options of `sweep --emit slurm` and `lut --emit slurm`.
/// `invert EVENTS --table DIR ...`: the options of one inversion (docs/lut.md).
#[derive(clap::Args, Debug)]
struct InvertArgs {
    /// Events CSV with the columns `area_um` [um^2] and `deform` (with `--observables
    /// perimeter-velocity`: `perimeter_um` [um] and `velocity_m_s` [m/s]).
    events: PathBuf,
    /// The pair of observables the events hold: `area-deform` (RT-DC's) or
    /// `perimeter-velocity` (the throat pair of a constriction table).
    #[arg(
        long,
        default_value = "area-deform",
        value_parser = clap::builder::PossibleValuesParser::new(Observables::ALL.map(Observables::name))
    )]
    observables: String,
    /// Table directory (with table.csv and table.json).
    #[arg(long)]
    table: PathBuf,
    /// Channel width [um].
    #[arg(long, value_name = "UM")]
    width: f64,
    /// Flow rate [uL/s].
    #[arg(long, value_name = "ULS")]
    flow_rate: f64,
    /// Viscosity of the medium [mPa s].
    #[arg(long, value_name = "MPAS")]
    viscosity: f64,
    /// Standard deviation of the measured area [um^2].
    #[arg(long, default_value_t = 0.0)]
    noise_area: f64,
    /// Standard deviation of the measured deformation.
    #[arg(long, default_value_t = 0.0)]
    noise_deform: f64,
    /// Standard deviation of the measured perimeter [um] (`perimeter-velocity`).
    #[arg(long, default_value_t = 0.0)]
    noise_perimeter: f64,
    /// Standard deviation of the measured velocity [m/s] (`perimeter-velocity`).
    #[arg(long, default_value_t = 0.0)]
    noise_velocity: f64,
    /// Shell thickness [um]: adds `emodulus_kpa = 3 Gs / t`.
    #[arg(long, value_name = "UM")]
    thickness: Option<f64>,
    /// Output CSV (default: EVENTS with `.gs.csv`).
    #[arg(short = 'o', long)]
    out: Option<PathBuf>,
    /// Figure stem (default: the output without `.csv`, plus `_isoelastics`).
    #[arg(long)]
    figure: Option<PathBuf>,
    /// Also write the figure as SVG.
    #[arg(long)]
    svg: bool,
}

#[derive(clap::Args, Debug)]
struct SlurmArgs {
    /// Slurm: time limit of each task.
    #[arg(long, default_value = "24:00:00")]
    time: String,
    /// Slurm: CPUs of each task.
    #[arg(long, default_value_t = 2)]
    cpus_per_task: usize,
    /// Slurm: partition.
    #[arg(long)]
    partition: Option<String>,
    /// Slurm: at most this many tasks at once.
    #[arg(long)]
    max_running: Option<usize>,
}

impl From<SlurmArgs> for SlurmOptions {
    fn from(a: SlurmArgs) -> Self {
        SlurmOptions {
            cpus_per_task: a.cpus_per_task,
            time: a.time,
            partition: a.partition,
            max_running: a.max_running,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (a preset name or a TOML file). Without arguments: S4 at Ca = 0.3, draft.
    Run {
        /// Scene preset (`shear`, `channel`, `duct`, `S4`, `S6`, `S8`, `A6`, `R6`, `D6`) or file.
        #[arg(default_value = "S4")]
        scene: String,
        /// Override a scene key, e.g. `--set flow.ca=0.05` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Fidelity preset (`draft`, `standard`, `paper`).
        #[arg(long)]
        fidelity: Option<String>,
        /// Output directory (default `runs/<scene>-ca<Ca>-<fidelity>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar, no log echo.
        #[arg(long)]
        quiet: bool,
    },
    /// List the scene and fidelity presets, with what they cost.
    Presets,
    /// Validate a scene and print it fully resolved (TOML).
    Check {
        /// Scene preset or file.
        #[arg(default_value = "S4")]
        scene: String,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Fidelity preset.
        #[arg(long)]
        fidelity: Option<String>,
        /// Also list every scene key.
        #[arg(long)]
        keys: bool,
    },
    /// The study's figures (PNG, and SVG with --svg) from run directories.
    Figures {
        /// Run directories (each with scene.toml; timeseries.csv, summary.json, sections/ and
        /// flow/ used when present).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "figures")]
        out: PathBuf,
        /// Also write SVG.
        #[arg(long)]
        svg: bool,
    },
    /// Continue a run from the last checkpoint in DIR.
    Resume {
        /// Run directory.
        dir: PathBuf,
        /// No progress bar, no log echo.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a sweep: a base scene and lists or ranges of scene keys (docs/sweeps.md).
    Sweep {
        /// Sweep file (TOML).
        file: PathBuf,
        /// Runs at a time on this machine (each child gets cores / N rayon threads unless
        /// RAYON_NUM_THREADS is set).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Sweep directory (default `sweeps/<sweep name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write a job-array script and the manifest instead of running (`slurm`).
        #[arg(long, value_name = "KIND")]
        emit: Option<EmitKind>,
        /// Resolve and check every point, print the plan; write nothing.
        #[arg(long)]
        dry_run: bool,
        #[command(flatten)]
        slurm: SlurmArgs,
        /// No progress bars (one line per event instead).
        #[arg(long)]
        quiet: bool,
    },
    /// Run, resume or skip point INDEX of a sweep manifest (one Slurm array task).
    SweepTask {
        /// The sweep's `sweep.json`.
        manifest: PathBuf,
        /// Point index.
        index: usize,
    },
    /// Build a deformability lookup table: run its sweep, write the table (docs/lut.md).
    Lut {
        /// Table file (TOML).
        file: PathBuf,
        /// Table directory (default `luts/<table name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at a time on this machine (as `sweep --jobs`).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Write the Slurm job array of the runs instead of running them (`slurm`); then
        /// `lut FILE --table-only` writes the table once the tasks have finished.
        #[arg(long, value_name = "KIND")]
        emit: Option<EmitKind>,
        /// Resolve and check every point, print the plan; write nothing.
        #[arg(long)]
        dry_run: bool,
        /// Run nothing: write the table from the runs that have finished.
        #[arg(long)]
        table_only: bool,
        #[command(flatten)]
        slurm: SlurmArgs,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
    },
    /// Per measured event: shell shear modulus Gs and radius from a table (docs/lut.md).
    Invert(InvertArgs),
    /// Merge every run's summary.json under DIR into one CSV (docs/outputs.md).
    Collect {
        /// Sweep directory or any tree of run directories.
        dir: PathBuf,
        /// Output CSV (default DIR/summaries.csv; `-` for standard output).
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
    },
}

/// What `sweep --emit` writes.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum EmitKind {
    /// A Slurm job-array script `sweep.sbatch` plus the manifest.
    Slurm,
}

fn default_out(scene: &Scene) -> PathBuf {
    PathBuf::from("runs").join(format!(
        "{}-ca{}-{}",
        scene.name,
        scene.flow.ca,
        scene.fidelity.name()
    ))
}

/// Model for a scene; for the argument-less default run, falls back to the most complete
/// scene the linked libraries support (straight channel, then unbounded shear) and says so.
fn model_or_fallback(
    scene: Scene,
    is_default: bool,
) -> Result<(Scene, Box<dyn VelocityModel>), DriverError> {
    match build_model(&scene) {
        Ok(m) => Ok((scene, m)),
        Err(e) if is_default => {
            eprintln!("note: the S4 scene cannot run with the linked libraries yet: {e}");
            for (name, what) in [
                (
                    "channel",
                    "the straight-channel scene (hold phase to the steady state)",
                ),
                ("shear", "the unbounded shear scene"),
            ] {
                let s = load_scene(
                    &SceneSource::Preset(name.into()),
                    Some(scene.fidelity.name()),
                    &["flow.ca=0.3".into()],
                )?;
                match build_model(&s) {
                    Ok(m) => {
                        eprintln!("note: running {what} at Ca = 0.3 instead");
                        return Ok((s, m));
                    }
                    Err(e) => eprintln!("note: {name} is not available either: {e}"),
                }
            }
            eprintln!(
                "note: no physics model is available: running the kinematic placeholder \
                 (affine shear of a sphere, no membrane mechanics)"
            );
            let mut s = load_scene(&SceneSource::Preset("shear".into()), None, &[])?;
            s.name = "kinematic-shear".into();
            s.protocol.t_end = 2.0;
            Ok((s, Box::new(AffineFlow::shear(1.0))))
        }
        Err(e) => Err(e),
    }
}

fn real_main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            set,
            fidelity,
            out,
            quiet,
        } => {
            let is_default = scene == "S4" && set.is_empty() && fidelity.is_none();
            let source = SceneSource::from_arg(&scene)?;
            let resolved = load_scene(&source, fidelity.as_deref(), &set)?;
            let (resolved, model) = model_or_fallback(resolved, is_default)?;
            let out = out.unwrap_or_else(|| default_out(&resolved));
            let opts = RunOptions {
                out_dir: out,
                progress: !quiet,
                verbose: !quiet,
                stop_after_rows: None,
            };
            let rep = run_scene(&resolved, model, &opts)?;
            print_report(&rep);
        }
        Command::Presets => {
            outln!("Scene presets:");
            for p in SCENE_PRESETS {
                outln!("  {p:8} {}", Scene::describe_preset(p));
            }
            outln!(
                "\nFidelity presets (cost: measured wall time of one S4 time step, see docs/performance.md):"
            );
            for f in Fidelity::ALL {
                let r = f.resolution();
                let lag = capsule_constriction::lagged::RefreshRule::of(&r).summary();
                let step = match r.integrator {
                    capsule_constriction::scene::IntegratorKind::Explicit => "explicit step",
                    capsule_constriction::scene::IntegratorKind::Imex => "IMEX step",
                };
                outln!(
                    "  {:9} p = {:2}, dealias {}, alpha {}, global grid {}x{}x{}, tol {:e}, {step}, {lag}: {}",
                    f.name(),
                    r.sh_degree,
                    r.dealias,
                    r.alpha,
                    r.global_nx,
                    r.global_ny,
                    r.global_nz,
                    r.rtol,
                    f.describe()
                );
            }
            outln!(
                "\nIn a constriction the global grid has at least {} points in x over the \
                 constriction length (S4: 96; docs/model.md, \"Fidelity presets\").",
                capsule_constriction::scene::POINTS_PER_CONSTRICTION
            );
            outln!("\nMeasured costs: docs/performance.md (section capsule-constriction).");
        }
        Command::Check {
            scene,
            set,
            fidelity,
            keys,
        } => {
            let source = SceneSource::from_arg(&scene)?;
            let resolved = load_scene(&source, fidelity.as_deref(), &set)?;
            out!("{}", scene_to_toml(&resolved));
            if keys {
                outln!("\n# keys:");
                for k in scene_keys() {
                    outln!("# {k}");
                }
            }
        }
        Command::Figures { dirs, out, svg } => {
            let rep = capsule_constriction::figures::make_figures(&dirs, &out, svg)?;
            for line in &rep.skipped {
                eprintln!("{line}");
            }
            outln!(
                "{} files in {} ({} figures skipped)",
                rep.written.len(),
                out.display(),
                rep.skipped.len()
            );
        }
        Command::Resume { dir, quiet } => {
            let ck = read_checkpoint(&dir)?;
            if ck.finished {
                // Nothing to integrate: the summaries and plots are recomputed from the stored
                // rows (useful after an update of the summary code).
                outln!(
                    "run in {} has already finished: rewriting summary.json and the plots",
                    dir.display()
                );
            }
            let model = build_model(&ck.scene)
                .with_context(|| format!("rebuilding the model of {}", dir.display()))?;
            let opts = RunOptions {
                out_dir: dir,
                progress: !quiet,
                verbose: !quiet,
                stop_after_rows: None,
            };
            let rep = resume_run(ck, model, &opts)?;
            print_report(&rep);
        }
        Command::Sweep {
            file,
            jobs,
            out,
            emit,
            dry_run,
            slurm,
            quiet,
        } => {
            let spec = SweepSpec::read(&file)?;
            let dir = out.unwrap_or_else(|| PathBuf::from("sweeps").join(&spec.name));
            let plan = Plan::new(spec, &dir)?;
            let program = std::env::current_exe().context("locating this executable")?;
            let slurm = SlurmOptions::from(slurm);
            outln!(
                "sweep `{}`: {} points in {} (varied: {})",
                plan.spec.name,
                plan.points.len(),
                plan.dir.display(),
                plan.varied.join(", ")
            );
            if dry_run {
                print_plan(&plan);
                if emit.is_some() {
                    out!(
                        "\n{}",
                        sbatch_text(
                            &plan.spec.name,
                            plan.points.len(),
                            &plan.dir,
                            &program,
                            &slurm
                        )
                    );
                }
                outln!("dry run: nothing written");
                return Ok(());
            }
            if let Some(EmitKind::Slurm) = emit {
                let script = emit_slurm(&plan, &program, &slurm)?;
                outln!(
                    "wrote {} and {}",
                    plan.dir.join(MANIFEST_FILE).display(),
                    script.display()
                );
                outln!("submit with: sbatch {}", script.display());
                return Ok(());
            }
            let opts = SweepOptions {
                program,
                jobs,
                progress: !quiet,
            };
            let rep = run_sweep(&plan, &opts)?;
            print_sweep_report(&rep);
            outln!(
                "merge the summaries: capsule-constriction collect {}",
                plan.dir.display()
            );
            if !rep.failed.is_empty() {
                // 1: the sweep ran, some points failed (recorded in sweep.json).
                std::process::exit(1);
            }
        }
        Command::SweepTask { manifest, index } => {
            let program = std::env::current_exe().context("locating this executable")?;
            let rep = run_task(&manifest, index, &program)?;
            print_sweep_report(&rep);
            if let Some(f) = rep.failed.first() {
                std::process::exit(f.exit_code.filter(|&c| c != 0).unwrap_or(1));
            }
        }
        Command::Lut {
            file,
            out,
            jobs,
            emit,
            dry_run,
            table_only,
            slurm,
            quiet,
        } => lut_command(
            &file,
            out,
            jobs,
            emit,
            dry_run,
            table_only,
            slurm.into(),
            quiet,
        )?,
        Command::Invert(a) => invert_command(a)?,
        Command::Collect { dir, out } => {
            let table = collect(&dir)?;
            let text = table.to_csv();
            match out {
                Some(p) if p.as_os_str() == "-" => out!("{text}"),
                out => {
                    let p = out.unwrap_or_else(|| dir.join("summaries.csv"));
                    capsule_constriction::output::write_atomic(&p, text.as_bytes())?;
                    outln!(
                        "{} runs, {} columns: {}",
                        table.rows.len(),
                        table.header.len(),
                        p.display()
                    );
                }
            }
        }
    }
    Ok(())
}

/// `--dry-run`: each point's action and command line.
fn print_plan(plan: &Plan) {
    let m = capsule_constriction::sweep::Manifest::from_plan(plan);
    for (rec, action) in m.points.iter().zip(plan.actions()) {
        let args = child_args(&plan.dir, m.fidelity.as_deref(), rec, action);
        outln!(
            "{:>5} {:6} {}",
            rec.index,
            format!("{action:?}").to_lowercase(),
            args.join(" ")
        );
    }
}

/// `lut FILE`: plan the table's sweep, run it (or emit Slurm), write the table.
#[allow(clippy::too_many_arguments)] // the subcommand's options, passed through
fn lut_command(
    file: &std::path::Path,
    out: Option<PathBuf>,
    jobs: usize,
    emit: Option<EmitKind>,
    dry_run: bool,
    table_only: bool,
    slurm: SlurmOptions,
    quiet: bool,
) -> anyhow::Result<()> {
    use capsule_constriction::lut::{build, spec::LutSpec};
    let spec = LutSpec::read(file)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("luts").join(&spec.name));
    let plan = build::plan(&spec, &dir)?;
    outln!(
        "table `{}`: {} a/W x {} Ca = {} runs in {}",
        spec.name,
        spec.a_over_w.len(),
        spec.ca.len(),
        plan.points.len(),
        plan.dir.display()
    );
    let program = std::env::current_exe().context("locating this executable")?;
    if dry_run {
        print_plan(&plan);
        outln!("dry run: nothing written");
        return Ok(());
    }
    let sweep_file = build::write_sweep_file(&spec, &dir)?;
    if !table_only {
        if let Some(EmitKind::Slurm) = emit {
            let script = emit_slurm(&plan, &program, &slurm)?;
            outln!("wrote {} and {}", sweep_file.display(), script.display());
            outln!(
                "submit with: sbatch {}; then: capsule-constriction lut {} --out {} --table-only",
                script.display(),
                file.display(),
                dir.display()
            );
            return Ok(());
        }
        let opts = SweepOptions {
            program,
            jobs,
            progress: !quiet,
        };
        let rep = run_sweep(&plan, &opts)?;
        print_sweep_report(&rep);
        if !rep.failed.is_empty() {
            anyhow::bail!(
                "{} runs failed (recorded in {}): no table written",
                rep.failed.len(),
                rep.manifest.display()
            );
        }
    }
    let (_, files) = build::write_table(&spec, &plan, &dir)?;
    for f in files {
        outln!("wrote {}", f.display());
    }
    Ok(())
}

/// `invert`: per-event moduli from a table, their CSV and the isoelastics figure.
fn invert_command(a: InvertArgs) -> anyhow::Result<()> {
    let InvertArgs {
        events,
        table,
        width,
        flow_rate,
        viscosity,
        observables,
        noise_area,
        noise_deform,
        noise_perimeter,
        noise_velocity,
        thickness,
        out,
        figure,
        svg,
    } = a;
    use capsule_constriction::lut::{invert, table::Table, units::Physical};
    let physical = Physical::new(width, flow_rate, viscosity)?;
    let obs = Observables::ALL
        .into_iter()
        .find(|o| o.name() == observables)
        .expect("clap admits only the pairs' names");
    let pairs = [
        (
            Observables::AreaDeform,
            [
                ("--noise-area", noise_area),
                ("--noise-deform", noise_deform),
            ],
        ),
        (
            Observables::PerimeterVelocity,
            [
                ("--noise-perimeter", noise_perimeter),
                ("--noise-velocity", noise_velocity),
            ],
        ),
    ];
    let mut noise = [0.0; 2];
    for (o, opts) in pairs {
        for (i, (k, v)) in opts.into_iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DriverError::invalid(k, v, "a finite number >= 0").into());
            }
            if o == obs {
                noise[i] = v;
            } else if v != 0.0 {
                return Err(DriverError::invalid(
                    k,
                    v,
                    format!(
                        "only with --observables {} (these events: {})",
                        o.name(),
                        obs.name()
                    ),
                )
                .into());
            }
        }
    }
    if let Some(t) = thickness.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(DriverError::invalid("--thickness", t, "a finite number > 0").into());
    }
    // Everything is read and checked before anything is written.
    let tab = Table::read(&table)?;
    let evs = invert::read_events(&events, obs)?;
    let opts = invert::InvertOptions {
        physical,
        observables: obs,
        noise,
        thickness_um: thickness,
    };
    let res = invert::invert_events(&tab, &evs, &opts);
    let out = out.unwrap_or_else(|| events.with_extension("gs.csv"));
    capsule_constriction::output::write_atomic(&out, invert::results_csv(&res, obs).as_bytes())?;
    let stem = figure.unwrap_or_else(|| {
        let mut s = out.with_extension("").into_os_string();
        s.push("_isoelastics");
        PathBuf::from(s)
    });
    let figs = invert::isoelastics_figure(&tab, &physical, obs, &res, &stem, svg)?;
    let inside = res
        .iter()
        .filter(|r| r.flag == invert::Flag::Inside)
        .count();
    outln!(
        "{} events: {inside} inside the table, {} outside (flagged, no values): {}",
        res.len(),
        res.len() - inside,
        out.display()
    );
    for f in figs {
        outln!("figure: {}", f.display());
    }

    Ok(())
}

fn print_report(rep: &capsule_constriction::run::RunReport) {
    let s = &rep.summary;
    outln!(
        "{} `{}` ({}): {}; t = {:.3}, {} steps, {} solver calls, {:.1} s wall",
        if s.finished { "finished" } else { "stopped" },
        s.scene,
        s.fidelity,
        s.stop_reason,
        s.t_final,
        s.cost.steps,
        s.cost.solver_calls,
        s.cost.wall_seconds
    );
    if let Some(st) = &s.steady {
        outln!(
            "steady state: A/A_R = {:.5}, V_cap = {:.5}, tau_iso = {:.4} (t = {:.2})",
            st.area_ratio_ref,
            st.v_cap,
            st.tau_iso,
            st.t_steady
        );
    }
    if let Some(sh) = &s.shear {
        outln!(
            "shear: D = {:.5} (small-deformation theory {:.5}), inclination {:.2} deg",
            sh.taylor_d,
            sh.taylor_d_theory,
            sh.incl_deg
        );
    }
    outln!("volume drift: {:.2e}", s.volume_drift_max);
    let d = rep.out_dir.display();
    outln!("results: {d}/timeseries.csv, {d}/summary.json, {d}/scene.toml, {d}/membrane.pvd");
    if !rep.plots.is_empty() {
        outln!(
            "plots:   {}",
            rep.plots
                .iter()
                .map(|p| format!("{d}/{p}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

fn print_sweep_report(rep: &SweepReport) {
    outln!(
        "{} points: {} skipped (finished before), {} run, {} resumed; {} done, {} failed",
        rep.points,
        rep.skipped,
        rep.started,
        rep.resumed,
        rep.done,
        rep.failed.len()
    );
    if !rep.busy.is_empty() {
        outln!(
            "{} points left alone: another process holds their point.lock (points {:?})",
            rep.busy.len(),
            rep.busy
        );
    }
    for f in &rep.failed {
        outln!(
            "failed: {} (exit code {}): {}",
            f.dir,
            f.exit_code
                .map(|c| c.to_string())
                .unwrap_or_else(|| "-".into()),
            f.last_line
        );
    }
    outln!("manifest: {}", rep.manifest.display());
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // 3: the run went unstable (checkpoint kept); 2: bad input or I/O.
            match e.downcast_ref::<DriverError>() {
                Some(DriverError::Unstable { .. }) => ExitCode::from(3),
                _ => ExitCode::from(2),
            }
        }
    }
}
