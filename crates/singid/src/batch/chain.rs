//! A robot's chain in the form the per-configuration loop wants: every joint moving about or
//! along its local z axis, fixed-size arrays, base and tool folded into the ends, positions
//! measured from the first joint's origin (as [`Robot::local_chain_state`] measures them).
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

use nalgebra::{ArrayStorage, Matrix3, Rotation3, SMatrix, Unit, Vector3};

use crate::model::{JointKind, Robot};
use crate::second_order::MAX_MAGNITUDE;

/// How the fixed rotation between two joint frames acts. Denavit–Hartenberg chains, and most
/// URDFs, twist only about the local x axis, often by 0 or ±π/2: their products then skip the
/// entries that are exactly 0 or 1 (which changes no bit of a product but the sign of a zero).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Twist {
    /// No rotation.
    Identity,
    /// `[1 0 0; 0 c −s; 0 s c]`.
    AboutX { c: f64, s: f64 },
    /// Any other rotation, in `FixedChain::rot`.
    General,
}

impl Twist {
    /// The form of `rot`; exact comparisons, since only exact zeros and ones may be skipped.
    #[allow(clippy::float_cmp)]
    fn of(rot: &Matrix3<f64>) -> Self {
        let (c, s) = (rot[(1, 1)], rot[(2, 1)]);
        let about_x = rot[(0, 0)] == 1.0
            && [rot[(1, 0)], rot[(2, 0)], rot[(0, 1)], rot[(0, 2)]] == [0.0; 4]
            && rot[(1, 2)] == -s
            && rot[(2, 2)] == c;
        match (about_x, c == 1.0 && s == 0.0) {
            (true, true) => Self::Identity,
            (true, false) => Self::AboutX { c, s },
            (false, _) => Self::General,
        }
    }
}

/// The tool point and the last joint frame's orientation at one configuration, base frame,
/// the point measured from the first joint's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainPose {
    /// Columns of the last joint frame's rotation.
    pub rotation: [[f64; 3]; 3],
    /// The tool point, measured from the first joint's origin.
    pub position: [f64; 3],
}

/// The chain of a robot with `N` joints.
#[derive(Debug, Clone)]
pub struct FixedChain<const N: usize> {
    /// Rotation of joint j's frame in its parent (after the previous joint's motion), with the
    /// joint axis turned onto local z.
    rot: [Matrix3<f64>; N],
    /// The form of `rot[j]`.
    twist: [Twist; N],
    /// Translation of joint j's frame in its parent.
    trans: [Vector3<f64>; N],
    /// Whether joint j is prismatic.
    prismatic: [bool; N],
    /// Tool point in the last joint frame.
    tool: Vector3<f64>,
}

/// A rotation taking `e_z` onto `axis`.
fn z_onto(axis: &Unit<Vector3<f64>>) -> Matrix3<f64> {
    Rotation3::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
        .into_inner()
}

impl<const N: usize> FixedChain<N> {
    /// `q` with its revolute angles as the fibre walks them ([`crate::fibre::walked_angle`]).
    pub(crate) fn walked(&self, q: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| {
            if self.prismatic[j] {
                q[j]
            } else {
                crate::fibre::walked_angle(q[j])
            }
        })
    }

    /// The chain of `robot`, which must have `N` joints.
    pub fn new(robot: &Robot) -> Self {
        assert_eq!(robot.dof(), N, "FixedChain size");
        let mut rot = [Matrix3::identity(); N];
        let mut trans = [Vector3::zeros(); N];
        let mut prismatic = [false; N];
        // Rotation left over from the previous joint's axis alignment: Qᵀ.
        let mut carry = Matrix3::identity();
        for (j, joint) in robot.joints().iter().enumerate() {
            let origin = if j == 0 {
                robot.base() * joint.origin
            } else {
                joint.origin
            };
            let q = z_onto(&joint.axis);
            rot[j] = carry * origin.rotation.to_rotation_matrix().into_inner() * q;
            // The first joint's origin is the chain's anchor: positions are measured from it.
            if j > 0 {
                trans[j] = carry * origin.translation.vector;
            }
            prismatic[j] = joint.kind == JointKind::Prismatic;
            carry = q.transpose();
        }
        let end = robot.flange() * robot.tool();
        let tool = carry * end.translation.vector;
        Self {
            twist: rot.map(|r| Twist::of(&r)),
            rot,
            trans,
            prismatic,
            tool,
        }
    }

    /// Geometric Jacobian (rows `[v; ω]`, base frame, tool point) at `q`; all NaN where a joint
    /// origin or the tool position exceeds [`MAX_MAGNITUDE`] (or overflows), which leaves such
    /// configurations to the general analysis. Every position along the chain is bounded, not
    /// only the tool's: huge terms that cancel in this sum can overflow in `Robot::chain_state`,
    /// which sums them in another order.
    #[inline(always)]
    pub fn jacobian(&self, q: &[f64]) -> SMatrix<f64, 6, N> {
        self.pose_and_jacobian(q).1
    }

    /// The tool pose and the Jacobian of [`Self::jacobian`] at `q`, from one pass down the chain.
    /// The pose's rotation is the last joint frame's, which differs from the tool frame's by a
    /// constant factor on the right: `R(q) R(q₀)ᵀ` is the tool's.
    #[inline(always)]
    pub fn pose_and_jacobian(&self, q: &[f64]) -> (ChainPose, SMatrix<f64, 6, N>) {
        Self::pose_of(&self.one(q))
    }

    /// [`Self::pose_and_jacobian`] and the chain's extent `ℓ` at `q`
    /// ([`crate::ChainState::extent`]), for the rounding level there.
    #[inline(always)]
    pub fn pose_jacobian_and_extent(&self, q: &[f64]) -> (ChainPose, SMatrix<f64, 6, N>, f64) {
        let chain = self.one(q);
        let (pose, jac) = Self::pose_of(&chain);
        (pose, jac, chain.extent()[0])
    }

    /// The one-lane chain at `q`.
    #[inline(always)]
    fn one(&self, q: &[f64]) -> LaneChain<N, 1> {
        let angles: [[f64; 1]; N] = std::array::from_fn(|j| [q[j]]);
        self.lanes(&angles)
    }

    /// The pose and the Jacobian (all NaN unless bounded) of a one-lane chain.
    #[inline(always)]
    fn pose_of(chain: &LaneChain<N, 1>) -> (ChainPose, SMatrix<f64, 6, N>) {
        let pose = ChainPose {
            rotation: chain.rotation.map(|c| c.map(|x| x[0])),
            position: chain.position.map(|x| x[0]),
        };
        if chain.bounded[0] {
            let columns = chain.columns.map(|c| c.map(|x| x[0]));
            (pose, SMatrix::from_array_storage(ArrayStorage(columns)))
        } else {
            (pose, SMatrix::from_element(f64::NAN))
        }
    }

    /// The chain at `L` configurations side by side (`q[j][l]`: joint j in lane l): the one
    /// arithmetic of every path, so that a lane's numbers equal a one-configuration call's bit
    /// for bit.
    #[inline(always)]
    pub fn lanes<const L: usize>(&self, q: &[[f64; L]; N]) -> LaneChain<N, L> {
        let (sin, cos) = super::trig::sin_cos_lanes(q);
        self.columns(q, &sin, &cos)
    }

    /// Jacobian columns at `q`, whose sines and cosines are `sin` and `cos`, the pose, and
    /// whether every position along the chain is within [`MAX_MAGNITUDE`], lane by lane.
    #[inline(always)]
    fn columns<const L: usize>(
        &self,
        q: &[[f64; L]; N],
        sin: &[[f64; L]; N],
        cos: &[[f64; L]; N],
    ) -> LaneChain<N, L> {
        // No early exit, no branch: the comparison vectorises.
        let within = |v: &[[f64; L]; 3], ok: &mut [bool; L]| {
            for x in v {
                for l in 0..L {
                    ok[l] &= x[l].abs() <= MAX_MAGNITUDE;
                }
            }
        };
        // Plain arrays and explicit products, which skip the exact zeros and ones of the
        // chain's constants. `r[c]` is column `c` of the current frame's rotation, `p` its
        // origin.
        let (one, zero) = ([1.0; L], [0.0; L]);
        let mut r = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
        let mut p = [zero; 3];
        let mut axes = [[zero; 3]; N];
        let mut origins = [[zero; 3]; N];
        let mut bounded = [true; L];
        for j in 0..N {
            // p += R t.
            let t = &self.trans[j];
            for k in 0..3 {
                if t[k] != 0.0 {
                    for i in 0..3 {
                        for l in 0..L {
                            p[i][l] += r[k][i][l] * t[k];
                        }
                    }
                }
            }
            within(&p, &mut bounded);
            // R ← R · rot.
            match self.twist[j] {
                Twist::Identity => {}
                Twist::AboutX { c, s } => {
                    let (y, z) = (r[1], r[2]);
                    for i in 0..3 {
                        for l in 0..L {
                            r[1][i][l] = y[i][l] * c + z[i][l] * s;
                            r[2][i][l] = z[i][l] * c - y[i][l] * s;
                        }
                    }
                }
                Twist::General => {
                    let (old, rot) = (r, &self.rot[j]);
                    for c in 0..3 {
                        for i in 0..3 {
                            for l in 0..L {
                                r[c][i][l] = old[0][i][l] * rot[(0, c)]
                                    + old[1][i][l] * rot[(1, c)]
                                    + old[2][i][l] * rot[(2, c)];
                            }
                        }
                    }
                }
            }
            // The joint's own motion along or about z.
            let z = r[2];
            axes[j] = z;
            origins[j] = p;
            if self.prismatic[j] {
                for i in 0..3 {
                    for l in 0..L {
                        p[i][l] += z[i][l] * q[j][l];
                    }
                }
                within(&p, &mut bounded);
            } else {
                let (s, c) = (&sin[j], &cos[j]);
                let (x, y) = (r[0], r[1]);
                for i in 0..3 {
                    for l in 0..L {
                        r[0][i][l] = x[i][l] * c[l] + y[i][l] * s[l];
                        r[1][i][l] = y[i][l] * c[l] - x[i][l] * s[l];
                    }
                }
            }
        }
        let mut tool = p;
        for k in 0..3 {
            for i in 0..3 {
                for l in 0..L {
                    tool[i][l] += r[k][i][l] * self.tool[k];
                }
            }
        }
        within(&tool, &mut bounded);
        let mut columns = [[zero; 6]; N];
        for j in 0..N {
            let z = axes[j];
            if self.prismatic[j] {
                columns[j][..3].copy_from_slice(&z);
            } else {
                let o = origins[j];
                for l in 0..L {
                    let d = [tool[0][l] - o[0][l], tool[1][l] - o[1][l], tool[2][l] - o[2][l]];
                    columns[j][0][l] = z[1][l] * d[2] - z[2][l] * d[1];
                    columns[j][1][l] = z[2][l] * d[0] - z[0][l] * d[2];
                    columns[j][2][l] = z[0][l] * d[1] - z[1][l] * d[0];
                    columns[j][3][l] = z[0][l];
                    columns[j][4][l] = z[1][l];
                    columns[j][5][l] = z[2][l];
                }
            }
        }
        LaneChain {
            columns,
            rotation: r,
            position: tool,
            origins,
            bounded,
        }
    }
}

/// The chain at `L` configurations side by side ([`FixedChain::lanes`]), every value indexed
/// by lane last.
pub struct LaneChain<const N: usize, const L: usize> {
    /// Jacobian columns `[v; ω]` (base frame, tool point): `columns[j][row][lane]`.
    pub columns: [[[f64; L]; 6]; N],
    /// Columns of the last joint frame's rotation.
    pub rotation: [[[f64; L]; 3]; 3],
    /// The tool point, measured from the first joint's origin.
    pub position: [[f64; L]; 3],
    /// The joint origins `o_j` (base frame, measured from the first joint's origin):
    /// `origins[j][coordinate][lane]`.
    pub origins: [[[f64; L]; 3]; N],
    /// Whether every position along the chain is within [`MAX_MAGNITUDE`].
    pub bounded: [bool; L],
}

impl<const N: usize, const L: usize> LaneChain<N, L> {
    /// The chain's extent `ℓ` ([`crate::ChainState::extent`]): the largest absolute coordinate
    /// of the tool point and of the joint origins, lane by lane. A comparison, one instruction,
    /// where `f64::max` also orders NaN: NaN positions are out of `bounded`.
    #[inline(always)]
    pub fn extent(&self) -> [f64; L] {
        let mut extent = [0.0_f64; L];
        for point in std::iter::once(&self.position).chain(&self.origins) {
            for x in point {
                for l in 0..L {
                    let a = x[l].abs();
                    extent[l] = if a > extent[l] { a } else { extent[l] };
                }
            }
        }
        extent
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;
    use crate::kinematics::Frame;

    fn check<const N: usize>(robot: &Robot) {
        let chain = FixedChain::<N>::new(robot);
        for s in 0..10 {
            let q: Vec<f64> = (0..N)
                .map(|j| ((s * 7 + j * 3) as f64 * 0.37).sin() * 2.0)
                .collect();
            let expected = robot.jacobian(&q, Frame::Base).unwrap();
            let got = chain.jacobian(&q);
            for r in 0..6 {
                for c in 0..N {
                    assert!(
                        (expected[(r, c)] - got[(r, c)]).abs() < 1e-13,
                        "{} ({r},{c})",
                        robot.name()
                    );
                }
            }
        }
    }

    #[test]
    fn fixed_jacobian_of_joint_frames_in_general_position() {
        // Origins rotated about tilted axes and tilted joint axes: every `Twist` is `General`.
        use crate::model::Joint;
        use nalgebra::{Isometry3, Vector3};
        let joints = (0..6)
            .map(|j| {
                let f = f64::from(j);
                Joint {
                    name: format!("j{j}"),
                    kind: if j == 2 {
                        JointKind::Prismatic
                    } else {
                        JointKind::Revolute
                    },
                    origin: Isometry3::new(
                        Vector3::new(0.1 * f, -0.05, 0.2),
                        Vector3::new(0.3 + 0.1 * f, -0.2 * f, 0.15),
                    ),
                    axis: Unit::new_normalize(Vector3::new(0.2, 1.0 - 0.1 * f, 0.3 * f)),
                    limits: None,
                }
            })
            .collect();
        let robot = Robot::new("general", joints, Isometry3::translation(0.0, 0.0, 0.1)).unwrap();
        let chain = FixedChain::<6>::new(&robot);
        assert!(
            chain.twist.iter().all(|t| *t == Twist::General),
            "{:?}",
            chain.twist
        );
        check::<6>(&robot);
    }

    #[test]
    fn fixed_jacobian_equals_the_general_one() {
        use nalgebra::{Isometry3, Vector3};
        for name in catalog::NAMES {
            let robot = catalog::by_name(name, &[]).unwrap();
            let moved = robot
                .clone()
                .with_base(Isometry3::new(
                    Vector3::new(0.1, -0.2, 0.3),
                    Vector3::new(0.3, 0.2, -0.1),
                ))
                .unwrap()
                .with_tool(Isometry3::new(
                    Vector3::new(0.05, 0.02, 0.1),
                    Vector3::new(-0.2, 0.4, 0.1),
                ))
                .unwrap();
            for r in [&robot, &moved] {
                match r.dof() {
                    2 => check::<2>(r),
                    3 => check::<3>(r),
                    6 => check::<6>(r),
                    7 => check::<7>(r),
                    n => panic!("{n}"),
                }
            }
        }
    }
}
