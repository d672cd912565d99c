//! Recorded human motion: a skeleton (a joint hierarchy with offsets) and its frames, read from a
//! BVH file (the interchange format of motion capture) or a DeepMimic motion file (the clips the
//! `pybullet` wheel ships), and played back with the rotations interpolated (slerp) between
//! frames and the root's position linearly: positions continuous, speeds finite.
//!
//! Everything is converted on loading to the cell's convention: metres (`unit_m`), z up (a Y-up
//! file is turned +90° about x: y → z, z → −y, so a Y-up file facing +x with its left at −z keeps
//! facing +x with its left at +y).

use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion};

use crate::error::{Error, Result};
use crate::math::Vec3;

/// A rotation (unit quaternion).
pub type Rot = UnitQuaternion<f64>;

/// One joint of a clip's skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name in the file.
    pub name: String,
    /// Its parent (None for the root).
    pub parent: Option<usize>,
    /// Where it sits in its parent's frame at rest \[m\] (z up).
    pub offset: Vec3,
    /// End sites below it (BVH `End Site`, the DeepMimic foot's sole and hand) in its own frame
    /// \[m\]: points of the body, not joints.
    pub ends: Vec<Vec3>,
}

/// One frame: the root's position \[m\] and every joint's rotation in its parent's frame (the
/// root's in the file's world frame), all converted to z up.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The root joint's position.
    pub root: Vec3,
    /// One rotation per joint, in [`Clip::joints`]' order.
    pub rotations: Vec<Rot>,
}

/// The file a clip came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClipFormat {
    /// Biovision hierarchy (`.bvh`).
    Bvh,
    /// DeepMimic's motion file (`.txt`, JSON).
    DeepMimic,
}

/// A recorded motion: a skeleton and its frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Which format it was read from.
    pub format: ClipFormat,
    /// The joints, every parent before its children.
    pub joints: Vec<Joint>,
    /// The frames.
    pub frames: Vec<Frame>,
    /// Time between frames \[s\].
    pub frame_s: f64,
    /// Whether the file says its last frame meets its first again (DeepMimic `"Loop": "wrap"`).
    pub wraps: bool,
}

/// The up axis of a clip file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Up {
    /// Y up (BVH from CMU's library, DeepMimic).
    Y,
    /// Z up.
    Z,
}

impl Up {
    /// A vector of the file in the cell's z-up convention.
    fn vector(self, v: Vec3) -> Vec3 {
        match self {
            Up::Y => Vec3::new(v.x, -v.z, v.y),
            Up::Z => v,
        }
    }

    /// A rotation of the file in the cell's z-up convention (conjugated by the change of axes).
    fn rotation(self, q: Rot) -> Rot {
        match self {
            Up::Y => {
                let r = Rot::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2);
                r * q * r.inverse()
            }
            Up::Z => q,
        }
    }
}

/// Spherical linear interpolation along the shorter arc (the quaternions' sign flipped when
/// they are more than 90° apart on the sphere), normalised linear interpolation where they
/// nearly coincide.
pub fn slerp(a: &Rot, b: &Rot, alpha: f64) -> Rot {
    let (qa, mut qb) = (a.into_inner().coords, b.into_inner().coords);
    let mut dot = qa.dot(&qb);
    if dot < 0.0 {
        qb = -qb;
        dot = -dot;
    }
    let q = if dot > 0.9995 {
        qa + (qb - qa) * alpha
    } else {
        let theta = dot.min(1.0).acos();
        let s = theta.sin();
        qa * (((1.0 - alpha) * theta).sin() / s) + qb * ((alpha * theta).sin() / s)
    };
    Rot::new_normalize(Quaternion::from(q))
}

impl Clip {
    /// Reads a clip: `.bvh` as BVH, anything else as a DeepMimic motion file; lengths times
    /// `unit_m`, `up` the file's up axis. Errors name the file, the line or frame, and what is
    /// allowed.
    pub fn from_file(path: &Path, unit_m: f64, up: Up) -> Result<Clip> {
        let text = std::fs::read_to_string(path).map_err(Error::io(path, "cannot read"))?;
        let is_bvh = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
        if is_bvh {
            parse_bvh(path, &text, unit_m, up)
        } else {
            parse_deepmimic(path, &text, unit_m, up)
        }
    }

    /// Duration from the first frame to the last \[s\].
    pub fn duration(&self) -> f64 {
        (self.frames.len() - 1) as f64 * self.frame_s
    }

    /// This clip low-pass filtered: every frame's root position and rotations replaced by their
    /// average over the frames within `half_width_s` \[s\] on either side, weighted by a triangle
    /// (1 at the frame, 0 at the half width; each rotation's sign aligned with the frame's own,
    /// the weighted sum normalised), the window narrowed near the clip's ends to what both sides
    /// have (the first and last frames stay as recorded, and with them how far the clip walks).
    /// Spreads a recording's jump over the window; 0 leaves the clip as recorded.
    pub fn smoothed(mut self, half_width_s: f64) -> Clip {
        let k = (half_width_s / self.frame_s).floor() as isize;
        if k < 1 {
            return self;
        }
        let n = self.frames.len() as isize;
        let original = self.frames.clone();
        for (i, frame) in self.frames.iter_mut().enumerate() {
            let i = i as isize;
            let reach = k.min(i).min(n - 1 - i);
            let window: Vec<(usize, f64)> =
                (-reach..=reach).map(|d| ((i + d) as usize, 1.0 - d.abs() as f64 / (k + 1) as f64)).collect();
            let total: f64 = window.iter().map(|w| w.1).sum();
            frame.root = window.iter().map(|&(j, w)| original[j].root * w).sum::<Vec3>() / total;
            for q in 0..frame.rotations.len() {
                let own = original[i as usize].rotations[q].into_inner().coords;
                let mut sum = nalgebra::Vector4::zeros();
                for &(j, w) in &window {
                    let c = original[j].rotations[q].into_inner().coords;
                    sum += if c.dot(&own) < 0.0 { -c } else { c } * w;
                }
                frame.rotations[q] = Rot::new_normalize(Quaternion::from(sum));
            }
        }
        self
    }

    /// The joint named `name`.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The joints' names, comma-separated (for messages).
    pub fn joint_names(&self) -> String {
        self.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
    }

    /// The root's position and every rotation at clip time `tau` ∈ [0, duration] \[s\]: the two
    /// frames around it interpolated (lerp, slerp).
    pub fn frame_at(&self, tau: f64) -> (Vec3, Vec<Rot>) {
        let n = self.frames.len();
        let x = (tau / self.frame_s).clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n - 2);
        let alpha = x - i as f64;
        let (a, b) = (&self.frames[i], &self.frames[i + 1]);
        let root = a.root + (b.root - a.root) * alpha;
        let rotations = a.rotations.iter().zip(&b.rotations).map(|(p, q)| slerp(p, q, alpha)).collect();
        (root, rotations)
    }

    /// Forward kinematics of `rotations` with the root at `root` and the joint offsets
    /// `offsets` (the clip's own, or rescaled): each joint's position and world rotation.
    pub fn pose(&self, offsets: &[Vec3], root: Vec3, rotations: &[Rot]) -> Vec<(Vec3, Rot)> {
        let mut out: Vec<(Vec3, Rot)> = Vec::with_capacity(self.joints.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let placed = match joint.parent {
                None => (root + offsets[j], rotations[j]),
                Some(p) => {
                    let (pp, pr) = out[p];
                    (pp + pr * offsets[j], pr * rotations[j])
                }
            };
            out.push(placed);
        }
        out
    }

    /// The rest pose's positions (every rotation the identity, the root at the origin).
    pub fn rest_positions(&self, offsets: &[Vec3]) -> Vec<Vec3> {
        let ids = vec![Rot::identity(); self.joints.len()];
        self.pose(offsets, Vec3::zeros(), &ids).into_iter().map(|p| p.0).collect()
    }

    /// The joints from `from` (excluded) down to `to` (included), if `to` lies below `from`.
    pub fn chain(&self, from: usize, to: usize) -> Option<Vec<usize>> {
        let mut path = Vec::new();
        let mut j = to;
        while j != from {
            path.push(j);
            j = self.joints[j].parent?;
        }
        path.reverse();
        Some(path)
    }

    /// Every joint below `j` (its subtree, `j` excluded).
    pub fn descendants(&self, j: usize) -> Vec<usize> {
        (0..self.joints.len()).filter(|&k| k != j && self.chain(j, k).is_some()).collect()
    }
}

/// A finite number of a clip file, or an error naming where.
fn finite(path: &Path, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(path, key, format!("is {v}; allowed: a finite number")))
    }
}

/// A unit quaternion (w, x, y, z) of a clip file, normalised; a norm of 0 (or not finite) is an
/// error naming where.
fn quaternion(path: &Path, key: &str, w: f64, x: f64, y: f64, z: f64) -> Result<Rot> {
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !(norm.is_finite() && norm > 1e-9) {
        return Err(Error::invalid(
            path,
            key,
            format!(
                "is the quaternion ({w}, {x}, {y}, {z}) of norm {norm}; allowed: a rotation (a quaternion of norm 1)"
            ),
        ));
    }
    Ok(Rot::new_normalize(q))
}

/// DeepMimic's humanoid (`pybullet_data/humanoid/humanoid.urdf` at the 0.25 scale pybullet loads
/// it with; Y up, x forward, z to the right), joint by joint: (name, parent, offset \[m\], kind of
/// its entry in a frame, end sites). The sole below each ankle is the foot box's underside, the
/// hand's end the wrist sphere's surface (0.04 m): points of the body for its rest height and
/// reach. `tests/human_recorded.rs` reads the shipped URDF and checks every offset.
pub const DEEPMIMIC_HUMANOID: [(&str, Option<usize>, [f64; 3], DeepMimicDof, &[[f64; 3]]); 15] = [
    ("root", None, [0.0, 0.0, 0.0], DeepMimicDof::Root, &[]),
    ("chest", Some(0), [0.0, 0.236151, 0.0], DeepMimicDof::Spherical, &[]),
    ("neck", Some(1), [0.0, 0.223894, 0.0], DeepMimicDof::Spherical, &[]),
    ("right_hip", Some(0), [0.0, 0.0, 0.084887], DeepMimicDof::Spherical, &[]),
    ("right_knee", Some(3), [0.0, -0.421546, 0.0], DeepMimicDof::Revolute, &[]),
    ("right_ankle", Some(4), [0.0, -0.40987, 0.0], DeepMimicDof::Spherical, &[[0.045, -0.05, 0.0]]),
    ("right_shoulder", Some(1), [-0.02405, 0.2435, 0.18311], DeepMimicDof::Spherical, &[]),
    ("right_elbow", Some(6), [0.0, -0.274788, 0.0], DeepMimicDof::Revolute, &[]),
    ("right_wrist", Some(7), [0.0, -0.258947, 0.0], DeepMimicDof::Fixed, &[[0.0, -0.04, 0.0]]),
    ("left_hip", Some(0), [0.0, 0.0, -0.084887], DeepMimicDof::Spherical, &[]),
    ("left_knee", Some(9), [0.0, -0.421546, 0.0], DeepMimicDof::Revolute, &[]),
    ("left_ankle", Some(10), [0.0, -0.40987, 0.0], DeepMimicDof::Spherical, &[[0.045, -0.05, 0.0]]),
    ("left_shoulder", Some(1), [-0.02405, 0.2435, -0.18311], DeepMimicDof::Spherical, &[]),
    ("left_elbow", Some(12), [0.0, -0.274788, 0.0], DeepMimicDof::Revolute, &[]),
    ("left_wrist", Some(13), [0.0, -0.258947, 0.0], DeepMimicDof::Fixed, &[[0.0, -0.04, 0.0]]),
];

/// How a joint of DeepMimic's humanoid enters a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeepMimicDof {
    /// Position (3) and rotation (w, x, y, z).
    Root,
    /// A quaternion (w, x, y, z).
    Spherical,
    /// An angle about the joint's z axis \[rad\].
    Revolute,
    /// Nothing: rigid with its parent.
    Fixed,
}

/// The order in which a DeepMimic frame lists the joints after its duration and root: chest,
/// neck, right hip, knee, ankle, shoulder, elbow, then the left ones (indices of
/// [`DEEPMIMIC_HUMANOID`]).
const DEEPMIMIC_ORDER: [usize; 12] = [1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13];

/// Numbers per DeepMimic frame: duration, root position (3), root rotation (4), then 8
/// quaternions and 4 angles.
pub const DEEPMIMIC_FRAME_LEN: usize = 44;

fn parse_deepmimic(path: &Path, text: &str, unit_m: f64, up: Up) -> Result<Clip> {
    let doc: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| Error::Parse { file: path.into(), message: format!("not a DeepMimic motion file (JSON): {e}") })?;
    let frames_json = doc.get("Frames").and_then(|f| f.as_array()).ok_or_else(|| {
        Error::invalid(
            path,
            "Frames",
            "is missing; allowed: a DeepMimic motion file ({\"Loop\": ..., \"Frames\": [[...], ...]})",
        )
    })?;
    if frames_json.len() < 2 {
        return Err(Error::invalid(
            path,
            "Frames",
            format!("holds {} frames; allowed: two or more", frames_json.len()),
        ));
    }
    let wraps = match doc.get("Loop").and_then(|l| l.as_str()) {
        None | Some("none") => false,
        Some("wrap") => true,
        Some(other) => {
            return Err(Error::invalid(path, "Loop", format!("is {other:?}; allowed: \"wrap\" or \"none\"")))
        }
    };
    let joints: Vec<Joint> = DEEPMIMIC_HUMANOID
        .iter()
        .map(|(name, parent, o, _, ends)| Joint {
            name: name.to_string(),
            parent: *parent,
            offset: up.vector(Vec3::from(*o)) * unit_m,
            ends: ends.iter().map(|e| up.vector(Vec3::from(*e)) * unit_m).collect(),
        })
        .collect();
    let mut frames = Vec::with_capacity(frames_json.len());
    let mut frame_s = None;
    for (i, f) in frames_json.iter().enumerate() {
        let key = |k: usize| format!("Frames[{i}][{k}]");
        let values = f.as_array().filter(|v| v.len() == DEEPMIMIC_FRAME_LEN).ok_or_else(|| {
            Error::invalid(path, format!("Frames[{i}]"), format!("is not a list of {DEEPMIMIC_FRAME_LEN} numbers; allowed: [duration, root position (3), root rotation (w, x, y, z), chest, neck, right hip (quaternions), right knee (angle), right ankle, right shoulder (quaternions), right elbow (angle), left hip, left knee, left ankle, left shoulder, left elbow]"))
        })?;
        let mut v = Vec::with_capacity(DEEPMIMIC_FRAME_LEN);
        for (k, x) in values.iter().enumerate() {
            let x =
                x.as_f64().ok_or_else(|| Error::invalid(path, key(k), "is not a number; allowed: a finite number"))?;
            v.push(finite(path, &key(k), x)?);
        }
        if i + 1 < frames_json.len() {
            let d = v[0];
            if !(d > 0.0) {
                return Err(Error::invalid(path, key(0), format!("is a frame duration of {d} s; allowed: > 0")));
            }
            match frame_s {
                None => frame_s = Some(d),
                Some(f0) if (d - f0).abs() > 1e-6 * f0 => {
                    return Err(Error::invalid(path, key(0), format!("is a frame duration of {d} s, and frame 0's is {f0} s; allowed: one duration for every frame")));
                }
                Some(_) => {}
            }
        }
        let mut rotations = vec![Rot::identity(); joints.len()];
        rotations[0] = up.rotation(quaternion(path, &key(4), v[4], v[5], v[6], v[7])?);
        let mut at = 8;
        for &j in &DEEPMIMIC_ORDER {
            match DEEPMIMIC_HUMANOID[j].3 {
                DeepMimicDof::Spherical => {
                    rotations[j] = up.rotation(quaternion(path, &key(at), v[at], v[at + 1], v[at + 2], v[at + 3])?);
                    at += 4;
                }
                DeepMimicDof::Revolute => {
                    rotations[j] = up.rotation(Rot::from_axis_angle(&Vec3::z_axis(), v[at]));
                    at += 1;
                }
                DeepMimicDof::Root | DeepMimicDof::Fixed => {}
            }
        }
        frames.push(Frame { root: up.vector(Vec3::new(v[1], v[2], v[3])) * unit_m, rotations });
    }
    Ok(Clip { format: ClipFormat::DeepMimic, joints, frames, frame_s: frame_s.expect("two frames or more"), wraps })
}

/// A BVH channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channel {
    Position(usize),
    Rotation(usize),
}

fn parse_bvh(path: &Path, text: &str, unit_m: f64, up: Up) -> Result<Clip> {
    let bad = |line: usize, what: String| Error::Parse { file: path.into(), message: format!("line {line}: {what}") };
    // Tokens with their line numbers.
    let tokens: Vec<(usize, &str)> =
        text.lines().enumerate().flat_map(|(n, l)| l.split_whitespace().map(move |t| (n + 1, t))).collect();
    let mut i = 0;
    let mut next = |what: &str| -> Result<(usize, &str)> {
        let t = tokens
            .get(i)
            .copied()
            .ok_or_else(|| bad(tokens.last().map_or(1, |t| t.0), format!("the file ends where {what} was expected")))?;
        i += 1;
        Ok(t)
    };
    let (n, t) = next("HIERARCHY")?;
    if t != "HIERARCHY" {
        return Err(bad(n, format!("`{t}`; allowed: a BVH file beginning with HIERARCHY")));
    }
    let mut joints: Vec<Joint> = Vec::new();
    let mut channels: Vec<(usize, Vec<Channel>)> = Vec::new();
    let mut stack: Vec<Option<usize>> = Vec::new();
    let mut pending: Option<(String, Option<usize>, bool)> = None;
    loop {
        let (n, t) = next("ROOT, JOINT, End Site, } or MOTION")?;
        match t {
            "ROOT" | "JOINT" => {
                let (_, name) = next("a joint name")?;
                if t == "ROOT" && !joints.is_empty() {
                    return Err(bad(n, "a second ROOT; allowed: one skeleton".into()));
                }
                pending = Some((name.to_string(), stack.last().copied().flatten(), false));
            }
            "End" => {
                let (n2, site) = next("Site")?;
                if site != "Site" {
                    return Err(bad(n2, format!("`End {site}`; allowed: End Site")));
                }
                pending = Some((String::new(), stack.last().copied().flatten(), true));
            }
            "{" => {
                let Some((name, parent, end)) = pending.take() else {
                    return Err(bad(n, "`{` without a joint; allowed: ROOT name {, JOINT name { or End Site {".into()));
                };
                let (n2, o) = next("OFFSET")?;
                if o != "OFFSET" {
                    return Err(bad(n2, format!("`{o}`; allowed: OFFSET x y z")));
                }
                let mut offset = [0.0; 3];
                for (k, v) in offset.iter_mut().enumerate() {
                    let (n3, x) = next("an offset")?;
                    *v = x
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(n3, format!("OFFSET value {k} is `{x}`; allowed: a finite number")))?;
                }
                let offset = up.vector(Vec3::from(offset)) * unit_m;
                if end {
                    let p = parent.ok_or_else(|| bad(n, "an End Site outside any joint".into()))?;
                    joints[p].ends.push(offset);
                    stack.push(None);
                    continue;
                }
                let j = joints.len();
                joints.push(Joint { name: name.clone(), parent, offset, ends: Vec::new() });
                let (n3, c) = next("CHANNELS")?;
                if c != "CHANNELS" {
                    return Err(bad(n3, format!("joint {name}: `{c}`; allowed: CHANNELS n and its channel names")));
                }
                let (n4, count) = next("a channel count")?;
                let count: usize = count
                    .parse()
                    .map_err(|_| bad(n4, format!("joint {name}: channel count `{count}`; allowed: a whole number")))?;
                let mut list = Vec::with_capacity(count);
                for _ in 0..count {
                    let (n5, ch) = next("a channel name")?;
                    let axis = |c: char| match c {
                        'X' | 'x' => Some(0),
                        'Y' | 'y' => Some(1),
                        'Z' | 'z' => Some(2),
                        _ => None,
                    };
                    let kind = ch.get(1..).map(str::to_ascii_lowercase);
                    let a = ch.chars().next().and_then(axis);
                    list.push(match (a, kind.as_deref()) {
                        (Some(a), Some("position")) => Channel::Position(a),
                        (Some(a), Some("rotation")) => Channel::Rotation(a),
                        _ => return Err(bad(n5, format!("joint {name}: channel `{ch}`; allowed: Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation"))),
                    });
                }
                if parent.is_some() && list.iter().filter(|c| matches!(c, Channel::Rotation(_))).count() != 3 {
                    return Err(bad(
                        n3,
                        format!(
                            "joint {name} has {} rotation channels; allowed: three (its rotation)",
                            list.iter().filter(|c| matches!(c, Channel::Rotation(_))).count()
                        ),
                    ));
                }
                if parent.is_none() && list.len() != 6 {
                    return Err(bad(
                        n3,
                        format!(
                            "the root {name} has {} channels; allowed: six (three positions, three rotations)",
                            list.len()
                        ),
                    ));
                }
                channels.push((j, list));
                stack.push(Some(j));
            }
            "}" => {
                if stack.pop().is_none() {
                    return Err(bad(n, "`}` without an open joint".into()));
                }
            }
            "MOTION" => break,
            other => {
                return Err(bad(
                    n,
                    format!("`{other}`; allowed: ROOT, JOINT, End Site, OFFSET, CHANNELS, braces, MOTION"),
                ))
            }
        }
    }
    if joints.is_empty() {
        return Err(bad(1, "no ROOT; allowed: a skeleton".into()));
    }
    let max = crate::human::recorded::MAX_CLIP_JOINTS;
    if joints.len() > max {
        return Err(bad(1, format!("{} joints; allowed: at most {max}", joints.len())));
    }
    let (n, f) = next("Frames:")?;
    if f != "Frames:" {
        return Err(bad(n, format!("`{f}`; allowed: Frames: n")));
    }
    let (n, count) = next("a frame count")?;
    let count: usize = count
        .parse()
        .ok()
        .filter(|c| *c >= 2)
        .ok_or_else(|| bad(n, format!("frame count `{count}`; allowed: a whole number of at least 2")))?;
    let (n, a) = next("Frame Time:")?;
    let (_, b) = next("Frame Time:")?;
    if (a, b) != ("Frame", "Time:") {
        return Err(bad(n, format!("`{a} {b}`; allowed: Frame Time: seconds")));
    }
    let (n, dt) = next("a frame time")?;
    let frame_s: f64 = dt.parse().ok().filter(|d: &f64| d.is_finite() && *d > 0.0).ok_or_else(|| {
        Error::invalid(path, format!("Frame Time (line {n})"), format!("is `{dt}`; allowed: a finite time > 0 s"))
    })?;
    let per_frame: usize = channels.iter().map(|c| c.1.len()).sum();
    let mut frames = Vec::with_capacity(count);
    for f in 0..count {
        let mut values = Vec::with_capacity(per_frame);
        let mut line = 0;
        for k in 0..per_frame {
            let (n, v) = next(&format!("value {k} of frame {f}"))?;
            line = n;
            let x = v.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                Error::invalid(
                    path,
                    format!("frame {f} (line {n})"),
                    format!("value {k} is `{v}`; allowed: a finite number ({per_frame} per frame, one per channel)"),
                )
            })?;
            values.push(x);
        }
        let _ = line;
        let mut rotations = vec![Rot::identity(); joints.len()];
        let mut root = Vec3::zeros();
        let mut at = 0;
        for (j, list) in &channels {
            let mut r = Rot::identity();
            let mut p = [0.0; 3];
            for ch in list {
                let v = values[at];
                at += 1;
                match *ch {
                    Channel::Position(a) => p[a] = v,
                    Channel::Rotation(a) => {
                        let axis = [Vec3::x_axis(), Vec3::y_axis(), Vec3::z_axis()][a];
                        r *= Rot::from_axis_angle(&axis, v.to_radians());
                    }
                }
            }
            rotations[*j] = up.rotation(r);
            if joints[*j].parent.is_none() {
                root = up.vector(Vec3::from(p)) * unit_m;
            }
        }
        frames.push(Frame { root, rotations });
    }
    if let Some((n, t)) = tokens.get(i) {
        return Err(bad(
            *n,
            format!(
                "`{t}` after the last of the {count} frames; allowed: {per_frame} values per frame, one per channel"
            ),
        ));
    }
    Ok(Clip { format: ClipFormat::Bvh, joints, frames, frame_s, wraps: false })
}
