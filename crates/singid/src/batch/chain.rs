//! A robot's chain in the form the per-configuration loop wants: every joint moving about or
//! along its local z axis, fixed-size arrays, base and tool folded into the ends.

use nalgebra::{Matrix3, Rotation3, SMatrix, Unit, Vector3};

use crate::model::{JointKind, Robot};
use crate::second_order::MAX_MAGNITUDE;

/// The chain of a robot with `N` joints.
#[derive(Debug, Clone)]
pub struct FixedChain<const N: usize> {
    /// Rotation of joint j's frame in its parent (after the previous joint's motion), with the
    /// joint axis turned onto local z.
    rot: [Matrix3<f64>; N],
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
            trans[j] = carry * origin.translation.vector;
            prismatic[j] = joint.kind == JointKind::Prismatic;
            carry = q.transpose();
        }
        let end = robot.flange() * robot.tool();
        let tool = carry * end.translation.vector;
        Self {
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
    #[inline]
    pub fn jacobian(&self, q: &[f64]) -> SMatrix<f64, 6, N> {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        let mut axes = [Vector3::zeros(); N];
        let mut origins = [Vector3::zeros(); N];
        let within = |v: &Vector3<f64>| v.iter().all(|x| x.abs() <= MAX_MAGNITUDE);
        let mut bounded = true;
        let (sin, cos) = super::trig::sin_cos::<N>(q);
        for j in 0..N {
            p += r * self.trans[j];
            bounded &= within(&p);
            r *= self.rot[j];
            let z = r.column(2).into_owned();
            axes[j] = z;
            origins[j] = p;
            if self.prismatic[j] {
                p += z * q[j];
                bounded &= within(&p);
            } else {
                let (s, c) = (sin[j], cos[j]);
                let x = r.column(0).into_owned();
                let y = r.column(1).into_owned();
                r.set_column(0, &(x * c + y * s));
                r.set_column(1, &(y * c - x * s));
            }
        }
        let tool = p + r * self.tool;
        if !(bounded && within(&tool)) {
            return SMatrix::from_element(f64::NAN);
        }
        let mut jac = SMatrix::<f64, 6, N>::zeros();
        for j in 0..N {
            let z = axes[j];
            if self.prismatic[j] {
                jac.fixed_view_mut::<3, 1>(0, j).copy_from(&z);
            } else {
                jac.fixed_view_mut::<3, 1>(0, j)
                    .copy_from(&z.cross(&(tool - origins[j])));
                jac.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
            }
        }
        jac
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
