//! The 3R position-task arm of THEORY.md §6, whose singular surface has cusps, and the cusps
//! themselves, located on its singular curve (Newton on `det J`, then the secant method on the
//! analysis' `A_unit` along the curve).

use std::f64::consts::FRAC_PI_2;

use singid::{AnalysisOptions, DhConvention, DhRow, Robot, Task};

use super::task_jacobian;

/// The 3R position-task arm of THEORY.md §6, with cusps of its singular surface.
pub fn cuspidal_arm() -> Robot {
    let rows = [(1.0, -FRAC_PI_2, 0.0), (2.0, FRAC_PI_2, 1.0), (1.5, 0.0, 0.0)];
    let dh: Vec<DhRow> = rows
        .iter()
        .map(|&(a, alpha, d)| DhRow {
            name: None,
            kind: singid::JointKind::Revolute,
            a,
            alpha,
            d,
            theta: 0.0,
            limits: None,
        })
        .collect();
    Robot::from_dh("cuspidal", DhConvention::Standard, &dh)
        .unwrap()
        .with_task(Task::Position)
        .unwrap()
}

/// θ₃ on the singular set `det J = 0` near `theta3` for the given θ₁, θ₂ (Newton on det J).
fn singular_theta3(robot: &Robot, theta1: f64, theta2: f64, theta3: f64) -> f64 {
    let det = |t3: f64| task_jacobian(robot, &[theta1, theta2, t3], &[0, 1, 2]).determinant();
    let mut t3 = theta3;
    for _ in 0..50 {
        let h = 1e-6;
        let slope = (det(t3 + h) - det(t3 - h)) / (2.0 * h);
        let step = det(t3) / slope;
        t3 -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    t3
}

/// A cusp of [`cuspidal_arm`] near `(theta2, theta3)`: the point of the singular curve where
/// `A_unit` vanishes, by the secant method along the curve.
pub fn cusp(robot: &Robot, theta2: f64, theta3: f64) -> Vec<f64> {
    let theta1 = 0.3;
    let a_at = |t2: f64| {
        let t3 = singular_theta3(robot, theta1, t2, theta3);
        let analysis = robot
            .analyze(&[theta1, t2, t3], &AnalysisOptions::default())
            .expect("valid configuration");
        let terms = analysis.singular.as_ref().expect("on the singular curve");
        (terms.a_unit[0][(0, 0)], t3)
    };
    let (mut x0, mut x1) = (theta2 - 1e-3, theta2 + 1e-3);
    let (mut f0, mut f1) = (a_at(x0).0, a_at(x1).0);
    for _ in 0..40 {
        if (f1 - f0).abs() < f64::MIN_POSITIVE {
            break;
        }
        let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        (x0, f0) = (x1, f1);
        x1 = x2;
        f1 = a_at(x1).0;
        if (x1 - x0).abs() < 1e-14 {
            break;
        }
    }
    vec![theta1, x1, a_at(x1).1]
}
