//! Scene loading: presets, overrides, resolution, and every error class of docs/errors.md.

use capsule_constriction::DriverError;
use capsule_constriction::scene::{
    BendingLawKind, Fidelity, GeometryKind, LawKind, SCENE_PRESETS, Scene, SceneSource, load_scene,
    scene_keys, scene_to_toml,
};

fn preset(name: &str, sets: &[&str]) -> Result<Scene, DriverError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset(name.into()), None, &sets)
}

fn text(t: &str) -> Result<Scene, DriverError> {
    load_scene(
        &SceneSource::Text {
            name: "test.toml".into(),
            text: t.into(),
        },
        None,
        &[],
    )
}

fn invalid_key(r: Result<Scene, DriverError>) -> String {
    match r {
        Err(DriverError::InvalidValue { key, .. }) => key,
        other => panic!("expected InvalidValue, got {other:?}"),
    }
}

#[test]
fn every_preset_resolves_and_validates() {
    for p in SCENE_PRESETS {
        let s = preset(p, &[]).unwrap_or_else(|e| panic!("{p}: {e}"));
        assert!(
            s.capsule.x.is_finite() && s.protocol.x_end.is_finite(),
            "{p}"
        );
    }
}

#[test]
fn constriction_protocol_defaults_follow_spec() {
    // docs/model.md, Run protocol: x0 = -(l/2 + 6), x_end = l/2 + 8.
    let s = preset("S4", &[]).unwrap();
    assert_eq!(s.capsule.x, -8.0);
    assert_eq!(s.protocol.x_end, 10.0);
    let s = preset("R6", &[]).unwrap();
    assert_eq!(s.capsule.x, -9.0);
    assert_eq!(s.geometry.exponent, 48);
    // The constriction gap is h = 1.6 at x = 0 and the walls are flat outside |x| < l/2.
    let (b, t) = s.geometry.walls_at(0.0);
    assert!((t - b - 1.6).abs() < 1e-12);
    assert_eq!(s.geometry.walls_at(3.5), (-2.0, 2.0));
    // Asymmetric: flat bottom wall, the top wall comes down to -2 + 1.6.
    let a = preset("A6", &[]).unwrap();
    let (b, t) = a.geometry.walls_at(0.0);
    assert_eq!(b, -2.0);
    assert!((t + 0.4).abs() < 1e-12);
}

#[test]
fn required_keys_exist_and_override() {
    let s = preset(
        "S4",
        &[
            "flow.ca=0.05",
            "membrane.law=skalak",
            "membrane.skalak_c=2",
            "membrane.cb=0",
            "resolution.sh_degree=12",
            "protocol.x_end=9.5",
        ],
    )
    .unwrap();
    assert_eq!(s.flow.ca, 0.05);
    assert_eq!(s.membrane.law, LawKind::Skalak);
    assert_eq!(s.membrane.skalak_c, 2.0);
    assert_eq!(s.membrane.cb, 0.0);
    assert_eq!(s.resolution.sh_degree, 12);
    assert_eq!(s.protocol.x_end, 9.5);
}

#[test]
fn fidelity_fills_unset_resolution_only() {
    let s = load_scene(&SceneSource::Preset("S4".into()), Some("paper"), &[]).unwrap();
    assert_eq!(s.fidelity, Fidelity::Paper);
    assert_eq!(s.resolution.sh_degree, 24);
    let s = load_scene(
        &SceneSource::Preset("S4".into()),
        Some("paper"),
        &["resolution.sh_degree=10".into()],
    )
    .unwrap();
    assert_eq!(s.resolution.sh_degree, 10);
    assert_eq!(s.resolution.rtol, Fidelity::Paper.resolution().rtol);
}

/// The global grid resolves a constriction: at least 12 points in `x` over its length `l`,
/// rounded up to a multiple of 16 (S4: 12 * 28 / 4 = 84 -> 96; S6: 60 -> 64; S8: 48), the
/// fidelity's count is the floor (paper S4 keeps 128), straight channels keep the preset's count,
/// and an explicit `resolution.global_nx` wins.
#[test]
fn constriction_sets_a_floor_on_the_x_grid() {
    let nx = |name: &str, fid: Option<&str>, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        load_scene(&SceneSource::Preset(name.into()), fid, &sets)
            .unwrap()
            .resolution
            .global_nx
    };
    let draft = Fidelity::Draft.resolution().global_nx;
    assert_eq!(draft, 48);
    assert_eq!(nx("S4", None, &[]), 96);
    assert_eq!(nx("S6", None, &[]), 64);
    assert_eq!(nx("S8", None, &[]), 48);
    assert_eq!(nx("D6", None, &[]), 64);
    assert_eq!(nx("channel", None, &[]), draft);
    assert_eq!(nx("duct", None, &[]), draft);
    assert_eq!(nx("S4", Some("paper"), &[]), 128);
    assert_eq!(nx("S4", None, &["resolution.global_nx=48"]), 48);
    // A longer constriction in the same box needs fewer points.
    assert_eq!(nx("S4", None, &["geometry.constriction_length=8"]), 48);
}

/// The global grid also resolves the wall profile: the rounded rectangle R6 (`d = 48`) needs 144
/// points for its trigonometric interpolant to stay within 1 % of the gap (0.75 % at 144, 2.1 %
/// at 96, measured by `channel_geometry::wall_interpolation_error`), above both the constriction
/// floor (64) and the paper count (128); an explicit value still wins, and the sinusoidal
/// presets keep the constriction floor (their walls are resolved at 48).
#[test]
fn sharp_wall_sets_a_floor_on_the_x_grid() {
    let nx = |name: &str, fid: Option<&str>, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        load_scene(&SceneSource::Preset(name.into()), fid, &sets)
            .unwrap()
            .resolution
            .global_nx
    };
    assert_eq!(nx("R6", None, &[]), 144);
    assert_eq!(nx("R6", Some("paper"), &[]), 144);
    assert_eq!(nx("R6", None, &["resolution.global_nx=64"]), 64);
    assert_eq!(nx("A6", None, &[]), 64);
    assert_eq!(
        capsule_constriction::scene::wall_resolution_nx(&Default::default()),
        48
    );
}

#[test]
fn file_with_base_and_resolved_round_trip() {
    let s = text("base = \"D6\"\n[flow]\nca = 0.6\n").unwrap();
    assert_eq!(s.geometry.kind, GeometryKind::Constriction);
    assert_eq!(s.geometry.depth, 4.0);
    assert_eq!(s.flow.ca, 0.6);
    // The resolved TOML loads back to the identical scene.
    let again = text(&scene_to_toml(&s)).unwrap();
    assert_eq!(again, s);
}

#[test]
fn unknown_key_suggests_the_closest() {
    match preset("S4", &["flow.cap=0.3"]) {
        Err(DriverError::UnknownKey { key, suggestion }) => {
            assert_eq!(key, "flow.cap");
            assert_eq!(suggestion.as_deref(), Some("flow.ca"));
        }
        other => panic!("{other:?}"),
    }
    match text("[membrane]\nskalak = 1.0\n") {
        Err(DriverError::UnknownKey { suggestion, .. }) => {
            assert_eq!(suggestion.as_deref(), Some("membrane.skalak_c"))
        }
        other => panic!("{other:?}"),
    }
    let msg = preset("S4", &["resolution.sh_degre=8"])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("resolution.sh_degree"), "{msg}");
    assert!(scene_keys().len() > 30);
}

#[test]
fn negative_or_zero_ca_is_rejected_with_range() {
    let e = preset("S4", &["flow.ca=-0.3"]).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("flow.ca") && msg.contains("-0.3") && msg.contains("> 0"),
        "{msg}"
    );
    assert_eq!(invalid_key(preset("shear", &["flow.ca=0"])), "flow.ca");
    let msg = preset("S4", &["resolution.preconditioner_memory_gb=-1"])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("resolution.preconditioner_memory_gb") && msg.contains(">= 0"),
        "{msg}"
    );
}

#[test]
fn degree_out_of_range_is_rejected() {
    for p in ["2", "65", "-1"] {
        let key = invalid_key(preset("S4", &[&format!("resolution.sh_degree={p}")]));
        assert_eq!(key, "resolution.sh_degree");
    }
    let msg = preset("S4", &["resolution.sh_degree=100"])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("4 ..= 64"), "{msg}");
}

#[test]
fn constriction_wider_than_the_channel_is_rejected() {
    assert_eq!(
        invalid_key(preset("S4", &["geometry.gap=4.5"])),
        "geometry.gap"
    );
    assert_eq!(
        invalid_key(preset("S4", &["geometry.gap=-1"])),
        "geometry.gap"
    );
    assert_eq!(
        invalid_key(preset("S4", &["geometry.constriction_length=30"])),
        "geometry.constriction_length"
    );
}

#[test]
fn capsule_outside_the_channel_is_rejected() {
    assert_eq!(invalid_key(preset("S4", &["capsule.y=1.5"])), "capsule.y");
    // Inside the constriction the gap (1.6) is narrower than the capsule (2).
    assert_eq!(invalid_key(preset("S4", &["capsule.x=0"])), "capsule.y");
    assert_eq!(invalid_key(preset("duct", &["capsule.z=1.2"])), "capsule.z");
    assert_eq!(invalid_key(preset("S4", &["capsule.x=20"])), "capsule.x");
    assert_eq!(
        invalid_key(preset("S4", &["capsule.radius=2.5"])),
        "capsule.radius"
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    for v in ["nan", "inf", "-inf"] {
        let e = preset("S4", &[&format!("flow.ca={v}")]).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
    }
    assert_eq!(invalid_key(text("[membrane]\ncb = nan\n")), "membrane.cb");
}

#[test]
fn wrong_kinds_and_enum_values_are_rejected() {
    let msg = preset("S4", &["membrane.law=mooney"])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("neo-hookean") && msg.contains("skalak"),
        "{msg}"
    );
    assert_eq!(invalid_key(preset("S4", &["flow.ca=fast"])), "flow.ca");
    assert_eq!(
        invalid_key(preset("S4", &["resolution.sh_degree=8.5"])),
        "resolution.sh_degree"
    );
    assert_eq!(invalid_key(preset("S4", &["flow.kind=shear"])), "flow.kind");
    assert!(matches!(
        preset("S4", &["flow.ca"]),
        Err(DriverError::MalformedOverride { .. })
    ));
    assert!(matches!(
        SceneSource::from_arg("no-such-scene"),
        Err(DriverError::UnknownScene { .. })
    ));
    assert!(matches!(text("[flow\nca=1"), Err(DriverError::Toml { .. })));
}

#[test]
fn bending_law_key_defaults_to_linear_isotropic_and_rejects_unknown_laws() {
    // Default of every scene, written explicitly in the resolved scene.
    for p in SCENE_PRESETS {
        let s = preset(p, &[]).unwrap();
        assert_eq!(s.membrane.bending, BendingLawKind::LinearIsotropic, "{p}");
        assert!(
            scene_to_toml(&s).contains("bending = \"linear-isotropic\""),
            "{p}: resolved scene names the law"
        );
    }
    assert!(scene_keys().contains(&"membrane.bending".to_string()));
    // Good values: override and file.
    let s = preset("S4", &["membrane.bending=helfrich"]).unwrap();
    assert_eq!(s.membrane.bending, BendingLawKind::Helfrich);
    assert_eq!(
        s.membrane.bending.to_membrane(),
        membrane_sh::BendingKind::Helfrich
    );
    let s = text("[membrane]\nbending = \"helfrich\"\n").unwrap();
    assert_eq!(s.membrane.bending, BendingLawKind::Helfrich);
    assert_eq!(text(&scene_to_toml(&s)).unwrap(), s);
    let s = preset("shear", &["membrane.bending=linear-isotropic"]).unwrap();
    assert_eq!(s.membrane.bending, BendingLawKind::LinearIsotropic);
    // Bad values name the key and the allowed laws.
    let r = preset("S4", &["membrane.bending=willmore"]);
    let msg = r.as_ref().unwrap_err().to_string();
    assert!(
        msg.contains("linear-isotropic") && msg.contains("helfrich"),
        "{msg}"
    );
    assert_eq!(invalid_key(r), "membrane.bending");
    assert_eq!(
        invalid_key(text("[membrane]\nbending = 1\n")),
        "membrane.bending"
    );
}

/// Every key of the schema, written out: the resolved scene must state
/// each one explicitly, whatever the preset and the fidelity.
const SCENE_KEYS: [&str; 60] = [
    "base",
    "capsule.radius",
    "capsule.x",
    "capsule.y",
    "capsule.z",
    "fidelity",
    "flow.ca",
    "flow.kind",
    "flow.mean_velocity",
    "flow.shear_rate",
    "geometry.constriction_length",
    "geometry.corner_radius",
    "geometry.depth",
    "geometry.exponent",
    "geometry.gap",
    "geometry.height",
    "geometry.kind",
    "geometry.length",
    "geometry.profile",
    "geometry.spanwise",
    "geometry.yb",
    "membrane.bending",
    "membrane.cb",
    "membrane.law",
    "membrane.reference_radius",
    "membrane.skalak_c",
    "name",
    "output.checkpoint_every",
    "output.dt",
    "output.dx",
    "output.flow_half_length",
    "output.flow_slices",
    "output.flow_spacing",
    "output.plots",
    "output.sections",
    "output.vtk_degree",
    "output.vtk_every",
    "protocol.hold",
    "protocol.hold_max_time",
    "protocol.hold_tol",
    "protocol.release",
    "protocol.t_end",
    "protocol.x_end",
    "resolution.alpha",
    "resolution.cutoff",
    "resolution.dealias",
    "resolution.dt_initial",
    "resolution.dt_max",
    "resolution.dt_min",
    "resolution.global_every",
    "resolution.global_lag",
    "resolution.global_nx",
    "resolution.global_ny",
    "resolution.global_nz",
    "resolution.integrator",
    "resolution.preconditioner_memory_gb",
    "resolution.rtol",
    "resolution.sh_degree",
    "resolution.unbounded_split",
    "resolution.wall_skip_distance",
];

fn flat_keys(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flat_keys(&key, sub, &mut *out),
            _ => out.push(key),
        }
    }
}

#[test]
fn every_key_of_the_resolved_scene_is_explicit() {
    for p in SCENE_PRESETS {
        for f in Fidelity::ALL {
            let s = load_scene(&SceneSource::Preset(p.into()), Some(f.name()), &[]).unwrap();
            let table: toml::Table = toml::from_str(&scene_to_toml(&s)).unwrap();
            let mut keys = Vec::new();
            flat_keys("", &table, &mut keys);
            keys.sort();
            assert_eq!(keys, SCENE_KEYS, "{p} at {}", f.name());
            // The checkpoint form (JSON) states them too: no null anywhere.
            let json = serde_json::to_string(&s).unwrap();
            assert!(!json.contains("null"), "{p}: {json}");
            let back: Scene = serde_json::from_str(&json).unwrap();
            assert_eq!(back, s, "{p}: JSON round trip");
        }
    }
    assert_eq!(scene_keys(), SCENE_KEYS);
}

#[test]
fn a_stored_scene_without_a_later_key_loads_with_its_default() {
    // A scene written before `resolution.wall_skip_distance`, `resolution.unbounded_split` and
    // `membrane.bending` existed (an old checkpoint) reads back with their documented defaults
    // (docs/model.md: 2, false, linear-isotropic), and an unset knob with its fidelity's value.
    let s = preset("S4", &["membrane.cb=0.02"]).unwrap();
    let mut v: serde_json::Value = serde_json::to_value(&s).unwrap();
    let res = v["resolution"].as_object_mut().unwrap();
    res.remove("wall_skip_distance");
    res.remove("unbounded_split");
    res.remove("preconditioner_memory_gb");
    v["membrane"].as_object_mut().unwrap().remove("bending");
    let old: Scene = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(old, s);
    assert_eq!(old.resolution.wall_skip_distance, 2.0);
    assert_eq!(old.resolution.preconditioner_memory_gb, 4.0);
    assert!(!old.resolution.unbounded_split);
    // Standard fidelity without `sh_degree`: p = 16 (the standard preset's degree).
    v["fidelity"] = "standard".into();
    v["resolution"].as_object_mut().unwrap().remove("sh_degree");
    let old: Scene = serde_json::from_value(v).unwrap();
    assert_eq!(old.resolution.sh_degree, 16);
    assert_eq!(old.resolution.rtol, 1e-4, "stated keys keep their value");
}

#[test]
fn side_walls_are_one_answer_for_resolution_and_channel() {
    // A duct is `kind = duct` or `spanwise = walls` (docs/model.md, Geometry); the resolved
    // `global_nz` (Chebyshev points across the width: `global_ny` by default) and the channel
    // built for the solver both follow it.
    let cases: [(&str, &[&str], bool); 6] = [
        ("duct", &[], true),
        ("D6", &[], true),
        ("channel", &["geometry.spanwise=walls"], true),
        ("channel", &[], false),
        ("S4", &[], false),
        ("duct", &["geometry.spanwise=periodic"], true),
    ];
    for (name, sets, duct) in cases {
        let s = preset(name, sets).unwrap();
        assert_eq!(s.geometry.side_walls(), duct, "{name} {sets:?}");
        let nz = if duct { 17 } else { 24 };
        assert_eq!(s.resolution.global_nz, nz, "{name} {sets:?}");
        let ch = capsule_constriction::physics::build_channel(&s).unwrap();
        let walls = ch.spanwise == channel_geometry::Spanwise::Walls;
        assert_eq!(walls, duct, "{name} {sets:?}");
    }
    let s = preset("duct", &["resolution.global_ny=21"]).unwrap();
    assert_eq!(s.resolution.global_nz, 21);
}

#[test]
fn the_model_reads_the_resolved_resolution() {
    // The membrane mechanics take the degree and dealiasing of the resolved scene (standard
    // fidelity: p = 16, grid 17 x 34 = 578 points), and an override of either.
    let s = load_scene(&SceneSource::Preset("shear".into()), Some("standard"), &[]).unwrap();
    let d = capsule_constriction::physics::build_model(&s)
        .unwrap()
        .describe()
        .join("\n");
    assert!(
        d.contains("degree p = 16, grid 578 points, dealias x2"),
        "{d}"
    );
    let s = preset("shear", &["resolution.sh_degree=6", "resolution.dealias=3"]).unwrap();
    let d = capsule_constriction::physics::build_model(&s)
        .unwrap()
        .describe()
        .join("\n");
    assert!(
        d.contains("degree p = 6, grid 98 points, dealias x3"),
        "{d}"
    );
}

#[test]
fn the_log_names_the_global_preconditioner_and_its_memory() {
    // S4 at draft: grid 96 x 17 x 24, 12 spanwise blocks of 26 nx (4 ny)^2 bytes = 0.139 GB of
    // factors, within the default 4 GB; a budget below it gives the flat preconditioner.
    let describe = |sets: &[&str]| {
        capsule_constriction::physics::build_model(&preset("S4", sets).unwrap())
            .unwrap()
            .describe()
            .join("\n")
    };
    let d = describe(&[]);
    assert!(
        d.contains("preconditioner: finite differences") && d.contains("0.14 GB"),
        "{d}"
    );
    let d = describe(&["resolution.preconditioner_memory_gb=0.1"]);
    assert!(
        d.contains("preconditioner: flat channel") && d.contains("0.14 GB > "),
        "{d}"
    );
}
