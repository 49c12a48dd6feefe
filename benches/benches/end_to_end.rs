//! End-to-end benches: one full time step of the composed model per fidelity preset.
//!
//! `capsule-constriction/step/<fidelity>`: straight-channel scene (load + local singular
//! quadrature + channel-stokes global solve + background), one step of the preset's integrator
//! (explicit Bogacki-Shampine at draft, IMEX at standard and paper; the global part solved once
//! per step). `capsule-constriction/step-S4/<fidelity>`: the same on the S4 constriction
//! (mapped walls, GMRES global solve, capsule at its start position `x = -8`).
//! `capsule-constriction/step-shear/<fidelity>`: unbounded shear scene (no mesh).
//! The step size is fixed (1e-3) so every iteration does the same work; planning is outside the
//! timed loop.

use capsule_constriction::physics::build_model;
use capsule_constriction::run::StepHarness;
use capsule_constriction::scene::{SceneSource, load_scene};
use criterion::{Criterion, criterion_group, criterion_main};
use std::time::Duration;

fn bench_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("capsule-constriction");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(1));
    for (label, scene) in [
        ("step", "channel"),
        ("step-S4", "S4"),
        ("step-shear", "shear"),
    ] {
        for fid in ["draft", "standard", "paper"] {
            let s = load_scene(&SceneSource::Preset(scene.into()), Some(fid), &[]).unwrap();
            let model = build_model(&s).unwrap();
            let mut h = StepHarness::new(&s, model, 1e-3).unwrap();
            g.bench_function(format!("{label}/{fid}"), |b| b.iter(|| h.step().unwrap()));
        }
    }
    g.finish();
}

// No plots: the workspace's plotters is built without system fonts (ab_glyph), so
// criterion's plotters backend cannot draw text (FontUnavailable).
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench_steps
}
criterion_main!(benches);
