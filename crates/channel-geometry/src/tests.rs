//! Tests: closed forms, brute-force cross-checks, convergence and bad inputs.

use super::*;
use std::f64::consts::PI;

const EPS: f64 = f64::EPSILON;

fn all_presets() -> Vec<(&'static str, ConstrictionParams, Channel)> {
    presets()
        .into_iter()
        .map(|(n, p)| (n, p.clone(), p.build().unwrap()))
        .collect()
}

#[test]
fn preset_table_values() {
    let want = [
        ("S4", 28.0, 14.0, 4.0, 0.0, 2.0, Spanwise::Periodic),
        ("S6", 30.0, 14.0, 6.0, 0.0, 2.0, Spanwise::Periodic),
        ("S8", 32.0, 14.0, 8.0, 0.0, 2.0, Spanwise::Periodic),
        ("A6", 30.0, 14.0, 6.0, 2.0, 2.0, Spanwise::Periodic),
        ("R6", 30.0, 14.0, 6.0, 0.0, 48.0, Spanwise::Periodic),
        ("D6", 30.0, 4.0, 6.0, 0.0, 2.0, Spanwise::Walls),
    ];
    for (n, l_, d_, l, yb, d, sp) in want {
        let p = preset(n).unwrap();
        assert_eq!(
            (
                p.length,
                p.depth,
                p.constriction_length,
                p.yb,
                p.exponent,
                p.spanwise,
                p.gap,
                p.height
            ),
            (l_, d_, l, yb, d, sp, 1.6, 4.0),
            "{n}"
        );
    }
    assert_eq!(PRESET_NAMES.len(), 6);
    assert!(matches!(
        preset("S5"),
        Err(GeometryError::UnknownPreset { .. })
    ));
}

#[test]
fn profile_closed_forms_centre_and_edges() {
    // Round-off of a few flops on O(1) values.
    let tol = 8.0 * EPS * 4.0;
    for (name, p, ch) in all_presets() {
        let l = p.constriction_length;
        // Gap h at the centre.
        assert!(
            (ch.gap(0.0) - 1.6).abs() < tol,
            "{name}: gap(0) = {}",
            ch.gap(0.0)
        );
        // Walls meet the straight walls at the edges and beyond.
        for x in [
            -0.5 * l,
            0.5 * l,
            0.5 * l + 1.0,
            -0.5 * p.length,
            0.5 * p.length - 1e-9,
        ] {
            assert!((ch.top_at(x)[0] - 2.0).abs() < tol, "{name}: top({x})");
            assert!(
                (ch.bottom_at(x)[0] + 2.0).abs() < tol,
                "{name}: bottom({x})"
            );
        }
        if p.yb == 0.0 {
            // Symmetric: top = -bottom = h/2 at the centre, mirror symmetric everywhere.
            assert!((ch.top_at(0.0)[0] - 0.8).abs() < tol);
            for x in [0.3, 1.1, 0.49 * l] {
                assert!((ch.top_at(x)[0] + ch.bottom_at(x)[0]).abs() < tol);
                assert!((ch.top_at(x)[0] - ch.top_at(-x)[0]).abs() < tol);
            }
        } else {
            // Asymmetric: top at -2 + h = -0.4, bottom flat at -2.
            assert!((ch.top_at(0.0)[0] + 0.4).abs() < tol);
            for x in [0.0, 0.3, 1.1, 0.49 * l] {
                assert_eq!(ch.bottom_at(x), [-2.0, 0.0, 0.0]);
            }
        }
        // Periodicity in x.
        for x in [0.2, 1.3, -1.7] {
            let a = ch.top_at(x);
            let b = ch.top_at(x + 3.0 * p.length);
            for k in 0..3 {
                // x + 3L loses ~3L*eps of x; the derivative amplifies it by |h'| <= ~2.
                assert!(
                    (a[k] - b[k]).abs() < 1e-12 * (1.0 + a[k].abs()),
                    "{name} periodic"
                );
            }
        }
    }
}

#[test]
fn d2_profile_matches_explicit_sinusoid() {
    // For d = 2, |sin|^2 = (1 - cos(2 pi x/l))/2: an independent closed form of S4's top wall.
    let ch = preset("S4").unwrap().build().unwrap();
    let (l, amp) = (4.0, 2.0 * (1.0 - 0.4));
    // Interior points only: at |x| = l/2 the flat branch (h'' = 0) is returned.
    for i in 1..40 {
        let x = -2.0 + 4.0 * i as f64 / 40.0;
        let w = 2.0 * PI / l;
        let want = [
            0.8 + amp * 0.5 * (1.0 - (w * x).cos()),
            amp * 0.5 * w * (w * x).sin(),
            amp * 0.5 * w * w * (w * x).cos(),
        ];
        let got = ch.top_at(x);
        for k in 0..3 {
            // O(1) values times a few flops; 1e-14 leaves room for pow vs cos differences.
            assert!(
                (got[k] - want[k]).abs() < 1e-13,
                "x={x} k={k}: {} vs {}",
                got[k],
                want[k]
            );
        }
    }
}

#[test]
fn slope_continuous_at_constriction_edges() {
    for (name, p, ch) in all_presets() {
        let l = p.constriction_length;
        for &xe in &[-0.5 * l, 0.5 * l] {
            for wall in [&ch.top, &ch.bottom] {
                // Outside the slope is exactly 0; inside it vanishes linearly, h'(xe -+ dl) ~
                // h''(xe) dl with |h''(xe)| = d (pi/l)^2 * amp, amp <= H - h = 2.4.
                let bound = |dl: f64| 1.05 * p.exponent * (PI / l).powi(2) * 2.4 * dl + 1e-14;
                let outside = wall.eval(xe + xe.signum() * 1e-9)[1];
                assert_eq!(outside, 0.0);
                for dl in [1e-3, 1e-5, 1e-7] {
                    let inside = wall.eval(xe - xe.signum() * dl)[1];
                    assert!(
                        inside.abs() <= bound(dl),
                        "{name}: h'({}) = {inside}",
                        xe - xe.signum() * dl
                    );
                }
                // The second derivative at the edge is -d (pi/l)^2 * amp (the documented jump).
                let amp = (wall.eval(xe)[0] - wall.eval(0.0)[0]).abs();
                let h2 = wall.eval(xe - xe.signum() * 1e-9)[2];
                let want = -p.exponent * (PI / l).powi(2) * amp * wall.eval(xe)[0].signum();
                // Taylor term over 1e-9 of h''' ~ d^3 k^3 amp: far below 1e-6 relative.
                assert!(
                    (h2 - want).abs() <= 1e-6 * (1.0 + want.abs()),
                    "{name}: h'' edge {h2} vs {want}"
                );
            }
        }
    }
}

/// Check `[h, h', h'']` of a wall against central differences on a set of points away from the
/// edges, with the tolerance `(dx^2/6) M3 + 2 eps M0/dx` of the central difference (`M3` a
/// bound on the next derivative, `M0` on the differenced quantity).
fn check_fd(wall: &dyn WallProfile, xs: &[f64], m3: f64) {
    let dx = 1e-5;
    for &x in xs {
        let [_, f1, f2] = wall.eval(x);
        let (p, m) = (wall.eval(x + dx), wall.eval(x - dx));
        let fd1 = (p[0] - m[0]) / (2.0 * dx);
        let fd2 = (p[1] - m[1]) / (2.0 * dx);
        let tol1 = dx * dx / 6.0 * m3 + 2.0 * EPS * 4.0 / dx;
        let tol2 = dx * dx / 6.0 * m3 * 10.0 + 2.0 * EPS * (1.0 + f1.abs() + f2.abs()) / dx;
        assert!(
            (fd1 - f1).abs() < tol1 + 1e-9 * f1.abs(),
            "x={x}: h' {f1} fd {fd1}"
        );
        assert!(
            (fd2 - f2).abs() < tol2 + 1e-9 * f2.abs(),
            "x={x}: h'' {f2} fd {fd2}"
        );
    }
}

#[test]
fn derivatives_match_finite_differences() {
    for (name, p, ch) in all_presets() {
        let l = p.constriction_length;
        let k = PI / l;
        // |d^3/dx^3 |sin(kx)|^d| <= (d k)^3 (each derivative brings at most a factor d k), times
        // the amplitude 2.4; the h''' -> h'''' bound for the second check is covered by the x10.
        let m3 = (p.exponent * k).powi(3) * 2.4;
        let mut xs: Vec<f64> = (0..60)
            .map(|i| -0.49 * l + 0.98 * l * i as f64 / 59.0)
            .collect();
        // Close to the edges, where sin^48 varies fastest (still > dx = 1e-5 inside).
        for dl in [1e-2, 1e-3, 1e-4] {
            xs.push(0.5 * l - dl);
            xs.push(-0.5 * l + dl);
        }
        check_fd(ch.top.as_ref(), &xs, m3);
        check_fd(ch.bottom.as_ref(), &xs, m3);
        let _ = name;
    }
}

#[test]
fn tabulated_spline_fourth_order_and_periodic() {
    // A smooth periodic wall on non-uniform samples; the periodic cubic spline converges at
    // fourth order in the value (h^4 f''''/384), so doubling the samples divides the error by ~16.
    let len = 20.0;
    let f =
        |x: f64| 2.0 - 0.6 * (2.0 * PI * x / len).cos().powi(2) + 0.1 * (4.0 * PI * x / len).sin();
    let err = |n: usize| {
        let x: Vec<f64> = (0..=n)
            .map(|i| {
                let u = i as f64 / n as f64;
                -10.0 + len * (u + 0.05 * (2.0 * PI * u).sin())
            })
            .collect();
        let y: Vec<f64> = x.iter().map(|&v| f(v)).collect();
        let w = TabulatedWall::new("top", &x, &y, len).unwrap();
        let mut e: f64 = 0.0;
        for i in 0..2000 {
            let xq = -10.0 + len * (i as f64 + 0.37) / 2000.0;
            e = e.max((w.eval(xq)[0] - f(xq)).abs());
            // Periodic: the same value one period away.
            assert!((w.eval(xq)[0] - w.eval(xq + len)[0]).abs() < 1e-12);
        }
        e
    };
    let (e1, e2, e3) = (err(32), err(64), err(128));
    let (o1, o2) = ((e1 / e2).log2(), (e2 / e3).log2());
    assert!(
        o1 > 3.6 && o2 > 3.6,
        "orders {o1} {o2} (errors {e1} {e2} {e3})"
    );
    // Derivatives continuous across knots (C^2): compare left and right limits at a knot.
    let x: Vec<f64> = (0..=16).map(|i| -10.0 + len * i as f64 / 16.0).collect();
    let y: Vec<f64> = x.iter().map(|&v| f(v)).collect();
    let w = TabulatedWall::new("top", &x, &y, len).unwrap();
    for &xk in &x[1..16] {
        let (a, b) = (w.eval(xk - 1e-10), w.eval(xk + 1e-10));
        // Over 2e-10 the first derivative changes by h'' * 2e-10 ~ 1e-10; h'' is continuous too.
        assert!(
            (a[1] - b[1]).abs() < 1e-8 && (a[2] - b[2]).abs() < 1e-6,
            "knot {xk}"
        );
    }
    // Interpolates the samples, including the wrap-around interval.
    for i in 0..16 {
        assert!((w.eval(x[i])[0] - y[i]).abs() < 1e-13);
    }
}

#[test]
fn tabulated_bad_inputs() {
    let len = 10.0;
    let x: Vec<f64> = (0..=8).map(|i| -5.0 + len * i as f64 / 8.0).collect();
    let top: Vec<f64> = x
        .iter()
        .map(|&v| 2.0 - 0.3 * (PI * v / 5.0).cos())
        .collect();
    let bottom = vec![-2.0; 9];
    let spec = |x: Vec<f64>, top: Vec<f64>, bottom: Vec<f64>| TabulatedParams {
        length: len,
        depth: 14.0,
        spanwise: Spanwise::Periodic,
        x,
        top,
        bottom,
    };
    assert!(spec(x.clone(), top.clone(), bottom.clone()).build().is_ok());
    let mut t2 = top.clone();
    t2[8] += 0.01;
    assert!(matches!(
        spec(x.clone(), t2, bottom.clone()).build(),
        Err(GeometryError::TableNotPeriodic { wall: "top", .. })
    ));
    let mut x2 = x.clone();
    x2.swap(3, 4);
    assert!(matches!(
        spec(x2, top.clone(), bottom.clone()).build(),
        Err(GeometryError::TableNotMonotone { index: 4, .. })
    ));
    let mut x3 = x.clone();
    x3[8] = 4.0;
    assert!(matches!(
        spec(x3, top.clone(), bottom.clone()).build(),
        Err(GeometryError::TableSpan { .. })
    ));
    assert!(matches!(
        spec(x[..3].to_vec(), top[..3].to_vec(), bottom[..3].to_vec()).build(),
        Err(GeometryError::TableTooShort { got: 3, min: 4 })
    ));
    assert!(matches!(
        spec(x.clone(), top.clone(), vec![-2.0; 8]).build(),
        Err(GeometryError::TableLengthMismatch {
            wall: "bottom",
            expected: 9,
            got: 8
        })
    ));
    assert!(matches!(
        spec(x.clone(), top.clone(), vec![1.8; 9]).build(),
        Err(GeometryError::WallsCross { .. })
    ));
}

#[test]
fn constriction_bad_inputs() {
    let ok = preset("S4").unwrap();
    let with = |f: &dyn Fn(&mut ConstrictionParams)| {
        let mut p = ok.clone();
        f(&mut p);
        p.build().map(|_| ())
    };
    assert!(matches!(
        with(&|p| p.gap = 0.0),
        Err(GeometryError::GapOutOfRange {
            value: 0.0,
            height: 4.0
        })
    ));
    assert!(matches!(
        with(&|p| p.gap = 4.0),
        Err(GeometryError::GapOutOfRange { .. })
    ));
    assert!(matches!(
        with(&|p| p.gap = -1.0),
        Err(GeometryError::GapOutOfRange { .. })
    ));
    assert!(matches!(
        with(&|p| p.length = -28.0),
        Err(GeometryError::NonPositiveLength {
            param: "length",
            value: -28.0
        })
    ));
    assert!(matches!(
        with(&|p| p.depth = f64::NAN),
        Err(GeometryError::NonPositiveLength { param: "depth", .. })
    ));
    assert!(matches!(
        with(&|p| p.constriction_length = -4.0),
        Err(GeometryError::NonPositiveLength {
            param: "constriction_length",
            ..
        })
    ));
    assert!(matches!(
        with(&|p| p.constriction_length = 30.0),
        Err(GeometryError::ConstrictionTooLong {
            value: 30.0,
            length: 28.0
        })
    ));
    assert!(matches!(
        with(&|p| p.exponent = 0.5),
        Err(GeometryError::ExponentTooSmall { value: 0.5 })
    ));
    assert!(matches!(
        with(&|p| p.yb = 2.5),
        Err(GeometryError::OffsetOutOfRange { .. })
    ));
    assert!(with(&|p| p.exponent = 1.0).is_ok());
    let e = with(&|p| p.gap = 4.5).unwrap_err().to_string();
    assert!(e.contains("4.5") && e.contains("(0, 4)"), "{e}");
    assert!(
        StraightParams {
            length: 0.0,
            ..Default::default()
        }
        .build(Spanwise::Periodic)
        .is_err()
    );
}

#[test]
fn straight_channel_and_duct_distance() {
    let ch = GeometrySpec::Straight(StraightParams::default())
        .build()
        .unwrap();
    for &(x, y, z) in &[(0.0, 0.0, 0.0), (3.3, 1.5, 5.0), (-7.0, -1.9, -100.0)] {
        let d = ch.wall_distance([x, y, z]);
        assert!(
            (d.distance - (2.0 - f64::abs(y))).abs() < 4.0 * EPS,
            "{d:?}"
        );
        assert_eq!(
            d.wall,
            if y >= 0.0 {
                if y == 0.0 { Wall::Bottom } else { Wall::Top }
            } else {
                Wall::Bottom
            }
        );
        assert!((d.point[0] - x).abs() < 1e-12 && (d.point[1].abs() - 2.0).abs() < 4.0 * EPS);
    }
    let duct = GeometrySpec::Duct(StraightParams::default_duct())
        .build()
        .unwrap();
    let d = duct.wall_distance([1.0, 0.5, 1.7]);
    assert!((d.distance - 0.3).abs() < 4.0 * EPS && d.wall == Wall::SidePlus);
    let d = duct.wall_distance([1.0, -1.9, -1.7]);
    assert!((d.distance - 0.1).abs() < 4.0 * EPS && d.wall == Wall::Bottom);
    assert!(!duct.is_inside([0.0, 0.0, 2.1]) && ch.is_inside([0.0, 0.0, 2.1]));
    assert!((duct.area(3.0) - 16.0).abs() < 1e-14 && (ch.area(3.0) - 56.0).abs() < 1e-13);
}

/// Brute-force distance to a wall curve by dense sampling: an upper bound on the true distance
/// exceeding it by at most `D''(t*) (dt/2)^2 / 2`.
fn brute_distance(f: &dyn WallProfile, x0: f64, y0: f64, dt: f64) -> f64 {
    let n = (8.0 / dt) as usize;
    (0..=n)
        .map(|i| {
            let t = x0 - 4.0 + dt * i as f64;
            ((t - x0).powi(2) + (f.eval(t)[0] - y0).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn distance_to_curved_walls_matches_dense_sampling() {
    let dt = 2e-5;
    for name in ["S4", "A6", "R6"] {
        let ch = preset(name).unwrap().build().unwrap();
        for &(x, y) in &[
            (0.0, 0.0),
            (0.3, 0.5),
            (-1.5, 0.7),
            (1.9, -0.6),
            (2.5, 1.5),
            (-3.1, -1.2),
            (0.0, -0.79),
            (2.2, 1.9),
            (-2.9, 0.2),
        ] {
            let p = [x, y, 0.3];
            if !ch.is_inside(p) {
                continue;
            }
            let d = ch.wall_distance(p);
            let bb = brute_distance(ch.bottom.as_ref(), x, y, dt);
            let bt = brute_distance(ch.top.as_ref(), x, y, dt);
            let brute = bb.min(bt);
            // Sampling overestimates by <= D'' (dt/2)^2/2 with D'' <= (1 + h'^2 + D|h''|)/D;
            // here |h'| <= 2.66, |h''| <= 15.8 (R6 edge, measured by central differences on
            // 2e5 points), D >= 0.01: bound (dt^2/8) (8.1 + 16 D)/D.
            let slack = (dt * dt / 8.0) * (8.1 + 16.0 * brute) / brute.max(1e-2);
            assert!(
                d.distance <= brute + 1e-13,
                "{name} {p:?}: {} > brute {brute}",
                d.distance
            );
            assert!(
                brute - d.distance <= slack + 1e-13,
                "{name} {p:?}: {} vs brute {brute}",
                d.distance
            );
            // The reported nearest point is on the reported wall at the reported distance.
            let prof = if d.wall == Wall::Top {
                &ch.top
            } else {
                &ch.bottom
            };
            assert!((prof.eval(d.point[0])[0] - d.point[1]).abs() < 1e-14);
            let back = ((d.point[0] - x).powi(2) + (d.point[1] - y).powi(2)).sqrt();
            assert!((back - d.distance).abs() < 1e-14);
            // Strictly smaller than the vertical gap where the wall is sloped.
            let vert = (ch.top_at(x)[0] - y).min(y - ch.bottom_at(x)[0]);
            assert!(d.distance <= vert + 1e-15);
        }
    }
}

#[test]
fn distance_is_perpendicular_to_wall() {
    // At the nearest point the connecting segment is normal to the wall: (p - q) . (1, h') = 0.
    let ch = preset("S4").unwrap().build().unwrap();
    for &(x, y) in &[(0.7, 0.3), (-1.2, -0.5), (1.6, 1.2)] {
        let d = ch.wall_distance([x, y, 0.0]);
        let prof = if d.wall == Wall::Top {
            &ch.top
        } else {
            &ch.bottom
        };
        let h1 = prof.eval(d.point[0])[1];
        let dot = (x - d.point[0]) + (y - d.point[1]) * h1;
        // Newton converges g' to round-off: |g'| ~ eps * |t| scale.
        assert!(dot.abs() < 1e-12, "{dot}");
    }
}

#[test]
fn box_map_round_trip_and_derivatives() {
    for (name, p, ch) in all_presets() {
        let l = p.constriction_length;
        for i in 0..25 {
            let x = -0.45 * l + 0.9 * l * i as f64 / 24.0;
            for &eta in &[-1.0, -0.7, 0.0, 0.31, 1.0] {
                let inv = ch.map_from_box(x, eta);
                let m = ch.map_to_box(x, inv.y);
                // Two affine maps composed: round-off ~ few eps.
                assert!(
                    (m.eta - eta).abs() < 16.0 * EPS,
                    "{name}: {} vs {eta}",
                    m.eta
                );
                assert!((m.eta_y * inv.y_eta - 1.0).abs() < 8.0 * EPS);
                // Wall values at eta = -+1.
                if eta == 1.0 {
                    assert!((inv.y - ch.top_at(x)[0]).abs() < 8.0 * EPS);
                }
                // Finite differences of eta(x, y) at fixed y and of y(x, eta) at fixed eta:
                // central differences with dx = 1e-5 err by dx^2/6 * M3 ~ 1e-10 * 300 (R6).
                let dx = 1e-5;
                let y = inv.y;
                let (mp, mm) = (ch.map_to_box(x + dx, y), ch.map_to_box(x - dx, y));
                let tol = 1e-10 * (p.exponent * PI / l).powi(3) * 2.4 + 1e-9;
                assert!(
                    ((mp.eta - mm.eta) / (2.0 * dx) - m.eta_x).abs() < tol,
                    "{name} eta_x"
                );
                assert!(
                    ((mp.eta_x - mm.eta_x) / (2.0 * dx) - m.eta_xx).abs() < 10.0 * tol,
                    "{name} eta_xx"
                );
                let (my, myy) = (ch.map_to_box(x, y + dx), ch.map_to_box(x, y - dx));
                assert!(((my.eta - myy.eta) / (2.0 * dx) - m.eta_y).abs() < 1e-9);
                assert!(((my.eta_x - myy.eta_x) / (2.0 * dx) - m.eta_xy).abs() < 1e-8);
                let (ip, im) = (ch.map_from_box(x + dx, eta), ch.map_from_box(x - dx, eta));
                assert!(((ip.y - im.y) / (2.0 * dx) - inv.y_x).abs() < tol);
                assert!(((ip.y_x - im.y_x) / (2.0 * dx) - inv.y_xx).abs() < 10.0 * tol);
                assert!(((ip.y_eta - im.y_eta) / (2.0 * dx) - inv.y_xeta).abs() < tol);
            }
        }
    }
}

#[test]
fn area_and_mean_velocity() {
    let ch = preset("S4").unwrap().build().unwrap();
    let q = ch.flow_rate_for_mean_velocity(1.0);
    assert!((q - 4.0 * 14.0).abs() < 1e-12);
    // Mass conservation: V_f(0) = U H / h = 2.5 U.
    assert!((ch.mean_velocity(q, 0.0) - 2.5).abs() < 1e-14);
    let d6 = preset("D6").unwrap().build().unwrap();
    assert!((d6.area(0.0) - 1.6 * 4.0).abs() < 1e-14);
}

#[test]
fn wall_points_on_walls_with_outward_normals() {
    let ch = preset("D6").unwrap().build().unwrap();
    let pts = ch.wall_points(32, 5);
    assert_eq!(pts.len(), 2 * 32 * 5 + 2 * 32 * 5);
    for w in &pts {
        let [x, y, z] = w.position;
        let n = w.normal;
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 4.0 * EPS);
        // A small step along the normal leaves the fluid, a step against it enters.
        if w.wall != Wall::Bottom
            && w.wall != Wall::Top
            && ((y - ch.top_at(x)[0]).abs() < 1e-12 || (y - ch.bottom_at(x)[0]).abs() < 1e-12)
        {
            continue; // side-wall points at the corners (eta = -+1) also lie on the top/bottom wall
        }
        let out = [x + 1e-6 * n[0], y + 1e-6 * n[1], z + 1e-6 * n[2]];
        let inn = [x - 1e-6 * n[0], y - 1e-6 * n[1], z - 1e-6 * n[2]];
        assert!(!ch.is_inside(out) && ch.is_inside(inn), "{w:?}");
        assert!(ch.wall_distance(inn).distance < 1.01e-6);
    }
}

#[test]
fn capsule_inside_check() {
    let ch = preset("S4").unwrap().build().unwrap();
    let sphere = |xc: f64| -> Vec<[f64; 3]> {
        let mut v = Vec::new();
        for i in 0..=20 {
            let th = PI * i as f64 / 20.0;
            for j in 0..40 {
                let ph = 2.0 * PI * j as f64 / 40.0;
                v.push([xc + th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
            }
        }
        v
    };
    assert!(ch.check_inside(&sphere(-8.0), 0.5).is_ok());
    // Closed form: the unit sphere at the centre of the channel is 1 from both walls.
    let (dmin, _) = ch.min_wall_distance(&sphere(-8.0));
    assert!((dmin - 1.0).abs() < 1e-12);
    assert!(matches!(
        ch.check_inside(&sphere(-8.0), 1.5),
        Err(GeometryError::CapsuleOutside { .. })
    ));
    assert!(matches!(
        ch.check_inside(&[[0.0, f64::NAN, 0.0]], 0.0),
        Err(GeometryError::CapsuleOutside { index: 0, .. })
    ));
    // A unit sphere does not fit through the 1.6 gap.
    match ch.check_inside(&sphere(0.0), 0.0) {
        Err(GeometryError::CapsuleOutside { distance, .. }) => assert!(distance < 0.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn spec_from_toml() {
    let s: GeometrySpec = toml::from_str("kind = \"preset\"\nname = \"A6\"").unwrap();
    assert_eq!(
        s.resolved().unwrap(),
        GeometrySpec::Constriction(preset("A6").unwrap())
    );
    let s: GeometrySpec = toml::from_str(
        "kind = \"constriction\"\nL = 24\nD = 10\nl = 5\nh = 1.2\nd = 4\nspanwise = \"walls\"",
    )
    .unwrap();
    let GeometrySpec::Constriction(p) = &s else {
        panic!()
    };
    assert_eq!(
        (p.length, p.constriction_length, p.gap, p.exponent, p.yb),
        (24.0, 5.0, 1.2, 4.0, 0.0)
    );
    assert_eq!(p.spanwise, Spanwise::Walls);
    assert!((s.build().unwrap().gap(0.0) - 1.2).abs() < 1e-14);
    // Round trip through TOML.
    let back: GeometrySpec = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
    // Unknown keys are rejected.
    assert!(
        toml::from_str::<GeometrySpec>("kind = \"straight\"\nlength = 10\ndepth = 4\nwidth = 3")
            .is_err()
    );
    let s: GeometrySpec = toml::from_str("kind = \"duct\"\nlength = 10\ndepth = 4").unwrap();
    assert_eq!(s.build().unwrap().spanwise, Spanwise::Walls);
    // Preset overrides; unknown keys in a preset are rejected, not ignored.
    let s: GeometrySpec = toml::from_str("kind = \"preset\"\nname = \"S4\"\ngap = 1.4").unwrap();
    let GeometrySpec::Constriction(p) = s.resolved().unwrap() else {
        panic!()
    };
    assert_eq!((p.gap, p.length, p.constriction_length), (1.4, 28.0, 4.0));
    assert!((s.build().unwrap().gap(0.0) - 1.4).abs() < 1e-14);
    assert!(
        toml::from_str::<GeometrySpec>("kind = \"preset\"\nname = \"S4\"\ngapp = 1.4").is_err()
    );
    assert_eq!(
        GeometrySpec::preset("R6").resolved().unwrap(),
        GeometrySpec::Constriction(preset("R6").unwrap())
    );
    let back: GeometrySpec =
        toml::from_str(&toml::to_string(&GeometrySpec::preset("S4")).unwrap()).unwrap();
    assert_eq!(back, GeometrySpec::preset("S4"));
    let bad: GeometrySpec =
        toml::from_str("kind = \"constriction\"\nL = 24\nD = 10\nl = 5\nh = 5").unwrap();
    assert!(matches!(
        bad.build(),
        Err(GeometryError::GapOutOfRange { value: 5.0, .. })
    ));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// For random interior points of the constricted presets: the distance is at most the
    /// vertical gap, the nearest point lies on its wall at that distance, and no wall sample of
    /// a coarse brute-force scan (step 1e-3) is closer (up to its own sampling slack).
    #[test]
    fn distance_properties(ix in 0usize..3, x in -4.0f64..4.0, eta in -0.98f64..0.98, z in -1.9f64..1.9) {
        let name = ["S4", "A6", "R6"][ix];
        let ch = preset(name).unwrap().build().unwrap();
        let y = ch.map_from_box(x, eta).y;
        let p = [x, y, z];
        let d = ch.wall_distance(p);
        let vert = (ch.top_at(x)[0] - y).min(y - ch.bottom_at(x)[0]);
        proptest::prop_assert!(d.distance <= vert + 1e-15);
        let prof = if d.wall == Wall::Top { &ch.top } else { &ch.bottom };
        proptest::prop_assert!((prof.eval(d.point[0])[0] - d.point[1]).abs() < 1e-14);
        let brute = brute_distance(ch.top.as_ref(), x, y, 1e-3).min(brute_distance(ch.bottom.as_ref(), x, y, 1e-3));
        // Sampling slack (dt^2/8) (8.1 + 16 D)/D as in the dense test.
        let slack = 1e-6 / 8.0 * (8.1 + 16.0 * brute) / brute.max(1e-3);
        proptest::prop_assert!(d.distance <= brute + 1e-13);
        proptest::prop_assert!(brute - d.distance <= slack + 1e-13, "{} vs {}", d.distance, brute);
    }
}

#[test]
fn pruned_minimum_equals_exhaustive_minimum() {
    // Ellipsoidal point clouds at several positions (straight part, throat, edges, off-centre,
    // partly outside): the slope-bound pruning must give the exhaustive minimum exactly.
    for name in ["S4", "A6", "R6", "D6"] {
        let ch = preset(name).unwrap().build().unwrap();
        let plan = WallDistancePlan::new(&ch);
        // S4 max slope: (H - h)/2 * pi/l = 0.94; the bound lies within 1 % above it.
        if name == "S4" {
            let s = 1.2 * PI / 4.0;
            assert!(
                plan.slope_bound() >= s && plan.slope_bound() < 1.01 * s,
                "{}",
                plan.slope_bound()
            );
        }
        for &(xc, yc, rx) in &[
            (-8.0, 0.0, 1.0),
            (0.0, 0.0, 0.7),
            (-2.5, 0.4, 0.9),
            (1.8, -0.5, 0.8),
            (0.0, 0.0, 1.0),
        ] {
            let mut pts = Vec::new();
            for i in 0..13 {
                let th = PI * (i as f64 + 0.5) / 13.0;
                for j in 0..26 {
                    let ph = PI * j as f64 / 13.0;
                    pts.push([
                        xc + rx * th.sin() * ph.cos(),
                        yc + 0.75 * th.sin() * ph.sin(),
                        0.9 * th.cos(),
                    ]);
                }
            }
            let exhaustive =
                pts.iter()
                    .enumerate()
                    .fold((f64::INFINITY, usize::MAX), |acc, (i, &p)| {
                        let d = ch.signed_wall_distance(p);
                        if d < acc.0 { (d, i) } else { acc }
                    });
            assert_eq!(plan.min_wall_distance(&pts), exhaustive, "{name} at {xc}");
            for &p in &pts {
                assert_eq!(
                    plan.signed_wall_distance(p),
                    ch.signed_wall_distance(p),
                    "{name} {p:?}"
                );
            }
        }
    }
}

#[test]
fn distance_near_steep_rounded_rectangle_edge() {
    // A point 0.0455 above the R6 bottom wall near its steep edge (found by the proptest
    // above): a 5-sample scan window picked the wrong local minimum (0.04628). The reference
    // is a brute-force scan with step 1e-6 (error below 1e-11 at this distance).
    let ch = preset("R6").unwrap().build().unwrap();
    let (x, eta) = (-2.76020380837874, -0.9207166991979374);
    let y = ch.map_from_box(x, eta).y;
    let d = ch.wall_distance([x, y, 0.0]);
    let brute = brute_distance(ch.bottom.as_ref(), x, y, 1e-6);
    assert_eq!(d.wall, Wall::Bottom);
    assert!(
        (d.distance - brute).abs() < 1e-10,
        "{} vs {brute}",
        d.distance
    );
}

fn step(yb: f64, r: f64) -> StepParams {
    StepParams {
        length: 30.0,
        depth: 14.0,
        constriction_length: 6.0,
        gap: 1.6,
        yb,
        corner_radius: r,
        height: 4.0,
        spanwise: Spanwise::Periodic,
    }
}

/// The rounded step against its geometric definition: flat parts at the straight-part and
/// throat heights, the inflection at `|x| = l/2` halfway down with slope `tan theta`, and on the
/// transitions the curvature `|y''| / (1 + y'^2)^(3/2)` of a circle of radius `r` (an identity of
/// the arcs, independent of how the profile is written).
#[test]
fn rounded_step_is_flat_parts_joined_by_arcs_of_the_corner_radius() {
    for (yb, r) in [(0.0, 1.0), (0.0, 2.5), (2.0, 2.0)] {
        let p = step(yb, r);
        let ch = p.build().unwrap();
        let delta = p.drop();
        let theta = StepWall::turn_angle(delta, r);
        let s = StepWall::half_width_of(delta, r);
        // Throat gap h and straight-part walls at +-2, whatever yb.
        let gap0 = ch.top.eval(0.0)[0] - ch.bottom.eval(0.0)[0];
        assert!((gap0 - 1.6).abs() < 1e-14, "yb {yb}: gap {gap0}");
        for x in [0.5 * 6.0 + s + 1e-9, 14.9, -9.0] {
            assert_eq!(ch.top.eval(x), [2.0, 0.0, 0.0], "x {x}");
            assert_eq!(ch.bottom.eval(x), [-2.0, 0.0, 0.0], "x {x}");
        }
        let top = ch.top.as_ref();
        let (yt, yw) = (top.eval(0.0)[0], 2.0);
        assert!((yw - yt - delta).abs() < 1e-14, "drop");
        for sx in [1.0, -1.0] {
            let [y, y1, _] = top.eval(sx * 3.0);
            assert!((y - 0.5 * (yt + yw)).abs() < 1e-13, "inflection height {y}");
            // Slope tan(theta) at the inflection, rising away from the throat.
            assert!(
                (y1 - sx * theta.tan()).abs() < 1e-9 * theta.tan(),
                "slope {y1}"
            );
        }
        for i in 1..40 {
            let u = -s + 2.0 * s * i as f64 / 40.0;
            if u.abs() < 1e-9 {
                continue;
            }
            let [_, y1, y2] = top.eval(3.0 + u);
            let kappa = y2.abs() / (1.0 + y1 * y1).powf(1.5);
            // Round-off of sqrt(r^2 - v^2) near v = r dominates: a few eps over q^3.
            assert!(
                (kappa * r - 1.0).abs() < 1e-10,
                "u {u}: r kappa {}",
                kappa * r
            );
        }
        // Slope and height continuous across the three joins (C^1).
        for xj in [3.0 - s, 3.0, 3.0 + s] {
            let (a, b) = (top.eval(xj - 1e-9), top.eval(xj + 1e-9));
            assert!((a[0] - b[0]).abs() < 1e-8, "height jump at {xj}");
            assert!(
                (a[1] - b[1]).abs() < 1e-3,
                "slope jump at {xj}: {} {}",
                a[1],
                b[1]
            );
        }
        // Derivatives against central differences inside each arc (the bound on y''' is that
        // of a circle arc at slope tan theta: 3 tan(theta) / (r^2 cos^5 theta)).
        let m3 = 3.0 * theta.tan() / (r * r * theta.cos().powi(5));
        let xs: Vec<f64> = (1..20)
            .flat_map(|i| {
                let f = i as f64 / 20.0;
                [3.0 - s * f, 3.0 + s * f * 0.999, -3.0 + s * f]
            })
            .filter(|x| (x.abs() - 3.0).abs() > 1e-4)
            .collect();
        check_fd(ch.top.as_ref(), &xs, m3);
        if yb == 0.0 {
            // Symmetric: the bottom wall mirrors the top one.
            for &x in &xs {
                let (t, b) = (ch.top.eval(x), ch.bottom.eval(x));
                assert_eq!([t[0], t[1], t[2]], [-b[0], -b[1], -b[2]], "x {x}");
            }
        } else {
            assert_eq!(ch.bottom.eval(0.0), [-2.0, 0.0, 0.0], "flat bottom wall");
        }
    }
}

#[test]
fn rounded_step_bad_corner_radius() {
    // Symmetric drop 1.2: the smallest radius is 1.2 / (2 (1 - cos 75 deg)) = 0.8094.
    let r_min = 1.2 / (2.0 * (1.0 - 75f64.to_radians().cos()));
    match step(0.0, 0.8).validate() {
        Err(GeometryError::CornerRadiusTooSmall { value, min, .. }) => {
            assert_eq!(value, 0.8);
            assert!((min - r_min).abs() < 1e-12, "{min}");
        }
        other => panic!("{other:?}"),
    }
    assert!(step(0.0, 0.81).validate().is_ok());
    // Each transition is 2 sqrt(1.2 r - 0.36) long (r sin theta with cos theta = 1 - 0.6/r):
    // it exceeds half the 6-long throat (3) once 1.2 r - 0.36 > 9, r > 7.8.
    assert!(step(0.0, 7.7).validate().is_ok());
    assert!(matches!(
        step(0.0, 7.9).validate(),
        Err(GeometryError::CornerRadiusTooLarge { .. })
    ));
    assert!(matches!(
        step(0.0, f64::NAN).validate(),
        Err(GeometryError::CornerRadiusTooSmall { .. })
    ));
    let mut p = step(0.0, 1.0);
    p.gap = 4.5;
    assert!(matches!(
        p.validate(),
        Err(GeometryError::GapOutOfRange { .. })
    ));
}

fn single_mode_channel(m0: f64, length: f64) -> Channel {
    let k = 2.0 * PI * m0 / length;
    Channel {
        length,
        depth: 1.0,
        spanwise: Spanwise::Periodic,
        bottom: Box::new(FlatWall { y: -2.0 }),
        top: Box::new(FnWall(move |x: f64| {
            let (s, c) = (k * x).sin_cos();
            [2.0 - 0.5 * c, 0.5 * k * s, 0.5 * k * k * c]
        })),
    }
}

#[test]
fn resolving_nx_of_a_single_mode_is_the_first_grid_above_it() {
    // A wall with one Fourier mode m0 is reproduced exactly (round-off) once nx/2 > m0 and
    // aliased (error of the mode's amplitude 0.5) before: the smallest multiple of 16 above 2 m0.
    for (m0, want) in [(3.0, 16), (10.0, 32), (17.0, 48), (40.0, 96)] {
        let ch = single_mode_channel(m0, 10.0);
        assert_eq!(resolving_nx(&ch, 1e-6, 512), want, "m0 = {m0}");
        // Round-off of an nx-term sum of O(1) values: 1e3 eps nx.
        assert!(wall_interpolation_error(&ch, want) < 1e3 * EPS * want as f64);
        if want > 16 {
            assert!(wall_interpolation_error(&ch, want - 16) > 0.4);
        }
    }
    // The narrowest gap of 2 - 0.5 cos - (-2) is 3.5.
    assert!((narrowest_gap(&single_mode_channel(3.0, 10.0)) - 3.5).abs() < 1e-12);
}

#[test]
fn straight_channel_is_resolved_by_the_smallest_grid() {
    let ch = StraightParams::default().build(Spanwise::Periodic).unwrap();
    assert_eq!(resolving_nx(&ch, 1e-12, 256), 16);
}

#[test]
fn wall_interpolation_error_of_the_presets_converges_at_the_curvature_jump_rate() {
    // The presets' curvature jumps at |x| = l/2: the interpolant's error decays like nx^-2
    // (a jump in y'' gives coefficients ~ m^-3, summed tail ~ nx^-2), not monotonically (where
    // the jump falls between nodes matters). Four times the points must gain at least a factor
    // 8 (nx^-1.5; nx^-2 would give 16).
    for (name, _, ch) in all_presets() {
        let e: Vec<f64> = [128, 256, 512]
            .iter()
            .map(|&n| wall_interpolation_error(&ch, n))
            .collect();
        eprintln!(
            "{name}: {:?}, resolving nx at 1e-2 / 1e-3 of the gap: {} / {}",
            e,
            resolving_nx(&ch, 1e-2, 2048),
            resolving_nx(&ch, 1e-3, 2048)
        );
        assert!(e[2] < e[0] / 8.0, "{name}: {e:?}");
        let coarse: Vec<String> = [48, 64, 96, 144]
            .iter()
            .map(|&n| format!("{n}: {:.3}", wall_interpolation_error(&ch, n)))
            .collect();
        eprintln!("{name}: {coarse:?}");
    }
}
