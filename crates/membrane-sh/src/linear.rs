//! The linearized response of a membrane sphere in Stokes flow: the stiff part of `dX/dt = u(X)`
//! as a block-diagonal operator in vector spherical harmonics.
//!
//! # What is linearized
//!
//! A capsule whose stress-free shape is the sphere of radius `a` (material point `(theta, phi)` at
//! `a r(theta, phi)`, `r` the unit radial vector), in a fluid of viscosity `mu` on both sides
//! (viscosity ratio 1), with a small displacement `w(theta, phi)` of its material points. Expand
//! `w` in vector spherical harmonics of the unit sphere (`grad_1` the gradient on the unit
//! sphere, `L = n(n+1)`):
//!
//! ```text
//! w = sum_{n,m}  zeta_nm Y_n^m r  +  eta_nm grad_1 Y_n^m  +  chi_nm r x grad_1 Y_n^m
//! ```
//!
//! (radial, poloidal and toroidal families; the harmonics of the crate docs). To first order in
//! `w` the membrane load `f` (force per area on the fluid, `crate::load`) and the single-layer
//! velocity of the sphere are both diagonal in `(n, m)` and mix only `zeta` with `eta`.
//!
//! **Load** (2D linear elasticity with shear modulus `mu_s` and area-dilation modulus `K`,
//! strain `eps = sym(grad_s w_t) + (w_r / a) P`, tension `T = (K - mu_s) tr(eps) P + 2 mu_s eps`,
//! `f = div_s T`; plus bending with modulus `Gb`, about the stress-free sphere):
//!
//! ```text
//! f_r   = -(2K/a^2) (2 zeta - L eta)              - (Gb/a^4) beta_n zeta
//! f_eta =  (1/a^2) (2K zeta - ((K + mu_s) L - 2 mu_s) eta) + (Gb/a^4) tau_n zeta
//! f_chi = -(mu_s/a^2) (L - 2) chi
//! ```
//!
//! with `beta_n = (L-2)^2`, `tau_n = 0` for Helfrich and `beta_n = L (L-2)`, `tau_n = L - 2` for
//! the linear isotropic moment law (its tangential load `B . q`; its normal stiffness is larger
//! by `L / (L-2)`). Neo-Hookean: `K = 3 mu_s`; Skalak: `K = mu_s (1 + 2C)`. The tangential part
//! uses `div_s sym(grad_s v) = (1 - L)/a^2 v` on a gradient field and `(2 - L)/(2a^2) v` on a
//! toroidal one (Bochner identity on the sphere, Gaussian curvature `1/a^2`); the bending part
//! uses `delta(2H) = (L - 2) zeta / a^2` and `q = Gb grad_s delta(2H)`.
//!
//! **Single layer** (the membrane velocity for a load `f`, viscosity ratio 1): interior and
//! exterior Lamb solutions with continuous velocity and traction jump `f` give, per `(n, m)`,
//!
//! ```text
//! (u_r, u_eta) = a / (mu (2n+1) (4L-3)) [[2L, 3L], [3, 2L+3]] (f_r, f_eta),
//! u_chi        = a / (mu (2n+1)) f_chi,
//! ```
//!
//! (so `grad_1 Y - (n+1) Y r` and `grad_1 Y + n Y r` are eigenfunctions with eigenvalues
//! `a n/(mu (2n+1)(2n+3))` and `a (n+1)/(mu (2n-1)(2n+1))`; `n = 1` gives the Stokes drag of a
//! translating sphere, `a (2/3)/mu`, and the torque of a rotating one, `a/(3 mu)`). The rate of the
//! linearized motion `dw/dt = A w` is the product: a 2x2 block `A_n` on `(zeta, eta)` and the
//! toroidal rate `-mu_s (L-2) / (mu a (2n+1))`. Translations (`zeta = eta`, `n = 1`) and rotations
//! (`chi`, `n = 1`) have rate 0; the uniform radial mode (`n = 0`) moves no fluid. For large `n`
//! the rates grow like `mu_s n / mu` (elastic) and `Gb n^3 / (mu a^2)` (bending).
//!
//! # The operator on Cartesian SH coefficients
//!
//! The state is the three Cartesian components of `X`, each a degree-`p` series
//! (`[cx | cy | cz]`). The toroidal field of degree `n` has Cartesian degree `n`, the combinations
//! `V_n = grad_1 Y - (n+1) Y r` and `W_n = grad_1 Y + n Y r` have Cartesian degrees `n+1` and
//! `n-1`. The degree-`p` Cartesian space is therefore spanned by `V_n` (`n <= p-1`), `W_n`
//! (`n <= p+1`) and the toroidal fields (`n <= p`); the operator is the exact projection of the
//! linearized rate onto it: the full block for `n <= p-1`, the `W`-component (`<W, A W> / |W|^2`
//! in the `L^2` product of vector fields, `|zeta Y r + eta grad_1 Y|^2 = zeta^2 + L eta^2`) for
//! `n = p, p+1`. [`SphereResponse::apply`] and [`SphereResponse::solve`] go through the grid of a
//! degree-`p+1` plan (exact for every product involved).
//!
//! The operator is linear in `X` and annihilates the reference sphere itself (its position field
//! `a r` is the `n = 0` radial mode, which moves no fluid) and every translation, so it may act on
//! `X` directly instead of on `X - (centroid + a r)`. A rigid rotation of the material is not in
//! its kernel at finite angle; [`SphereResponse::set_frame`] conjugates the operator by a
//! rotation (`R A R^T` on the Cartesian components): the linearization about the rotated sphere.

use crate::MembraneError;
use crate::bending::BendingKind;
use crate::index::check_len;
use crate::sht::{ShtPlan, ShtScratch, coeff_index, n_coeffs};

/// Material and fluid parameters of the linearization.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearParams {
    /// Radius `a` of the stress-free sphere.
    pub radius: f64,
    /// Fluid viscosity `mu` (both sides).
    pub viscosity: f64,
    /// In-plane shear modulus `mu_s` (`Gs`).
    pub shear_modulus: f64,
    /// Area-dilation modulus `K` (`3 Gs` neo-Hookean, `Gs (1 + 2C)` Skalak).
    pub area_modulus: f64,
    /// Bending law and modulus `Gb` (`None`: no bending).
    pub bending: Option<(BendingKind, f64)>,
}

/// The linearized rate of one degree: `d/dt (zeta, eta) = block (zeta, eta)`, `d chi/dt =
/// toroidal chi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DegreeRates {
    /// The 2x2 block on `(zeta, eta)`, row-major.
    pub block: [[f64; 2]; 2],
    /// The toroidal rate.
    pub toroidal: f64,
}

impl LinearParams {
    /// Closed-form linearized load of degree `n` per unit displacement (module docs): the
    /// block maps `(zeta, eta)` to `(f_r, f_eta)`, the scalar `chi` to `f_chi`.
    pub fn load(&self, n: usize) -> DegreeRates {
        let a = self.radius;
        let l = (n * (n + 1)) as f64;
        let (k, ms) = (self.area_modulus, self.shear_modulus);
        let (beta, tau, gb) = match self.bending {
            None => (0.0, 0.0, 0.0),
            Some((BendingKind::Helfrich, gb)) => ((l - 2.0) * (l - 2.0), 0.0, gb),
            Some((BendingKind::LinearIsotropic, gb)) => (l * (l - 2.0), l - 2.0, gb),
        };
        let a2 = a * a;
        let a4 = a2 * a2;
        DegreeRates {
            block: [
                [-4.0 * k / a2 - gb * beta / a4, 2.0 * k * l / a2],
                [
                    2.0 * k / a2 + gb * tau / a4,
                    -((k + ms) * l - 2.0 * ms) / a2,
                ],
            ],
            toroidal: -ms * (l - 2.0) / a2,
        }
    }

    /// Closed-form single-layer mobility of degree `n >= 1` (module docs): the block maps
    /// `(f_r, f_eta)` to `(u_r, u_eta)`, the scalar `f_chi` to `u_chi`.
    pub fn mobility(&self, n: usize) -> DegreeRates {
        let l = (n * (n + 1)) as f64;
        let s = self.radius / (self.viscosity * (2 * n + 1) as f64);
        let d = 4.0 * l - 3.0;
        DegreeRates {
            block: [
                [s * 2.0 * l / d, s * 3.0 * l / d],
                [s * 3.0 / d, s * (2.0 * l + 3.0) / d],
            ],
            toroidal: s,
        }
    }

    /// Closed-form rates of degree `n`: mobility times load (module docs); all zero at `n = 0`.
    pub fn rates(&self, n: usize) -> DegreeRates {
        if n == 0 {
            return DegreeRates {
                block: [[0.0; 2]; 2],
                toroidal: 0.0,
            };
        }
        let (f, m) = (self.load(n), self.mobility(n));
        let mut block = [[0.0; 2]; 2];
        for (i, row) in block.iter_mut().enumerate() {
            for (j, b) in row.iter_mut().enumerate() {
                *b = m.block[i][0] * f.block[0][j] + m.block[i][1] * f.block[1][j];
            }
        }
        DegreeRates {
            block,
            toroidal: m.toroidal * f.toroidal,
        }
    }
}

/// Eigenvalues (real parts) of a 2x2 block: `(tr -+ sqrt(disc)) / 2`; complex pairs give their
/// common real part twice.
fn block_eigen_real(b: &[[f64; 2]; 2]) -> [f64; 2] {
    let tr = b[0][0] + b[1][1];
    let det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        let r = disc.sqrt();
        [0.5 * tr - r, 0.5 * tr + r]
    } else {
        [0.5 * tr, 0.5 * tr]
    }
}

/// The linearized membrane-sphere rate as an operator on degree-`p` Cartesian SH coefficients
/// `[cx | cy | cz]` (module docs).
pub struct SphereResponse {
    p: usize,
    params: LinearParams,
    rates: Vec<DegreeRates>,
    plan: ShtPlan,
    scratch: ShtScratch,
    frame: [[f64; 3]; 3],
    // Work buffers (degree p+1 coefficients, grid values).
    pad: Vec<f64>,
    vsh: [Vec<f64>; 3],
    g: [Vec<f64>; 9],
    fld: [Vec<f64>; 3],
    rot: Vec<f64>,
}

impl std::fmt::Debug for SphereResponse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SphereResponse")
            .field("degree", &self.p)
            .field("params", &self.params)
            .finish()
    }
}

impl SphereResponse {
    /// The operator of degree `p` for `params`.
    ///
    /// # Errors
    /// [`MembraneError::OutOfRange`] for a non-positive or non-finite radius, viscosity or modulus;
    /// [`MembraneError::InvalidDegree`] for an unsupported `p`.
    pub fn new(p: usize, params: LinearParams) -> Result<Self, MembraneError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(MembraneError::OutOfRange {
                    name,
                    value: format!("{v}"),
                    allowed: "finite and > 0",
                })
            }
        };
        positive("radius", params.radius)?;
        positive("viscosity", params.viscosity)?;
        positive("shear_modulus", params.shear_modulus)?;
        positive("area_modulus", params.area_modulus)?;
        if let Some((_, gb)) = params.bending {
            positive("bending modulus", gb)?;
        }
        let plan = ShtPlan::for_degree(p + 1)?;
        let scratch = plan.make_scratch();
        let np = plan.n_points();
        let nc = plan.n_coeffs();
        let z = || vec![0.0; np];
        Ok(SphereResponse {
            p,
            params,
            rates: (0..=p + 1).map(|n| params.rates(n)).collect(),
            scratch,
            frame: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            pad: vec![0.0; nc],
            vsh: [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]],
            g: [z(), z(), z(), z(), z(), z(), z(), z(), z()],
            fld: [z(), z(), z()],
            rot: vec![0.0; 3 * n_coeffs(p)],
            plan,
        })
    }

    /// Degree `p` of the state.
    pub fn degree(&self) -> usize {
        self.p
    }

    /// The parameters.
    pub fn params(&self) -> &LinearParams {
        &self.params
    }

    /// Closed-form rates of degree `n <= p+1`.
    pub fn rates(&self, n: usize) -> DegreeRates {
        self.rates[n.min(self.p + 1)]
    }

    /// The rates the operator actually applies at degree `n`: the eigenvalues (real parts) of
    /// the block (`n <= p-1`) or the `W`-projected rate twice (`n = p, p+1`), and the toroidal
    /// rate (0 at `n = p+1`, absent from the degree-`p` space).
    pub fn effective_rates(&self, n: usize) -> [f64; 3] {
        let r = self.rates(n);
        if n < self.p {
            let [e0, e1] = block_eigen_real(&r.block);
            [e0, e1, r.toroidal]
        } else {
            let w = w_rate(&r.block, n);
            [w, w, if n <= self.p { r.toroidal } else { 0.0 }]
        }
    }

    /// The most negative rate over all degrees (the stiffness an explicit scheme must resolve).
    pub fn stiffest_rate(&self) -> f64 {
        (0..=self.p + 1)
            .flat_map(|n| self.effective_rates(n))
            .fold(0.0, f64::min)
    }

    /// Sets the frame rotation `R` (rows: the rotated axes' components): the operator becomes
    /// `R A R^T` acting on the Cartesian components.
    pub fn set_frame(&mut self, r: [[f64; 3]; 3]) {
        self.frame = r;
    }

    /// The current frame rotation.
    pub fn frame(&self) -> [[f64; 3]; 3] {
        self.frame
    }

    fn check(&self, a: usize, b: usize) -> Result<(), MembraneError> {
        let n = 3 * n_coeffs(self.p);
        check_len("input", a, n)?;
        check_len("output", b, n)
    }

    /// `out = A x` (with the frame: `R A R^T x`).
    ///
    /// # Errors
    /// [`MembraneError::BufferLength`] unless both have length `3 (p+1)^2`.
    pub fn apply(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), MembraneError> {
        self.check(x.len(), out.len())?;
        self.map(x, out, |b, _| {
            (
                b,
                [[b[0][0], b[0][1]], [b[1][0], b[1][1]]],
                |t: f64| t,
                |w: f64| w,
            )
        })
    }

    /// `out = (I - c A)^{-1} rhs` for `c >= 0` (the implicit stage solve; exact per block).
    ///
    /// # Errors
    /// [`MembraneError::BufferLength`] unless both have length `3 (p+1)^2`;
    /// [`MembraneError::OutOfRange`] for a negative or non-finite `c`.
    pub fn solve(&mut self, c: f64, rhs: &[f64], out: &mut [f64]) -> Result<(), MembraneError> {
        self.check(rhs.len(), out.len())?;
        if !(c.is_finite() && c >= 0.0) {
            return Err(MembraneError::OutOfRange {
                name: "c",
                value: format!("{c}"),
                allowed: "finite and >= 0",
            });
        }
        self.map(rhs, out, move |b, _| {
            // (I - cB)^{-1}; the rates are <= 0, so det >= 1.
            let m = [
                [1.0 - c * b[0][0], -c * b[0][1]],
                [-c * b[1][0], 1.0 - c * b[1][1]],
            ];
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            let inv = [
                [m[1][1] / det, -m[0][1] / det],
                [-m[1][0] / det, m[0][0] / det],
            ];
            (
                b,
                inv,
                move |t: f64| 1.0 / (1.0 - c * t),
                move |w: f64| 1.0 / (1.0 - c * w),
            )
        })
    }

    /// Applies a per-degree map: `op(block, n)` returns the block, the 2x2 matrix to apply, the
    /// scalar function of the toroidal rate and that of the `W`-projected rate.
    fn map<F, T, W>(&mut self, x: &[f64], out: &mut [f64], op: F) -> Result<(), MembraneError>
    where
        F: Fn([[f64; 2]; 2], usize) -> ([[f64; 2]; 2], [[f64; 2]; 2], T, W),
        T: Fn(f64) -> f64,
        W: Fn(f64) -> f64,
    {
        let ncp = n_coeffs(self.p);
        // R^T x.
        let r = self.frame;
        for i in 0..3 {
            for c in 0..ncp {
                self.rot[i * ncp + c] = (0..3).map(|k| r[k][i] * x[k * ncp + c]).sum();
            }
        }
        let xr = std::mem::take(&mut self.rot);
        self.analyze_vector(&xr)?;
        self.rot = xr;
        let p = self.p;
        for n in 1..=p + 1 {
            let rates = self.rates[n];
            let (b, m, tf, wf) = op(rates.block, n);
            let l = (n * (n + 1)) as f64;
            for mm in -(n as i64)..=(n as i64) {
                let i = coeff_index(n, mm);
                let (z, e) = (self.vsh[0][i], self.vsh[1][i]);
                if n < p {
                    self.vsh[0][i] = m[0][0] * z + m[0][1] * e;
                    self.vsh[1][i] = m[1][0] * z + m[1][1] * e;
                } else {
                    // W = (n, 1) in (zeta, eta); its L^2 weight n^2 + L.
                    let nn = n as f64;
                    let w = (nn * z + l * e) / (nn * nn + l);
                    let w2 = wf(w_rate(&b, n)) * w;
                    self.vsh[0][i] = nn * w2;
                    self.vsh[1][i] = w2;
                }
                self.vsh[2][i] = if n <= p {
                    tf(rates.toroidal) * self.vsh[2][i]
                } else {
                    0.0
                };
            }
        }
        // n = 0: only the radial mode; it moves no fluid (A = 0, (I - cA)^{-1} = I).
        let identity_at_zero = op([[0.0; 2]; 2], 0).1[0][0];
        self.vsh[0][0] *= identity_at_zero;
        self.vsh[1][0] = 0.0;
        self.vsh[2][0] = 0.0;
        let mut tmp = std::mem::take(&mut self.rot);
        self.synthesize_vector(&mut tmp)?;
        // R (...).
        for c in 0..ncp {
            let v = [tmp[c], tmp[ncp + c], tmp[2 * ncp + c]];
            for i in 0..3 {
                out[i * ncp + c] = r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2];
            }
        }
        self.rot = tmp;
        Ok(())
    }

    /// Vector-SH coefficients `(zeta, eta, chi)` (degree `p+1`, into `self.vsh`) of the
    /// degree-`p` Cartesian field `x = [cx | cy | cz]`.
    fn analyze_vector(&mut self, x: &[f64]) -> Result<(), MembraneError> {
        let ncp = n_coeffs(self.p);
        let grid = self.plan.grid().clone();
        for k in 0..3 {
            self.pad.fill(0.0);
            self.pad[..ncp].copy_from_slice(&x[k * ncp..(k + 1) * ncp]);
            let (a, rest) = self.g.split_at_mut(3 * k + 1);
            let (b, rest) = rest.split_at_mut(1);
            self.plan.synthesize_gradient_into(
                &self.pad,
                &mut a[3 * k],
                &mut b[0],
                &mut rest[0],
                &mut self.scratch,
            )?;
        }
        let (nt, nph) = (grid.n_theta(), grid.n_phi());
        for it in 0..nt {
            let (st, ct) = (grid.sin_theta()[it], grid.cos_theta()[it]);
            for kp in 0..nph {
                let ph = grid.phi()[kp];
                let (sp, cp) = ph.sin_cos();
                let j = grid.index(it, kp);
                let r = [st * cp, st * sp, ct];
                let et = [ct * cp, ct * sp, -st];
                let ep = [-sp, cp, 0.0];
                // Gradients g[i] = grad_1 x_i.
                let mut gr = [[0.0; 3]; 3];
                let mut v = [0.0; 3];
                for i in 0..3 {
                    v[i] = self.g[3 * i][j];
                    let (dt, dp) = (self.g[3 * i + 1][j], self.g[3 * i + 2][j] / st);
                    for c in 0..3 {
                        gr[i][c] = et[c] * dt + ep[c] * dp;
                    }
                }
                let vr = v[0] * r[0] + v[1] * r[1] + v[2] * r[2];
                let div = gr[0][0] + gr[1][1] + gr[2][2];
                let curl = [
                    gr[2][1] - gr[1][2],
                    gr[0][2] - gr[2][0],
                    gr[1][0] - gr[0][1],
                ];
                self.fld[0][j] = vr;
                self.fld[1][j] = div - 2.0 * vr;
                self.fld[2][j] = curl[0] * r[0] + curl[1] * r[1] + curl[2] * r[2];
            }
        }
        for k in 0..3 {
            self.plan
                .analyze_into(&self.fld[k], &mut self.vsh[k], &mut self.scratch)?;
        }
        // div_1 w_t = -L eta Y, r . curl_1 w = -L chi Y.
        for n in 1..=self.p + 1 {
            let l = (n * (n + 1)) as f64;
            for m in -(n as i64)..=(n as i64) {
                let i = coeff_index(n, m);
                self.vsh[1][i] /= -l;
                self.vsh[2][i] /= -l;
            }
        }
        self.vsh[1][0] = 0.0;
        self.vsh[2][0] = 0.0;
        Ok(())
    }

    /// The degree-`p` Cartesian coefficients `[cx | cy | cz]` of the field with vector-SH
    /// coefficients `self.vsh` (which must lie in the degree-`p` space, module docs).
    fn synthesize_vector(&mut self, out: &mut [f64]) -> Result<(), MembraneError> {
        let ncp = n_coeffs(self.p);
        let grid = self.plan.grid().clone();
        {
            let [g0, g1, g2, g3, g4, g5, g6, ..] = &mut self.g;
            self.plan
                .synthesize_into(&self.vsh[0], g0, &mut self.scratch)?;
            self.plan
                .synthesize_gradient_into(&self.vsh[1], g1, g2, g3, &mut self.scratch)?;
            self.plan
                .synthesize_gradient_into(&self.vsh[2], g4, g5, g6, &mut self.scratch)?;
        }
        let (nt, nph) = (grid.n_theta(), grid.n_phi());
        for it in 0..nt {
            let (st, ct) = (grid.sin_theta()[it], grid.cos_theta()[it]);
            for kp in 0..nph {
                let (sp, cp) = grid.phi()[kp].sin_cos();
                let j = grid.index(it, kp);
                let r = [st * cp, st * sp, ct];
                let et = [ct * cp, ct * sp, -st];
                let ep = [-sp, cp, 0.0];
                let z = self.g[0][j];
                let (et_, ep_) = (self.g[2][j], self.g[3][j] / st);
                let (ct_, cp_) = (self.g[5][j], self.g[6][j] / st);
                for c in 0..3 {
                    // zeta r + grad_1 eta + r x grad_1 chi (r x e_t = e_p, r x e_p = -e_t).
                    self.fld[c][j] =
                        z * r[c] + et_ * et[c] + ep_ * ep[c] + ct_ * ep[c] - cp_ * et[c];
                }
            }
        }
        for k in 0..3 {
            self.plan
                .analyze_into(&self.fld[k], &mut self.pad, &mut self.scratch)?;
            out[k * ncp..(k + 1) * ncp].copy_from_slice(&self.pad[..ncp]);
        }
        Ok(())
    }

    /// Vector-SH coefficients `(zeta, eta, chi)`, each of degree `p+1`, of a degree-`p`
    /// Cartesian field `[cx | cy | cz]` (the frame is not applied).
    ///
    /// # Errors
    /// [`MembraneError::BufferLength`] for a wrong input length.
    pub fn vector_coefficients(&mut self, x: &[f64]) -> Result<[Vec<f64>; 3], MembraneError> {
        check_len("x", x.len(), 3 * n_coeffs(self.p))?;
        self.analyze_vector(x)?;
        Ok(self.vsh.clone())
    }

    /// The degree-`p` Cartesian coefficients `[cx | cy | cz]` of the vector field with
    /// vector-SH coefficients `(zeta, eta, chi)` (each of degree `p+1`; components outside the
    /// degree-`p` space, module docs, are dropped by the projection).
    ///
    /// # Errors
    /// [`MembraneError::BufferLength`] for wrong input lengths.
    pub fn cartesian_coefficients(
        &mut self,
        vsh: &[Vec<f64>; 3],
    ) -> Result<Vec<f64>, MembraneError> {
        for v in vsh {
            check_len("vsh", v.len(), n_coeffs(self.p + 1))?;
        }
        self.vsh = vsh.clone();
        let mut out = vec![0.0; 3 * n_coeffs(self.p)];
        self.synthesize_vector(&mut out)?;
        Ok(out)
    }

    /// The rotation `R` of the best-fitting rotated sphere of a shape `[cx | cy | cz]`: the
    /// polar factor of the 3x3 matrix of its degree-1 coefficients (`x_i = sum_j G_ij u_j + ...`,
    /// `u = r`), by Newton's iteration `R <- (R + R^-T)/2`. The identity when `G` is singular.
    ///
    /// # Errors
    /// [`MembraneError::BufferLength`] for a wrong input length.
    pub fn rotation_of_shape(&self, x: &[f64]) -> Result<[[f64; 3]; 3], MembraneError> {
        let ncp = n_coeffs(self.p);
        check_len("x", x.len(), 3 * ncp)?;
        if self.p < 1 {
            return Ok(IDENTITY);
        }
        // u_x, u_y, u_z = sqrt(4 pi / 3) Y_1^{1, -1, 0}.
        let idx = [coeff_index(1, 1), coeff_index(1, -1), coeff_index(1, 0)];
        let mut g = [[0.0; 3]; 3];
        for (i, row) in g.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = x[i * ncp + idx[j]];
            }
        }
        Ok(polar_rotation(g))
    }
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The rate of the `W_n = (n, 1)` direction of a block, projected in the `L^2` product.
fn w_rate(b: &[[f64; 2]; 2], n: usize) -> f64 {
    let nn = n as f64;
    let l = nn * (nn + 1.0);
    let bw = [b[0][0] * nn + b[0][1], b[1][0] * nn + b[1][1]];
    (nn * bw[0] + l * bw[1]) / (nn * nn + l)
}

fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// Polar factor of a 3x3 matrix with positive determinant (identity otherwise).
pub fn polar_rotation(g: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let d = det3(&g);
    let scale = g.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
    if !(d.is_finite() && d > 1e-12 * scale * scale * scale) {
        return IDENTITY;
    }
    let mut r = g;
    for _ in 0..50 {
        let dt = det3(&r);
        // Inverse transpose = cofactor matrix / det.
        let mut cof = [[0.0; 3]; 3];
        for (i, row) in cof.iter_mut().enumerate() {
            for (j, c) in row.iter_mut().enumerate() {
                let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
                let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
                *c = r[i1][j1] * r[i2][j2] - r[i1][j2] * r[i2][j1];
            }
        }
        let mut change = 0.0f64;
        for i in 0..3 {
            for j in 0..3 {
                let nv = 0.5 * (r[i][j] + cof[i][j] / dt);
                change = change.max((nv - r[i][j]).abs());
                r[i][j] = nv;
            }
        }
        // Quadratic convergence: stop at round-off of an O(1) entry.
        if change < 1e-15 {
            break;
        }
    }
    r
}
