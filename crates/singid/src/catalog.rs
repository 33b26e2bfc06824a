//! Well-known arms with their published kinematic parameters.
//!
//! Every model follows the DH table of the source named in its doc comment; lengths in metres,
//! angles in radians. [`by_name`] builds any of them from its name and optional parameters, as
//! the Python `Robot.catalog(name, **params)` does.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::dh::{DhConvention, DhRow};
use crate::error::{Error, Result};
use crate::kinematics::Task;
use crate::model::Robot;

/// Names accepted by [`by_name`], in catalog order.
pub const NAMES: [&str; 9] = [
    "paper", "ur5", "ur10", "puma560", "stanford", "panda", "iiwa14", "planar2r", "planar3r",
];

/// Parameters of the paper's robot (THEORY.md §8): the prismatic first joint's offset `a₁`, the
/// upper-arm length `a₂` and the forearm length `d₄`, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperParams {
    /// `a₁`, default 0.1 m.
    pub a1: f64,
    /// `a₂`, default 0.5 m.
    pub a2: f64,
    /// `d₄`, default 0.4 m.
    pub d4: f64,
}

impl Default for PaperParams {
    fn default() -> Self {
        Self {
            a1: 0.1,
            a2: 0.5,
            d4: 0.4,
        }
    }
}

const DEG: f64 = PI / 180.0;

fn build(name: &str, convention: DhConvention, rows: &[DhRow]) -> Robot {
    Robot::from_dh(name, convention, rows).expect("catalog tables are valid")
}

/// The robot of Sharifi and Black, "Identification Algorithm to Determine the Trajectory of
/// Robots with Singularities", section IV (standard DH, rows `(θ, d, a, α)`):
/// `(0, d₁ var, a₁, 0)` prismatic, `(θ₂, 0, a₂, 0)`, `(θ₃, 0, 0, 90°)`, `(θ₄, d₄, 0, −90°)`,
/// `(θ₅, 0, 0, 90°)`, `(θ₆, 0, 0, 0)`. The tool point is the wrist centre (the origin of frame
/// 4, which frames 5 and 6 share). `det J = a₂ d₄ cos θ₃ sin θ₅`.
///
/// # Errors
/// [`Error::InvalidParameter`] unless `a₂` and `d₄` are positive and all are finite.
pub fn paper(params: PaperParams) -> Result<Robot> {
    let PaperParams { a1, a2, d4 } = params;
    for (name, value) in [("a1", a1), ("a2", a2), ("d4", d4)] {
        if !value.is_finite() {
            return Err(Error::InvalidParameter {
                name: name.into(),
                reason: format!("{value} is not finite"),
            });
        }
    }
    for (name, value) in [("a2", a2), ("d4", d4)] {
        if value <= 0.0 {
            return Err(Error::InvalidParameter {
                name: name.into(),
                reason: format!("{value} must be positive"),
            });
        }
    }
    let rows = vec![
        DhRow::prismatic(a1, 0.0, 0.0, 0.0).named("d1").limited(-1.0, 1.0),
        DhRow::revolute(a2, 0.0, 0.0, 0.0)
            .named("theta2")
            .limited(-PI, PI),
        DhRow::revolute(0.0, FRAC_PI_2, 0.0, 0.0)
            .named("theta3")
            .limited(-PI, PI),
        DhRow::revolute(0.0, -FRAC_PI_2, d4, 0.0)
            .named("theta4")
            .limited(-PI, PI),
        DhRow::revolute(0.0, FRAC_PI_2, 0.0, 0.0)
            .named("theta5")
            .limited(-PI, PI),
        DhRow::revolute(0.0, 0.0, 0.0, 0.0)
            .named("theta6")
            .limited(-PI, PI),
    ];
    Robot::from_dh("paper", DhConvention::Standard, &rows)
}

fn universal_robot(name: &str, d: [f64; 6], a: [f64; 6]) -> Robot {
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let rows: Vec<DhRow> = (0..6)
        .map(|i| {
            DhRow::revolute(a[i], alpha[i], d[i], 0.0)
                .named(format!("joint{}", i + 1))
                .limited(-2.0 * PI, 2.0 * PI)
        })
        .collect();
    build(name, DhConvention::Standard, &rows)
}

/// Universal Robots UR5 (CB series), standard DH from Universal Robots, "Parameters for
/// calculations of kinematics and dynamics": `d = [0.089159, 0, 0, 0.10915, 0.09465, 0.0823]`,
/// `a = [0, −0.425, −0.39225, 0, 0, 0]`, `α = [90°, 0, 0, 90°, −90°, 0]`; limits ±2π.
/// `det J = a₂ a₃ s₃ s₅ (a₂c₂ + a₃c₂₃ + d₅ s₂₃₄)`.
#[must_use]
pub fn ur5() -> Robot {
    universal_robot(
        "ur5",
        [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823],
        [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0],
    )
}

/// Universal Robots UR10 (CB series), standard DH from the same Universal Robots page as
/// [`ur5`]: `d = [0.1273, 0, 0, 0.163941, 0.1157, 0.0922]`, `a = [0, −0.612, −0.5723, 0, 0, 0]`.
#[must_use]
pub fn ur10() -> Robot {
    universal_robot(
        "ur10",
        [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922],
        [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0],
    )
}

/// Unimation PUMA 560, standard DH of Corke, "A Robotics Toolbox for MATLAB" (`mdl_puma560`,
/// after Armstrong, Khatib and Burdick, 1986): `a₂ = 0.4318`, `a₃ = 0.0203`, `d₃ = 0.15005`,
/// `d₄ = 0.4318`, `α = [90°, 0, −90°, 90°, −90°, 0]`, limits of that model.
/// `det J = a₂ s₅ (a₃s₃ + d₄c₃)(a₂c₂ + a₃c₂₃ − d₄s₂₃)`.
#[must_use]
pub fn puma560() -> Robot {
    let rows = vec![
        DhRow::revolute(0.0, FRAC_PI_2, 0.0, 0.0).limited(-160.0 * DEG, 160.0 * DEG),
        DhRow::revolute(0.4318, 0.0, 0.0, 0.0).limited(-110.0 * DEG, 110.0 * DEG),
        DhRow::revolute(0.0203, -FRAC_PI_2, 0.15005, 0.0).limited(-135.0 * DEG, 135.0 * DEG),
        DhRow::revolute(0.0, FRAC_PI_2, 0.4318, 0.0).limited(-266.0 * DEG, 266.0 * DEG),
        DhRow::revolute(0.0, -FRAC_PI_2, 0.0, 0.0).limited(-100.0 * DEG, 100.0 * DEG),
        DhRow::revolute(0.0, 0.0, 0.0, 0.0).limited(-266.0 * DEG, 266.0 * DEG),
    ];
    build("puma560", DhConvention::Standard, &rows)
}

/// The Stanford arm (Scheinman), standard DH of Corke's Robotics Toolbox (`Stanford`, from
/// Stanford AIM-177, figure 2.3): `d₁ = 0.412`, `d₂ = 0.154`, joint 3 prismatic with `θ₃ = −90°`,
/// `a₃ = 0.0203`, `α = [−90°, 90°, 0, −90°, 90°, 0]`; prismatic range 12 to 50 inches.
#[must_use]
pub fn stanford() -> Robot {
    let inch = 0.0254;
    let rows = vec![
        DhRow::revolute(0.0, -FRAC_PI_2, 0.412, 0.0).limited(-170.0 * DEG, 170.0 * DEG),
        DhRow::revolute(0.0, FRAC_PI_2, 0.154, 0.0).limited(-170.0 * DEG, 170.0 * DEG),
        DhRow::prismatic(0.0203, 0.0, 0.0, -FRAC_PI_2).limited(12.0 * inch, 50.0 * inch),
        DhRow::revolute(0.0, -FRAC_PI_2, 0.0, 0.0).limited(-170.0 * DEG, 170.0 * DEG),
        DhRow::revolute(0.0, FRAC_PI_2, 0.0, 0.0).limited(-90.0 * DEG, 90.0 * DEG),
        DhRow::revolute(0.0, 0.0, 0.0, 0.0).limited(-170.0 * DEG, 170.0 * DEG),
    ];
    build("stanford", DhConvention::Standard, &rows)
}

/// Franka Emika Panda (7 joints), modified DH of Franka's "Robot and interface specifications"
/// (control parameters page): `a = [0, 0, 0, 0.0825, −0.0825, 0, 0.088]`,
/// `d = [0.333, 0, 0.316, 0, 0.384, 0, 0]`, `α = [0, −90°, 90°, 90°, −90°, 90°, 90°]`, then the
/// flange `d = 0.107` (end link `panda_link8`); Franka's joint limits.
#[must_use]
pub fn panda() -> Robot {
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
    ];
    let limits = [
        (-2.8973, 2.8973),
        (-1.7628, 1.7628),
        (-2.8973, 2.8973),
        (-3.0718, -0.0698),
        (-2.8973, 2.8973),
        (-0.0175, 3.7525),
        (-2.8973, 2.8973),
    ];
    let rows: Vec<DhRow> = (0..7)
        .map(|i| {
            DhRow::revolute(a[i], alpha[i], d[i], 0.0)
                .named(format!("panda_joint{}", i + 1))
                .limited(limits[i].0, limits[i].1)
        })
        .collect();
    let robot = build("panda", DhConvention::Modified, &rows);
    let flange = *robot.flange() * Isometry3::translation(0.0, 0.0, 0.107);
    robot.with_flange(flange).expect("finite flange")
}

/// KUKA LBR iiwa 14 R820 (7 joints), standard DH with KUKA's link lengths (base–shoulder
/// 0.36 m, shoulder–elbow 0.42 m, elbow–wrist 0.40 m, wrist–flange 0.126 m) in the table of
/// Faria et al., "Position-based kinematics for 7-DoF serial manipulators with global
/// configuration control, joint space limits and joint rate limits", Mechanism and Machine
/// Theory 121 (2018): `d = [0.36, 0, 0.42, 0, 0.4, 0, 0.126]`, `a = 0`,
/// `α = [−90°, 90°, 90°, −90°, −90°, 90°, 0]`; KUKA's limits ±170°, ±120°, ±170°, ±120°, ±170°,
/// ±120°, ±175°.
#[must_use]
pub fn iiwa14() -> Robot {
    let d = [0.36, 0.0, 0.42, 0.0, 0.4, 0.0, 0.126];
    let alpha = [
        -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, 0.0,
    ];
    let limit = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0];
    let rows: Vec<DhRow> = (0..7)
        .map(|i| {
            DhRow::revolute(0.0, alpha[i], d[i], 0.0)
                .named(format!("iiwa_joint_{}", i + 1))
                .limited(-limit[i] * DEG, limit[i] * DEG)
        })
        .collect();
    build("iiwa14", DhConvention::Standard, &rows)
}

/// A planar arm of revolute joints about z with the given link lengths; its default task is the
/// planar one: rows `[vx, vy]` for two links, `[vx, vy, ωz]` for three or more.
///
/// # Errors
/// [`Error::InvalidParameter`] for a non-positive or non-finite length.
pub fn planar(lengths: &[f64]) -> Result<Robot> {
    for (i, &l) in lengths.iter().enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::InvalidParameter {
                name: format!("l{}", i + 1),
                reason: format!("link length {l} must be positive and finite"),
            });
        }
    }
    let rows: Vec<DhRow> = lengths
        .iter()
        .map(|&l| DhRow::revolute(l, 0.0, 0.0, 0.0).limited(-PI, PI))
        .collect();
    let name = format!("planar{}r", lengths.len());
    let task = if lengths.len() == 2 {
        Task::Rows(vec![0, 1])
    } else {
        Task::Rows(vec![0, 1, 5])
    };
    Robot::from_dh(name, DhConvention::Standard, &rows)?.with_task(task)
}

/// Builds a catalog robot by name (case-insensitive), with optional numeric parameters:
/// `paper` takes `a1`, `a2`, `d4`; `planar2r` takes `l1`, `l2`; `planar3r` takes `l1`, `l2`,
/// `l3` (default lengths 1 m). The others take none.
///
/// ```
/// let robot = singid::catalog::by_name("paper", &[("a2", 0.3)])?;
/// assert_eq!(robot.dof(), 6);
/// # Ok::<(), singid::Error>(())
/// ```
///
/// # Errors
/// [`Error::UnknownRobot`] for an unknown name, [`Error::InvalidParameter`] for a parameter the
/// robot does not take or a value it rejects.
pub fn by_name(name: &str, params: &[(&str, f64)]) -> Result<Robot> {
    let key = name.to_ascii_lowercase();
    let accepted: &[&str] = match key.as_str() {
        "paper" => &["a1", "a2", "d4"],
        "planar2r" => &["l1", "l2"],
        "planar3r" => &["l1", "l2", "l3"],
        k if NAMES.contains(&k) => &[],
        _ => {
            return Err(Error::UnknownRobot {
                name: name.to_owned(),
                known: NAMES.join(", "),
            })
        }
    };
    for (i, (param, _)) in params.iter().enumerate() {
        if !accepted.contains(param) {
            return Err(Error::InvalidParameter {
                name: (*param).to_owned(),
                reason: if accepted.is_empty() {
                    format!("catalog robot '{key}' takes no parameters")
                } else {
                    format!("catalog robot '{key}' takes {}", accepted.join(", "))
                },
            });
        }
        if params[..i].iter().any(|(p, _)| p == param) {
            return Err(Error::InvalidParameter {
                name: (*param).to_owned(),
                reason: "given twice".into(),
            });
        }
    }
    let get = |p: &str, default: f64| params.iter().find(|(k, _)| *k == p).map_or(default, |(_, v)| *v);
    match key.as_str() {
        "paper" => {
            let d = PaperParams::default();
            paper(PaperParams {
                a1: get("a1", d.a1),
                a2: get("a2", d.a2),
                d4: get("d4", d.d4),
            })
        }
        "ur5" => Ok(ur5()),
        "ur10" => Ok(ur10()),
        "puma560" => Ok(puma560()),
        "stanford" => Ok(stanford()),
        "panda" => Ok(panda()),
        "iiwa14" => Ok(iiwa14()),
        "planar2r" => planar(&[get("l1", 1.0), get("l2", 1.0)]),
        _ => planar(&[get("l1", 1.0), get("l2", 1.0), get("l3", 1.0)]),
    }
}

fn rot_z(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
    )
}

/// The Panda hand's tool transform in `panda_link8` (Franka: 0.1034 m along z, −45° about z),
/// for users who want the fingertip centre rather than the flange as tool point.
#[must_use]
pub fn panda_hand_tool() -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, 0.1034) * rot_z(-FRAC_PI_4)
}
