//! The split velocity off the surface (`SplitPlan::field_into`) against the closed-form flow of
//! a sphere carrying a uniform force density in unbounded Stokes flow.
//!
//! A uniform density `f` on the sphere `|y| = a` (total force `F = 4 pi a^2 f`) drives the
//! flow of a rigid sphere translating with `U = F / (6 pi mu a)` (Happel & Brenner 1965, §4.17;
//! the single layer of a uniform density is continuous across `S`):
//!
//! ```text
//! inside  (r <= a): u = U = F / (6 pi mu a)
//! outside (r >= a): u = (1/(8 pi mu)) [ (I + x x^T / r^2) / r + (a^2/3) (I - 3 x x^T / r^2) / r^3 ] F
//! ```
//!
//! The plan splits it into the local part (off-surface rule) and the smooth part (`FreeSpace`,
//! closed form); their sum must not depend on `alpha`.

use ggem_stokes::single_layer::{Parallelism, SingleLayerParams, SingleLayerPlan};
use ggem_stokes::{FreeSpace, SplitParams, SplitPlan, SplitSurface};
use membrane_sh::{ShtPlan, Surface, shapes};

fn exact(x: [f64; 3], f_total: [f64; 3], a: f64, mu: f64) -> [f64; 3] {
    let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let pi = std::f64::consts::PI;
    if r <= a {
        return f_total.map(|c| c / (6.0 * pi * mu * a));
    }
    let xf = x[0] * f_total[0] + x[1] * f_total[1] + x[2] * f_total[2];
    std::array::from_fn(|i| {
        let stokeslet = (f_total[i] + x[i] * xf / (r * r)) / r;
        let dipole = (a * a / 3.0) * (f_total[i] - 3.0 * x[i] * xf / (r * r)) / (r * r * r);
        (stokeslet + dipole) / (8.0 * pi * mu)
    })
}

#[test]
fn field_of_a_uniformly_loaded_sphere_matches_the_translating_sphere() {
    let (p, a, mu) = (16, 1.0, 1.0);
    let sht = ShtPlan::for_degree(p).unwrap();
    let sphere = Surface::from_coeffs(&sht, &shapes::sphere(p, a, [0.0; 3]).unwrap()).unwrap();
    let positions = sphere.position().to_vec();
    let weights = sphere.area_weights().to_vec();
    let density = [0.3, -0.2, 1.0];
    let forces = vec![density; positions.len()];
    let area: f64 = weights.iter().sum();
    let f_total = density.map(|c| c * area);
    // Targets inside, near (both sides, 0.05 off the surface) and far, in several directions.
    let mut targets = Vec::new();
    for (k, r) in [0.0, 0.4, 0.8, 0.95, 1.05, 1.3, 2.0, 4.0]
        .iter()
        .enumerate()
    {
        let t = 0.7 + 0.9 * k as f64;
        let ph = 0.3 + 2.1 * k as f64;
        targets.push([r * t.sin() * ph.cos(), r * t.sin() * ph.sin(), r * t.cos()]);
    }
    let u_ref = exact(targets[0], f_total, a, mu)[2];
    for alpha in [1.0, 2.0] {
        let split = SplitParams {
            alpha,
            r_cut: 4.0 / alpha,
            mu,
        };
        let mut prm = SingleLayerParams::new(p);
        prm.near = SplitPlan::<FreeSpace>::near_params(p);
        let single = SingleLayerPlan::new(prm).unwrap();
        let global = FreeSpace::new(mu, Parallelism::Sequential).unwrap();
        let mut plan = SplitPlan::new(split, single, global, Parallelism::Rayon).unwrap();
        let surface = SplitSurface {
            positions: &positions,
            forces: &forces,
            weights: &weights,
        };
        let mut out = vec![[0.0; 3]; targets.len()];
        plan.field_into(surface, &targets, &mut out, true).unwrap();
        for (t, u) in targets.iter().zip(&out) {
            let e = exact(*t, f_total, a, mu);
            let err = (0..3).map(|k| (u[k] - e[k]).abs()).fold(0.0, f64::max);
            // Measured (p = 16, both alpha): round-off (3e-15 of U) away from the surface,
            // 5e-9 at 0.05 inside and 5e-8 at 0.05 outside (the near rule); 1e-6 of the
            // sphere's velocity leaves a 20x margin, and a missing or doubled part is O(1).
            assert!(
                err < 1e-6 * u_ref,
                "alpha {alpha}, target {t:?}: {u:?} vs {e:?} (err {err:.2e})"
            );
        }
        // Without a new solve the last global part is evaluated: the same numbers.
        let mut again = vec![[0.0; 3]; targets.len()];
        plan.field_into(surface, &targets, &mut again, false)
            .unwrap();
        assert_eq!(again, out);
    }
}
