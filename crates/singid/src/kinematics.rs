//! Forward kinematics, the geometric Jacobian and the kinematic Hessian, all analytic.
//!
//! Conventions: a Jacobian column is the twist `[v; ω]` (linear then angular velocity) that a
//! unit rate of one joint gives. Lengths in metres, angles in radians. The Hessian is returned as
//! `H[k] = ∂J/∂q_k`: `n` matrices of the Jacobian's shape, `H[k][(r, j)] = ∂J[(r, j)]/∂q_k`.

use nalgebra::{DMatrix, Isometry3, Matrix3, Matrix6xX, Vector3};

use crate::error::{check_finite, Error, Result};
use crate::model::{JointKind, Robot};

/// The frame in which a Jacobian's twist is expressed, and the point it refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Frame {
    /// Velocity of the tool point, both vectors in the base frame (Pinocchio's
    /// `LOCAL_WORLD_ALIGNED`). The frame singid's analysis works in.
    #[default]
    Base,
    /// Velocity of the tool point, both vectors in the tool frame (Pinocchio's `LOCAL`).
    Tool,
    /// Spatial twist: velocity of the point at the base origin and angular velocity, in the base
    /// frame (Pinocchio's `WORLD`).
    Spatial,
}

impl Frame {
    /// Parses `"base"`, `"tool"` or `"spatial"` (also `"world"` for spatial, `"local"` for tool).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the accepted values.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "base" | "local_world_aligned" => Ok(Self::Base),
            "tool" | "local" => Ok(Self::Tool),
            "spatial" | "world" => Ok(Self::Spatial),
            _ => Err(Error::InvalidParameter {
                name: "frame".into(),
                reason: format!("'{name}' is not one of 'base', 'tool', 'spatial'"),
            }),
        }
    }
}

/// Which rows of the 6-row twist `[vx, vy, vz, ωx, ωy, ωz]` form the task `x = f(q)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub enum Task {
    /// All six rows.
    #[default]
    Full,
    /// The tool point's position (rows 0..3).
    Position,
    /// The tool's orientation (rows 3..6).
    Orientation,
    /// Explicit rows, each in `0..6`, distinct, in the order given.
    Rows(Vec<usize>),
}

impl Task {
    /// The selected rows.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an empty list, a row outside `0..6` or a repeated row.
    pub fn rows(&self) -> Result<Vec<usize>> {
        let rows = match self {
            Self::Full => (0..6).collect(),
            Self::Position => (0..3).collect(),
            Self::Orientation => (3..6).collect(),
            Self::Rows(rows) => rows.clone(),
        };
        if rows.is_empty() {
            return Err(Error::InvalidParameter {
                name: "task".into(),
                reason: "no rows selected".into(),
            });
        }
        for (i, &r) in rows.iter().enumerate() {
            if r >= 6 {
                return Err(Error::InvalidParameter {
                    name: "task".into(),
                    reason: format!("row {r} is outside 0..6 (vx, vy, vz, wx, wy, wz)"),
                });
            }
            if rows[..i].contains(&r) {
                return Err(Error::InvalidParameter {
                    name: "task".into(),
                    reason: format!("row {r} is selected twice"),
                });
            }
        }
        Ok(rows)
    }

    /// Parses `"full"`, `"position"` or `"orientation"`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the accepted values.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "full" | "pose" => Ok(Self::Full),
            "position" | "translation" => Ok(Self::Position),
            "orientation" | "rotation" => Ok(Self::Orientation),
            _ => Err(Error::InvalidParameter {
                name: "task".into(),
                reason: format!(
                    "'{name}' is not one of 'full', 'position', 'orientation' (or a list of rows)"
                ),
            }),
        }
    }

    /// The selected rows of a 6-row matrix.
    ///
    /// # Errors
    /// As [`Task::rows`].
    pub fn select(&self, full: &Matrix6xX<f64>) -> Result<DMatrix<f64>> {
        let rows = self.rows()?;
        Ok(DMatrix::from_fn(rows.len(), full.ncols(), |i, j| {
            full[(rows[i], j)]
        }))
    }
}

/// The chain at one configuration: every joint frame, axis and origin, and the tool pose.
///
/// Orientations are in the base frame; positions are measured from `anchor`, a point given in
/// the base frame: the base frame's origin ([`Robot::chain_state`], `anchor = 0`) or the first
/// joint's origin `o₁` ([`Robot::local_chain_state`]). The local chain is computed from `o₁`, so
/// a base placed far from the base frame's origin does not enter the rounding of its positions
/// and of their differences `p − o_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    /// The point the positions are measured from, in the base frame (metres).
    pub anchor: Vector3<f64>,
    /// Pose of each joint frame in the base frame, after its motion (`n` entries), its
    /// translation measured from `anchor`.
    pub joint_frames: Vec<Isometry3<f64>>,
    /// Unit joint axes `z_j` in the base frame.
    pub axes: Vec<Vector3<f64>>,
    /// Joint origins `o_j` (points on the axes), measured from `anchor`.
    pub origins: Vec<Vector3<f64>>,
    /// Tool pose in the base frame, its translation measured from `anchor`.
    pub tool: Isometry3<f64>,
}

impl ChainState {
    /// The chain's extent `ℓ`: the largest absolute coordinate of a joint origin or of the tool
    /// point, measured from `anchor` (metres; finite for finite positions). Positions are
    /// computed to about `ε ℓ` from the anchor, and the anchor itself is one rounding away from
    /// its exact place.
    #[must_use]
    pub fn extent(&self) -> f64 {
        let tool = self.tool.translation.vector.amax();
        self.origins.iter().fold(tool, |m, o| m.max(o.amax()))
    }

    /// The tool point in the base frame, `anchor` added (metres).
    #[must_use]
    pub fn tool_point(&self) -> Vector3<f64> {
        self.anchor + self.tool.translation.vector
    }
}

/// [`check_finite`] on values computed from valid input, where a non-finite entry means that
/// finite lengths or joint values overflowed f64.
pub(crate) fn check_overflow(what: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    check_finite(
        &format!("{what} at this configuration (lengths or prismatic joint values too large for f64)"),
        values,
    )
}

impl Robot {
    /// Forward kinematics of every joint frame and of the tool, positions in the base frame
    /// (`anchor = 0`).
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`; [`Error::NonFinite`] when the
    /// positions overflow.
    pub fn chain_state(&self, q: &[f64]) -> Result<ChainState> {
        let mut state = self.local_chain_state(q)?;
        let anchor = std::mem::replace(&mut state.anchor, Vector3::zeros());
        for (frame, origin) in state.joint_frames.iter_mut().zip(&mut state.origins) {
            frame.translation.vector += anchor;
            *origin += anchor;
        }
        state.tool.translation.vector += anchor;
        check_overflow("tool position", state.tool.translation.vector.as_slice())?;
        Ok(state)
    }

    /// Forward kinematics of every joint frame and of the tool, positions measured from the first
    /// joint's origin `o₁` (`anchor = o₁`, [`ChainState`]): the chain the analyses use.
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`; [`Error::NonFinite`] when the
    /// positions overflow.
    pub fn local_chain_state(&self, q: &[f64]) -> Result<ChainState> {
        self.check_q(q)?;
        let n = self.dof();
        let mut state = ChainState {
            anchor: Vector3::zeros(),
            joint_frames: Vec::with_capacity(n),
            axes: Vec::with_capacity(n),
            origins: Vec::with_capacity(n),
            tool: Isometry3::identity(),
        };
        let mut frame = *self.base();
        for (j, (joint, &qi)) in self.joints().iter().zip(q).enumerate() {
            frame *= joint.origin;
            if j == 0 {
                state.anchor = std::mem::replace(&mut frame.translation.vector, Vector3::zeros());
            }
            let axis = frame.rotation * joint.axis.into_inner();
            state.axes.push(axis);
            state.origins.push(frame.translation.vector);
            match joint.kind {
                JointKind::Revolute => {
                    frame.rotation *= nalgebra::UnitQuaternion::from_axis_angle(&joint.axis, qi);
                }
                JointKind::Prismatic => frame.translation.vector += axis * qi,
            }
            state.joint_frames.push(frame);
        }
        state.tool = frame * self.flange() * self.tool();
        // A non-finite position stays non-finite down the chain, so the tool's tells for all.
        check_overflow("tool position", state.tool.translation.vector.as_slice())?;
        check_overflow("first joint's origin", state.anchor.as_slice())?;
        Ok(state)
    }

    /// Tool pose in the base frame (a rigid transform: `pose * p_tool = p_base`).
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`; [`Error::NonFinite`] when the
    /// positions overflow.
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        Ok(self.chain_state(q)?.tool)
    }

    /// Geometric Jacobian (6 × n, rows `[v; ω]`) in the requested frame.
    ///
    /// ```
    /// use singid::{catalog, Frame};
    /// let robot = catalog::ur5();
    /// let j = robot.jacobian(&[0.1, -1.0, 1.2, 0.3, 0.9, -0.4], Frame::Base)?;
    /// assert_eq!(j.shape(), (6, 6));
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`; [`Error::NonFinite`] when the
    /// positions or the Jacobian overflow.
    pub fn jacobian(&self, q: &[f64], frame: Frame) -> Result<Matrix6xX<f64>> {
        let state = self.local_chain_state(q)?;
        let base = base_jacobian(self, &state);
        let jac = match frame {
            Frame::Base => base,
            Frame::Tool => rotate_twists(
                &state.tool.rotation.to_rotation_matrix().matrix().transpose(),
                &base,
            ),
            Frame::Spatial => to_spatial(&base, &state.tool_point()),
        };
        check_overflow("Jacobian", jac.as_slice())?;
        Ok(jac)
    }

    /// Kinematic Hessian `H[k] = ∂J/∂q_k` of the Jacobian in the requested frame: `n` matrices of
    /// shape 6 × n.
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`; [`Error::NonFinite`] when the
    /// positions, the Jacobian or the Hessian overflow.
    pub fn hessian(&self, q: &[f64], frame: Frame) -> Result<Vec<Matrix6xX<f64>>> {
        let state = self.local_chain_state(q)?;
        let jac = base_jacobian(self, &state);
        check_overflow("Jacobian", jac.as_slice())?;
        let h_base = base_hessian(&jac);
        let hessian: Vec<Matrix6xX<f64>> = match frame {
            Frame::Base => h_base,
            Frame::Tool => {
                // J_tool = Rᵀ J, ∂Rᵀ/∂q_k = −Rᵀ [ω_k]×, so ∂J_tool/∂q_k = Rᵀ (H_k − ω_k × J).
                let rt = state.tool.rotation.to_rotation_matrix().matrix().transpose();
                h_base
                    .iter()
                    .enumerate()
                    .map(|(k, hk)| {
                        let wk = angular(&jac, k);
                        let mut d = hk.clone();
                        for j in 0..jac.ncols() {
                            let v = wk.cross(&linear(&jac, j));
                            let w = wk.cross(&angular(&jac, j));
                            let mut dv = d.fixed_view_mut::<3, 1>(0, j);
                            dv -= v;
                            let mut dw = d.fixed_view_mut::<3, 1>(3, j);
                            dw -= w;
                        }
                        rotate_twists(&rt, &d)
                    })
                    .collect()
            }
            Frame::Spatial => spatial_hessian(&to_spatial(&jac, &state.tool_point())),
        };
        for hk in &hessian {
            check_overflow("Hessian", hk.as_slice())?;
        }
        Ok(hessian)
    }
}

fn linear(jac: &Matrix6xX<f64>, j: usize) -> Vector3<f64> {
    jac.fixed_view::<3, 1>(0, j).into_owned()
}

fn angular(jac: &Matrix6xX<f64>, j: usize) -> Vector3<f64> {
    jac.fixed_view::<3, 1>(3, j).into_owned()
}

/// Jacobian at the tool point in the base frame: revolute `[z × (p − o); z]`, prismatic `[z; 0]`.
pub(crate) fn base_jacobian(robot: &Robot, state: &ChainState) -> Matrix6xX<f64> {
    let p = state.tool.translation.vector;
    let mut jac = Matrix6xX::zeros(robot.dof());
    for (j, joint) in robot.joints().iter().enumerate() {
        let z = state.axes[j];
        let (v, w) = match joint.kind {
            JointKind::Revolute => (z.cross(&(p - state.origins[j])), z),
            JointKind::Prismatic => (z, Vector3::zeros()),
        };
        jac.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
        jac.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
    }
    jac
}

/// Column j of `∂J/∂q_k` for the base-frame tool-point Jacobian, from the twists `a = J_k` and
/// `b = J_j`: for `k < j`, `[ω_a × v_b; ω_a × ω_b]`; for `k ≥ j`, `[ω_b × v_a; 0]`.
///
/// The map is bilinear in `(a, b)`, so the derivative of the Hessian along a joint direction
/// follows from the same formula (used for the third-order term of the analysis).
pub(crate) fn hessian_column(
    a: &Matrix6xX<f64>,
    k: usize,
    b: &Matrix6xX<f64>,
    j: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    if k < j {
        let wa = angular(a, k);
        (wa.cross(&linear(b, j)), wa.cross(&angular(b, j)))
    } else {
        (angular(b, j).cross(&linear(a, k)), Vector3::zeros())
    }
}

/// Hessian of the base-frame tool-point Jacobian, from the Jacobian alone (see
/// [`hessian_column`]).
pub(crate) fn base_hessian(jac: &Matrix6xX<f64>) -> Vec<Matrix6xX<f64>> {
    let n = jac.ncols();
    (0..n)
        .map(|k| {
            let mut hk = Matrix6xX::zeros(n);
            for j in 0..n {
                let (v, w) = hessian_column(jac, k, jac, j);
                hk.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
                hk.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
            }
            hk
        })
        .collect()
}

/// Hessian of the spatial Jacobian: `∂J_j/∂q_k = ad(J_k) J_j` for `k < j`, zero for `k ≥ j`,
/// with `ad([v; ω]) [v'; ω'] = [ω × v' + v × ω'; ω × ω']`.
fn spatial_hessian(jac: &Matrix6xX<f64>) -> Vec<Matrix6xX<f64>> {
    let n = jac.ncols();
    (0..n)
        .map(|k| {
            let mut hk = Matrix6xX::zeros(n);
            let (vk, wk) = (linear(jac, k), angular(jac, k));
            for j in (k + 1)..n {
                let (vj, wj) = (linear(jac, j), angular(jac, j));
                hk.fixed_view_mut::<3, 1>(0, j)
                    .copy_from(&(wk.cross(&vj) + vk.cross(&wj)));
                hk.fixed_view_mut::<3, 1>(3, j).copy_from(&wk.cross(&wj));
            }
            hk
        })
        .collect()
}

/// Applies the rotation `r` to both halves of every column.
fn rotate_twists(r: &Matrix3<f64>, m: &Matrix6xX<f64>) -> Matrix6xX<f64> {
    let mut out = m.clone();
    for j in 0..m.ncols() {
        out.fixed_view_mut::<3, 1>(0, j).copy_from(&(r * linear(m, j)));
        out.fixed_view_mut::<3, 1>(3, j).copy_from(&(r * angular(m, j)));
    }
    out
}

/// Moves the reference point of every twist from `p` to the base origin: `v₀ = v_p − ω × p`.
fn to_spatial(m: &Matrix6xX<f64>, p: &Vector3<f64>) -> Matrix6xX<f64> {
    let mut out = m.clone();
    for j in 0..m.ncols() {
        let v = linear(m, j) - angular(m, j).cross(p);
        out.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
    }
    out
}
