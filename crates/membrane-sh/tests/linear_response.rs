//! The linearized membrane-sphere operator of `membrane_sh::linear`: its vector-SH transforms,
//! its load half against the nonlinear `MembraneLoad` (central differences about the stress-free
//! sphere), its kernel (the sphere, translations, rotations, rotated spheres) and its implicit
//! solve. The mobility half is checked against the single layer in the app's tests
//! (`apps/capsule-constriction/tests/imex.rs`).

use membrane_sh::bending::{BendingKind, BendingLaw};
use membrane_sh::linear::{LinearParams, SphereResponse, polar_rotation};
use membrane_sh::{
    LoadParams, MembraneLoad, NeoHookean, ReferenceSphere, ShtPlan, coeff_index, n_coeffs,
};

const P: usize = 12;

fn params(bending: Option<(BendingKind, f64)>) -> LinearParams {
    LinearParams {
        radius: 1.0,
        viscosity: 1.0,
        shear_modulus: 1.0,
        area_modulus: 3.0,
        bending,
    }
}

/// Vector-SH coefficient sets with one mode `(n, m)`: `(zeta, eta, chi)` amplitudes.
fn mode(n: usize, m: i64, amp: [f64; 3]) -> [Vec<f64>; 3] {
    let nc = n_coeffs(P + 1);
    let mut v = [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]];
    for k in 0..3 {
        v[k][coeff_index(n, m)] = amp[k];
    }
    v
}

/// The sphere of radius 1: `x = u` (degree-1 coefficients sqrt(4 pi / 3)).
fn unit_sphere() -> Vec<f64> {
    let nc = n_coeffs(P);
    let s = (4.0 * std::f64::consts::PI / 3.0).sqrt();
    let mut x = vec![0.0; 3 * nc];
    x[coeff_index(1, 1)] = s;
    x[nc + coeff_index(1, -1)] = s;
    x[2 * nc + coeff_index(1, 0)] = s;
    x
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn vector_transforms_round_trip_inside_the_degree_p_space() {
    let mut op = SphereResponse::new(P, params(None)).unwrap();
    for (n, m) in [(1usize, 0i64), (2, -1), (5, 3), (P - 1, 2), (P, -4)] {
        // Radial + poloidal in the degree-p space: V_n (n <= p-1) and W_n; toroidal n <= p.
        let amp = if n < P {
            [0.7, -0.3, 0.4]
        } else {
            [n as f64 * 0.5, 0.5, 0.2]
        };
        let v = mode(n, m, amp);
        let x = op.cartesian_coefficients(&v).unwrap();
        let back = op.vector_coefficients(&x).unwrap();
        for k in 0..3 {
            for (i, (a, b)) in back[k].iter().zip(&v[k]).enumerate() {
                // Exact quadratures: round-off eps times the transform length ~ 1e-13.
                assert!(
                    (a - b).abs() < 1e-12,
                    "n {n} m {m} family {k} index {i}: {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn load_half_matches_the_nonlinear_membrane_load() {
    let plan = ShtPlan::for_degree(P).unwrap();
    let reference = ReferenceSphere::new(1.0).unwrap();
    for bending in [
        None,
        Some((BendingKind::Helfrich, 0.05)),
        Some((BendingKind::LinearIsotropic, 0.05)),
    ] {
        let lp = params(bending);
        let mut op = SphereResponse::new(P, lp).unwrap();
        let law = NeoHookean::new(1.0).unwrap();
        let bl = bending.map(|(k, gb)| BendingLaw::new(k, gb, 1.0).unwrap());
        let mut load = MembraneLoad::new(
            P,
            law,
            reference,
            bl,
            LoadParams {
                dealias: 2,
                ..LoadParams::default()
            },
        )
        .unwrap();
        let nc = n_coeffs(P);
        for (n, m) in [(2usize, 1i64), (3, -2), (6, 0), (9, 5)] {
            for fam in 0..3 {
                let mut amp = [0.0; 3];
                amp[fam] = 1.0;
                let w = op.cartesian_coefficients(&mode(n, m, amp)).unwrap();
                let eps = 1e-5;
                let mut f_pm = Vec::new();
                for s in [eps, -eps] {
                    let x: Vec<f64> = unit_sphere()
                        .iter()
                        .zip(&w)
                        .map(|(a, b)| a + s * b)
                        .collect();
                    let out = load
                        .compute(&x[..nc], &x[nc..2 * nc], &x[2 * nc..])
                        .unwrap();
                    let mut fc = vec![0.0; 3 * nc];
                    for k in 0..3 {
                        let g: Vec<f64> = out.force.iter().map(|f| f[k]).collect();
                        fc[k * nc..(k + 1) * nc].copy_from_slice(&plan.analyze(&g).unwrap());
                    }
                    f_pm.push(fc);
                }
                let df: Vec<f64> = f_pm[0]
                    .iter()
                    .zip(&f_pm[1])
                    .map(|(a, b)| (a - b) / (2.0 * eps))
                    .collect();
                let got = op.vector_coefficients(&df).unwrap();
                let lb = lp.load(n);
                let want = match fam {
                    0 => [lb.block[0][0], lb.block[1][0], 0.0],
                    1 => [lb.block[0][1], lb.block[1][1], 0.0],
                    _ => [0.0, 0.0, lb.toroidal],
                };
                let scale = want.iter().fold(1.0f64, |s, v| s.max(v.abs()));
                let i = coeff_index(n, m);
                for k in 0..3 {
                    // Central difference: O(eps^2 |f''|) ~ 1e-9 relative; round-off of the load
                    // (~1e-13 |f|) / eps ~ 1e-8: 1e-6 relative is a safe bound.
                    assert!(
                        (got[k][i] - want[k]).abs() < 1e-6 * scale,
                        "{bending:?} n {n} m {m} family {fam} -> {k}: {} vs {}",
                        got[k][i],
                        want[k]
                    );
                }
                // Nothing leaks into other modes (the linear load is diagonal in (n, m)).
                let mut leak = 0.0f64;
                for k in 0..3 {
                    for (j, v) in got[k].iter().enumerate() {
                        if j != i {
                            leak = leak.max(v.abs());
                        }
                    }
                }
                assert!(
                    leak < 1e-6 * scale,
                    "{bending:?} n {n} family {fam}: leak {leak}"
                );
            }
        }
    }
}

#[test]
fn rigid_motions_and_the_sphere_are_in_the_kernel() {
    let mut op =
        SphereResponse::new(P, params(Some((BendingKind::LinearIsotropic, 0.01)))).unwrap();
    let nc = n_coeffs(P);
    let mut out = vec![0.0; 3 * nc];
    let stiff = -op.stiffest_rate();
    // Round-off of the transforms times the largest rate.
    let tol = 1e-12 * stiff;
    // The sphere, shifted.
    let mut x = unit_sphere();
    x[0] = 0.3;
    x[nc] = -1.2;
    op.apply(&x, &mut out).unwrap();
    assert!(max_abs(&out) < tol, "sphere: {}", max_abs(&out));
    // An infinitesimal rotation: u -> w x u (toroidal n = 1).
    let v = mode(1, 1, [0.0, 0.0, 1.0]);
    let w = op.cartesian_coefficients(&v).unwrap();
    op.apply(&w, &mut out).unwrap();
    assert!(max_abs(&out) < tol, "rotation: {}", max_abs(&out));
    // A finite rotation of the sphere in the rotated frame.
    let (c, s) = (0.8f64.cos(), 0.8f64.sin());
    let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
    let base = unit_sphere();
    let mut xr = vec![0.0; 3 * nc];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..nc {
                xr[i * nc + k] += r[i][j] * base[j * nc + k];
            }
        }
    }
    let found = op.rotation_of_shape(&xr).unwrap();
    for i in 0..3 {
        for j in 0..3 {
            // Newton's polar iteration converges to round-off.
            assert!((found[i][j] - r[i][j]).abs() < 1e-13, "{found:?}");
        }
    }
    op.set_frame(found);
    op.apply(&xr, &mut out).unwrap();
    assert!(max_abs(&out) < tol, "rotated sphere: {}", max_abs(&out));
    // Without the frame the rotated sphere is seen as strained.
    op.set_frame([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    op.apply(&xr, &mut out).unwrap();
    assert!(max_abs(&out) > 1e-3, "{}", max_abs(&out));
}

#[test]
fn rates_are_dissipative_and_the_solve_inverts_i_minus_c_a() {
    for bending in [
        None,
        Some((BendingKind::Helfrich, 0.01)),
        Some((BendingKind::LinearIsotropic, 0.01)),
    ] {
        let mut op = SphereResponse::new(P, params(bending)).unwrap();
        for n in 0..=P + 1 {
            for r in op.effective_rates(n) {
                assert!(r <= 1e-12, "{bending:?} n {n}: rate {r}");
            }
        }
        let nc = n_coeffs(P);
        let x: Vec<f64> = (0..3 * nc)
            .map(|i| ((i * 7919) % 113) as f64 / 113.0 - 0.5)
            .collect();
        let mut y = vec![0.0; 3 * nc];
        let mut ay = vec![0.0; 3 * nc];
        op.set_frame(polar_rotation([
            [1.0, 0.2, 0.0],
            [-0.1, 1.0, 0.3],
            [0.0, -0.2, 0.9],
        ]));
        for c in [0.0, 0.01, 1.0, 100.0] {
            op.solve(c, &x, &mut y).unwrap();
            op.apply(&y, &mut ay).unwrap();
            let res: f64 = y
                .iter()
                .zip(&ay)
                .zip(&x)
                .map(|((y, a), x)| (y - c * a - x).abs())
                .fold(0.0, f64::max);
            // Round-off of the transforms times c |A| |y|.
            let tol = 1e-12 * (1.0 + c * -op.stiffest_rate()) * max_abs(&x);
            assert!(res < tol, "{bending:?} c {c}: residual {res} (tol {tol})");
        }
    }
}

#[test]
fn single_layer_eigenfunctions_and_stokes_drag() {
    let lp = params(None);
    for n in 1..20usize {
        let m = lp.mobility(n).block;
        let nn = n as f64;
        // V_n = (-(n+1), 1), W_n = (n, 1) in (zeta, eta).
        for (v, lam) in [
            (
                [-(nn + 1.0), 1.0],
                nn / ((2.0 * nn + 1.0) * (2.0 * nn + 3.0)),
            ),
            (
                [nn, 1.0],
                (nn + 1.0) / ((2.0 * nn - 1.0) * (2.0 * nn + 1.0)),
            ),
        ] {
            for i in 0..2 {
                let mv = m[i][0] * v[0] + m[i][1] * v[1];
                // Closed forms in rational arithmetic: round-off only.
                assert!((mv - lam * v[i]).abs() < 1e-14, "n {n}");
            }
        }
    }
    // Translation: uniform traction 3 mu U / (2a) moves the sphere with U.
    let m = lp.mobility(1).block;
    assert!((m[0][0] + m[0][1] - 2.0 / 3.0).abs() < 1e-15);
    assert!((lp.mobility(1).toroidal - 1.0 / 3.0).abs() < 1e-15);
}
