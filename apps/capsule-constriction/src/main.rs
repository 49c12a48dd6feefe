//! Command-line driver: `run`, `presets`, `check`, `figures`, `resume` (see `--help`).

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

use capsule_constriction::DriverError;
use capsule_constriction::model::{AffineFlow, VelocityModel};
use capsule_constriction::physics::build_model;
use capsule_constriction::run::{RunOptions, read_checkpoint, resume_run, run_scene};
use capsule_constriction::scene::{
    Fidelity, SCENE_PRESETS, Scene, SceneSource, load_scene, scene_keys, scene_to_toml,
};

/// Elastic capsule carried by Stokes flow through a constricted microchannel.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
            println!("Scene presets:");
            for p in SCENE_PRESETS {
                println!("  {p:8} {}", Scene::describe_preset(p));
            }
            println!(
                "\nFidelity presets (cost: measured wall time of one S4 time step, see docs/performance.md):"
            );
            for f in Fidelity::ALL {
                let r = f.resolution();
                println!(
                    "  {:9} p = {:2}, dealias {}, alpha {}, global grid {}x{}x{}, tol {:e}: {}",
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
            println!(
                "\nIn a constriction the global grid has at least {} points in x over the \
                 constriction length (S4: 96; docs/model.md, \"Fidelity presets\").",
                capsule_constriction::scene::POINTS_PER_CONSTRICTION
            );
            println!("\nMeasured costs: docs/performance.md (section capsule-constriction).");
        }
        Command::Check {
            scene,
            set,
            fidelity,
            keys,
        } => {
            let source = SceneSource::from_arg(&scene)?;
            let resolved = load_scene(&source, fidelity.as_deref(), &set)?;
            print!("{}", scene_to_toml(&resolved));
            if keys {
                println!("\n# keys:");
                for k in scene_keys() {
                    println!("# {k}");
                }
            }
        }
        Command::Figures { dirs, out, svg } => {
            let rep = capsule_constriction::figures::make_figures(&dirs, &out, svg)?;
            for line in &rep.skipped {
                eprintln!("{line}");
            }
            println!(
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
                println!(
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
    }
    Ok(())
}

fn print_report(rep: &capsule_constriction::run::RunReport) {
    let s = &rep.summary;
    println!(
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
        println!(
            "steady state: A/A_R = {:.5}, V_cap = {:.5}, tau_iso = {:.4} (t = {:.2})",
            st.area_ratio_ref, st.v_cap, st.tau_iso, st.t_steady
        );
    }
    if let Some(sh) = &s.shear {
        println!(
            "shear: D = {:.5} (small-deformation theory {:.5}), inclination {:.2} deg",
            sh.taylor_d, sh.taylor_d_theory, sh.incl_deg
        );
    }
    println!("volume drift: {:.2e}", s.volume_drift_max);
    let d = rep.out_dir.display();
    println!("results: {d}/timeseries.csv, {d}/summary.json, {d}/scene.toml, {d}/membrane.pvd");
    if !rep.plots.is_empty() {
        println!(
            "plots:   {}",
            rep.plots
                .iter()
                .map(|p| format!("{d}/{p}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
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
