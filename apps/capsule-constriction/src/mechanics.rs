//! The capsule's membrane mechanics: the degree-`p` SH plan, the membrane load of `membrane-sh`
//! (dealiased, with the bending law of the scene), the coefficient <-> grid maps of the state,
//! and the membrane diagnostics of the output rows.
//!
//! State layout: `[cx | cy | cz]`, each `(p+1)^2` orthonormal SH coefficients in `membrane-sh`
//! order; grid values flattened as `[x0, y0, z0, x1, ...]`.

use capsule_diagnostics::{CurveSummary, InertiaEllipsoid, SurfaceView};
use ggem_stokes::SplitSurface;
use membrane_sh::bending::BendingLaw;
use membrane_sh::law::{MembraneLaw, NeoHookean, ReferenceSphere, Skalak};
use membrane_sh::load::{LoadOutput, LoadParams, MembraneLoad};
use membrane_sh::{ShtPlan, ShtScratch};

use crate::error::DriverError;
use crate::model::{MembraneData, SpectralDiag};
use crate::scene::{LawKind, Scene};

/// The capsule's mechanics: SH plan, membrane load, and the coefficient <-> grid maps.
pub struct CapsuleMechanics {
    plan: ShtPlan,
    scratch: ShtScratch,
    load: MembraneLoad,
    out: LoadOutput,
    coef: [Vec<f64>; 3],
    comp: Vec<f64>,
    comp2: Vec<f64>,
    /// Grid positions as `[f64; 3]`.
    pub positions: Vec<[f64; 3]>,
    /// Surface shear modulus `Gs`.
    pub gs: f64,
    bending: bool,
}

impl CapsuleMechanics {
    /// Plans the mechanics of `scene` with shear modulus `gs` (`mu U / Ca` or `mu gdot a / Ca`).
    pub fn new(scene: &Scene, gs: f64) -> Result<Self, DriverError> {
        let p = scene.resolution.sh_degree as usize;
        let plan = ShtPlan::for_degree(p).map_err(DriverError::from)?;
        let scratch = plan.make_scratch();
        let m = &scene.membrane;
        let reference = ReferenceSphere::new(m.reference_radius).map_err(DriverError::from)?;
        let law: MembraneLaw = match m.law {
            LawKind::NeoHookean => NeoHookean::new(gs).map_err(DriverError::from)?.into(),
            LawKind::Skalak => Skalak::new(gs, m.skalak_c)
                .map_err(DriverError::from)?
                .into(),
        };
        // Cb = 0 gives None: no bending work at all.
        let kind = m.bending.to_membrane();
        let bending = BendingLaw::from_cb(kind, m.cb, scene.capsule.radius, gs, &reference)
            .map_err(DriverError::from)?;
        let has_bending = bending.is_some();
        let params = LoadParams {
            dealias: scene.resolution.dealias as usize,
            parallel: true,
            ..LoadParams::default()
        };
        let load =
            MembraneLoad::new(p, law, reference, bending, params).map_err(DriverError::from)?;
        let out = load.make_output();
        let nc = plan.n_coeffs();
        let np = plan.n_points();
        Ok(CapsuleMechanics {
            plan,
            scratch,
            load,
            out,
            coef: [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]],
            comp: vec![0.0; np],
            comp2: vec![0.0; np],
            positions: vec![[0.0; 3]; np],
            gs,
            bending: has_bending,
        })
    }

    /// Coefficients per component.
    pub fn n_coeffs(&self) -> usize {
        self.plan.n_coeffs()
    }

    /// Spherical-harmonic degree `p`.
    pub fn degree(&self) -> usize {
        self.plan.degree()
    }

    /// The load at the grid positions `x` as the surface the single layer takes: positions,
    /// force density and area weights at the grid points (one crossing per evaluation).
    pub fn surface(&mut self, x: &[f64]) -> Result<SplitSurface<'_>, DriverError> {
        self.compute(x)?;
        Ok(SplitSurface {
            positions: &self.positions,
            forces: &self.out.force,
            weights: &self.out.area_weights,
        })
    }

    /// Synthesis: state `[cx | cy | cz]` to flattened grid positions.
    pub fn to_grid(&mut self, state: &[f64], grid: &mut [f64]) -> Result<(), DriverError> {
        let nc = self.plan.n_coeffs();
        for k in 0..3 {
            self.plan
                .synthesize_into(
                    &state[k * nc..(k + 1) * nc],
                    &mut self.comp,
                    &mut self.scratch,
                )
                .map_err(DriverError::from)?;
            for (j, v) in self.comp.iter().enumerate() {
                grid[3 * j + k] = *v;
            }
        }
        Ok(())
    }

    /// Analysis: flattened grid values to `[cx | cy | cz]`.
    pub fn to_state(&mut self, grid: &[f64], state: &mut [f64]) -> Result<(), DriverError> {
        let nc = self.plan.n_coeffs();
        for k in 0..3 {
            for (j, v) in self.comp.iter_mut().enumerate() {
                *v = grid[3 * j + k];
            }
            self.plan
                .analyze_into(
                    &self.comp,
                    &mut state[k * nc..(k + 1) * nc],
                    &mut self.scratch,
                )
                .map_err(DriverError::from)?;
        }
        Ok(())
    }

    /// Analyzes the grid positions `x` into the shape coefficients and fills
    /// [`CapsuleMechanics::positions`].
    fn set_shape(&mut self, x: &[f64]) -> Result<(), DriverError> {
        let nc = self.plan.n_coeffs();
        for k in 0..3 {
            for (j, v) in self.comp2.iter_mut().enumerate() {
                *v = x[3 * j + k];
            }
            self.plan
                .analyze_into(&self.comp2, &mut self.coef[k][..nc], &mut self.scratch)
                .map_err(DriverError::from)?;
        }
        for (j, p) in self.positions.iter_mut().enumerate() {
            *p = [x[3 * j], x[3 * j + 1], x[3 * j + 2]];
        }
        Ok(())
    }

    /// Membrane load at the grid positions `x` (also fills [`CapsuleMechanics::positions`]).
    pub fn compute(&mut self, x: &[f64]) -> Result<&LoadOutput, DriverError> {
        self.set_shape(x)?;
        let [cx, cy, cz] = &self.coef;
        self.load
            .compute_into(cx, cy, cz, &mut self.out)
            .map_err(DriverError::from)?;
        Ok(&self.out)
    }

    /// Tensions (units of `Gs`), energies (units of `Gs a^2`), spectral area at `x`.
    pub fn membrane_data(&mut self, x: &[f64]) -> Result<MembraneData, DriverError> {
        let gs = self.gs;
        let mut surf = crate::extrema::ContinuousSurface::from_grid(
            self.plan.degree(),
            x,
            crate::extrema::UPSAMPLE,
        )?;
        let a_ref = self.load.reference().radius();
        let (t_maj, t_iso) = crate::extrema::tension_maxima(&mut surf, self.load.law(), a_ref)?;
        let o = self.compute(x)?;
        Ok(MembraneData {
            surface_tension_max: Some([t_maj.value / gs, t_iso.value / gs]),
            tau1: o.tau_major.iter().map(|t| t / gs).collect(),
            tau2: o.tau_minor.iter().map(|t| t / gs).collect(),
            energy_shear: o.shear_energy / gs,
            energy_bending: o.bending_energy / gs,
            area: Some(o.area_weights.iter().sum()),
            volume: None,
        })
    }

    /// Spectral geometry at `x` with membrane velocity `u` (membrane-sh surface, diagnostics of
    /// capsule-diagnostics; the section uses `4p` samples along each meridian and `8p` points).
    pub fn spectral_diag(&mut self, x: &[f64], u: &[f64]) -> Result<SpectralDiag, DriverError> {
        self.set_shape(x)?;
        let [cx, cy, cz] = &self.coef;
        let surf = membrane_sh::Surface::new(&self.plan, cx, cy, cz).map_err(DriverError::from)?;
        let view = SurfaceView::new(&self.positions, surf.normal(), surf.area_weights())
            .map_err(DriverError::from)?;
        let vel: Vec<[f64; 3]> = u.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let centroid = view.centroid().map_err(DriverError::from)?;
        let cv = view.centroid_velocity(&vel).map_err(DriverError::from)?;
        let shear = InertiaEllipsoid::of_surface(&view)
            .map_err(DriverError::from)?
            .shear_plane_deformation();
        let p = self.plan.degree();
        let scratch = std::cell::RefCell::new(self.plan.make_scratch());
        let plan = &self.plan;
        let eval = |t: f64, ph: f64| -> [f64; 3] {
            let mut s = scratch.borrow_mut();
            let mut r = [f64::NAN; 3];
            for (k, c) in [cx, cy, cz].iter().enumerate() {
                r[k] = plan.evaluate(c, t, ph, &mut s).unwrap_or(f64::NAN);
            }
            r
        };
        let pts =
            capsule_diagnostics::z_section(eval, centroid[2], (6 * p).max(32), (3 * p).max(16))
                .ok();
        let section = pts
            .as_ref()
            .and_then(|pts| CurveSummary::from_periodic_samples(pts).ok())
            .map(|c| (c.perimeter, c.area, c.taylor));
        let taylor_d_radius = pts
            .as_ref()
            .and_then(|pts| {
                capsule_diagnostics::radius_deformation(pts, [centroid[0], centroid[1]]).ok()
            })
            .map_or(f64::NAN, |r| r.taylor_d);
        Ok(SpectralDiag {
            area: view.area(),
            volume: view.volume(),
            centroid,
            centroid_velocity: cv,
            taylor_d: shear.taylor_d,
            incl_deg: shear.inclination_deg,
            section,
            taylor_d_radius,
        })
    }

    /// Volume centroid of the spectral surface at grid positions `x`.
    pub fn centroid(&mut self, x: &[f64]) -> Result<[f64; 3], DriverError> {
        self.set_shape(x)?;
        let [cx, cy, cz] = &self.coef;
        let surf = membrane_sh::Surface::new(&self.plan, cx, cy, cz).map_err(DriverError::from)?;
        let view = SurfaceView::new(&self.positions, surf.normal(), surf.area_weights())
            .map_err(DriverError::from)?;
        view.centroid().map_err(DriverError::from)
    }

    /// Sections of the spectral surface at `x` with the planes `z = 0` (points `(x, y)`),
    /// `y = 0` (points `(x, z)`) and `x = x0` (points `(y, z)`): the `z = z0` section of
    /// capsule-diagnostics applied to the surface with its coordinates permuted, `6p` points
    /// (at least 32) as for the row's section. A plane that misses the surface gives no points.
    pub fn plane_sections(
        &mut self,
        x: &[f64],
        x0: f64,
    ) -> Result<[Vec<[f64; 2]>; 3], DriverError> {
        self.set_shape(x)?;
        let [cx, cy, cz] = &self.coef;
        let p = self.plan.degree();
        let scratch = std::cell::RefCell::new(self.plan.make_scratch());
        let plan = &self.plan;
        let eval = |t: f64, ph: f64| -> [f64; 3] {
            let mut s = scratch.borrow_mut();
            let mut r = [f64::NAN; 3];
            for (k, c) in [cx, cy, cz].iter().enumerate() {
                r[k] = plan.evaluate(c, t, ph, &mut s).unwrap_or(f64::NAN);
            }
            r
        };
        let (n, m) = ((6 * p).max(32), (3 * p).max(16));
        let cut = |perm: [usize; 3], level: f64| {
            capsule_diagnostics::z_section(
                |t, ph| {
                    let r = eval(t, ph);
                    [r[perm[0]], r[perm[1]], r[perm[2]]]
                },
                level,
                n,
                m,
            )
            .unwrap_or_default()
        };
        Ok([cut([0, 1, 2], 0.0), cut([0, 2, 1], 0.0), cut([1, 2, 0], x0)])
    }

    /// Log lines on the switches made.
    pub fn describe(&self) -> Vec<String> {
        vec![
            format!(
                "membrane-sh: degree p = {}, grid {} points, dealias x{}, Gs = {:.4}",
                self.plan.degree(),
                self.plan.n_points(),
                self.load.params().dealias,
                self.gs
            ),
            if let Some(b) = self.load.bending().filter(|_| self.bending) {
                format!(
                    "bending: on ({}, Gb = {:.4e}, reference curvature of the stress-free sphere)",
                    b.kind().name(),
                    b.modulus()
                )
            } else {
                "bending: off (Cb = 0: no bending work)".into()
            },
        ]
    }
}

/// The state-related [`VelocityModel`](crate::model::VelocityModel) methods of a model whose
/// state is the SH coefficients of its `mech: CapsuleMechanics` field (both SH models share
/// them verbatim).
macro_rules! spectral_state_methods {
    () => {
        fn state_len(&self, _n: usize) -> usize {
            3 * self.mech.n_coeffs()
        }
        fn to_grid(&mut self, state: &[f64], grid: &mut [f64]) -> Result<(), DriverError> {
            self.mech.to_grid(state, grid)
        }
        fn to_state(&mut self, grid: &[f64], state: &mut [f64]) -> Result<(), DriverError> {
            self.mech.to_state(grid, state)
        }
        fn error_scale(&self) -> f64 {
            (self.mech.n_coeffs() as f64 / (4.0 * std::f64::consts::PI)).sqrt()
        }
        fn membrane(&mut self, x: &[f64]) -> Result<MembraneData, DriverError> {
            self.mech.membrane_data(x)
        }
        fn spectral_diagnostics(
            &mut self,
            x: &[f64],
            u: &[f64],
        ) -> Result<Option<SpectralDiag>, DriverError> {
            self.mech.spectral_diag(x, u).map(Some)
        }
        fn centroid(&mut self, x: &[f64]) -> Result<Option<[f64; 3]>, DriverError> {
            self.mech.centroid(x).map(Some)
        }
        fn plane_sections(
            &mut self,
            x: &[f64],
            x0: f64,
        ) -> Result<Option<[Vec<[f64; 2]>; 3]>, DriverError> {
            self.mech.plane_sections(x, x0).map(Some)
        }
    };
}
pub(crate) use spectral_state_methods;
