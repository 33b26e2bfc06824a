//! Forward kinematics, Jacobians and Hessians checked three independent ways: against central
//! finite differences of the forward kinematics, against the definitions of the three twist
//! frames, and against the closed forms of THEORY.md §8 and §9. Also: bad input gives the
//! right error, and a prismatic joint translates the tool exactly along its axis.
//!
//! Finite-difference error budget (central differences of an `f` of scale `L` ≈ 1–3 m):
//! truncation `h² |f'''| / 6` plus rounding `ε L / h`. Both steps are `h = 1e-5`, near the
//! optimum `ε^(1/3)`: for the Jacobian from FK that is about `5e-11 + 7e-11`, for the Hessian
//! from the analytic Jacobian about the same. Measured worst cases over all catalog robots
//! (with and without base and tool transforms) are 1.5e-10 (J) and 1.7e-10 (H), relative to
//! `max(1, max |entry|)`; the tolerances are 2e-9, about ten times that. A step of `1e-6` is
//! rounding-bound and ten times worse (1.5e-9). `finite_difference_error_shrinks_quadratically`
//! shows the residual is the `h²` truncation of a correct derivative, not an offset hiding under
//! the tolerance.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Matrix3, Matrix6, Matrix6xX, Point3, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::catalog::{self, PaperParams};
use singid::{DhConvention, DhRow, Error, Frame, Robot};

/// Random configurations per robot and placement.
const SAMPLES: usize = 20;
/// Step of the central differences of FK that approximate the Jacobian.
const H_JACOBIAN: f64 = 1e-5;
/// Tolerance of the Jacobian against finite differences, relative to `max(1, max |J|)`.
const TOL_JACOBIAN: f64 = 2e-9;
/// Step of the central differences of the Jacobian that approximate the Hessian.
const H_HESSIAN: f64 = 1e-5;
/// Tolerance of the Hessian against finite differences, relative to `max(1, max |H|)`.
const TOL_HESSIAN: f64 = 2e-9;
const FRAMES: [Frame; 3] = [Frame::Base, Frame::Tool, Frame::Spatial];

fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A uniformly random configuration within the joint limits (±π for an unlimited joint).
fn random_q(robot: &Robot, rng: &mut StdRng) -> Vec<f64> {
    robot
        .joints()
        .iter()
        .map(|joint| match joint.limits {
            Some(l) => rng.random_range(l.lower..=l.upper),
            None => rng.random_range(-PI..=PI),
        })
        .collect()
}

/// A random rigid transform: translation in the unit cube, rotation up to π about a random axis.
fn random_isometry(rng: &mut StdRng) -> Isometry3<f64> {
    let t = Vector3::from_fn(|_, _| rng.random_range(-1.0..=1.0));
    let r = Vector3::from_fn(|_, _| rng.random_range(-1.8..=1.8));
    Isometry3::from_parts(t.into(), UnitQuaternion::from_scaled_axis(r))
}

/// Every catalog robot as `by_name` builds it, and the same robot placed under a random base
/// transform with a random tool transform.
fn catalog_robots(rng: &mut StdRng) -> Vec<Robot> {
    let mut robots = Vec::new();
    for name in catalog::NAMES {
        let robot = catalog::by_name(name, &[]).unwrap();
        let placed = robot
            .clone()
            .with_base(random_isometry(rng))
            .unwrap()
            .with_tool(random_isometry(rng))
            .unwrap()
            .with_name(format!("{name} (placed)"));
        robots.push(robot);
        robots.push(placed);
    }
    robots
}

/// The rotation vector `φ` with `exp([φ]×) = r`, `|φ| ≤ π`. Accurate for tiny angles, unlike an
/// `acos` of the scalar part.
fn rotation_log(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if r.w >= 0.0 {
        (r.w, r.imag())
    } else {
        (-r.w, -r.imag())
    };
    let s = v.norm();
    if s == 0.0 {
        Vector3::zeros()
    } else {
        v * (2.0 * s.atan2(w) / s)
    }
}

fn plus_minus(q: &[f64], j: usize, h: f64) -> (Vec<f64>, Vec<f64>) {
    let mut plus = q.to_vec();
    let mut minus = q.to_vec();
    plus[j] += h;
    minus[j] -= h;
    (plus, minus)
}

/// Central finite differences of FK: the twist of the tool per unit rate of each joint, in the
/// requested frame.
///
/// - Base: `v = Δp / 2h`, `ω = log(R₊ R₋ᵀ) / 2h` (spatial angular velocity).
/// - Tool: `v = Rᵀ Δp / 2h`, `ω = log(R₋ᵀ R₊) / 2h` (body angular velocity).
/// - Spatial: `v` = velocity of the point fixed to the tool that is at the base origin at `q`,
///   `ω` as for Base.
fn fd_jacobian(robot: &Robot, q: &[f64], frame: Frame, h: f64) -> Matrix6xX<f64> {
    let pose = robot.fk(q).unwrap();
    let body_point = pose.inverse() * Point3::origin();
    let mut jac = Matrix6xX::zeros(robot.dof());
    for j in 0..robot.dof() {
        let (plus, minus) = plus_minus(q, j, h);
        let (tp, tm) = (robot.fk(&plus).unwrap(), robot.fk(&minus).unwrap());
        let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let (v, w) = match frame {
            Frame::Base => (dp, rotation_log(&(tp.rotation * tm.rotation.inverse()))),
            Frame::Tool => (
                pose.rotation.inverse() * dp,
                rotation_log(&(tm.rotation.inverse() * tp.rotation)),
            ),
            Frame::Spatial => (
                (tp * body_point - tm * body_point) / (2.0 * h),
                rotation_log(&(tp.rotation * tm.rotation.inverse())),
            ),
        };
        jac.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
        jac.fixed_view_mut::<3, 1>(3, j).copy_from(&(w / (2.0 * h)));
    }
    jac
}

/// Central finite differences of the analytic Jacobian: `H[k] ≈ (J(q + h e_k) − J(q − h e_k)) / 2h`.
fn fd_hessian(robot: &Robot, q: &[f64], frame: Frame, h: f64) -> Vec<Matrix6xX<f64>> {
    (0..robot.dof())
        .map(|k| {
            let (plus, minus) = plus_minus(q, k, h);
            (robot.jacobian(&plus, frame).unwrap() - robot.jacobian(&minus, frame).unwrap()) / (2.0 * h)
        })
        .collect()
}

fn max_abs(m: &Matrix6xX<f64>) -> f64 {
    m.iter().fold(0.0, |acc, x| acc.max(x.abs()))
}

fn max_diff(a: &Matrix6xX<f64>, b: &Matrix6xX<f64>) -> f64 {
    max_abs(&(a - b))
}

fn hessian_diff(a: &[Matrix6xX<f64>], b: &[Matrix6xX<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| max_diff(x, y)).fold(0.0, f64::max)
}

fn hessian_scale(h: &[Matrix6xX<f64>]) -> f64 {
    h.iter().map(max_abs).fold(1.0, f64::max)
}

/// Applies the rotation `r` to both halves `[v; ω]` of every column.
fn rotate_both_halves(r: &Matrix3<f64>, jac: &Matrix6xX<f64>) -> Matrix6xX<f64> {
    let mut out = jac.clone();
    for j in 0..jac.ncols() {
        let v = r * jac.fixed_view::<3, 1>(0, j);
        let w = r * jac.fixed_view::<3, 1>(3, j);
        out.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
        out.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
    }
    out
}

fn det6(jac: &Matrix6xX<f64>) -> f64 {
    assert_eq!(jac.ncols(), 6);
    jac.fixed_view::<6, 6>(0, 0).into_owned().determinant()
}

#[test]
fn jacobian_matches_finite_differences_in_every_frame() {
    let mut rng = rng(1);
    let mut worst = [0.0_f64; 3];
    for robot in catalog_robots(&mut rng) {
        for _ in 0..SAMPLES {
            let q = random_q(&robot, &mut rng);
            for (f, frame) in FRAMES.into_iter().enumerate() {
                let jac = robot.jacobian(&q, frame).unwrap();
                let fd = fd_jacobian(&robot, &q, frame, H_JACOBIAN);
                let err = max_diff(&jac, &fd) / max_abs(&jac).max(1.0);
                worst[f] = worst[f].max(err);
                assert!(
                    err < TOL_JACOBIAN,
                    "{} {frame:?} q={q:?}: relative error {err:e}\nanalytic {jac}fd {fd}",
                    robot.name()
                );
            }
        }
    }
    println!(
        "max relative error of J against FD (base, tool, spatial): {:.1e} {:.1e} {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn tool_and_spatial_jacobians_match_their_definitions() {
    let mut rng = rng(2);
    for robot in catalog_robots(&mut rng) {
        for _ in 0..SAMPLES {
            let q = random_q(&robot, &mut rng);
            let base = robot.jacobian(&q, Frame::Base).unwrap();
            let pose = robot.fk(&q).unwrap();
            let scale = max_abs(&base).max(1.0) * (1.0 + pose.translation.vector.norm());

            // Tool: both halves rotated into the tool frame by Rᵀ.
            let rt = pose.rotation.to_rotation_matrix().matrix().transpose();
            let tool = robot.jacobian(&q, Frame::Tool).unwrap();
            let err = max_diff(&tool, &rotate_both_halves(&rt, &base));
            assert!(err < 1e-14 * scale, "{} tool: {err:e}", robot.name());

            // Spatial: the reference point moves from p to the base origin, v₀ = v_p − ω × p.
            let p = pose.translation.vector;
            let spatial = robot.jacobian(&q, Frame::Spatial).unwrap();
            for j in 0..robot.dof() {
                let w = base.fixed_view::<3, 1>(3, j).into_owned();
                let v0 = base.fixed_view::<3, 1>(0, j) - w.cross(&p);
                let err = (spatial.fixed_view::<3, 1>(0, j) - v0).amax()
                    + (spatial.fixed_view::<3, 1>(3, j) - w).amax();
                assert!(err < 1e-14 * scale, "{} spatial col {j}: {err:e}", robot.name());
            }
        }
    }
}

#[test]
fn hessian_matches_finite_differences_in_every_frame() {
    let mut rng = rng(3);
    let mut worst = [0.0_f64; 3];
    for robot in catalog_robots(&mut rng) {
        for _ in 0..SAMPLES {
            let q = random_q(&robot, &mut rng);
            for (f, frame) in FRAMES.into_iter().enumerate() {
                let hessian = robot.hessian(&q, frame).unwrap();
                assert_eq!(hessian.len(), robot.dof());
                assert!(hessian.iter().all(|hk| hk.ncols() == robot.dof()));
                let fd = fd_hessian(&robot, &q, frame, H_HESSIAN);
                let err = hessian_diff(&hessian, &fd) / hessian_scale(&hessian);
                worst[f] = worst[f].max(err);
                assert!(
                    err < TOL_HESSIAN,
                    "{} {frame:?} q={q:?}: relative error {err:e}",
                    robot.name()
                );
            }
        }
    }
    println!(
        "max relative error of H against FD (base, tool, spatial): {:.1e} {:.1e} {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

/// While truncation dominates, the central-difference error must fall by 100 when h falls by
/// 10. A wrong analytic derivative would leave an error that does not shrink with h.
#[test]
fn finite_difference_error_shrinks_quadratically() {
    let mut rng = rng(4);
    let (coarse, fine) = (1e-2, 1e-3);
    let mut ratios = Vec::new();
    for robot in catalog_robots(&mut rng) {
        for _ in 0..5 {
            let q = random_q(&robot, &mut rng);
            for frame in FRAMES {
                let jac = robot.jacobian(&q, frame).unwrap();
                let e_coarse = max_diff(&jac, &fd_jacobian(&robot, &q, frame, coarse));
                let e_fine = max_diff(&jac, &fd_jacobian(&robot, &q, frame, fine));
                let hessian = robot.hessian(&q, frame).unwrap();
                let h_coarse = hessian_diff(&hessian, &fd_hessian(&robot, &q, frame, coarse));
                let h_fine = hessian_diff(&hessian, &fd_hessian(&robot, &q, frame, fine));
                for (what, c, f) in [("J", e_coarse, e_fine), ("H", h_coarse, h_fine)] {
                    // A planar chain's J is linear in some directions; an error this small is
                    // already rounding, with nothing to shrink.
                    if c < 1e-9 {
                        continue;
                    }
                    let ratio = c / f;
                    ratios.push(ratio);
                    assert!(
                        (90.0..110.0).contains(&ratio),
                        "{} {frame:?} {what}: error {c:e} at h={coarse}, {f:e} at h={fine} \
                         (ratio {ratio}, expected about 100)",
                        robot.name()
                    );
                }
            }
        }
    }
    let (lo, hi) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
    println!("{} error ratios for h 1e-2 -> 1e-3 in [{lo}, {hi}]", ratios.len());
}

fn random_paper_robot(rng: &mut StdRng) -> (Robot, PaperParams) {
    let params = PaperParams {
        a1: rng.random_range(0.01..1.0),
        a2: rng.random_range(0.05..1.5),
        d4: rng.random_range(0.05..1.5),
    };
    (catalog::paper(params).unwrap(), params)
}

/// THEORY.md §8: the paper's robot at its wrist centre, with the twist expressed in DH frame 3,
/// has exactly the paper's blocks.
///
/// Which singid frame is DH frame 3. Standard DH frame `i` is the frame after row `i`'s
/// transform `Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`, the frame in which joint `i+1` (1-based) moves
/// about `z_i`. singid builds a standard table so that joint index `j` (0-based, joint `j+1`)
/// has its frame, *before* its motion, equal to DH frame `j`, with `origins[j]` its origin and
/// `axes[j] = z_j`; `joint_frames[j]` is that frame *after* the motion, i.e. DH frame `j` times
/// `Rz(q_{j+1})`. So DH frame 3 is the frame of joint index 3 (θ₄) before it turns:
/// `R₃ = rot(joint_frames[3]) · Rz(−θ₄)`, equally `rot(joint_frames[2]) · Rx(α₃ = 90°)`
/// (frame of θ₃ after its motion, then the rest of row 3, which has `d = a = 0`).
/// `rot(joint_frames[3])` itself gives the paper's blocks only at θ₄ = 0.
///
/// The blocks (rows `[v; ω]`, columns `d₁, θ₂, θ₃ | θ₄, θ₅, θ₆`) come out with no sign change:
/// in frame 3, `z₀ = z₁ = z₂ = (0, 1, 0)`, `x₂ = (C₃, 0, S₃)`, `z₃ = (0, 0, 1)`,
/// `z₄ = (−S₄, C₄, 0)`, `z₅ = (C₄S₅, S₄S₅, C₅)`, and the wrist centre is `o₁ + a₂x₂ + d₄z₃`.
#[test]
fn paper_jacobian_in_frame_3_is_the_papers_blocks() {
    let mut rng = rng(5);
    for _ in 0..50 {
        let (robot, PaperParams { a2, d4, .. }) = random_paper_robot(&mut rng);
        let q = random_q(&robot, &mut rng);
        let state = robot.chain_state(&q).unwrap();
        let (s3, c3) = q[2].sin_cos();
        let (s4, c4) = q[3].sin_cos();
        let (s5, c5) = q[4].sin_cos();

        // DH frame 3, two ways.
        let r3 = state.joint_frames[3].rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -q[3]);
        let r3_alt =
            state.joint_frames[2].rotation * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        assert!(r3.angle_to(&r3_alt) < 1e-14);
        // Its z axis is the θ₄ axis; the tool point is the wrist centre o₃ + d₄ z₃, the origin
        // of DH frame 4 = the origin of the θ₅ joint.
        assert!((r3 * Vector3::z() - state.axes[3]).amax() < 1e-14);
        let wrist = state.origins[3] + d4 * state.axes[3];
        assert!((state.tool.translation.vector - wrist).amax() < 1e-14);
        assert!((state.origins[4] - wrist).amax() < 1e-14);

        let base = robot.jacobian(&q, Frame::Base).unwrap();
        let r3t = r3.to_rotation_matrix().matrix().transpose();
        let in_frame_3 = rotate_both_halves(&r3t, &base);

        #[rustfmt::skip]
        let expected = Matrix6::new(
            0.0, d4 + a2 * s3, d4,   0.0, 0.0, 0.0,
            1.0, 0.0,          0.0,  0.0, 0.0, 0.0,
            0.0, -a2 * c3,     0.0,  0.0, 0.0, 0.0,
            0.0, 0.0,          0.0,  0.0, -s4, c4 * s5,
            0.0, 1.0,          1.0,  0.0, c4,  s4 * s5,
            0.0, 0.0,          0.0,  1.0, 0.0, c5,
        );
        let err = (in_frame_3.fixed_view::<6, 6>(0, 0) - expected).amax();
        assert!(
            err < 1e-12,
            "q={q:?} a2={a2} d4={d4}: error {err:e}\n{in_frame_3}"
        );
    }
}

/// `det J = a₂ d₄ cos θ₃ sin θ₅` for the paper's robot. The changes of frame between Base,
/// Tool, Spatial and frame 3 are `diag(R, R)` and `[I, −[p]×; 0, I]`, all of determinant +1,
/// so the determinant, sign included, is the same in every frame; the test checks all three.
#[test]
fn paper_determinant_closed_form() {
    let mut rng = rng(6);
    for _ in 0..200 {
        let (robot, PaperParams { a2, d4, .. }) = random_paper_robot(&mut rng);
        let q = random_q(&robot, &mut rng);
        let expected = a2 * d4 * q[2].cos() * q[4].sin();
        for frame in FRAMES {
            let det = det6(&robot.jacobian(&q, frame).unwrap());
            assert!(
                (det - expected).abs() < 1e-12 * a2 * d4,
                "{frame:?} q={q:?}: det {det:e}, closed form {expected:e}"
            );
        }
    }
}

/// Compares `det J` in every frame with a closed form, to a relative tolerance of 1e-10 of the
/// closed form's scale (a plain relative error would blow up near the singular surfaces, where
/// the determinant is a small difference of large terms). The sign is compared too: it does
/// not depend on the frame (see `paper_determinant_closed_form`).
fn check_determinant(robot: &Robot, seed: u64, scale: f64, closed_form: impl Fn(&[f64]) -> f64) {
    let mut rng = rng(seed);
    let mut worst = 0.0_f64;
    for _ in 0..500 {
        let q = random_q(robot, &mut rng);
        let expected = closed_form(&q);
        for frame in FRAMES {
            let det = det6(&robot.jacobian(&q, frame).unwrap());
            let err = (det - expected).abs() / scale;
            worst = worst.max(err);
            assert!(
                err < 1e-10,
                "{} {frame:?} q={q:?}: det {det:e}, closed form {expected:e}",
                robot.name()
            );
        }
    }
    println!("{}: max |det J − closed form| / scale = {worst:e}", robot.name());
}

/// THEORY.md §9: `det J = a₂ a₃ s₃ s₅ (a₂c₂ + a₃c₂₃ + d₅ s₂₃₄)` for the UR5, same sign.
#[test]
fn ur5_determinant_closed_form() {
    let (a2, a3, d5) = (-0.425_f64, -0.39225, 0.09465);
    let scale = (a2 * a3 * (a2 + a3 - d5)).abs();
    check_determinant(&catalog::ur5(), 7, scale, |q| {
        let c2 = q[1].cos();
        let c23 = (q[1] + q[2]).cos();
        let s234 = (q[1] + q[2] + q[3]).sin();
        a2 * a3 * q[2].sin() * q[4].sin() * (a2 * c2 + a3 * c23 + d5 * s234)
    });
}

/// THEORY.md §9: `det J = a₂ s₅ (a₃s₃ + d₄c₃)(a₂c₂ + a₃c₂₃ − d₄s₂₃)` for the PUMA 560, same
/// sign.
#[test]
fn puma560_determinant_closed_form() {
    let (a2, a3, d4) = (0.4318, 0.0203, 0.4318);
    let scale = a2 * (a3 + d4) * (a2 + a3 + d4);
    check_determinant(&catalog::puma560(), 8, scale, |q| {
        let c2 = q[1].cos();
        let (s3, c3) = q[2].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        a2 * q[4].sin() * (a3 * s3 + d4 * c3) * (a2 * c2 + a3 * c23 - d4 * s23)
    });
}

#[test]
fn non_finite_q_is_rejected_by_every_entry_point() {
    let robot = catalog::ur5();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let q = [0.1, 0.2, bad, 0.4, 0.5, 0.6];
        let errors = [
            robot.fk(&q).unwrap_err(),
            robot.chain_state(&q).unwrap_err(),
            robot.jacobian(&q, Frame::Base).unwrap_err(),
            robot.hessian(&q, Frame::Spatial).unwrap_err(),
        ];
        for err in errors {
            match &err {
                Error::NonFinite { what, index, value } => {
                    assert_eq!(what, "q");
                    assert_eq!(*index, 2);
                    // The offending value itself, bit for bit (NaN included).
                    assert_eq!(value.to_bits(), bad.to_bits());
                }
                other => panic!("expected NonFinite, got {other:?}"),
            }
            let message = err.to_string();
            assert!(message.starts_with("q must be finite"), "{message}");
            assert!(message.contains("entry 2"), "{message}");
            assert!(message.contains(&bad.to_string()), "{message}");
        }
    }
}

#[test]
fn wrong_length_q_is_rejected_by_every_entry_point() {
    let robot = catalog::panda();
    for len in [0, 6, 8] {
        let q = vec![0.0; len];
        let errors = [
            robot.fk(&q).unwrap_err(),
            robot.chain_state(&q).unwrap_err(),
            robot.jacobian(&q, Frame::Tool).unwrap_err(),
            robot.hessian(&q, Frame::Base).unwrap_err(),
        ];
        for err in errors {
            assert_eq!(
                err,
                Error::Shape {
                    what: "q".into(),
                    expected: "(7,)".into(),
                    got: format!("({len},)"),
                }
            );
            assert_eq!(err.to_string(), format!("q has shape ({len},), expected (7,)"));
        }
    }
}

#[test]
fn unknown_catalog_name_is_rejected() {
    let err = catalog::by_name("ur6", &[]).unwrap_err();
    let Error::UnknownRobot { name, known } = &err else {
        panic!("expected UnknownRobot, got {err:?}");
    };
    assert_eq!(name, "ur6");
    for known_name in catalog::NAMES {
        assert!(known.contains(known_name), "{known}");
    }
    let message = err.to_string();
    assert!(message.contains("'ur6'") && message.contains("ur5"), "{message}");
    // Names are case-insensitive, so this is not an error.
    assert_eq!(catalog::by_name("UR5", &[]).unwrap().name(), "ur5");
}

/// Asserts that `catalog::by_name(robot, params)` fails with `InvalidParameter` naming `param`,
/// with a message that names it and contains `detail`.
fn assert_rejected(robot: &str, params: &[(&str, f64)], param: &str, detail: &str) {
    let err = catalog::by_name(robot, params).unwrap_err();
    let Error::InvalidParameter { name, .. } = &err else {
        panic!("{robot} {params:?}: expected InvalidParameter, got {err:?}");
    };
    assert_eq!(name, param);
    let message = err.to_string();
    assert!(message.contains(param) && message.contains(detail), "{message}");
}

#[test]
fn wrong_catalog_parameter_is_rejected() {
    assert_rejected(
        "ur5",
        &[("a2", 0.4)],
        "a2",
        "catalog robot 'ur5' takes no parameters",
    );
    assert_rejected("paper", &[("a3", 0.4)], "a3", "takes a1, a2, d4");
    assert_rejected("planar2r", &[("l3", 1.0)], "l3", "takes l1, l2");
    assert_rejected("paper", &[("a2", 0.4), ("a2", 0.5)], "a2", "given twice");
}

#[test]
fn non_positive_or_non_finite_link_length_is_rejected() {
    assert_rejected(
        "planar2r",
        &[("l2", -0.5)],
        "l2",
        "link length -0.5 must be positive",
    );
    assert_rejected("planar3r", &[("l1", 0.0)], "l1", "link length 0 must be positive");
    assert_rejected("planar3r", &[("l3", f64::INFINITY)], "l3", "link length inf");
    assert_rejected("paper", &[("a2", -0.3)], "a2", "-0.3 must be positive");
    assert_rejected("paper", &[("d4", 0.0)], "d4", "0 must be positive");
    assert_rejected("paper", &[("a1", f64::NAN)], "a1", "NaN is not finite");
    // The direct constructors agree with `by_name`.
    assert!(matches!(
        catalog::planar(&[1.0, -2.0]),
        Err(Error::InvalidParameter { name, .. }) if name == "l2"
    ));
    assert!(matches!(
        catalog::paper(PaperParams { d4: -1.0, ..PaperParams::default() }),
        Err(Error::InvalidParameter { name, .. }) if name == "d4"
    ));
}

/// Moving a prismatic joint by Δq translates the tool by Δq along the joint's axis and leaves
/// its orientation alone (to rounding: the chain is recomposed from scratch).
#[test]
fn prismatic_joint_moves_tool_along_its_axis() {
    let mut rng = rng(9);
    let custom = |convention| {
        Robot::from_dh(
            "custom",
            convention,
            &[
                DhRow::revolute(0.3, 0.4, 0.1, 0.2),
                DhRow::prismatic(-0.2, 1.1, 0.05, 0.7),
                DhRow::revolute(0.25, -0.8, 0.15, -0.3),
            ],
        )
        .unwrap()
    };
    let robots = [
        (catalog::paper(PaperParams::default()).unwrap(), 0),
        (catalog::stanford(), 2),
        (custom(DhConvention::Standard), 1),
        (custom(DhConvention::Modified), 1),
    ];
    for (robot, j) in robots {
        for placed in [false, true] {
            let robot = if placed {
                robot
                    .clone()
                    .with_base(random_isometry(&mut rng))
                    .unwrap()
                    .with_tool(random_isometry(&mut rng))
                    .unwrap()
            } else {
                robot.clone()
            };
            for _ in 0..SAMPLES {
                let q = random_q(&robot, &mut rng);
                let dq = rng.random_range(-0.5..0.5);
                let mut moved = q.clone();
                moved[j] += dq;
                let before = robot.chain_state(&q).unwrap();
                let after = robot.fk(&moved).unwrap();
                let axis = before.axes[j];
                assert!((axis.norm() - 1.0).abs() < 1e-15);
                let shift = after.translation.vector - before.tool.translation.vector;
                assert!(
                    (shift - dq * axis).amax() < 1e-14,
                    "{} q={q:?} dq={dq}: moved by {shift:?}, expected {:?}",
                    robot.name(),
                    dq * axis
                );
                assert!(after.rotation.angle_to(&before.tool.rotation) < 1e-14);
            }
        }
    }
}

/// A base placed 100 000 km away (and turned) leaves the Jacobian and the Hessian those of the
/// robot at the origin, turned, to the rounding of the robot's own size: the chain is computed
/// from its first joint's origin. From absolute positions, `p − o_j` would carry
/// `ε · 1e8 m ≈ 2e-8 m`. The tool pose is the placed one, to the rounding of its distance.
#[test]
fn a_far_base_leaves_the_jacobian_and_hessian_exact() {
    let mut rng = rng(11);
    for name in catalog::NAMES {
        let robot = catalog::by_name(name, &[]).unwrap();
        for distance in [1e3, 1e8] {
            let placement = Isometry3::new(
                Vector3::new(distance, -0.6 * distance, 0.3 * distance),
                Vector3::new(0.3, -0.2, 0.1),
            );
            let far = robot.clone().with_base(placement * robot.base()).unwrap();
            let r = placement.rotation.to_rotation_matrix().into_inner();
            for _ in 0..SAMPLES {
                let q = random_q(&robot, &mut rng);
                let near = robot.jacobian(&q, Frame::Base).unwrap();
                let scale = max_abs(&near).max(1.0);
                let err = max_diff(
                    &far.jacobian(&q, Frame::Base).unwrap(),
                    &rotate_both_halves(&r, &near),
                );
                assert!(
                    err < 1e-14 * scale,
                    "{name} at {distance} m: Jacobian off by {err:e}"
                );
                let turned: Vec<_> = robot
                    .hessian(&q, Frame::Base)
                    .unwrap()
                    .iter()
                    .map(|h| rotate_both_halves(&r, h))
                    .collect();
                let far_hessian = far.hessian(&q, Frame::Base).unwrap();
                let err = hessian_diff(&far_hessian, &turned);
                assert!(
                    err < 1e-14 * hessian_scale(&turned).max(1.0),
                    "{name} at {distance} m: Hessian off by {err:e}"
                );
                let expected = placement * robot.fk(&q).unwrap();
                let pose = far.fk(&q).unwrap();
                let err = (pose.translation.vector - expected.translation.vector).amax();
                assert!(
                    err < 1e-15 * distance * 4.0,
                    "{name} at {distance} m: tool point off by {err:e}"
                );
                assert!(pose.rotation.angle_to(&expected.rotation) < 1e-14);
            }
        }
    }
}
