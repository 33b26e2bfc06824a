//! Robots from URDF descriptions (urdf-rs).
//!
//! The loader reads the joint tree of a URDF and keeps the serial chain from a base link down to
//! a tip link:
//!
//! - `revolute` and `continuous` joints become [`JointKind::Revolute`] (a continuous joint has no
//!   limits), `prismatic` joints [`JointKind::Prismatic`];
//! - a `fixed` joint is folded into the `origin` of the next movable joint, or into the robot's
//!   flange when no movable joint follows it;
//! - the robot's base transform is the identity, so poses and Jacobians are expressed in the frame
//!   of the base link;
//! - a joint origin `xyz`, `rpy` is the transform `T(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`, and the
//!   joint axis is normalised.
//!
//! Every link of the file must belong to one tree (urdfdom's rule), even those off the chain.

use std::collections::{HashMap, HashSet};
use std::panic::{self, AssertUnwindSafe};
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{JointLimit, JointType};

use crate::error::{self, check_finite, Error, Result, MAX_LISTED};
use crate::model::{Joint, JointKind, Limits, Robot, MIN_AXIS_NORM};

/// Deepest XML element nesting accepted. urdf-rs's XML stack recurses once per level (1 to 2 KB
/// of stack each), so deeper input could overflow a thread's stack and abort the process; real
/// URDFs nest fewer than ten levels (robot, link, visual, geometry, mesh).
pub const MAX_XML_DEPTH: usize = 64;

impl Robot {
    /// Builds the serial chain from link `base` to link `tip` of a URDF given as text.
    ///
    /// `base` defaults to the tree's root link, `tip` to the only leaf below `base`. Poses are in
    /// the frame of the base link: fixed joints before the first movable joint are folded into
    /// that joint's origin, fixed joints after the last one into [`Robot::flange`], and
    /// [`Robot::base`] is the identity. Joint names are the URDF joint names, the robot's name
    /// is the URDF robot name. A revolute or prismatic joint without a `<limit>` element, or
    /// with both bounds infinite (URDF 1.2 omitted bounds), has no limits. A joint's
    /// `<limit velocity="…"/>` (rad/s, m/s) becomes its entry of [`Robot::velocity_limits`],
    /// the servo's default joint speed limit; a velocity of `0` (what exporters write for "not
    /// set") or an absent `<limit>` leaves it `None`.
    ///
    /// ```
    /// use singid::Robot;
    /// let urdf = r#"<robot name="arm">
    ///   <link name="base"/><link name="upper"/><link name="tool"/>
    ///   <joint name="shoulder" type="revolute">
    ///     <parent link="base"/><child link="upper"/>
    ///     <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 0 1"/>
    ///     <limit lower="-3" upper="3" effort="10" velocity="1"/>
    ///   </joint>
    ///   <joint name="tool_mount" type="fixed">
    ///     <parent link="upper"/><child link="tool"/><origin xyz="1 0 0"/>
    ///   </joint>
    /// </robot>"#;
    /// let robot = Robot::from_urdf_str(urdf, None, None)?;
    /// assert_eq!(robot.joints()[0].name, "shoulder");
    /// assert_eq!(robot.velocity_limits(), &[Some(1.0)]);
    /// let pose = robot.fk(&[std::f64::consts::FRAC_PI_2])?;
    /// assert!((pose.translation.vector - nalgebra::Vector3::new(0.0, 1.0, 0.5)).norm() < 1e-15);
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// - [`Error::UrdfParse`]: malformed XML or URDF, or a URDF without links;
    /// - [`Error::NotATree`]: duplicate link or joint names, a joint whose parent or child link
    ///   is not defined, a link with two parent joints, a cycle, several root links;
    /// - [`Error::UnknownLink`]: `base` or `tip` is not a link of the URDF (the error lists the
    ///   links);
    /// - [`Error::AmbiguousTip`]: `tip` not given and several leaves below `base` (the error
    ///   lists them);
    /// - [`Error::NoPath`]: `tip` does not lie below `base`;
    /// - [`Error::UnsupportedJoint`]: a floating, planar or spherical joint on the chain;
    /// - [`Error::MimicJoint`]: a movable joint on the chain that mimics another;
    /// - [`Error::NonFinite`]: a non-finite origin, axis or limit (a NaN velocity included) on
    ///   the chain;
    /// - [`Error::InvalidParameter`]: a zero axis, `lower > upper`, a negative velocity limit, or
    ///   a chain without a movable joint.
    pub fn from_urdf_str(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<Self> {
        let urdf = parse(text)?;
        let tree = Tree::new(&urdf)?;
        let base = match base {
            Some(name) => tree.link(name)?,
            None => tree.root,
        };
        let tip = match tip {
            Some(name) => tree.link(name)?,
            None => tree.only_leaf_below(base)?,
        };
        let path = tree.path(base, tip)?;
        build(&tree, &path, base, tip)
    }

    /// Builds the serial chain from `base` to `tip` of a URDF file.
    ///
    /// # Errors
    /// As [`Robot::from_urdf_str`], [`Error::FileNotFound`] when `path` does not exist, and
    /// [`Error::UrdfParse`] when the file cannot be read otherwise (a directory, no permission,
    /// not UTF-8).
    pub fn from_urdf_file(path: impl AsRef<Path>, base: Option<&str>, tip: Option<&str>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => Error::FileNotFound {
                path: path.to_path_buf(),
            },
            _ => Error::UrdfParse(format!("cannot read '{}': {e}", path.display())),
        })?;
        Self::from_urdf_str(&text, base, tip)
    }
}

/// Parses with urdf-rs. A panic inside the XML stack is turned into [`Error::UrdfParse`] so that
/// no input can unwind through singid (and into Python).
fn parse(text: &str) -> Result<urdf_rs::Robot> {
    check_nesting(text)?;
    match panic::catch_unwind(AssertUnwindSafe(|| urdf_rs::read_from_string(text))) {
        Ok(Ok(robot)) => Ok(robot),
        Ok(Err(e)) => Err(Error::UrdfParse(e.to_string())),
        Err(_) => Err(Error::UrdfParse("the XML parser failed on this input".into())),
    }
}

/// Rejects text whose elements nest deeper than [`MAX_XML_DEPTH`].
///
/// A light scan: start tags open a level unless they end in `/>` (quoted attribute values may
/// hold `>`), end tags close one; comments, CDATA sections, processing instructions and
/// declarations are skipped. It never counts fewer levels than a parser that accepts the text
/// would build; malformed text is left for urdf-rs to report.
fn check_nesting(text: &str) -> Result<()> {
    let bytes = text.as_bytes();
    let find = |from: usize, pattern: &[u8]| {
        bytes
            .get(from..)
            .and_then(|rest| rest.windows(pattern.len()).position(|w| w == pattern))
            .map_or(bytes.len(), |at| from + at + pattern.len())
    };
    let mut depth = 0_usize;
    let mut i = 0;
    while let Some(at) = bytes[i..].iter().position(|&b| b == b'<') {
        i += at + 1;
        let rest = &bytes[i..];
        if rest.starts_with(b"!--") {
            i = find(i + 3, b"-->");
        } else if rest.starts_with(b"![CDATA[") {
            i = find(i + 8, b"]]>");
        } else if rest.starts_with(b"?") {
            i = find(i + 1, b"?>");
        } else if rest.starts_with(b"!") {
            i = find(i + 1, b">");
        } else if rest.starts_with(b"/") {
            depth = depth.saturating_sub(1);
            i = find(i + 1, b">");
        } else {
            let mut quote = None;
            let mut j = i;
            while j < bytes.len() {
                match (quote, bytes[j]) {
                    (None, b'"' | b'\'') => quote = Some(bytes[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            let self_closing = j < bytes.len() && j > i && bytes[j - 1] == b'/';
            if !self_closing {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(Error::UrdfParse(format!(
                        "XML elements nest deeper than {MAX_XML_DEPTH} levels"
                    )));
                }
            }
            i = (j + 1).min(bytes.len());
        }
    }
    Ok(())
}

/// The first [`MAX_LISTED`] of `items` joined by `separator`, and how many more there are.
fn listing(items: impl ExactSizeIterator<Item = String>, separator: &str) -> String {
    let total = items.len();
    let mut listed: Vec<String> = items.take(MAX_LISTED).collect();
    if total > MAX_LISTED {
        listed.push(format!("and {} more", total - MAX_LISTED));
    }
    listed.join(separator)
}

/// The rotation of a URDF `rpy` triple: `Rz(yaw) · Ry(pitch) · Rx(roll)` (fixed axes x, y, z).
fn rpy_to_rotation(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
}

/// The transform of a URDF `<origin xyz rpy>`: translation `xyz`, then the `rpy` rotation.
fn pose_to_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(Translation3::new(x, y, z), rpy_to_rotation(roll, pitch, yaw))
}

/// The links and joints of a URDF, checked to form one tree.
struct Tree<'a> {
    urdf: &'a urdf_rs::Robot,
    /// Link index by name.
    links: HashMap<&'a str, usize>,
    /// For each link, the joint of which it is the child (`None` for the root).
    parent_joint: Vec<Option<usize>>,
    /// For each joint, the indices of its parent and child links.
    ends: Vec<(usize, usize)>,
    /// For each link, the joints of which it is the parent.
    child_joints: Vec<Vec<usize>>,
    /// The root link.
    root: usize,
}

impl<'a> Tree<'a> {
    fn new(urdf: &'a urdf_rs::Robot) -> Result<Self> {
        if urdf.links.is_empty() {
            return Err(Error::UrdfParse("the URDF defines no links".into()));
        }
        let mut links = HashMap::with_capacity(urdf.links.len());
        for (i, link) in urdf.links.iter().enumerate() {
            if links.insert(link.name.as_str(), i).is_some() {
                return Err(Error::NotATree(format!("link '{}' is defined twice", link.name)));
            }
        }
        let mut joint_names = HashSet::with_capacity(urdf.joints.len());
        for joint in &urdf.joints {
            if !joint_names.insert(joint.name.as_str()) {
                return Err(Error::NotATree(format!(
                    "joint '{}' is defined twice",
                    joint.name
                )));
            }
        }
        let mut parent_joint = vec![None; urdf.links.len()];
        let mut child_joints = vec![Vec::new(); urdf.links.len()];
        let mut ends = Vec::with_capacity(urdf.joints.len());
        for (j, joint) in urdf.joints.iter().enumerate() {
            let end = |role: &str, name: &str| {
                links.get(name).copied().ok_or_else(|| {
                    Error::NotATree(format!(
                        "joint '{}' has {role} link '{name}', which is not defined",
                        joint.name
                    ))
                })
            };
            let parent = end("parent", &joint.parent.link)?;
            let child = end("child", &joint.child.link)?;
            if parent == child {
                return Err(Error::NotATree(format!(
                    "joint '{}' connects link '{}' to itself",
                    joint.name, joint.parent.link
                )));
            }
            if let Some(other) = parent_joint[child] {
                let other: &urdf_rs::Joint = &urdf.joints[other];
                return Err(Error::NotATree(format!(
                    "link '{}' is the child of two joints, '{}' and '{}'",
                    joint.child.link, other.name, joint.name
                )));
            }
            parent_joint[child] = Some(j);
            child_joints[parent].push(j);
            ends.push((parent, child));
        }
        let roots: Vec<usize> = (0..urdf.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let mut tree = Self {
            urdf,
            links,
            parent_joint,
            ends,
            child_joints,
            root: 0,
        };
        match roots.as_slice() {
            [] => return Err(tree.cycle_error(0)),
            [root] => tree.root = *root,
            _ => {
                let roots = roots.iter().map(|&l| format!("'{}'", urdf.links[l].name));
                return Err(Error::NotATree(format!(
                    "it has several root links ({}); links must hang from a single root",
                    listing(roots, ", ")
                )));
            }
        }
        // Each link has at most one parent, so a link not reached from the root lies on a cycle
        // or hangs below one.
        let mut reached = vec![false; urdf.links.len()];
        let mut stack = vec![tree.root];
        while let Some(link) = stack.pop() {
            reached[link] = true;
            stack.extend(tree.child_joints[link].iter().map(|&j| tree.ends[j].1));
        }
        if let Some(link) = reached.iter().position(|r| !r) {
            return Err(tree.cycle_error(link));
        }
        Ok(tree)
    }

    /// The error for a cycle found by walking up the parent joints from `link`, which must not be
    /// connected to a root.
    fn cycle_error(&self, link: usize) -> Error {
        let mut seen = vec![false; self.parent_joint.len()];
        let mut cur = link;
        while !seen[cur] {
            seen[cur] = true;
            match self.parent_joint[cur] {
                Some(j) => cur = self.ends[j].0,
                None => break,
            }
        }
        // `cur` is on the cycle; walk it once more to list its joints in order.
        let mut cycle = Vec::new();
        let start = cur;
        while let Some(j) = self.parent_joint[cur] {
            cycle.push(format!("'{}'", self.urdf.joints[j].name));
            cur = self.ends[j].0;
            if cur == start || cycle.len() > self.parent_joint.len() {
                break;
            }
        }
        cycle.reverse();
        Error::NotATree(format!(
            "the joints {} form a cycle through link '{}'",
            listing(cycle.into_iter(), " -> "),
            self.urdf.links[start].name
        ))
    }

    /// The link called `name`; the error lists the URDF's links.
    fn link(&self, name: &str) -> Result<usize> {
        self.links.get(name).copied().ok_or_else(|| {
            let (candidates, omitted) = error::candidates(self.urdf.links.iter().map(|l| l.name.clone()));
            Error::UnknownLink {
                link: name.to_owned(),
                candidates,
                omitted,
            }
        })
    }

    /// The only leaf in the subtree of `base` (`base` itself when it has no children).
    fn only_leaf_below(&self, base: usize) -> Result<usize> {
        let mut leaves = Vec::new();
        let mut stack = vec![base];
        while let Some(link) = stack.pop() {
            let children = &self.child_joints[link];
            if children.is_empty() {
                leaves.push(link);
            }
            stack.extend(children.iter().map(|&j| self.ends[j].1));
        }
        leaves.sort_unstable();
        if let [leaf] = leaves.as_slice() {
            return Ok(*leaf);
        }
        let (candidates, omitted) =
            error::candidates(leaves.iter().map(|&l| self.urdf.links[l].name.clone()));
        Err(Error::AmbiguousTip { candidates, omitted })
    }

    /// The joints from `base` down to `tip`, in chain order.
    fn path(&self, base: usize, tip: usize) -> Result<Vec<usize>> {
        let mut path = Vec::new();
        let mut cur = tip;
        while cur != base {
            match self.parent_joint[cur] {
                // The tree has no cycle, so this walk ends at the root at the latest.
                Some(j) if path.len() < self.ends.len() => {
                    path.push(j);
                    cur = self.ends[j].0;
                }
                _ => {
                    return Err(Error::NoPath {
                        base: self.urdf.links[base].name.clone(),
                        tip: self.urdf.links[tip].name.clone(),
                    })
                }
            }
        }
        path.reverse();
        Ok(path)
    }
}

/// Builds the robot from the joints of `path` (chain order).
fn build(tree: &Tree<'_>, path: &[usize], base: usize, tip: usize) -> Result<Robot> {
    let urdf = tree.urdf;
    let mut joints = Vec::new();
    let mut velocity_limits = Vec::new();
    // Fixed transforms since the last movable joint.
    let mut carry = Isometry3::identity();
    for &j in path {
        let joint = &urdf.joints[j];
        let name = &joint.name;
        let kind = match joint.joint_type {
            JointType::Revolute | JointType::Continuous => Some(JointKind::Revolute),
            JointType::Prismatic => Some(JointKind::Prismatic),
            JointType::Fixed => None,
            JointType::Floating | JointType::Planar | JointType::Spherical => {
                return Err(Error::UnsupportedJoint {
                    joint: name.clone(),
                    kind: joint_type_name(&joint.joint_type).into(),
                })
            }
        };
        check_finite(&format!("origin xyz of joint '{name}'"), &joint.origin.xyz.0)?;
        check_finite(&format!("origin rpy of joint '{name}'"), &joint.origin.rpy.0)?;
        let origin = pose_to_isometry(&joint.origin);
        let Some(kind) = kind else {
            carry *= origin;
            continue;
        };
        if let Some(mimic) = &joint.mimic {
            return Err(Error::MimicJoint {
                joint: name.clone(),
                mimicked: mimic.joint.clone(),
            });
        }
        check_finite(&format!("axis of joint '{name}'"), &joint.axis.xyz.0)?;
        let axis = Unit::try_new(Vector3::from(joint.axis.xyz.0), MIN_AXIS_NORM).ok_or_else(|| {
            Error::InvalidParameter {
                name: format!("axis of joint '{name}'"),
                reason: format!(
                    "{:?} is a zero vector; a {} joint needs a direction",
                    joint.axis.xyz.0,
                    joint_type_name(&joint.joint_type)
                ),
            }
        })?;
        let limits = if joint.joint_type == JointType::Continuous {
            None
        } else {
            limits(name, &joint.limit)?
        };
        velocity_limits.push(velocity_limit(name, joints.len(), &joint.limit)?);
        joints.push(Joint {
            name: name.clone(),
            kind,
            origin: carry * origin,
            axis,
            limits,
        });
        carry = Isometry3::identity();
    }
    if joints.is_empty() {
        return Err(Error::InvalidParameter {
            name: "URDF chain".into(),
            reason: format!(
                "the chain from link '{}' to link '{}' has no revolute, continuous or prismatic joint",
                urdf.links[base].name, urdf.links[tip].name
            ),
        });
    }
    Robot::new(urdf.name.clone(), joints, carry)?.with_velocity_limits(&velocity_limits)
}

/// The speed limit `<limit velocity="…"/>` of the movable joint `joint` (number `index` of the
/// chain): `None` when the `<limit>` element is absent, or its velocity is `0` (the value
/// exporters write for "not set"; a joint that cannot move is a fixed joint) or `+∞`.
///
/// # Errors
/// [`Error::NonFinite`] for NaN, [`Error::InvalidParameter`] for a negative velocity.
fn velocity_limit(joint: &str, index: usize, limit: &JointLimit) -> Result<Option<f64>> {
    if *limit == JointLimit::default() || limit.velocity == 0.0 {
        return Ok(None);
    }
    crate::model::checked_velocity_limit(joint, index, Some(limit.velocity))
}

/// The limits of a revolute or prismatic joint: `None` when the `<limit>` element is absent
/// (urdf-rs then gives its default, all zero) or both bounds are infinite.
fn limits(joint: &str, limit: &JointLimit) -> Result<Option<Limits>> {
    if *limit == JointLimit::default() || (limit.lower == f64::NEG_INFINITY && limit.upper == f64::INFINITY) {
        return Ok(None);
    }
    let what = format!("limits of joint '{joint}'");
    for (index, value) in [limit.lower, limit.upper].into_iter().enumerate() {
        if value.is_nan() {
            return Err(Error::NonFinite { what, index, value });
        }
    }
    if limit.lower > limit.upper {
        return Err(Error::InvalidParameter {
            name: what,
            reason: format!("lower bound {} is above upper bound {}", limit.lower, limit.upper),
        });
    }
    Limits::new(limit.lower, limit.upper).map(Some)
}

fn joint_type_name(kind: &JointType) -> &'static str {
    match kind {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Matrix3;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn rpy_quarter_turns_match_hand_computed_matrices() {
        // roll = 90°: Rx maps y to z and z to -y.
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
        assert_relative_eq!(
            *rpy_to_rotation(FRAC_PI_2, 0.0, 0.0).to_rotation_matrix().matrix(),
            rx,
            epsilon = 1e-15
        );
        // roll = 90°, yaw = 90°: Rz(90°) · Rx(90°) maps x to y, y to z, z to x.
        let rzx = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        assert_relative_eq!(
            *rpy_to_rotation(FRAC_PI_2, 0.0, FRAC_PI_2)
                .to_rotation_matrix()
                .matrix(),
            rzx,
            epsilon = 1e-15
        );
        // pitch = 90°, yaw = 90°: Ry(90°) maps x to -z, y to y, z to x; Rz(90°) then maps
        // -z to -z, y to -x, x to y. Columns (images of x, y, z): -z, -x, y.
        let rzy = Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0);
        assert_relative_eq!(
            *rpy_to_rotation(0.0, FRAC_PI_2, FRAC_PI_2)
                .to_rotation_matrix()
                .matrix(),
            rzy,
            epsilon = 1e-15
        );
    }

    #[test]
    fn rpy_matches_the_closed_form() {
        // R = Rz(y) Ry(p) Rx(r), written out entry by entry.
        let (r, p, y) = (0.3_f64, -0.7_f64, 2.1_f64);
        let (sr, cr) = r.sin_cos();
        let (sp, cp) = p.sin_cos();
        let (sy, cy) = y.sin_cos();
        let expected = Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        );
        assert_relative_eq!(
            *rpy_to_rotation(r, p, y).to_rotation_matrix().matrix(),
            expected,
            epsilon = 1e-15
        );
    }

    #[test]
    fn nesting_scan_counts_elements_only() {
        let nest = |n: usize| format!("{}{}", "<a>".repeat(n), "</a>".repeat(n));
        assert!(check_nesting(&nest(MAX_XML_DEPTH)).is_ok());
        assert!(matches!(
            check_nesting(&nest(MAX_XML_DEPTH + 1)),
            Err(Error::UrdfParse(_))
        ));
        // Siblings, self-closing tags (also with '>' or '/>' in a quoted value), comments, CDATA,
        // declarations and processing instructions add no level.
        let flat = format!(
            "<?xml version=\"1.0\"?><!DOCTYPE robot><r>{}</r>",
            "<a/><b x='>'/><c y=\"/>\"></c><!-- <d><d><d> --><![CDATA[<e><e>]]><?pi <f>?>".repeat(200)
        );
        assert!(check_nesting(&flat).is_ok());
        // Unterminated constructs end the scan without a panic.
        for text in ["<", "<!--", "<![CDATA[", "<?", "<!", "</", "<a x='", "<a/", "<a"] {
            assert!(check_nesting(text).is_ok(), "{text}");
        }
    }

    #[test]
    fn origin_translates_then_rotates() {
        let pose = urdf_rs::Pose {
            xyz: urdf_rs::Vec3([1.0, 2.0, 3.0]),
            rpy: urdf_rs::Vec3([0.0, 0.0, FRAC_PI_2]),
        };
        let iso = pose_to_isometry(&pose);
        // A point on the child's x axis lands at xyz + parent y.
        let p = iso * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert_relative_eq!(p.coords, Vector3::new(1.0, 3.0, 3.0), epsilon = 1e-15);
    }
}
