//! RBF neural-network adaptive sliding-mode control (docs/MODEL.md section 2a).
//!
//! One network per joint with `m` Gaussian nodes whose centres and widths all joints share:
//!
//! ```text
//! x_i    = [e_i, de_i, q_d,i, dq_d,i, ddq_d,i]
//! phi_ij = exp(-||x_i - c_j||^2 / b_j^2)
//! fhat_i = sum_j W_ij phi_ij
//! tau_i  = fhat_i + Kv_i r_i + (epsN + bd) s(r_i)        s = sgn, sat(. / phi) or 0
//! W_ij  <- W_ij + h Gamma phi_ij r_i                      after tau is formed
//! ```

// Index loops over joints, nodes and inputs read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::{
    ControlInputs, ControlOutput, Controller, InputError, JointSensitivity, ParamError, RefPoint,
    check, check_h, sens,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Node capacity: the largest number of hidden nodes a network can have.
pub const CAPACITY: usize = 16;
/// Inputs of each joint's network: `[e, de, q_d, dq_d, ddq_d]`.
pub const INPUTS: usize = 5;

/// The robust (switching) term of the control law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RobustTerm {
    /// `(epsN + bd) sgn(r)`, `sgn(0) = 0`: the paper's choice.
    #[default]
    Sign,
    /// `(epsN + bd) sat(r / phi)`: a boundary layer of half-width `phi`.
    Saturation,
    /// No robust term.
    None,
}

impl RobustTerm {
    /// The switching function `s(r)` and its derivative `ds/dr` (0 where not differentiable).
    #[inline]
    fn eval(self, r: f64, phi: f64) -> (f64, f64) {
        match self {
            Self::Sign => {
                let s = if r > 0.0 {
                    1.0
                } else if r < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                (s, 0.0)
            }
            Self::Saturation => {
                let z = r / phi;
                if z.abs() < 1.0 {
                    (z, 1.0 / phi)
                } else {
                    (z.signum(), 0.0)
                }
            }
            Self::None => (0.0, 0.0),
        }
    }
}

/// Centres and widths of a network: `centres[d][j]` is input `d` of node `j`, `widths[j]` = b_j
/// (a [`usable_width`] once in [`RbfParams`], which validates it). Slots past `nodes` are
/// carried but unused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CentreSet {
    pub nodes: usize,
    pub centres: [[f64; CAPACITY]; INPUTS],
    pub widths: [f64; CAPACITY],
}

/// The half-ranges of the centres, per input `[e, de, q_d, dq_d, ddq_d]` (docs/MODEL.md
/// section 3).
pub const CENTRE_BOUNDS: [f64; INPUTS] = [0.5, 2.0, 0.3, 0.3, 0.3];
/// The width of every node of the untuned grid.
pub const GRID_WIDTH: f64 = 1.0;

impl CentreSet {
    /// The untuned grid of `m` nodes (clamped to 1..=CAPACITY): node `j` sits at
    /// `s_j * CENTRE_BOUNDS[d]` on every input `d`, with `s_j` evenly spaced over [-1, 1]
    /// (`s = 0` for a single node), and every width is [`GRID_WIDTH`]. Unused slots repeat the
    /// last node.
    pub fn grid(m: usize) -> Self {
        let m = m.clamp(1, CAPACITY);
        let mut centres = [[0.0; CAPACITY]; INPUTS];
        for j in 0..CAPACITY {
            let jj = j.min(m - 1);
            let s = if m == 1 {
                0.0
            } else {
                -1.0 + 2.0 * jj as f64 / (m - 1) as f64
            };
            for d in 0..INPUTS {
                centres[d][j] = s * CENTRE_BOUNDS[d];
            }
        }
        Self {
            nodes: m,
            centres,
            widths: [GRID_WIDTH; CAPACITY],
        }
    }

    /// The plain baseline's hand-set network: `m = 7`, `c_{d,j} = 0.1 (-1.5 + 0.5 (j - 1))` on
    /// every input, `b_j = 10`.
    pub fn plain_baseline() -> Self {
        let mut centres = [[0.0; CAPACITY]; INPUTS];
        for row in centres.iter_mut() {
            for (j, c) in row.iter_mut().enumerate() {
                // j is 0-based here: j - 1 of the formula is j.
                *c = 0.1 * (-1.5 + 0.5 * j.min(6) as f64);
            }
        }
        Self {
            nodes: 7,
            centres,
            widths: [10.0; CAPACITY],
        }
    }
}

/// Where the improved method's default centres and widths live: the PSO tuner's best set
/// (docs/MODEL.md section 3), as JSON of a [`CentreSet`]. `fmu-build tune --write-defaults`
/// rewrites it; the shipped one is the default run (20 particles x 30 iterations, 2 x 10 s,
/// seed 1), J = 213.2 against 372.4 for the untuned 9-node grid.
pub const IMPROVED_CENTRES_JSON: &str = include_str!("improved_centres.json");

/// THE default centre/width set of the improved method (m = 9): the tuned set of
/// [`IMPROVED_CENTRES_JSON`], parsed once.
pub fn improved_centre_set() -> CentreSet {
    static SET: std::sync::OnceLock<CentreSet> = std::sync::OnceLock::new();
    *SET.get_or_init(|| {
        // The file is part of the source, checked by a unit test; it is not user input.
        serde_json::from_str(IMPROVED_CENTRES_JSON)
            .expect("src/control/improved_centres.json holds a CentreSet")
    })
}

/// Parameters of [`RbfSmc`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfParams {
    /// Hidden nodes in use, 1..=[`CAPACITY`].
    pub nodes: usize,
    /// `centers[d][j]`: input `d` (0 = e, 1 = de, 2 = q_d, 3 = dq_d, 4 = ddq_d) of node `j`.
    pub centers: [[f64; CAPACITY]; INPUTS],
    /// `widths[j]` = b_j, each a [`usable_width`].
    pub widths: [f64; CAPACITY],
    /// Adaptation gain Gamma >= 0.
    pub gamma: f64,
    /// Kv, per joint, >= 0.
    pub kv: [f64; 3],
    /// Lam, per joint, >= 0.
    pub lambda: [f64; 3],
    /// epsN >= 0.
    pub eps_n: f64,
    /// bd >= 0.
    pub bd: f64,
    pub robust: RobustTerm,
    /// Boundary-layer half-width of [`RobustTerm::Saturation`] [rad/s], > 0.
    pub phi: f64,
}

impl Default for RbfParams {
    /// The paper's improved method: m = 9 nodes from [`improved_centre_set`], Gamma = 100,
    /// Kv = 50, Lam = 5, epsN = 0.3, bd = 0.1, sgn robust term, phi = 0.05.
    fn default() -> Self {
        Self::with_centre_set(&improved_centre_set(), 100.0)
    }
}

impl RbfParams {
    /// The paper's gains with the given network and adaptation gain.
    pub fn with_centre_set(set: &CentreSet, gamma: f64) -> Self {
        Self {
            nodes: set.nodes,
            centers: set.centres,
            widths: set.widths,
            gamma,
            kv: [50.0; 3],
            lambda: [5.0; 3],
            eps_n: 0.3,
            bd: 0.1,
            robust: RobustTerm::Sign,
            phi: 0.05,
        }
    }

    /// The paper's plain RBF-NN SMC baseline: m = 7, `c_{d,j} = 0.1 (-1.5 + 0.5 (j-1))`,
    /// b = 10, Gamma = 15.
    pub fn plain_baseline() -> Self {
        Self::with_centre_set(&CentreSet::plain_baseline(), 15.0)
    }

    /// The network part of these parameters.
    pub fn centre_set(&self) -> CentreSet {
        CentreSet {
            nodes: self.nodes,
            centres: self.centers,
            widths: self.widths,
        }
    }

    /// Replaces the network part (nodes, centres, widths).
    pub fn set_centre_set(&mut self, set: &CentreSet) {
        self.nodes = set.nodes;
        self.centers = set.centres;
        self.widths = set.widths;
    }

    /// Checks every parameter; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.nodes == 0 || self.nodes > CAPACITY {
            return Err(ParamError::Nodes {
                value: self.nodes,
                max: CAPACITY,
            });
        }
        for j in 0..self.nodes {
            let b = self.widths[j];
            check(|| format!("b[{}]", j + 1), b, usable_width(b), WIDTH_RULE)?;
            for d in 0..INPUTS {
                let c = self.centers[d][j];
                check(|| format!("c[{},{}]", d + 1, j + 1), c, true, "finite")?;
            }
        }
        check(
            || "Gamma".into(),
            self.gamma,
            self.gamma >= 0.0,
            "finite and >= 0",
        )?;
        for i in 0..3 {
            check(
                || format!("Kv[{}]", i + 1),
                self.kv[i],
                self.kv[i] >= 0.0,
                "finite and >= 0",
            )?;
            check(
                || format!("Lambda[{}]", i + 1),
                self.lambda[i],
                self.lambda[i] >= 0.0,
                "finite and >= 0",
            )?;
        }
        check(
            || "epsN".into(),
            self.eps_n,
            self.eps_n >= 0.0,
            "finite and >= 0",
        )?;
        check(|| "bd".into(), self.bd, self.bd >= 0.0, "finite and >= 0")?;
        check(|| "phi".into(), self.phi, self.phi > 0.0, "finite and > 0")?;
        Ok(())
    }
}

/// The smallest width whose square does not underflow to 0.
pub const WIDTH_MIN: f64 = 1.5717277847026288e-162;
/// The largest width whose square does not overflow.
pub const WIDTH_MAX: f64 = 1.3407807929942596e154;

/// Whether `b` can be a node width: phi = exp(-||x - c||^2 / b^2) needs b^2 positive and
/// finite, which is `WIDTH_MIN <= b <= WIDTH_MAX`. A width whose square underflows to 0 makes
/// phi NaN at x = c; one whose square overflows makes it NaN where ||x - c||^2 overflows. With
/// a usable width every phi lies in [0, 1] for finite inputs.
pub fn usable_width(b: f64) -> bool {
    (WIDTH_MIN..=WIDTH_MAX).contains(&b)
}

/// The rule of [`usable_width`], as error messages state it.
pub const WIDTH_RULE: &str =
    "in [1.5717277847026288e-162, 1.3407807929942596e154], so that b^2 is neither 0 nor infinite";

/// `w[i][j] += h * gamma * r[i] * basis[i][j]` for the first `n` nodes of each joint: the one
/// adaptation kernel, whether W is updated in place or a copy is formed. With `SUMS` it also
/// returns `sum_j |w[i][j]|` of the new weights per joint, taken in the same pass (without, the
/// sums are 0 and cost nothing).
#[inline]
fn add_adaptation<const SUMS: bool>(
    w: &mut [[f64; CAPACITY]; 3],
    n: usize,
    g: f64,
    h: f64,
    r: &Vector3<f64>,
    basis: &[[f64; CAPACITY]; 3],
) -> [f64; 3] {
    let mut sums = [0.0; 3];
    for i in 0..3 {
        let k = h * g * r[i];
        for (w, b) in w[i][..n].iter_mut().zip(&basis[i][..n]) {
            *w += k * b;
            if SUMS {
                sums[i] += w.abs();
            }
        }
    }
    sums
}

/// The RBF-NN adaptive sliding-mode controller: parameters and the weights W (3 x CAPACITY).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfSmc {
    pub params: RbfParams,
    /// `weights[i][j]` = W_ij; W(0) = 0. Slots past `nodes` stay 0.
    pub weights: [[f64; CAPACITY]; 3],
}

/// Basis values of one sample: `phi[i][j]` (slots past `nodes` are 0).
pub type Basis = [[f64; CAPACITY]; 3];

/// What [`RbfSmc::adapt_bounded`] keeps from one step to the next besides W: upper bounds on
/// `sum_j |W_ij|` over the used nodes, per joint, for the current W. Each step grows them by the
/// most it can add ([`RbfSmc::grown_weight_bounds`]) and so bounds the outputs without a pass
/// over W or a copy of it. They stay valid while only [`RbfSmc::adapt_bounded`] changes W and
/// `nodes` stays as it was; a parameter that changes between steps (Gamma, the gains) does not
/// invalidate them, since each step grows them with the parameters of that step. `None` when
/// not known (before the first step, a step whose sums overflowed): the next step sums W
/// exactly.
pub type WeightBounds = Option<[f64; 3]>;

/// Why [`RbfSmc::adapt_bounded`] refused a step (W is as it was).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Divergence {
    #[error("the network weights would become non-finite")]
    Weights,
    #[error("the outputs would become non-finite")]
    Outputs,
}

impl RbfSmc {
    /// A controller with W = 0, after validating the parameters.
    pub fn new(params: RbfParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            weights: [[0.0; CAPACITY]; 3],
        })
    }

    /// Sets W back to 0.
    pub fn reset(&mut self) {
        self.weights = [[0.0; CAPACITY]; 3];
    }

    /// The network input vector of joint `i`.
    #[inline]
    fn x(&self, i: usize, q: &Vector3<f64>, dq: &Vector3<f64>, rf: &RefPoint) -> [f64; INPUTS] {
        [
            rf.qd[i] - q[i],
            rf.dqd[i] - dq[i],
            rf.qd[i],
            rf.dqd[i],
            rf.ddqd[i],
        ]
    }

    #[inline]
    fn basis_of(&self, x: &[f64; INPUTS], out: &mut [f64; CAPACITY]) {
        let p = &self.params;
        for (j, o) in out.iter_mut().enumerate().take(p.nodes) {
            let mut d2 = 0.0;
            for (d, xd) in x.iter().enumerate() {
                let dx = xd - p.centers[d][j];
                d2 += dx * dx;
            }
            let b = p.widths[j];
            *o = (-d2 / (b * b)).exp();
        }
    }

    fn eval(
        &self,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
        basis: &mut Basis,
    ) -> ControlOutput {
        let p = &self.params;
        let mut out = ControlOutput {
            tau: Vector3::zeros(),
            e: Vector3::zeros(),
            r: Vector3::zeros(),
            fhat: Vector3::zeros(),
        };
        let k_rob = p.eps_n + p.bd;
        for i in 0..3 {
            let x = self.x(i, q, dq, rf);
            let (e, de) = (x[0], x[1]);
            let r = de + p.lambda[i] * e;
            self.basis_of(&x, &mut basis[i]);
            let fhat: f64 = (0..p.nodes).map(|j| self.weights[i][j] * basis[i][j]).sum();
            let (s, _) = p.robust.eval(r, p.phi);
            out.e[i] = e;
            out.r[i] = r;
            out.fhat[i] = fhat;
            out.tau[i] = fhat + p.kv[i] * r + k_rob * s;
        }
        out
    }

    /// The outputs at the current state for inputs `(q, dq)` and reference `rf`. Pure: calling
    /// it any number of times changes nothing.
    pub fn output(&self, q: &Vector3<f64>, dq: &Vector3<f64>, rf: &RefPoint) -> ControlOutput {
        let mut basis = [[0.0; CAPACITY]; 3];
        self.eval(q, dq, rf, &mut basis)
    }

    /// [`Self::output`] together with the basis it was formed from, so that a caller holding
    /// both can adapt later ([`Self::adapt_from`]) without evaluating the network again.
    /// The output is bit for bit the one [`Self::output`] gives.
    pub fn output_with_basis(
        &self,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> (ControlOutput, Basis) {
        let mut basis = [[0.0; CAPACITY]; 3];
        let out = self.eval(q, dq, rf, &mut basis);
        (out, basis)
    }

    /// W <- W + h Gamma phi r in place (no copy of W).
    #[inline]
    fn adapt(&mut self, h: f64, r: &Vector3<f64>, basis: &Basis) {
        let (n, g) = (self.params.nodes, self.params.gamma);
        add_adaptation::<false>(&mut self.weights, n, g, h, r, basis);
    }

    /// Commits the adaptation from a sample's `r` and `basis` in place (W becomes, bit for bit,
    /// what [`Self::advance`] gives from that sample) and returns `sum_j |W_ij|` of the new weights per
    /// joint, found in the same pass: a caller that may have to undo the step keeps a copy of
    /// `weights`. Every weight is finite when all the sums are; a sum that is not may still be
    /// an overflow of finite terms, which [`Self::weights_finite`] tells apart.
    pub fn adapt_from(
        &mut self,
        h: f64,
        r: &Vector3<f64>,
        basis: &Basis,
    ) -> Result<[f64; 3], InputError> {
        check_h(h)?;
        let (n, g) = (self.params.nodes, self.params.gamma);
        Ok(add_adaptation::<true>(&mut self.weights, n, g, h, r, basis))
    }

    /// Commits the adaptation from a sample's `r` and `basis` in place, as [`Self::adapt_from`]
    /// does (bit for bit the same W), without forming the sums: for a caller that has bounded
    /// the result beforehand.
    #[inline]
    pub fn adapt_in_place(
        &mut self,
        h: f64,
        r: &Vector3<f64>,
        basis: &Basis,
    ) -> Result<(), InputError> {
        check_h(h)?;
        self.adapt(h, r, basis);
        Ok(())
    }

    /// `bounds` on `sum_j |W_ij|` grown by the most one adaptation by `h` from a sample with
    /// sliding variable `r` can add: with `0 <= phi <= 1` (every width is usable:
    /// [`usable_width`]) each used weight moves by at most `|h Gamma r_i|`. Each new weight is
    /// rounded on its own, which can take the sum past `bounds + n |h Gamma r_i|` by a few
    /// roundings: a relative margin of 4 eps covers them (and the rounding of the bound itself),
    /// so the result is an upper bound again. A caller keeping bounds from step to step so
    /// learns that W stays finite without a pass over it.
    #[inline]
    pub fn grown_weight_bounds(&self, bounds: [f64; 3], h: f64, r: &Vector3<f64>) -> [f64; 3] {
        // |fl(w + d)| <= (|w| + |d|)(1 + eps/2) per weight; the bound's sum, product and this
        // multiplication add at most 3 roundings of eps/2 more.
        const GROWTH_MARGIN: f64 = 1.0 + 4.0 * f64::EPSILON;
        let n = self.params.nodes as f64;
        std::array::from_fn(|i| {
            (bounds[i] + n * (h * self.params.gamma * r[i]).abs()) * GROWTH_MARGIN
        })
    }

    /// Upper bounds on `|tau_i|` for weights whose row sums `sum_j |W_ij|` are at most `w_sums`
    /// and a sliding variable with `|r_i| <= r_max[i]`: with `0 <= phi <= 1`,
    /// `|tau_i| <= sum_j |W_ij| + Kv_i |r_i| + epsN + bd`.
    #[inline]
    pub fn torque_bounds(&self, w_sums: &[f64; 3], r_max: &[f64; 3]) -> [f64; 3] {
        let p = &self.params;
        std::array::from_fn(|i| w_sums[i] + p.kv[i] * r_max[i] + (p.eps_n + p.bd))
    }

    /// Whether every used weight is finite.
    pub fn weights_finite(&self) -> bool {
        let n = self.params.nodes;
        self.weights
            .iter()
            .all(|row| row[..n].iter().all(|w| w.is_finite()))
    }

    /// True when the outputs with weights whose row sums `sum_j |W_ij|` are `w_sums`, the
    /// inputs `io` and any reference point they can give are certainly finite, from
    /// [`Self::torque_bounds`] (which need every width usable: [`usable_width`], as
    /// [`RbfParams::validate`] checks) with `|q_d| <= |A|`, `|dq_d| <= |A omega|` (internal
    /// reference; external: the inputs). False means "evaluate to know".
    #[inline]
    fn outputs_surely_finite(&self, w_sums: &[f64; 3], io: &ControlInputs) -> bool {
        const LIMIT: f64 = 1e300;
        let lambda = &self.params.lambda;
        let r_max: [f64; 3] = std::array::from_fn(|i| {
            let (qd, dqd) = if io.external() {
                (io.inputs[sens::QD][i].abs(), io.inputs[sens::DQD][i].abs())
            } else {
                let a = io.amplitude[i].abs();
                (a, a * io.omega.abs())
            };
            (dqd + io.inputs[sens::DQ][i].abs()) + lambda[i] * (qd + io.inputs[sens::Q][i].abs())
        });
        self.torque_bounds(w_sums, &r_max)
            .iter()
            .all(|b| *b < LIMIT)
    }

    /// The adaptation of one step of length `h` from the sample with sliding variable `r` and
    /// basis `basis` ([`Self::output_into`]), committed only if W and the outputs after the
    /// step stay finite: `Ok(Err(_))` refuses the step and leaves W as it was. The outputs
    /// after the step are those at the inputs `io`, held, and time `t_next`.
    ///
    /// Usually the kept `bounds`, grown by this step, already show that W and the outputs stay
    /// finite, and W is adapted in place with no copy and no sums. Otherwise W is adapted in
    /// the pass that also sums |W| exactly, and a copy taken first is put back when the step is
    /// refused; when even the exact sums do not settle it (huge weights or gains), the outputs
    /// at `t_next` are evaluated. The exact sums are the next steps' bounds (when they did not
    /// overflow). The parameters are not validated here.
    #[inline]
    pub fn adapt_bounded(
        &mut self,
        h: f64,
        r: &Vector3<f64>,
        basis: &Basis,
        bounds: &mut WeightBounds,
        io: &ControlInputs,
        t_next: f64,
    ) -> Result<Result<(), Divergence>, InputError> {
        if let Some(kept) = *bounds {
            let grown = self.grown_weight_bounds(kept, h, r);
            if self.outputs_surely_finite(&grown, io) {
                self.adapt_in_place(h, r, basis)?;
                *bounds = Some(grown);
                return Ok(Ok(()));
            }
        }
        let before = self.weights;
        let w_sums = self.adapt_from(h, r, basis)?;
        if !(w_sums.iter().all(|s| s.is_finite()) || self.weights_finite()) {
            self.weights = before;
            return Ok(Err(Divergence::Weights));
        }
        // Rare (huge weights or gains): evaluate the outputs at `t_next` exactly.
        let (q, dq) = (io.inputs[sens::Q].into(), io.inputs[sens::DQ].into());
        if !self.outputs_surely_finite(&w_sums, io)
            && !self.output(&q, &dq, &io.ref_point_at(t_next)).is_finite()
        {
            self.weights = before;
            return Ok(Err(Divergence::Outputs));
        }
        *bounds = w_sums.iter().all(|s| s.is_finite()).then_some(w_sums);
        Ok(Ok(()))
    }

    /// [`Self::output_with_basis`] writing the basis into `basis` (every slot: those past
    /// `nodes` are set to 0) instead of returning it by value.
    pub fn output_into(
        &self,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
        basis: &mut Basis,
    ) -> ControlOutput {
        *basis = [[0.0; CAPACITY]; 3];
        self.eval(q, dq, rf, basis)
    }

    /// The adaptation over a step of length `h` from the sample `(q, dq, rf)`:
    /// `W <- W + h Gamma phi r` (forward Euler), with phi and r of that sample.
    pub fn advance(
        &mut self,
        h: f64,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> Result<(), InputError> {
        check_h(h)?;
        super::check_inputs(q, dq, rf)?;
        let mut basis = [[0.0; CAPACITY]; 3];
        let out = self.eval(q, dq, rf, &mut basis);
        self.adapt(h, &out.r, &basis);
        Ok(())
    }

    /// Per-joint sensitivities of `[tau, e, r, fhat]` to `[q, dq, q_d, dq_d, ddq_d]` at the
    /// current point, exact. The sgn term contributes 0 (its derivative is 0 wherever it exists);
    /// the sat term contributes `(epsN + bd) / phi` inside the boundary layer, 0 outside.
    pub fn sensitivities(
        &self,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> [JointSensitivity; 3] {
        let p = &self.params;
        let mut out = [[[0.0; 5]; 4]; 3];
        let mut basis = [0.0; CAPACITY];
        for (i, s) in out.iter_mut().enumerate() {
            let x = self.x(i, q, dq, rf);
            let lam = p.lambda[i];
            let r = x[1] + lam * x[0];
            self.basis_of(&x, &mut basis);
            // g[d] = d fhat / d x_d
            let mut g = [0.0; INPUTS];
            for j in 0..p.nodes {
                let b = p.widths[j];
                let w = self.weights[i][j] * basis[j] * (-2.0 / (b * b));
                for d in 0..INPUTS {
                    g[d] += w * (x[d] - p.centers[d][j]);
                }
            }
            // d x / d inputs: e = qd - q, de = dqd - dq, x2 = qd, x3 = dqd, x4 = ddqd
            let fh = [-g[0], -g[1], g[0] + g[2], g[1] + g[3], g[4]];
            let e = [-1.0, 0.0, 1.0, 0.0, 0.0];
            let rr = [-lam, -1.0, lam, 1.0, 0.0];
            let (_, ds) = p.robust.eval(r, p.phi);
            let k = p.kv[i] + (p.eps_n + p.bd) * ds;
            for c in 0..5 {
                s[sens::TAU][c] = fh[c] + k * rr[c];
                s[sens::E][c] = e[c];
                s[sens::R][c] = rr[c];
                s[sens::FHAT][c] = fh[c];
            }
        }
        out
    }
}

impl Controller for RbfSmc {
    fn lambda(&self) -> [f64; 3] {
        self.params.lambda
    }

    fn output(&self, q: &Vector3<f64>, dq: &Vector3<f64>, rf: &RefPoint) -> ControlOutput {
        RbfSmc::output(self, q, dq, rf)
    }

    /// One evaluation serves both the output and the adaptation.
    fn step(
        &mut self,
        h: f64,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> ControlOutput {
        let mut basis = [[0.0; CAPACITY]; 3];
        let out = self.eval(q, dq, rf, &mut basis);
        self.adapt(h, &out.r, &basis);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::SineReference;

    fn zero() -> Vector3<f64> {
        Vector3::zeros()
    }

    /// Grown weight bounds never fall below the exact sums, even when every weight rounds up.
    #[test]
    fn grown_weight_bounds_stay_above_the_sum_when_every_weight_rounds_up() {
        // phi = 1 on 3 nodes, W = 1 and a step of 0.51 ulp(1) per weight: each weight rounds
        // up to 1 + ulp(1), while 3 + 3 * 0.51 ulp(1) rounds down to 3 + 2 ulp(1).
        let mut c = RbfSmc::new(RbfParams::default()).unwrap();
        c.params.nodes = 3;
        c.params.gamma = 1.0;
        c.weights = [[1.0; CAPACITY]; 3];
        let h = 1e-3;
        let r = Vector3::from([0.51 * f64::EPSILON / h; 3]);
        let basis = [[1.0; CAPACITY]; 3];
        let grown = c.grown_weight_bounds([3.0; 3], h, &r);
        c.adapt_in_place(h, &r, &basis).unwrap();
        for (row, bound) in c.weights.iter().zip(grown) {
            let sum: f64 = row[..3].iter().map(|w| w.abs()).sum();
            assert!(sum > 3.0 + 1.53 * f64::EPSILON, "the case is tight: {sum}");
            assert!(bound >= sum, "bound {bound} < sum {sum}");
        }
    }

    #[test]
    fn torque_bounds_hold_the_law_s_torque() {
        // At t = 0, q = dq = 0, W = 0: |tau_i| = 10.4 <= 0 + Kv 0.2 + epsN + bd = 10.4.
        let c = RbfSmc::new(RbfParams::default()).unwrap();
        let out = c.output(&zero(), &zero(), &SineReference::default().at(0.0));
        let bounds = c.torque_bounds(&[0.0; 3], &[0.2; 3]);
        for i in 0..3 {
            assert!(
                out.tau[i].abs() <= bounds[i] + 1e-12,
                "{} > {}",
                out.tau[i],
                bounds[i]
            );
        }
    }

    #[test]
    fn check_value_at_t0() {
        // docs/MODEL.md section 2a: t = 0, q = dq = 0, W = 0 -> r_i = 0.2,
        // tau_i = 50 * 0.2 + 0.4 = 10.4.
        for params in [RbfParams::default(), RbfParams::plain_baseline()] {
            let c = RbfSmc::new(params).unwrap();
            let rf = SineReference::default().at(0.0);
            let out = c.output(&zero(), &zero(), &rf);
            for i in 0..3 {
                assert!((out.r[i] - 0.2).abs() < 1e-15);
                assert!((out.tau[i] - 10.4).abs() < 1e-12, "tau = {}", out.tau[i]);
                assert_eq!(out.fhat[i], 0.0);
                assert_eq!(out.e[i], 0.0);
            }
        }
    }

    #[test]
    fn plain_baseline_values() {
        let p = RbfParams::plain_baseline();
        assert_eq!(p.nodes, 7);
        assert_eq!(p.gamma, 15.0);
        let expect = [-0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15];
        for d in 0..INPUTS {
            for (j, want) in expect.iter().enumerate() {
                assert!((p.centers[d][j] - want).abs() < 1e-15);
                assert_eq!(p.widths[j], 10.0);
            }
        }
        let d = RbfParams::default();
        assert_eq!((d.nodes, d.gamma, d.robust), (9, 100.0, RobustTerm::Sign));
    }

    #[test]
    fn output_is_pure_and_advance_is_forward_euler() {
        let mut c = RbfSmc::new(RbfParams::default()).unwrap();
        let q = Vector3::new(0.01, -0.02, 0.03);
        let dq = Vector3::new(0.1, 0.0, -0.1);
        let rf = SineReference::default().at(0.3);
        let a = c.output(&q, &dq, &rf);
        let b = c.output(&q, &dq, &rf);
        assert_eq!(a, b);
        let h = 1e-3;
        c.advance(h, &q, &dq, &rf).unwrap();
        // W_ij = h Gamma phi_ij r_i, computed independently
        let p = c.params;
        for i in 0..3 {
            let x = [
                rf.qd[i] - q[i],
                rf.dqd[i] - dq[i],
                rf.qd[i],
                rf.dqd[i],
                rf.ddqd[i],
            ];
            for j in 0..p.nodes {
                let d2: f64 = (0..5).map(|d| (x[d] - p.centers[d][j]).powi(2)).sum();
                let phi = (-d2 / p.widths[j].powi(2)).exp();
                let want = h * p.gamma * phi * a.r[i];
                assert!((c.weights[i][j] - want).abs() < 1e-15 * want.abs().max(1.0));
            }
            for j in p.nodes..CAPACITY {
                assert_eq!(c.weights[i][j], 0.0);
            }
        }
        // the trait's step gives the same output and the same new weights
        let mut c2 = RbfSmc::new(RbfParams::default()).unwrap();
        let out = Controller::step(&mut c2, h, &q, &dq, &rf);
        assert_eq!(out, a);
        assert_eq!(c2.weights, c.weights);
        // now fhat is non-zero and the output moved
        let after = c.output(&q, &dq, &rf);
        assert!(after.fhat.norm() > 0.0);
    }

    #[test]
    fn output_with_basis_and_adapt_from_match_output_and_advance_bit_for_bit() {
        let c = trained(RobustTerm::Saturation);
        let q = Vector3::new(0.03, -0.02, 0.11);
        let dq = Vector3::new(-0.4, 0.25, 0.07);
        let rf = SineReference::default().at(0.37);
        let (out, basis) = c.output_with_basis(&q, &dq, &rf);
        assert_eq!(out, c.output(&q, &dq, &rf));
        assert!(basis.iter().flatten().any(|b| *b != 0.0));
        let mut advanced = c.clone();
        advanced.advance(1e-3, &q, &dq, &rf).unwrap();
        let w = advanced.weights;
        assert_ne!(w, c.weights);
        let mut into = [[1.0; CAPACITY]; 3];
        assert_eq!(c.output_into(&q, &dq, &rf, &mut into), out);
        assert_eq!(into, basis);
        let mut committed = c.clone();
        let sums = committed.adapt_from(1e-3, &out.r, &basis).unwrap();
        assert_eq!(committed.weights, w);
        for i in 0..3 {
            let s: f64 = w[i][..c.params.nodes].iter().map(|x| x.abs()).sum();
            assert_eq!(sums[i].to_bits(), s.to_bits());
        }
        assert!(committed.weights_finite());
        assert!(committed.adapt_from(0.0, &out.r, &basis).is_err());
        assert!(committed.adapt_from(f64::NAN, &out.r, &basis).is_err());
        assert_eq!(committed.weights, w, "a refused step size leaves W alone");
        let huge = Vector3::repeat(f64::INFINITY);
        let mut overflowed = c.clone();
        let sums = overflowed.adapt_from(1e-3, &huge, &basis).unwrap();
        assert!(sums.iter().any(|s| !s.is_finite()));
        assert!(!overflowed.weights_finite());
        // Finite weights whose absolute sum overflows: the element check tells them apart.
        let mut big = c.clone();
        big.weights = [[f64::MAX; CAPACITY]; 3];
        let sums = big.adapt_from(1e-3, &Vector3::zeros(), &basis).unwrap();
        assert!(sums.iter().all(|s| s.is_infinite()));
        assert!(big.weights_finite());
    }

    #[test]
    fn usable_widths_keep_the_outputs_finite_at_the_centres_and_far_away() {
        // The smallest and largest usable widths (b^2 the smallest subnormal, and just below
        // the largest double), and the first ones past them.
        let tiny = f64::MIN_POSITIVE.sqrt() / 2f64.powi(26);
        let huge = f64::MAX.sqrt() * 0.999;
        assert!(usable_width(tiny) && usable_width(huge));
        assert!(!usable_width(tiny / 4.0) && !usable_width(huge * 1.01));
        assert!(!usable_width(0.0) && !usable_width(-1.0) && !usable_width(f64::NAN));
        // The bounds are exact: their squares are positive and finite, their outer neighbours'
        // are not.
        let (lo, hi) = (WIDTH_MIN, WIDTH_MAX);
        assert!(lo * lo > 0.0 && (hi * hi).is_finite());
        assert!(
            lo.next_down() * lo.next_down() == 0.0 && (hi.next_up() * hi.next_up()).is_infinite()
        );
        // A network whose first node sits at x = 0, with trained (non-zero) weights: phi at the
        // centre (distance 0) and at a distance whose square overflows.
        let rf = RefPoint {
            qd: zero(),
            dqd: zero(),
            ddqd: zero(),
        };
        for b in [tiny, 1.0, huge] {
            let mut p = RbfParams {
                widths: [b; CAPACITY],
                ..RbfParams::default()
            };
            for d in 0..INPUTS {
                p.centers[d][0] = 0.0;
            }
            let mut c = RbfSmc::new(p).unwrap();
            c.weights = [[0.5; CAPACITY]; 3];
            for q in [zero(), Vector3::new(1e200, -1e200, 1e200)] {
                let out = c.output(&q, &zero(), &rf);
                assert!(
                    out.fhat.iter().all(|x| x.is_finite()),
                    "b = {b:e}, q = {q:?}: fhat = {:?}",
                    out.fhat
                );
            }
        }
        // Just past the smallest usable width, phi at the centre is 0 / 0: why it is refused.
        let p = RbfParams {
            widths: [tiny / 4.0; CAPACITY],
            ..RbfParams::default()
        };
        assert!(p.validate().is_err());
    }

    #[test]
    fn robust_terms() {
        let rf = RefPoint::default();
        let q = zero();
        for (robust, dq1, want) in [
            (RobustTerm::Sign, -0.01, 50.0 * 0.01 + 0.4),
            (RobustTerm::Saturation, -0.01, 50.0 * 0.01 + 0.4 * 0.2),
            (RobustTerm::Saturation, -0.1, 50.0 * 0.1 + 0.4),
            (RobustTerm::None, -0.01, 50.0 * 0.01),
            (RobustTerm::Sign, 0.0, 0.0),
        ] {
            let p = RbfParams {
                robust,
                ..RbfParams::default()
            };
            let c = RbfSmc::new(p).unwrap();
            let out = c.output(&q, &Vector3::new(dq1, 0.0, 0.0), &rf);
            assert!(
                (out.tau[0] - want).abs() < 1e-12,
                "{robust:?} {dq1}: {} vs {want}",
                out.tau[0]
            );
        }
    }

    #[test]
    fn validate_rejects_bad_parameters() {
        let ok = RbfParams::default();
        assert!(ok.validate().is_ok());
        let cases: Vec<(RbfParams, &str)> = vec![
            (RbfParams { nodes: 0, ..ok }, "nodes"),
            (
                RbfParams {
                    nodes: CAPACITY + 1,
                    ..ok
                },
                "nodes",
            ),
            (
                RbfParams {
                    gamma: f64::NAN,
                    ..ok
                },
                "Gamma",
            ),
            (RbfParams { gamma: -1.0, ..ok }, "Gamma"),
            (
                RbfParams {
                    kv: [50.0, -1.0, 50.0],
                    ..ok
                },
                "Kv[2]",
            ),
            (
                RbfParams {
                    lambda: [5.0, 5.0, f64::INFINITY],
                    ..ok
                },
                "Lambda[3]",
            ),
            (RbfParams { eps_n: -0.1, ..ok }, "epsN"),
            (RbfParams { bd: f64::NAN, ..ok }, "bd"),
            (RbfParams { phi: 0.0, ..ok }, "phi"),
            (
                {
                    let mut p = ok;
                    p.widths[3] = 0.0;
                    p
                },
                "b[4]",
            ),
            (
                {
                    let mut p = ok;
                    p.widths[0] = -2.0;
                    p
                },
                "b[1]",
            ),
            (
                {
                    let mut p = ok;
                    p.widths[1] = 1e-200;
                    p
                },
                "b[2]",
            ),
            (
                {
                    let mut p = ok;
                    p.widths[2] = 1e160;
                    p
                },
                "b[3]",
            ),
            (
                {
                    let mut p = ok;
                    p.centers[1][2] = f64::NAN;
                    p
                },
                "c[2,3]",
            ),
        ];
        for (p, name) in cases {
            let err = p.validate().unwrap_err().to_string();
            assert!(err.contains(name), "{err} should name {name}");
            assert!(RbfSmc::new(p).is_err());
        }
        // an unused slot may hold anything
        let mut p = ok;
        p.widths[CAPACITY - 1] = -1.0;
        assert!(p.validate().is_ok());
    }

    #[test]
    fn advance_rejects_bad_input() {
        let mut c = RbfSmc::new(RbfParams::default()).unwrap();
        let rf = RefPoint::default();
        assert!(c.advance(0.0, &zero(), &zero(), &rf).is_err());
        assert!(c.advance(f64::NAN, &zero(), &zero(), &rf).is_err());
        let bad = Vector3::new(0.0, f64::NAN, 0.0);
        let err = c.advance(1e-3, &bad, &zero(), &rf).unwrap_err();
        assert!(err.to_string().contains("q"));
        assert_eq!(c.weights, [[0.0; CAPACITY]; 3]);
    }

    /// A controller with non-trivial weights, to make fhat's derivatives matter.
    fn trained(robust: RobustTerm) -> RbfSmc {
        let p = RbfParams {
            robust,
            ..RbfParams::default()
        };
        let mut c = RbfSmc::new(p).unwrap();
        let sr = SineReference::default();
        for k in 0..300 {
            let t = k as f64 * 1e-2;
            let q = Vector3::new(0.05 * t.sin(), -0.03 * t.cos(), 0.02 * t);
            let dq = Vector3::new(0.05 * t.cos(), 0.03 * t.sin(), 0.02);
            c.advance(1e-2, &q, &dq, &sr.at(t)).unwrap();
        }
        c
    }

    fn fd_sens(
        c: &RbfSmc,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> [JointSensitivity; 3] {
        let d = 1e-6;
        let mut s = [[[0.0; 5]; 4]; 3];
        for i in 0..3 {
            for col in 0..5 {
                let shift = |sgn: f64| {
                    let (mut q, mut dq, mut rf) = (*q, *dq, *rf);
                    match col {
                        0 => q[i] += sgn * d,
                        1 => dq[i] += sgn * d,
                        2 => rf.qd[i] += sgn * d,
                        3 => rf.dqd[i] += sgn * d,
                        _ => rf.ddqd[i] += sgn * d,
                    }
                    c.output(&q, &dq, &rf)
                };
                let (p, m) = (shift(1.0), shift(-1.0));
                for (row, f) in [
                    (sens::TAU, (p.tau - m.tau) / (2.0 * d)),
                    (sens::E, (p.e - m.e) / (2.0 * d)),
                    (sens::R, (p.r - m.r) / (2.0 * d)),
                    (sens::FHAT, (p.fhat - m.fhat) / (2.0 * d)),
                ] {
                    s[i][row][col] = f[i];
                }
                // decoupling: other joints do not move
                for k in (0..3).filter(|&k| k != i) {
                    assert_eq!(p.tau[k], m.tau[k]);
                }
            }
        }
        s
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let rf = SineReference::default().at(1.3);
        // r_i well away from 0 for Sign; inside the layer for Saturation on joint 0.
        for (robust, q, dq) in [
            (
                RobustTerm::Sign,
                Vector3::new(0.1, -0.05, 0.2),
                Vector3::new(0.3, 0.1, -0.2),
            ),
            (
                RobustTerm::Saturation,
                Vector3::new(rf.qd[0], -0.05, 0.2),
                Vector3::new(rf.dqd[0] - 0.01, 0.1, -0.2),
            ),
            (
                RobustTerm::None,
                Vector3::new(0.1, -0.05, 0.2),
                Vector3::new(0.3, 0.1, -0.2),
            ),
        ] {
            let c = trained(robust);
            assert!(
                c.output(&q, &dq, &rf).fhat.norm() > 1e-3,
                "weights should matter"
            );
            let exact = c.sensitivities(&q, &dq, &rf);
            let fd = fd_sens(&c, &q, &dq, &rf);
            for i in 0..3 {
                for row in 0..4 {
                    for col in 0..5 {
                        let (a, b) = (exact[i][row][col], fd[i][row][col]);
                        assert!(
                            (a - b).abs() < 1e-5 * (1.0 + a.abs()),
                            "{robust:?} joint {i} [{row}][{col}]: {a} vs {b}"
                        );
                    }
                }
            }
            let (jq, jdq) = crate::control::tau_jacobians(&c.sensitivities(&q, &dq, &rf));
            for i in 0..3 {
                assert_eq!(jq[(i, i)], exact[i][sens::TAU][sens::Q]);
                assert_eq!(jdq[(i, i)], exact[i][sens::TAU][sens::DQ]);
                for k in (0..3).filter(|&k| k != i) {
                    assert_eq!(jq[(i, k)], 0.0);
                    assert_eq!(jdq[(i, k)], 0.0);
                }
            }
        }
        // the saturation case really is inside the layer on joint 0: its slope has the extra
        // (epsN + bd) / phi = 8 on top of Kv = 50
        let c = trained(RobustTerm::Saturation);
        let q = Vector3::new(rf.qd[0], -0.05, 0.2);
        let dq = Vector3::new(rf.dqd[0] - 0.01, 0.1, -0.2);
        let s = c.sensitivities(&q, &dq, &rf);
        let s_fh = s[0][sens::FHAT][sens::DQ];
        assert!((s[0][sens::TAU][sens::DQ] - s_fh + 58.0).abs() < 1e-12);
    }

    #[test]
    fn serde_round_trip() {
        let c = trained(RobustTerm::Saturation);
        let text = serde_json::to_string(&c).unwrap();
        let back: RbfSmc = serde_json::from_str(&text).unwrap();
        // serde_json's default float parsing may be 1 ulp off
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        assert_eq!(back.params.nodes, c.params.nodes);
        assert_eq!(back.params.robust, c.params.robust);
        for i in 0..3 {
            for j in 0..CAPACITY {
                assert!(close(back.weights[i][j], c.weights[i][j]));
            }
        }
        for d in 0..INPUTS {
            for j in 0..CAPACITY {
                assert!(close(back.params.centers[d][j], c.params.centers[d][j]));
            }
        }
        assert_eq!(back.params.widths, c.params.widths);
        assert_eq!(
            (back.params.gamma, back.params.kv),
            (c.params.gamma, c.params.kv)
        );
    }

    #[test]
    fn shipped_improved_set_is_valid_and_not_the_grid() {
        let set = improved_centre_set();
        assert_eq!(set.nodes, 9);
        let p = RbfParams::default();
        p.validate().unwrap();
        assert_eq!(p.centre_set(), set);
        assert_ne!(set, CentreSet::grid(9));
        for j in 0..9 {
            assert!((0.05..=10.0).contains(&set.widths[j]));
            for d in 0..INPUTS {
                assert!(set.centres[d][j].abs() <= CENTRE_BOUNDS[d]);
            }
        }
    }

    #[test]
    fn grid_spans_the_bounds() {
        let g = CentreSet::grid(9);
        assert_eq!(g.nodes, 9);
        for d in 0..INPUTS {
            assert!((g.centres[d][0] + CENTRE_BOUNDS[d]).abs() < 1e-15);
            assert!((g.centres[d][8] - CENTRE_BOUNDS[d]).abs() < 1e-15);
            assert!(g.centres[d][4].abs() < 1e-15);
        }
        assert_eq!(CentreSet::grid(1).centres[0][0], 0.0);
        assert_eq!(CentreSet::grid(0).nodes, 1);
        assert_eq!(CentreSet::grid(99).nodes, CAPACITY);
    }

    /// One bounded step from `(q, dq)` with the internal reference at `t`, as a caller keeping
    /// the bounds in `bounds` takes it.
    fn bounded_step(
        c: &mut RbfSmc,
        bounds: &mut WeightBounds,
        (q, dq): (Vector3<f64>, Vector3<f64>),
        t: f64,
        h: f64,
    ) -> Result<(), Divergence> {
        let mut io = ControlInputs::default();
        io.inputs[sens::Q] = q.into();
        io.inputs[sens::DQ] = dq.into();
        let (out, basis) = c.output_with_basis(&q, &dq, &io.ref_point_at(t));
        c.adapt_bounded(h, &out.r, &basis, bounds, &io, t + h)
            .unwrap()
    }

    /// The steps the kept bounds on `sum_j |W_ij|` let skip the exact pass (all but the first)
    /// leave W, bit for bit, as the exact path does, and the bounds hold.
    #[test]
    fn kept_weight_bounds_hold_and_change_nothing() {
        let mut quick = RbfSmc::new(RbfParams {
            gamma: 1e4,
            ..RbfParams::default()
        })
        .unwrap();
        let mut exact = quick.clone();
        let mut kept = None;
        let mut quick_steps = 0;
        for k in 0..2000 {
            let x = 0.3 * (k as f64 * 0.01).sin();
            let v = 0.5 * (k as f64 * 0.013).cos();
            let inputs = (Vector3::new(x, -x, 0.5 * x), Vector3::new(v, -0.2 * v, x));
            quick_steps += usize::from(kept.is_some());
            let t = 1e-3 * k as f64;
            assert_eq!(bounded_step(&mut quick, &mut kept, inputs, t, 1e-3), Ok(()));
            assert_eq!(bounded_step(&mut exact, &mut None, inputs, t, 1e-3), Ok(()));
            assert_eq!(quick, exact, "step {k}");
            let bounds = kept.expect("kept");
            for (i, row) in quick.weights.iter().enumerate() {
                let sum: f64 = row[..quick.params.nodes].iter().map(|w| w.abs()).sum();
                assert!(
                    bounds[i] >= sum,
                    "step {k} joint {i}: {} < {sum}",
                    bounds[i]
                );
            }
        }
        assert_eq!(quick_steps, 1999);
        assert!(quick.weights[0][0] != 0.0);
    }

    /// A step after which a weight or an output would not be finite is refused with W kept.
    #[test]
    fn diverging_steps_are_refused_with_the_weights_kept() {
        // wide nodes: phi is about 1 wherever the inputs are
        let params = RbfParams {
            gamma: 1e308,
            widths: [1e3; CAPACITY],
            ..RbfParams::default()
        };
        let mut c = RbfSmc::new(params).unwrap();
        let mut bounds = None;
        // r = 0.2: W = 1e308 * 1e-3 * phi * 0.2, large but finite
        let still = (zero(), zero());
        assert_eq!(bounded_step(&mut c, &mut bounds, still, 0.0, 1e-3), Ok(()));
        assert!(c.weights[0][0] > 1e304);
        // r = 10.2 over a step of 1 s: W would overflow
        let before = c.clone();
        let fast = (zero(), Vector3::new(-10.0, 0.0, 0.0));
        let refused = bounded_step(&mut c, &mut bounds, fast, 1e-3, 1.0);
        assert_eq!(refused, Err(Divergence::Weights));
        assert_eq!(c, before);
        // finite weights whose sum overflows: r = 1, W_1j = 1e308 * phi_j each, 9 of them sum
        // past f64::MAX, so the outputs after the step would be infinite
        let mut n = RbfSmc::new(params).unwrap();
        let moving = (zero(), Vector3::new(-0.8, 0.0, 0.0));
        let refused = bounded_step(&mut n, &mut None, moving, 0.0, 1.0);
        assert_eq!(refused, Err(Divergence::Outputs));
        assert_eq!(n.weights, [[0.0; CAPACITY]; 3]);
        // a bad step size is the caller's error, with W kept
        let io = ControlInputs::default();
        for h in [0.0, f64::NAN] {
            let basis = [[1.0; CAPACITY]; 3];
            assert!(
                c.adapt_bounded(h, &zero(), &basis, &mut bounds, &io, h)
                    .is_err()
            );
        }
        assert_eq!(c, before);
    }
}
