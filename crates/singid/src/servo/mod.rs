//! A singularity-aware velocity servo: task twist in, joint rate out, every cycle
//! (THEORY.md §11).
//!
//! Away from singularities it is the exact inverse (`J⁻¹v`, or the minimum-norm rate when
//! `n > m`). Inside the band `σ_min ≤ band·σ_1` the command `v` is split into its regular part
//! `U_r U_rᵀ v`, always tracked by the well-conditioned pseudo-inverse, and its components
//! `δ_k = u_kᵀv` along the directions being lost, which first-order resolvers (the
//! pseudo-inverse, damped least squares) cannot realise at the singularity. Those are handled
//! by what the identification says of the singularity:
//!
//! - a fold (`A ≠ 0`): the component toward `f = sign(A)·u` by the second-order null motion
//!   `q̇ = N q̇_s`, `|q̇_s| = √(δ/(|A| τ))`, which builds the tool's speed along `f` to `δ` within
//!   the ramp time τ; the component toward `−f` is not amplified (the far side of a fold cannot
//!   be reached) and the step says `Blocked`;
//! - `A = 0` (self-motions, every wrist singularity of the common 6R arms, and cusps): a null
//!   motion in the sense that turns the lost direction away from the command, the tool at rest
//!   along it and the regular rows tracked, until the command lies in the range of J;
//! - near a self-motion but off its singular set (`σ_min > |A|·1 rad`): the regular rows
//!   tracked and the lost direction turned away from the command (`Turning`), so that the
//!   command lies in the range of J where the singularity is crossed;
//! - corank ≥ 2: the reachable cone (THEORY.md §7): a lost component inside it by a null rate
//!   its second-order map sends onto it, one outside it `Blocked`, a cone that is `{0}` to
//!   second order by the null motion that leaves the singularity fastest (`Fallback`).
//!
//! A first-order term `v_k δ_k σ_k / b²` (`b` the band's absolute width) joins the singular
//! components to the exact inverse at the band's edge, where the null motions' weight
//! `1 − (σ_k/b)²` has fallen to zero: the joint rate is continuous across the edge. Joint speeds
//! and accelerations are limited by scaling the whole rate (its direction kept), and no joint
//! is commanded past a position limit.
//!
//! For chains of up to 7 joints a step outside the band and in a corank-1 band runs on stack
//! arrays and allocates nothing on the heap; at corank ≥ 2 the SVD and the forms run on the
//! stack and the cone and its search on vectors allocated with the servo ([`Servo::step_into`]
//! says what still allocates).

mod corank;
mod cusp;
mod fixed;

use nalgebra::{DMatrix, DMatrixView, DVector};

use crate::analysis::{rounding_level, Tolerances};
use crate::error::{check_finite, check_positive, check_task_vector, Error, Result};
use crate::fibre::{follow_self_motion, within_limits, OnStack};
use crate::kinematics::{base_jacobian, check_overflow, Task};
use crate::model::Robot;
use crate::second_order::{symmetric_part, Derivatives};
use crate::svd::{canonical_sign, Svd};

/// Options of [`Servo`].
#[derive(Debug, Clone, PartialEq)]
pub struct ServoOptions {
    /// The task; `None` uses the robot's default task.
    pub task: Option<Task>,
    /// Width of the singular band relative to `σ_1`: inside `σ_min ≤ band·σ_1` the singular
    /// mechanisms blend in. In `(0, 1)`; default `2e-2` (a condition number of 50): near a
    /// self-motion the lost direction is turned away from the command across the band, and a
    /// wider band leaves more time for that; a wider one also takes in more second singular
    /// values (the UR5's at `q = 0` is `0.033 σ_1`), which then count as lost.
    pub band: f64,
    /// Time τ (seconds) in which the second-order motion builds the commanded speed along the
    /// lost direction; positive, default `0.1`.
    pub ramp_time: f64,
    /// The largest joint speed of the reconfiguration along a self-motion while the command is
    /// misaligned with the range of J (rad/s or m/s; the tool is at rest meanwhile, so it runs
    /// as fast as this allows); positive, default `3.0`. It slows as the command turns into the
    /// range. Also the cap on the joint-space speed (norm) of the other null motions.
    pub reconfiguration_speed: f64,
    /// Per-joint speed limits (length n, positive, `+∞` for none on that joint; rad/s, m/s);
    /// `None` takes the robot's [`Robot::velocity_limits`] (a URDF's `<limit velocity>`), and
    /// no limit where the robot has none.
    pub max_joint_speed: Option<Vec<f64>>,
    /// Per-joint acceleration limits (length n, positive, `+∞` for none on that joint),
    /// `None` for none.
    pub max_joint_acceleration: Option<Vec<f64>>,
    /// Whether the robot's joint position limits are respected (default true).
    pub position_limits: bool,
    /// Tolerances of the rank decision and the zero tolerance of `A`.
    pub tolerances: Tolerances,
}

impl Default for ServoOptions {
    fn default() -> Self {
        Self {
            task: None,
            band: 2e-2,
            ramp_time: 0.1,
            reconfiguration_speed: 3.0,
            max_joint_speed: None,
            max_joint_acceleration: None,
            position_limits: true,
            tolerances: Tolerances::default(),
        }
    }
}

/// `A` (unit null rate) under this fraction of the Hessian's scale counts as vanishing for the
/// servo: the second-order rate it would need is `√(1e3)` ≈ 30 times that of a typical fold.
pub const SERVO_A_RTOL: f64 = 1e-3;

/// Alignment `|uᵀv̂|` of the command with the lost direction under which a self-motion's
/// reconfiguration counts as done (the command's regular part fully tracked), and over which it
/// runs at full speed with the tool at rest.
const ALIGNED: f64 = 0.02;
const MISALIGNED: f64 = 0.1;

/// Over this fraction of the lost part realised by the first-order terms (off the singular
/// set, toward the band's edge) a step whose second-order reading is `Blocked` reports
/// `NearSingular`: the tool does move along the command.
const REALISED: f64 = 0.5;

/// `status`, read as `NearSingular` where it is `Blocked` but the first-order terms realise
/// over [`REALISED`] of the command's lost part (the fraction `realised`).
fn first_order_relabel(status: ServoStatus, realised: f64, sigma_ratio: f64) -> ServoStatus {
    if matches!(status, ServoStatus::Blocked { .. }) && realised > REALISED {
        ServoStatus::NearSingular { sigma_ratio }
    } else {
        status
    }
}

/// The distance along the null motion (rad, or m for a prismatic joint) past which the singular
/// set counts as far: a near-singular configuration is near a self-motion, not a fold, where
/// `σ_min` exceeds `|A|` times it ([`Servo::turning_rate`]).
const SELF_MOTION_REACH: f64 = 1.0;

/// `g₀` of [`Servo::turning_rate`] relative to the Hessian's scale times `‖q̇_r‖`: where the
/// lost direction turns more slowly than this along the null motion, the turning rate falls.
const TURNING_FLOOR: f64 = 0.05;

/// A regular part `q̇_r` under `TIE_RTOL·ε‖v‖/σ_min` is the rounding of a command along u
/// ([`Servo::turning_rate`]).
const TIE_RTOL: f64 = 64.0;

/// The rate along the null motion that turns u away from the command
/// ([`Servo::turning_rate`]).
enum Turn {
    /// Along the null basis' column as it is.
    Rate(f64),
    /// Either sense turns u alike: this rate (non-negative), the sense chosen by
    /// [`Servo::continue_sign`].
    Tie(f64),
}

/// `0` under `lo`, `1` over `hi`, the cubic smoothstep between.
fn smoothstep(x: f64, lo: f64, hi: f64) -> f64 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// At corank ≥ 2, a functional certifying that the command lies outside the reachable cone
/// ([`ReachableCone::certifies_outside`]), kept between cycles: each cycle checks it on its own
/// cone (one Cholesky factorisation) before searching the cone, and where it holds the verdict
/// is the search's, outside.
///
/// [`ReachableCone::certifies_outside`]: crate::ReachableCone::certifies_outside
/// [`ReachableCone::separating_functional`]: crate::ReachableCone::separating_functional
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Separation {
    /// None looked for since the last verdict other than outside.
    Unknown,
    /// A functional certified the last outside verdict (kept in the corank ≥ 2 step's
    /// vectors, task space, length m).
    Certified,
    /// Looked for after an outside verdict and not found
    /// ([`ReachableCone::separating_functional`]): not looked for again until the verdict
    /// changes.
    NotFound,
}

/// A corank-1 band at one configuration, as the SVD or the stack step found it (borrowed:
/// stack arrays or the SVD's vectors).
struct Line<'a> {
    /// The lost direction `u` (unit, length m; either sign).
    u: &'a [f64],
    /// `σ_min`.
    sigma_min: f64,
    /// `σ_min / σ_1`.
    sigma_ratio: f64,
    /// The band's absolute width `b`.
    band: f64,
    /// The exact rate of the command's regular part, `Σ_{i<m} v_i u_iᵀ v / σ_i` (length n).
    regular: &'a [f64],
    /// `J_tᵀ u = σ_min v_m` (length n).
    lost_rate: &'a [f64],
}

/// A band of corank ≥ 2 at one configuration: the SVD of the task Jacobian (m × n), borrowed
/// from the full SVD or the stack step's, and the band.
struct Factors<'a> {
    /// Left singular vectors (m × m).
    u: DMatrixView<'a, f64>,
    /// Singular values, non-increasing (length m).
    sigma: &'a [f64],
    /// Right singular vectors (n × n).
    v: DMatrixView<'a, f64>,
    /// The band's absolute width `b`.
    band: f64,
    /// The number of singular values under `b` (at least 2).
    lost: usize,
}

/// The null motions of a corank-1 band: a basis of them and the eigen-decomposition of `A` on
/// it. `S` stores the column-major matrices (entry `(i, c)` of an `r`-row matrix at
/// `[c·r + i]`): a stack array `[f64; 49]` for chains of up to 7 joints, a `Vec` on the general
/// path.
struct NullTerms<S> {
    /// Joints n.
    n: usize,
    /// Dimension p of the null space (`n − m + 1`).
    p: usize,
    /// Orthonormal basis (n × p) of the null space of the regular rows.
    basis: S,
    /// `A = basisᵀ Θ_sym basis` (p × p) for the lost direction, diagonalised: its diagonal
    /// holds the eigenvalues.
    eigenvalues: S,
    /// The eigenvectors of `A` (p × p, column `i` for eigenvalue `i`).
    eigenvectors: S,
    /// The Hessian's scale ([`Derivatives::hessian_scale`]).
    hessian_scale: f64,
    /// `g = ∂δ/∂s = −xᵀ Θ q̇_r` along the basis' first column x: how the command's lost
    /// component `δ = uᵀv` changes along that null motion (`Θ_kj = uᵀ ∂J_j/∂q_k`, `q̇_r` the
    /// regular part's rate; the derivative of the smallest singular pair, to first order in
    /// `σ_min/σ_i`).
    slope: f64,
}

impl<S: AsRef<[f64]> + AsMut<[f64]>> NullTerms<S> {
    /// The terms from the basis (n × p), `A` on it (p × p, symmetric) and `Θ q̇_r` (length n);
    /// `scratch` (at least p² entries) becomes the eigenvectors.
    fn new(n: usize, p: usize, basis: S, form: S, scratch: S, hessian_scale: f64, turning: &[f64]) -> Self {
        let slope = -dot(&basis.as_ref()[..n], &turning[..n]);
        let (mut eigenvalues, mut eigenvectors) = (form, scratch);
        crate::eigen::symmetric_eigen_in_place(eigenvalues.as_mut(), eigenvectors.as_mut(), p);
        Self {
            n,
            p,
            basis,
            eigenvalues,
            eigenvectors,
            hessian_scale,
            slope,
        }
    }

    /// Eigenvalue `i` of `A`.
    fn eigenvalue(&self, i: usize) -> f64 {
        self.eigenvalues.as_ref()[i * self.p + i]
    }

    /// The null motion of eigenvector `i`, `basis · x_i` (a unit joint rate), into `out`
    /// (length n).
    fn motion(&self, i: usize, out: &mut [f64]) {
        let (basis, x) = (self.basis.as_ref(), self.eigenvectors.as_ref());
        for (r, o) in out.iter_mut().enumerate().take(self.n) {
            *o = (0..self.p)
                .map(|c| basis[c * self.n + r] * x[i * self.p + c])
                .sum();
        }
    }
}

/// The unit null motion (length n, into `out`) of the eigenvalue of `A` of smallest `|λ|` (the
/// first of equals): the least-curved null direction.
fn least_curved<S: AsRef<[f64]> + AsMut<[f64]>>(null: &NullTerms<S>, out: &mut [f64]) {
    let least = (0..null.p).fold(0, |best, i| {
        if null.eigenvalue(i).abs() < null.eigenvalue(best).abs() {
            i
        } else {
            best
        }
    });
    null.motion(least, out);
    let length = norm(out);
    for x in out.iter_mut() {
        *x /= length;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `a ← s·a`.
fn scale(a: &mut [f64], s: f64) {
    for x in a {
        *x *= s;
    }
}

/// A task-space vector (length m ≤ 6, the task's rows of `[v; ω]`) held inline: a status
/// carries one without touching the heap.
#[derive(Clone, Copy)]
pub struct TaskVector {
    values: [f64; 6],
    len: usize,
}

impl TaskVector {
    /// The vector of `values` (at most 6).
    ///
    /// # Panics
    /// For more than 6 values.
    #[must_use]
    pub fn from_slice(values: &[f64]) -> Self {
        let mut inline = [0.0; 6];
        inline[..values.len()].copy_from_slice(values);
        Self {
            values: inline,
            len: values.len(),
        }
    }

    /// `scale · values`.
    fn scaled(values: &[f64], scale: f64) -> Self {
        let mut out = Self::from_slice(values);
        for x in &mut out.values[..out.len] {
            *x *= scale;
        }
        out
    }

    /// The entries (length m).
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// As a nalgebra vector (allocates).
    #[must_use]
    pub fn to_dvector(&self) -> DVector<f64> {
        DVector::from_column_slice(self.as_slice())
    }
}

impl PartialEq for TaskVector {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl std::fmt::Debug for TaskVector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.as_slice().fmt(f)
    }
}

impl std::ops::Deref for TaskVector {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        self.as_slice()
    }
}

/// Why a step fell back to the null motion that leaves the singularity fastest
/// ([`ServoStatus::Fallback`]); its `Display` is the explanation the Python binding reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallbackReason {
    /// At corank `corank` (≥ 2) the lost part of the command is on the boundary of the
    /// reachable cone, or the cone is `{0}` at second order.
    ConeUndecided {
        /// The number of lost directions.
        corank: usize,
    },
}

impl std::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::ConeUndecided { corank } => write!(
                f,
                "corank {corank}: the lost part of the command is on the boundary of the \
                 reachable cone or the cone is {{0}} at second order; moving along the null \
                 motion that leaves the singularity fastest"
            ),
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub enum ServoStatus {
    /// Outside the singular band: the exact inverse.
    Tracking,
    /// Inside the band, the command's component along the lost directions is under 2 % of it,
    /// or the first-order term realises over half of a component that second order cannot:
    /// the regular part tracked, the lost part by the first-order term alone.
    NearSingular {
        /// `σ_min / σ_1`.
        sigma_ratio: f64,
    },
    /// Leaving along a lost direction by a null motion.
    Escaping {
        /// The task direction being realised (unit, length m).
        direction: TaskVector,
        /// 2 for the second-order motion of a fold or a corank ≥ 2 cone, 3 for the walk along
        /// the fibre out of a cusp.
        order: u8,
        /// `σ_min / σ_1`.
        sigma_ratio: f64,
    },
    /// `A = 0` (a self-motion, or a cusp): moving along the null motion that turns the lost
    /// direction away from the command, the tool at rest along it.
    Reconfiguring {
        /// `|uᵀv̂|`: the command's alignment with the lost direction, 0 when it is in the range.
        alignment: f64,
        /// `σ_min / σ_1`.
        sigma_ratio: f64,
    },
    /// Near a self-motion but off its singular set: the regular part tracked, the lost
    /// direction turned away from the command along the near-self-motion, so that the command
    /// lies in the range of J where the singularity is crossed.
    Turning {
        /// `|uᵀv̂|`: the command's alignment with the lost direction.
        alignment: f64,
        /// `σ_min / σ_1`.
        sigma_ratio: f64,
    },
    /// The command's component along `direction` (unit, length m) cannot be realised here (the
    /// far side of a fold, outside a corank ≥ 2 cone) and is not amplified; the rest is
    /// tracked. Where the first-order terms realise over half of it (off the singular set,
    /// toward the band's edge) the step says `NearSingular` instead.
    Blocked {
        /// The direction that cannot be taken (unit, length m).
        direction: TaskVector,
        /// `σ_min / σ_1`.
        sigma_ratio: f64,
    },
    /// No second-order way decides the lost component (a corank ≥ 2 cone that is `{0}`, or a
    /// direction on its boundary): the null motion that leaves the singularity fastest.
    Fallback {
        /// Why.
        reason: FallbackReason,
    },
}

impl ServoStatus {
    /// `"tracking"`, `"near_singular"`, `"escaping"`, `"reconfiguring"`, `"turning"`,
    /// `"blocked"` or `"fallback"`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Tracking => "tracking",
            Self::NearSingular { .. } => "near_singular",
            Self::Escaping { .. } => "escaping",
            Self::Reconfiguring { .. } => "reconfiguring",
            Self::Turning { .. } => "turning",
            Self::Blocked { .. } => "blocked",
            Self::Fallback { .. } => "fallback",
        }
    }
}

/// The result of one [`Servo::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct ServoStep {
    /// Joint rate (length n; rad/s, m/s).
    pub qdot: DVector<f64>,
    /// What the resolver did.
    pub status: ServoStatus,
    /// The factor (≤ 1) by which the joint speed and acceleration limits scaled the rate.
    pub limit_scale: f64,
    /// The joint whose position limit stopped the rate, if one did.
    pub joint_limit: Option<usize>,
}

/// A servo for one robot and task; it keeps the previous rate (for acceleration limits and the
/// continuity of the null motion's sign).
#[derive(Debug, Clone)]
pub struct Servo {
    robot: Robot,
    rows: Vec<usize>,
    options: ServoOptions,
    /// The speed limits in force: the options', else the robot's velocity limits (`+∞` where
    /// a joint has none), `None` where neither gives one.
    speed_limits: Option<Vec<f64>>,
    /// The stack step outside the band and in a corank-1 band (chains of up to 7 joints).
    stack: fixed::Stack,
    /// What the last step's stack step found: after a band of corank ≥ 2 the next one takes
    /// the SVD first ([`fixed::Stack::step`]).
    found: fixed::Found,
    /// The previous step's rate (length n), meaningful while `moving`.
    previous: Vec<f64>,
    /// Whether a step has been taken since construction or [`Servo::reset`].
    moving: bool,
    /// The previous null motion's direction (unit, length n), kept in place (no allocation per
    /// step); meaningful while `null_sign_known`.
    null_sign: Vec<f64>,
    null_sign_known: bool,
    /// At corank ≥ 2, what the last cycle's search left for a command outside the cone.
    separation: Separation,
    /// The corank ≥ 2 step's cone and vectors, one for each number of lost directions
    /// (2 … m), with the last inside verdict's null coordinates.
    cone_work: Vec<corank::ConeWork>,
    /// While reconfiguring along a self-motion: whether a way was found (`follow_self_motion`).
    reconfiguring: Option<bool>,
    /// The walk along a cusp's fibre (`A = 0`, `κ ≠ 0`), meaningful while `leaving_cusp`.
    cusp: cusp::CuspWalk,
    leaving_cusp: bool,
}

fn per_joint(name: &str, values: Option<&Vec<f64>>, n: usize) -> Result<()> {
    let Some(values) = values else {
        return Ok(());
    };
    if values.len() != n {
        return Err(Error::Shape {
            what: name.into(),
            expected: format!("({n},) (one per joint)"),
            got: format!("({},)", values.len()),
        });
    }
    for (i, &v) in values.iter().enumerate() {
        // +∞: no limit on that joint.
        if v.is_nan() || v <= 0.0 {
            return Err(Error::InvalidParameter {
                name: format!("{name}[{i}]"),
                reason: format!("{v} must be positive"),
            });
        }
    }
    Ok(())
}

impl Servo {
    /// A servo for `robot` with `options`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a band outside `(0, 1)`, a non-positive ramp time or
    /// reconfiguration speed, limits that are not positive (or NaN), bad tolerances or a task with more rows than
    /// joints; [`Error::Shape`] for limits of the wrong length.
    pub fn new(robot: &Robot, options: ServoOptions) -> Result<Self> {
        let n = robot.dof();
        options.tolerances.validate()?;
        if !(options.band.is_finite() && options.band > 0.0 && options.band < 1.0) {
            return Err(Error::InvalidParameter {
                name: "band".into(),
                reason: format!("{} is outside (0, 1)", options.band),
            });
        }
        check_positive("ramp_time", options.ramp_time)?;
        check_positive("reconfiguration_speed", options.reconfiguration_speed)?;
        per_joint("max_joint_speed", options.max_joint_speed.as_ref(), n)?;
        per_joint(
            "max_joint_acceleration",
            options.max_joint_acceleration.as_ref(),
            n,
        )?;
        let rows = options.task.as_ref().unwrap_or(robot.task()).rows()?;
        if rows.len() > n {
            return Err(Error::InvalidParameter {
                name: "task".into(),
                reason: format!("the task has {} rows but the robot only {n} joints", rows.len()),
            });
        }
        let speed_limits = options.max_joint_speed.clone().or_else(|| {
            let known = robot.velocity_limits();
            known
                .iter()
                .any(Option::is_some)
                .then(|| known.iter().map(|l| l.unwrap_or(f64::INFINITY)).collect())
        });
        let cone_work = corank::ConeWork::for_task(rows.len(), n);
        Ok(Self {
            speed_limits,
            stack: fixed::Stack::new(robot, &rows),
            robot: robot.clone(),
            rows,
            options,
            previous: vec![0.0; n],
            moving: false,
            null_sign: vec![0.0; n],
            null_sign_known: false,
            separation: Separation::Unknown,
            cone_work,
            found: fixed::Found::General,
            reconfiguring: None,
            cusp: cusp::CuspWalk::with_capacity(n),
            leaving_cusp: false,
        })
    }

    /// The task rows the twist is given in.
    #[must_use]
    pub fn task_rows(&self) -> &[usize] {
        &self.rows
    }

    /// The options.
    #[must_use]
    pub fn options(&self) -> &ServoOptions {
        &self.options
    }

    /// The joint speed limits in force (length n, `+∞` where a joint has none):
    /// [`ServoOptions::max_joint_speed`], else the robot's [`Robot::velocity_limits`]; `None`
    /// where neither gives one.
    #[must_use]
    pub fn max_joint_speed(&self) -> Option<&[f64]> {
        self.speed_limits.as_deref()
    }

    /// Forgets the previous rate and the null motion's sign (a new motion starts from rest).
    pub fn reset(&mut self) {
        self.moving = false;
        self.found = fixed::Found::General;
        self.forget_null_motion();
    }

    /// The joint rate for the task twist `twist` (length m, the task's rows of `[v; ω]` in the
    /// base frame) at `q`, for a cycle of `dt` seconds.
    ///
    /// ```
    /// use singid::{catalog, servo::{Servo, ServoOptions}};
    /// let robot = catalog::ur5();
    /// let mut servo = Servo::new(&robot, ServoOptions::default())?;
    /// // Stretched elbow (θ₃ = 0): the pseudo-inverse cannot move the tool inward; the servo can.
    /// let step = servo.step(&[0.3, -1.0, 0.0, 0.4, 1.1, 0.2], &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.002)?;
    /// assert_eq!(step.qdot.len(), 6);
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] / [`Error::NonFinite`] for a bad `q` or `twist`,
    /// [`Error::InvalidParameter`] for a non-positive or non-finite `dt`; the errors of the
    /// kinematics; [`Error::NonFinite`] naming the joint rate where a twist of finite entries
    /// is too large for its rate to be represented.
    pub fn step(&mut self, q: &[f64], twist: &[f64], dt: f64) -> Result<ServoStep> {
        let mut qdot = vec![0.0; self.robot.dof()];
        let (status, limit_scale, joint_limit) = self.step_into(q, twist, dt, &mut qdot)?;
        Ok(ServoStep {
            qdot: DVector::from_vec(qdot),
            status,
            limit_scale,
            joint_limit,
        })
    }

    /// [`Servo::step`] writing the joint rate into `qdot` (length n); returns the status, the
    /// limits' scale and the joint whose position limit stopped the rate.
    ///
    /// For chains of up to 7 joints a step allocates nothing on the heap, outside the singular
    /// band and in a corank-1 band alike (tracking, near-singular, escaping, blocked, and
    /// reconfiguring along a self-motion, its planning step included: the cubic coefficient `κ`
    /// and the walk of [`crate::fibre::follow_self_motion`]): it runs on stack arrays, and the
    /// status carries its direction inline ([`TaskVector`]). What may still allocate:
    /// - corank ≥ 2, only where the search of the reachable cone looks beside the zeros of its
    ///   quadratic map (fewer lost directions than null coordinates, and none of the searched
    ///   points reaching the command). The SVD and the forms run on the stack, and the cone,
    ///   the search, the certificate and the ellipsoid method that looks for one on vectors
    ///   allocated with the servo, one set for each number of lost directions;
    /// - chains of more than 7 joints (the full SVD at every step);
    /// - the configurations the stack step leaves to the full SVD: within a relative `1e-6` of
    ///   the band's edge, a task Jacobian numerically zero (a one-row task in the band), entries
    ///   too large for the fixed-size chain.
    ///
    /// # Errors
    /// As [`Servo::step`], and [`Error::Shape`] for a `qdot` of the wrong length.
    pub fn step_into(
        &mut self,
        q: &[f64],
        twist: &[f64],
        dt: f64,
        qdot: &mut [f64],
    ) -> Result<(ServoStatus, f64, Option<usize>)> {
        let n = self.robot.dof();
        let m = self.rows.len();
        self.robot.check_q(q)?;
        check_task_vector("twist", twist, m)?;
        check_positive("dt", dt)?;
        if qdot.len() != n {
            return Err(Error::Shape {
                what: "qdot".into(),
                expected: format!("({n},)"),
                got: format!("({},)", qdot.len()),
            });
        }
        // Outside the band (the common case) and in a corank-1 band, the stack step; elsewhere,
        // or for longer chains, the full SVD decides.
        let cone_first = self.found == fixed::Found::Cone;
        let fixed = self.stack.step(q, twist, self.options.band, cone_first, qdot);
        self.found = fixed.found();
        let status = match fixed {
            fixed::Fixed::Regular => {
                self.forget_null_motion();
                ServoStatus::Tracking
            }
            fixed::Fixed::Line(terms) => {
                self.separation = Separation::Unknown;
                let line = Line {
                    u: &terms.u[..m],
                    sigma_min: terms.sigma_min,
                    sigma_ratio: terms.sigma_min / terms.sigma_max.max(f64::MIN_POSITIVE),
                    band: terms.band,
                    regular: &terms.regular[..n],
                    lost_rate: &terms.lost_rate[..n],
                };
                let p = terms.null_dim;
                self.line(
                    q,
                    twist,
                    &line,
                    |_, _| {
                        // Column-major copies of the stack step's row-indexed arrays.
                        let (mut basis, mut form) = ([0.0; 49], [0.0; 49]);
                        for c in 0..p {
                            for i in 0..n {
                                basis[c * n + i] = terms.null_basis[i][c];
                            }
                            for a in 0..p {
                                form[c * p + a] = terms.form[a][c];
                            }
                        }
                        Ok(NullTerms::new(
                            n,
                            p,
                            basis,
                            form,
                            [0.0; 49],
                            terms.hessian_scale,
                            &terms.turning,
                        ))
                    },
                    qdot,
                )?
            }
            fixed::Fixed::Cone(terms) => {
                let factors = Factors {
                    u: DMatrixView::from_slice(terms.svd.u_matrix(), m, m),
                    sigma: &terms.svd.sigma[..m],
                    v: DMatrixView::from_slice(terms.svd.v_matrix(), n, n),
                    band: terms.band,
                    lost: terms.lost,
                };
                let forms = |servo: &Self, out: &mut [DMatrix<f64>]| Ok(servo.stack.cone_forms(&terms, out));
                self.cone(q, &factors, twist, forms, qdot)?
            }
            fixed::Fixed::General => {
                let state = self.robot.local_chain_state(q)?;
                let jacobian6 = base_jacobian(&self.robot, &state);
                check_overflow("Jacobian", jacobian6.as_slice())?;
                let jacobian = DMatrix::from_fn(m, n, |i, j| jacobian6[(self.rows[i], j)]);
                let svd = Svd::new(&jacobian)?;
                let rounding = rounding_level(jacobian6.norm(), state.extent());
                self.resolve(q, rounding, &svd, &DVector::from_column_slice(twist), qdot)?
            }
        };
        // A twist of finite entries can still be too large for its rate (1e300 m/s over a
        // singular value under 1): an error, not a rate of infinities.
        check_finite(
            "joint rate (the twist is too large for f64 at this configuration)",
            qdot,
        )?;
        let (scale, limit) = self.limit(q, qdot, dt);
        self.previous.copy_from_slice(qdot);
        self.moving = true;
        Ok((status, scale, limit))
    }

    /// Forgets the null motion's sign, the cone's start and certificate, the reconfiguration
    /// plan and the cusp's walk (outside the band, or on a reset).
    fn forget_null_motion(&mut self) {
        self.null_sign_known = false;
        for work in &mut self.cone_work {
            work.forget_start();
        }
        self.separation = Separation::Unknown;
        self.reconfiguring = None;
        self.leaving_cusp = false;
    }

    /// The general path (a full SVD): writes the unlimited joint rate into `out` (length n) and
    /// returns the status. A band goes through the same law as the stack step: [`Servo::line`]
    /// at corank 1, [`Servo::cone`] beyond.
    fn resolve(
        &mut self,
        q: &[f64],
        rounding: f64,
        svd: &Svd,
        v: &DVector<f64>,
        out: &mut [f64],
    ) -> Result<ServoStatus> {
        let (m, n) = (self.rows.len(), self.robot.dof());
        let sigma1 = svd.sigma_max();
        let band = (self.options.band * sigma1).max(rounding);
        let lost = svd.sigma.iter().filter(|&&s| s <= band).count();
        if lost >= 2 {
            let factors = Factors {
                u: svd.u.as_view(),
                sigma: svd.sigma.as_slice(),
                v: svd.v.as_view(),
                band,
                lost,
            };
            let forms = |servo: &Self, out: &mut [DMatrix<f64>]| {
                let derivatives = Derivatives::new(&servo.robot, q, servo.rows.clone())?;
                let null_basis = svd.v.columns(m - lost, n - m + lost).into_owned();
                for (form, i) in out.iter_mut().zip(m - lost..m) {
                    let theta = symmetric_part(&derivatives.theta(&svd.u.column(i).into_owned()));
                    form.copy_from(&(null_basis.transpose() * theta * &null_basis));
                }
                Ok(derivatives.hessian_scale())
            };
            return self.cone(q, &factors, v.as_slice(), forms, out);
        }
        let mut regular = DVector::zeros(n);
        // The regular part, exact.
        for i in 0..m - lost {
            regular += svd.v.column(i) * (svd.u.column(i).dot(v) / svd.sigma[i]);
        }
        if lost == 0 {
            self.forget_null_motion();
            out.copy_from_slice(regular.as_slice());
            return Ok(ServoStatus::Tracking);
        }
        let sigma_ratio = svd.sigma_min() / sigma1.max(f64::MIN_POSITIVE);
        self.separation = Separation::Unknown;
        let u = svd.u.column(m - 1).into_owned();
        let lost_rate = svd.v.column(m - 1) * svd.sigma[m - 1];
        let line = Line {
            u: u.as_slice(),
            sigma_min: svd.sigma[m - 1],
            sigma_ratio,
            band,
            regular: regular.as_slice(),
            lost_rate: lost_rate.as_slice(),
        };
        self.line(
            q,
            v.as_slice(),
            &line,
            |robot, rows| {
                let derivatives = Derivatives::new(robot, q, rows.to_vec())?;
                // The null space of the regular rows: v_m … v_n.
                let p = n - m + 1;
                let basis = svd.v.columns(m - 1, p).into_owned();
                let theta = derivatives.theta(&u);
                let turning = &theta * &regular;
                let form = basis.transpose() * symmetric_part(&theta) * &basis;
                Ok(NullTerms::new(
                    n,
                    p,
                    basis.as_slice().to_vec(),
                    form.as_slice().to_vec(),
                    vec![0.0; p * p],
                    derivatives.hessian_scale(),
                    turning.as_slice(),
                ))
            },
            out,
        )
    }

    /// The law of a corank-1 band (`line`), shared by the stack step and the general path:
    /// writes the unlimited rate for the command `v` (length m) into `out` (length n) and
    /// returns the status; `null_terms` gives the null space and `A` on it where the command
    /// has a lost component to realise. Allocates nothing itself for chains of up to 7 joints,
    /// beyond what `null_terms` does.
    fn line<S: AsRef<[f64]> + AsMut<[f64]>>(
        &mut self,
        q: &[f64],
        v: &[f64],
        line: &Line<'_>,
        null_terms: impl FnOnce(&Robot, &[usize]) -> Result<NullTerms<S>>,
        out: &mut [f64],
    ) -> Result<ServoStatus> {
        let delta = dot(line.u, v);
        let v_norm = norm(v);
        // The first-order term of the lost direction, `v_m δ σ_m / b²`, joining the exact
        // inverse at the edge.
        let first_order = delta / (line.band * line.band);
        // Weight of the null motions: 1 at the singularity, 0 at the band's edge.
        let weight = 1.0 - (line.sigma_min / line.band).powi(2);
        let sigma_ratio = line.sigma_ratio;
        let null = null_terms(&self.robot, &self.rows)?;
        if let Some(turn) = self.turning_rate(line, delta, v_norm, &null) {
            // Near a self-motion: the regular rows tracked, u turned away from the command.
            out.copy_from_slice(&null.basis.as_ref()[..null.n]);
            let rate = match turn {
                Turn::Rate(rate) => rate,
                Turn::Tie(rate) => {
                    self.continue_sign(q, out);
                    rate
                }
            };
            for ((o, r), l) in out.iter_mut().zip(line.regular).zip(line.lost_rate) {
                *o = r + l * first_order + *o * rate * weight;
            }
            let alignment = if v_norm > 0.0 { delta.abs() / v_norm } else { 0.0 };
            return Ok(ServoStatus::Turning {
                alignment,
                sigma_ratio,
            });
        }
        if delta.abs() <= ALIGNED * v_norm || v_norm == 0.0 {
            for ((o, r), l) in out.iter_mut().zip(line.regular).zip(line.lost_rate) {
                *o = r + l * first_order;
            }
            return Ok(ServoStatus::NearSingular { sigma_ratio });
        }
        // The null motion (unweighted) into `out`.
        let status = self.corank_one(q, line.u, delta, v, &null, sigma_ratio, out);
        // While reconfiguring along a self-motion the tool is held at rest: the command's
        // regular part (which, with u misaligned, is not along the command) is let in only as
        // the command turns into the range of J.
        if !matches!(status, ServoStatus::Reconfiguring { .. })
            && !matches!(status, ServoStatus::Blocked { .. })
        {
            self.reconfiguring = None;
        }
        let gain = match &status {
            ServoStatus::Reconfiguring { alignment, .. } => {
                1.0 - weight * smoothstep(*alignment, ALIGNED, MISALIGNED)
            }
            _ => 1.0,
        };
        for ((o, r), l) in out.iter_mut().zip(line.regular).zip(line.lost_rate) {
            *o = r * gain + l * first_order + *o * weight;
        }
        // Off the singular set the first-order term realises `(σ_min/b)²` of the lost part.
        let realised = (line.sigma_min / line.band).powi(2);
        Ok(first_order_relabel(status, realised, sigma_ratio))
    }

    /// Near a self-motion off its singular set, the rate along the null motion (`null`'s basis
    /// column, unit) that turns the lost direction away from the command; `None` elsewhere.
    ///
    /// Not while a reconfiguration entered on the singular set runs (it holds until the band is
    /// left or another law takes over). Near a self-motion means: one null motion x (`p = 1`),
    /// `σ_min` over the rank tolerance,
    /// and the singular set farther than [`SELF_MOTION_REACH`] along x (`σ_min > |A|·reach`,
    /// `σ_min ≈ |A| s` at a fold). There, realising `δ = uᵀv` at first order (`δ/σ_min` along
    /// x) turns u toward the command and needs ever larger rates as `σ_min → 0`; instead
    /// `δ` is zeroed in about the ramp time τ, at `−δ g/((g² + g₀²) τ)` with
    /// `g = ∂δ/∂s = −xᵀ Θ q̇_r` and `g₀ = TURNING_FLOOR·h·‖q̇_r‖` (h the Hessian's scale),
    /// capped at the reconfiguration speed (largest joint rate) and faded in over a decade past
    /// the rank tolerance, so that the command lies in the range of J where the singularity is
    /// crossed.
    ///
    /// Where the command `v` (norm `v_norm`) has no regular part beyond rounding
    /// (`‖q̇_r‖ ≤ TIE_RTOL·ε‖v‖/σ_min`: `v` along u, `δ` at its extreme along x), both senses
    /// turn u alike and `g` is rounding: a [`Turn::Tie`] at the capped rate, whose sense the
    /// caller takes from the limits and the previous step.
    fn turning_rate<S: AsRef<[f64]> + AsMut<[f64]>>(
        &self,
        line: &Line<'_>,
        delta: f64,
        v_norm: f64,
        null: &NullTerms<S>,
    ) -> Option<Turn> {
        if null.p != 1
            || self.reconfiguring.is_some()
            || line.sigma_ratio <= self.options.tolerances.rank_rtol
            || null.eigenvalue(0).abs() * SELF_MOTION_REACH >= line.sigma_min
        {
            return None;
        }
        let x = &null.basis.as_ref()[..null.n];
        let g = null.slope;
        let largest = x.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let cap = self.options.reconfiguration_speed / largest;
        // Faded in over a decade past the rank tolerance, where the singular set's own law
        // takes over.
        let rank = self.options.tolerances.rank_rtol;
        let fade = smoothstep(line.sigma_ratio, rank, 10.0 * rank);
        let regular = norm(line.regular);
        if delta != 0.0 && regular <= TIE_RTOL * f64::EPSILON * v_norm / line.sigma_min {
            return Some(Turn::Tie(cap * fade));
        }
        let floor = TURNING_FLOOR * null.hessian_scale * regular;
        let denominator = (g * g + floor * floor) * self.options.ramp_time;
        if denominator <= 0.0 || !denominator.is_finite() {
            return Some(Turn::Rate(0.0));
        }
        Some(Turn::Rate((-delta * g / denominator).clamp(-cap, cap) * fade))
    }

    /// The null motion of a corank-1 band (unweighted, into `out`, length n) and the status,
    /// for the lost direction `u` (length m), `δ = uᵀv` and the command `v` (length m).
    #[allow(clippy::too_many_arguments)]
    fn corank_one<S: AsRef<[f64]> + AsMut<[f64]>>(
        &mut self,
        q: &[f64],
        u: &[f64],
        delta: f64,
        v: &[f64],
        null: &NullTerms<S>,
        sigma_ratio: f64,
        out: &mut [f64],
    ) -> ServoStatus {
        let zero = SERVO_A_RTOL * null.hessian_scale;
        let toward = TaskVector::scaled(u, delta.signum());
        // Second order: the eigenvector whose eigenvalue has the sign of δ, the largest.
        let best = (0..null.p)
            .map(|i| (i, null.eigenvalue(i)))
            .filter(|&(_, l)| l.abs() > zero && l * delta > 0.0)
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if let Some((i, lambda)) = best {
            null.motion(i, out);
            // The second-order rate grows as |A| falls toward the threshold under which A counts
            // as vanishing: it is capped at the reconfiguration speed and faded out over the last
            // factor of four, so that the rate stays bounded and continuous at that threshold.
            let fade = smoothstep(lambda.abs(), zero, 4.0 * zero);
            let mut speed = (delta.abs() / (lambda.abs() * self.options.ramp_time))
                .sqrt()
                .min(self.options.reconfiguration_speed)
                * fade;
            self.continue_sign(q, out);
            // Leaving a cusp, `A ≈ κ s` grows from zero with the sign of δ: the walk's rate
            // hands over to the fold's as `A` clears its threshold.
            if self.leaving_cusp {
                let (ramp, cap) = (self.options.ramp_time, self.options.reconfiguration_speed);
                speed += (1.0 - fade) * self.cusp.speed_along(q, u, out, v, ramp, cap);
                if speed < 0.0 {
                    scale(&mut self.null_sign, -1.0);
                }
            }
            scale(out, speed);
            return ServoStatus::Escaping {
                direction: toward,
                order: 2,
                sigma_ratio,
            };
        }
        // Next to a cusp being left, `A` is small and the walk decides.
        let within_cusp = self.leaving_cusp && (0..null.p).all(|i| null.eigenvalue(i).abs() <= 4.0 * zero);
        if (0..null.p).any(|i| null.eigenvalue(i).abs() > zero) && !within_cusp {
            // A definite with the other sign: the far side of a fold.
            self.null_sign_known = false;
            out.fill(0.0);
            return ServoStatus::Blocked {
                direction: toward,
                sigma_ratio,
            };
        }
        // A = 0 (or next to a cusp being left). A cusp (κ ≠ 0, THEORY.md §6): both sides are
        // open along the fibre, at third order. It is read only where the configuration is
        // singular by the rank tolerance: off the singular set `κ` is not that of a singular
        // point (next to a self-motion it grows with σ_min).
        least_curved(null, out);
        if !self.leaving_cusp
            && self.reconfiguring.is_none()
            && sigma_ratio <= self.options.tolerances.rank_rtol
        {
            let m = self.rows.len();
            self.leaving_cusp = if let Some(cubic) = self.stack.cubic(q, out) {
                // On the stack (chains of up to 7 joints).
                let length = norm(out);
                let mut unit = [0.0; 7];
                for (x, d) in unit.iter_mut().zip(out.iter()) {
                    *x = d / length;
                }
                self.cusp.begin(&cubic, m, q, &unit[..out.len()], zero)
            } else {
                cusp::dynamic_cubic(&self.robot, &self.rows, q, out)
                    .is_ok_and(|(cubic, dir)| self.cusp.begin(&cubic, m, q, dir.as_slice(), zero))
            };
        }
        if self.leaving_cusp {
            let (ramp, cap) = (self.options.ramp_time, self.options.reconfiguration_speed);
            let speed = self.cusp.speed_along(q, u, out, v, ramp, cap);
            for (sign, x) in self.null_sign.iter_mut().zip(out.iter()) {
                *sign = x * speed.signum();
            }
            self.null_sign_known = true;
            scale(out, speed);
            return ServoStatus::Escaping {
                direction: toward,
                order: 3,
                sigma_ratio,
            };
        }
        self.self_motion(q, u, v, toward, sigma_ratio, out)
    }

    /// The `A = 0` case of [`Servo::corank_one`] for a self-motion: turn u away from the
    /// command along it (the least-curved null direction, in `out` on entry), the null motion
    /// into `out`. On
    /// entering, the way is planned: the shorter walk along the self-motion after which the
    /// command lies in the range of J (`follow_self_motion`'s walk, on the stack for chains of
    /// up to 7 joints); its starting sense is kept by continuity. Where no walk gets there, the
    /// lost part is blocked.
    fn self_motion(
        &mut self,
        q: &[f64],
        u: &[f64],
        v: &[f64],
        toward: TaskVector,
        sigma_ratio: f64,
        out: &mut [f64],
    ) -> ServoStatus {
        let v_norm = norm(v);
        let alignment = u.iter().zip(v).map(|(a, b)| a * (b / v_norm)).sum::<f64>().abs();
        if self.reconfiguring.is_none() {
            // The command's unit direction, on the stack (a task has at most 6 rows).
            let mut unit = [0.0; 6];
            for (x, y) in unit.iter_mut().zip(v) {
                *x = y / v_norm;
            }
            let unit = &unit[..v.len()];
            let tol = &self.options.tolerances;
            let within = |q: &[f64]| within_limits(&self.robot, q);
            let sense = match self.stack.self_motion_sense(q, out, unit, tol, &within) {
                OnStack::Reached(sign) => Some(sign),
                OnStack::Unreached => None,
                OnStack::Declined => {
                    // Chains of more than 7 joints, or a configuration the stack declines.
                    let (start, target) = (DVector::from_column_slice(out), DVector::from_column_slice(unit));
                    follow_self_motion(&self.robot, &self.rows, q, &start, &target, tol)
                        .ok()
                        .flatten()
                        .map(|plan| dot(plan.tangent.as_slice(), out).signum())
                }
            };
            if let Some(sign) = sense {
                if sign < 0.0 {
                    scale(out, -1.0);
                }
                self.null_sign.copy_from_slice(out);
                self.null_sign_known = true;
            }
            self.reconfiguring = Some(sense.is_some());
        }
        if self.reconfiguring != Some(true) {
            out.fill(0.0);
            return ServoStatus::Blocked {
                direction: toward,
                sigma_ratio,
            };
        }
        self.continue_sign(q, out);
        // Its largest joint rate at the reconfiguration speed.
        let largest = out.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        let speed = self.options.reconfiguration_speed / largest * (alignment / MISALIGNED).min(1.0);
        scale(out, speed);
        ServoStatus::Reconfiguring {
            alignment,
            sigma_ratio,
        }
    }

    /// Normalises `direction` (a null vector, length n) and flips it, if needed, to continue
    /// the previous step's null motion; on the first step, toward the side farther from the
    /// joint limits (on a tie, its largest entry positive). Kept as the sign to continue.
    fn continue_sign(&mut self, q: &[f64], direction: &mut [f64]) {
        let length = norm(direction);
        if length > 0.0 {
            for x in direction.iter_mut() {
                *x /= length;
            }
        }
        if self.null_sign_known {
            if dot(&self.null_sign, direction) < 0.0 {
                scale(direction, -1.0);
            }
        } else {
            // Where the limits do not tell (equal margins), the canonical sign: the choice
            // does not depend on the basis the null space came in.
            canonical_sign(direction);
            if self.limit_margin(q, direction, -1.0) > self.limit_margin(q, direction, 1.0) {
                scale(direction, -1.0);
            }
        }
        self.null_sign.copy_from_slice(direction);
        self.null_sign_known = true;
    }

    /// The smallest distance to a position limit after a step of 0.1 along `sign · direction`
    /// (`sign` ±1).
    fn limit_margin(&self, q: &[f64], direction: &[f64], sign: f64) -> f64 {
        self.robot
            .joints()
            .iter()
            .enumerate()
            .filter_map(|(i, joint)| {
                joint.limits.map(|l| {
                    let x = q[i] + 0.1 * (sign * direction[i]);
                    (x - l.lower).min(l.upper - x)
                })
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Scales `rate` in place to the speed and acceleration limits and stops it at the position
    /// limits; the limits' scale and the joint whose position limit stopped it.
    fn limit(&self, q: &[f64], rate: &mut [f64], dt: f64) -> (f64, Option<usize>) {
        let mut scale = 1.0_f64;
        if let Some(max) = &self.speed_limits {
            for (r, &limit) in rate.iter().zip(max) {
                if r.abs() > limit {
                    scale = scale.min(limit / r.abs());
                }
            }
            for r in rate.iter_mut() {
                *r *= scale;
            }
        }
        if let Some(max) = &self.options.max_joint_acceleration {
            // From rest on the first step.
            let previous = |i: usize| if self.moving { self.previous[i] } else { 0.0 };
            let mut factor = 1.0_f64;
            for (i, (r, &limit)) in rate.iter().zip(max).enumerate() {
                let change = (r - previous(i)).abs();
                if change > limit * dt {
                    factor = factor.min(limit * dt / change);
                }
            }
            if factor < 1.0 {
                for (i, r) in rate.iter_mut().enumerate() {
                    *r = previous(i) + (*r - previous(i)) * factor;
                }
                scale = scale.min(factor);
            }
        }
        let mut stopped = None;
        if self.options.position_limits {
            let mut factor = 1.0_f64;
            for (i, joint) in self.robot.joints().iter().enumerate() {
                let Some(l) = joint.limits else { continue };
                let next = q[i] + rate[i] * dt;
                let room = if next > l.upper {
                    (l.upper - q[i]).max(0.0) / (rate[i] * dt)
                } else if next < l.lower {
                    (l.lower - q[i]).min(0.0) / (rate[i] * dt)
                } else {
                    1.0
                };
                if room < factor {
                    factor = room.max(0.0);
                    stopped = Some(i);
                }
            }
            for r in rate.iter_mut() {
                *r *= factor;
            }
        }
        (scale, stopped)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::catalog;

    /// A seeded generator of uniform numbers in `[−½, ½)` (a 64-bit LCG's top 53 bits), for the
    /// servo modules' tests and the eigen-decomposition's.
    pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            #[allow(clippy::cast_precision_loss)]
            let x = (state >> 11) as f64 / (1_u64 << 53) as f64;
            x - 0.5
        }
    }

    #[test]
    fn away_from_singularities_it_is_the_exact_inverse() {
        let robot = catalog::ur5();
        let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
        let q = [0.3, -1.1, 0.9, 0.4, 1.1, 0.2];
        let twist = [0.01, -0.02, 0.03, 0.1, 0.0, -0.1];
        let step = servo.step(&q, &twist, 0.002).unwrap();
        assert_eq!(step.status, ServoStatus::Tracking);
        let j = robot.jacobian(&q, crate::Frame::Base).unwrap();
        let j = DMatrix::from_fn(6, 6, |r, c| j[(r, c)]);
        let exact = j.lu().solve(&DVector::from_column_slice(&twist)).unwrap();
        assert!((&step.qdot - &exact).norm() <= 1e-12 * exact.norm());
    }

    /// The fallback's reason reads as it did when it was a string (the Python binding passes
    /// it on), and a task vector compares and prints as its entries.
    #[test]
    fn status_payloads_read_as_before() {
        assert_eq!(
            FallbackReason::ConeUndecided { corank: 2 }.to_string(),
            "corank 2: the lost part of the command is on the boundary of the reachable cone or \
             the cone is {0} at second order; moving along the null motion that leaves the \
             singularity fastest"
        );
        let d = TaskVector::from_slice(&[0.6, -0.8, 0.0]);
        assert_eq!(d.as_slice(), &[0.6, -0.8, 0.0]);
        assert_eq!(d, TaskVector::scaled(&[-0.6, 0.8, -0.0], -1.0));
        assert_eq!(format!("{d:?}"), "[0.6, -0.8, 0.0]");
        assert_eq!(d.to_dvector().len(), 3);
    }

    /// Near the UR5's wrist self-motion a command along u turns u alike either way: the
    /// sense taken does not follow a rounding-level regular part of the command (±2e-14 along
    /// `u₅`, whose joint rate `2e-14/σ₅` is under the tie level `64 ε ‖v‖/σ_min ≈ 4e-13`;
    /// it flipped the sense before ties were recognised).
    #[test]
    fn a_command_along_u_turns_in_a_sense_rounding_does_not_choose() {
        let robot = catalog::ur5();
        let q = [0.3, -1.0, 0.7, 0.4, -3e-3, 0.2];
        let analysis = robot.analyze(&q, &crate::AnalysisOptions::default()).unwrap();
        let u = analysis.singular_directions.column(0).into_owned();
        let w = analysis.svd.u.column(4).into_owned();
        let rates: Vec<DVector<f64>> = [2e-14, -2e-14]
            .iter()
            .map(|eta| {
                let twist = &u * 0.05 + &w * *eta;
                let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
                let step = servo.step(&q, twist.as_slice(), 0.002).unwrap();
                assert_eq!(step.status.name(), "turning", "{:?}", step.status);
                step.qdot
            })
            .collect();
        let cosine = rates[0].dot(&rates[1]) / (rates[0].norm() * rates[1].norm());
        assert!(
            cosine > 0.999,
            "the senses differ: {} against {}",
            rates[0],
            rates[1]
        );
    }

    /// Steps a servo on the stack step and one on the general path side by side from `q0` under
    /// the constant `twist`, `steps` times, integrating the stack servo's rate: the same statuses
    /// and rates within 1e-7 of the larger (or of 1e-3 rad/s: a blocked command's rates are
    /// rounding around zero). Returns how many steps the stack step took as `case` says (read
    /// at the relative band 1e-2).
    fn agree_with_general(
        robot: &Robot,
        name: &str,
        q0: &[f64],
        twist: &DVector<f64>,
        steps: usize,
        case: impl Fn(&fixed::Fixed) -> bool,
    ) -> usize {
        let mut stack = Servo::new(robot, ServoOptions::default()).unwrap();
        let mut general = stack.clone();
        general.stack = fixed::Stack::general_only();
        let mut q = q0.to_vec();
        let mut taken = 0;
        for k in 0..steps {
            let mut scratch = vec![0.0; q.len()];
            taken += usize::from(case(&stack.stack.step(
                &q,
                twist.as_slice(),
                1e-2,
                false,
                &mut scratch,
            )));
            let a = stack.step(&q, twist.as_slice(), 0.002).unwrap();
            let b = general.step(&q, twist.as_slice(), 0.002).unwrap();
            assert_eq!(a.status.name(), b.status.name(), "{name} {twist} step {k}");
            let scale = a.qdot.norm().max(b.qdot.norm()).max(1e-3);
            let diff = (&a.qdot - &b.qdot).norm() / scale;
            assert!(diff < 1e-7, "{name} {twist} step {k}: {} vs {}", a.qdot, b.qdot);
            for (qi, r) in q.iter_mut().zip(a.qdot.iter()) {
                *qi += r * 0.002;
            }
        }
        taken
    }

    /// In a corank-1 band the stack step (inverse iteration for u, a QR of K) and the general
    /// path (faer's full SVD, `Derivatives`) give the same rates and statuses, step after step
    /// along the integrated motion: at the UR5's elbow fold and wrist self-motion, on and near
    /// the singularity, under commands along ±u, a mixed one and rest.
    #[test]
    fn the_stack_band_step_agrees_with_the_full_svd() {
        let robot = catalog::ur5();
        let mut lines = 0;
        for (name, q0) in [
            ("elbow", [0.3, -1.0, 0.0, 0.4, 1.1, 0.2]),
            ("elbow near", [0.3, -1.0, 2e-3, 0.4, 1.1, 0.2]),
            ("wrist", [0.3, -1.0, 0.7, 0.4, 0.0, 0.2]),
            ("wrist near", [0.3, -1.0, 0.7, 0.4, -3e-3, 0.2]),
        ] {
            let analysis = robot.analyze(&q0, &crate::AnalysisOptions::default()).unwrap();
            let u = analysis.singular_directions.column(0).into_owned();
            let mixed = DVector::from_vec(vec![0.01, -0.02, 0.03, 0.1, 0.0, -0.1]);
            for twist in [&u * 0.05, &u * -0.05, mixed, DVector::zeros(6)] {
                lines += agree_with_general(&robot, name, &q0, &twist, 150, |f| {
                    matches!(f, fixed::Fixed::Line(_))
                });
            }
        }
        assert!(lines > 500, "only {lines} steps went through the stack band step");
    }

    /// At corank ≥ 2 (the UR5's upright pose, corank 3, and a pose next to it) the stack step's
    /// SVD and forms give the general path's statuses and rates, commanded along each `±u_k`
    /// and a mix of them with a regular part, over integrated steps that leave the pose.
    #[test]
    fn the_stack_cone_step_agrees_with_the_full_svd() {
        let robot = catalog::ur5();
        let h = std::f64::consts::FRAC_PI_2;
        let mut cones = 0;
        for (name, q0) in [
            ("upright", [0.0, -h, 0.0, -h, 0.0, 0.0]),
            ("upright near", [0.0, -h, 1e-4, -h, -1e-4, 0.0]),
        ] {
            let analysis = robot.analyze(&q0, &crate::AnalysisOptions::default()).unwrap();
            let lost = &analysis.singular_directions;
            let mut twists: Vec<DVector<f64>> = Vec::new();
            for k in 0..lost.ncols() {
                twists.push(lost.column(k) * 0.05);
                twists.push(lost.column(k) * -0.05);
            }
            twists.push(
                lost * DVector::from_fn(lost.ncols(), |i, _| 0.02 * (i as f64 + 1.0))
                    + DVector::from_element(6, 0.01),
            );
            for twist in &twists {
                cones += agree_with_general(&robot, name, &q0, twist, 40, |f| {
                    matches!(f, fixed::Fixed::Cone(_))
                });
            }
        }
        assert!(cones > 300, "only {cones} steps went through the stack cone step");
    }

    /// The turning rate's derivative `∂δ/∂s = −xᵀ Θ q̇_r` (the stack step's `turning`) against
    /// central differences of `δ = uᵀv` along the null motion x, u from faer's SVD, next to the
    /// UR5's wrist self-motion: they agree to first order in `σ_min/σ_i`.
    #[test]
    fn the_lost_direction_turns_as_the_singular_vector_derivative_says() {
        let robot = catalog::ur5();
        let servo = Servo::new(&robot, ServoOptions::default()).unwrap();
        let lost = |q: &[f64]| {
            let j = robot.jacobian(q, crate::Frame::Base).unwrap();
            let svd = Svd::new(&DMatrix::from_fn(6, 6, |r, c| j[(r, c)])).unwrap();
            svd.u.column(5).into_owned()
        };
        let twist = [0.0246, 0.0, 0.0024, -0.0286, -0.0089, 0.2985];
        let mut errors = Vec::new();
        for theta5 in [1e-2, 1e-3, 1e-4] {
            let q = [0.3, -1.0, 0.7, 0.4, theta5, 0.2];
            let mut scratch = [0.0; 6];
            let fixed::Fixed::Line(terms) = servo.stack.step(&q, &twist, 4e-2, false, &mut scratch) else {
                panic!("no corank-1 band at theta5 = {theta5}");
            };
            let x: Vec<f64> = (0..6).map(|i| terms.null_basis[i][0]).collect();
            let g = -dot(&x, &terms.turning[..6]);
            let u0 = lost(&q);
            let h = 1e-6;
            let delta_at = |s: f64| {
                let qs: Vec<f64> = q.iter().zip(&x).map(|(a, b)| a + s * b).collect();
                let u = lost(&qs);
                u.dot(&DVector::from_column_slice(&twist)) * u.dot(&u0).signum()
            };
            // δ in the stack step's sign of u.
            let same = (0..6).map(|i| terms.u[i] * u0[i]).sum::<f64>().signum();
            let fd = same * (delta_at(h) - delta_at(-h)) / (2.0 * h);
            let sigma = norm(&terms.lost_rate[..6]);
            errors.push((g - fd).abs() / fd.abs());
            assert!(
                fd.abs() > 1e-2,
                "theta5 = {theta5}: the lost direction hardly turns ({fd:e})"
            );
            assert!(
                (g - fd).abs() <= 20.0 * sigma / terms.sigma_max * fd.abs(),
                "theta5 = {theta5}: g = {g:e}, differences {fd:e}, sigma_min {sigma:e}"
            );
        }
        // First order: the error falls with σ_min.
        assert!(errors[2] < 0.2 * errors[0], "errors {errors:?}");
    }
}
