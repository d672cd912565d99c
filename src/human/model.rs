//! The human model from TOML: body dimensions, arm pose and motion, strictly parsed and
//! validated (two levels: [`spec`] mirrors the file, [`HumanModel`] is checked).

use std::f64::consts::PI;
use std::path::Path;

use crate::error::{read_toml, Error, Result};
use crate::math::Vec3;

use super::motion::{Motion, PathMotion};

/// Number of human capsules: torso, head, upper arms L/R, forearms+hands L/R.
pub const N_HUMAN_CAPSULES: usize = 6;

/// Names of the six human capsules, in order.
pub const HUMAN_CAPSULE_NAMES: [&str; N_HUMAN_CAPSULES] =
    ["torso", "head", "upper-arm-left", "upper-arm-right", "forearm-hand-left", "forearm-hand-right"];

/// Serde mirror of a human TOML file.
pub mod spec {
    use serde::{Deserialize, Serialize};

    /// The whole file.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct HumanFile {
        /// `[human]`
        pub human: HumanSection,
        /// `[body]`
        pub body: Body,
        /// `[pose]`
        #[serde(default)]
        pub pose: Pose,
        /// `[motion]`
        pub motion: Motion,
        /// `[cell]`: the other people in the cell, if any.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub cell: Option<Cell>,
    }

    /// `[cell]`: who else is in the cell with this human.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Cell {
        /// Human files of the other people (relative to this file), each a person of his own who
        /// names no others; the zones, the metrics and the perception cover them all.
        pub others: Vec<String>,
    }

    /// `[human]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct HumanSection {
        /// Human-readable name.
        pub name: String,
        /// Height of the table top (the robot base) above the human's floor \[m\].
        pub table_height_m: f64,
    }

    /// A vertical capsule of the body frame.
    #[derive(Debug, Clone, Copy, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct VerticalCapsule {
        /// Lower end point above the floor \[m\].
        pub bottom_z_m: f64,
        /// Upper end point above the floor \[m\].
        pub top_z_m: f64,
        /// \[m\]
        pub radius_m: f64,
    }

    /// A limb segment.
    #[derive(Debug, Clone, Copy, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Limb {
        /// Distance between the segment's end points \[m\].
        pub length_m: f64,
        /// \[m\]
        pub radius_m: f64,
    }

    /// `[body]`: dimensions in the body frame (x forward, y left, z up; origin on the floor
    /// below the torso axis).
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Body {
        /// Torso (chest) capsule.
        pub torso: VerticalCapsule,
        /// Head capsule.
        pub head: VerticalCapsule,
        /// Lateral offset of each shoulder joint centre from the torso axis \[m\].
        pub shoulder_y_m: f64,
        /// Height of the shoulder joint centres above the floor \[m\].
        pub shoulder_z_m: f64,
        /// Upper arm: shoulder joint to elbow joint.
        pub upper_arm: Limb,
        /// Forearm with the hand: elbow joint to the hand's end point.
        pub forearm_hand: Limb,
    }

    /// A joint angle as a function of time: a constant, or
    /// `offset + amplitude·sin(2π t/period + phase)`.
    #[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
    #[serde(untagged)]
    pub enum Angle {
        /// A constant angle \[rad\].
        Constant(f64),
        /// A sinusoid.
        Sine {
            /// \[rad\]
            offset_rad: f64,
            /// \[rad\]
            amplitude_rad: f64,
            /// \[s\]
            period_s: f64,
            /// \[rad\]
            #[serde(default)]
            phase_rad: f64,
        },
    }

    impl Default for Angle {
        fn default() -> Self {
            Angle::Constant(0.0)
        }
    }

    /// One arm: its posture preset and four joint angles, added to the preset's (all zero
    /// under `custom`: hanging straight at the side).
    #[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Arm {
        /// This arm's preset; `same` (the default) takes `[pose] preset`.
        #[serde(default)]
        pub preset: ArmPreset,
        /// Rotation about the body's lateral axis; positive swings the arm forward.
        #[serde(default)]
        pub shoulder_flexion: Angle,
        /// Rotation about the body's forward axis; positive lifts the arm sideways, outward.
        #[serde(default)]
        pub shoulder_abduction: Angle,
        /// Rotation about the upper arm's own axis.
        #[serde(default)]
        pub shoulder_rotation: Angle,
        /// Elbow flexion; positive bends the forearm forward.
        #[serde(default)]
        pub elbow_flexion: Angle,
    }

    /// The preset of one arm: the pose's, or one of its own.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum ArmPreset {
        /// `[pose] preset`.
        #[default]
        Same,
        /// See [`PosePreset::Custom`]: the arm's angles alone.
        Custom,
        /// See [`PosePreset::Hanging`].
        Hanging,
        /// See [`PosePreset::Carrying`].
        Carrying,
        /// See [`PosePreset::Reaching`].
        Reaching,
    }

    impl ArmPreset {
        /// The preset this arm takes when the pose's is `pose`.
        pub fn resolve(self, pose: PosePreset) -> PosePreset {
            match self {
                ArmPreset::Same => pose,
                ArmPreset::Custom => PosePreset::Custom,
                ArmPreset::Hanging => PosePreset::Hanging,
                ArmPreset::Carrying => PosePreset::Carrying,
                ArmPreset::Reaching => PosePreset::Reaching,
            }
        }
    }

    /// `[pose]`: joint angles \[rad\] of both arms.
    #[derive(Debug, Clone, Copy, Default, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Pose {
        /// A named posture of both arms, or `custom` (the angles of `left` and `right`).
        #[serde(default)]
        pub preset: PosePreset,
        /// Left arm.
        #[serde(default)]
        pub left: Arm,
        /// Right arm.
        #[serde(default)]
        pub right: Arm,
        /// The arms' swing while walking, added to both arms' shoulder flexion.
        #[serde(default)]
        pub swing: Swing,
    }

    /// `[pose.swing]`: a gait arm swing coupled to the walk. Shoulder flexion gains
    /// ±A(v)·sin φ (left +, right −: the arms in antiphase), with the phase φ advancing with the
    /// distance walked — `cycles_per_lap` = round(perimeter / `stride_m`) arm cycles per lap, so
    /// the swing repeats every lap — and the amplitude A(v) set by the walking speed v of the
    /// speed profile (`coupling`). The posture it swings about is the arm's preset and angles.
    #[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Swing {
        /// Amplitude A₀ of the shoulder flexion swing \[rad\]; 0 (the default): no swing.
        #[serde(default)]
        pub amplitude_rad: f64,
        /// Distance walked per arm cycle (a stride, two steps) \[m\].
        #[serde(default = "default_stride")]
        pub stride_m: f64,
        /// Phase of the left arm's swing at the lap's start \[rad\].
        #[serde(default)]
        pub phase_rad: f64,
        /// How the amplitude follows the walking speed.
        #[serde(default)]
        pub coupling: SwingCoupling,
    }

    fn default_stride() -> f64 {
        1.6
    }

    impl Default for Swing {
        fn default() -> Self {
            Swing { amplitude_rad: 0.0, stride_m: default_stride(), phase_rad: 0.0, coupling: SwingCoupling::default() }
        }
    }

    /// How a gait swing's amplitude follows the walking speed v (peak v_peak, `motion.speed_mps`).
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum SwingCoupling {
        /// A = A₀·(1 − v/v_peak)²: the swing the walk leaves room for under v_peak — largest at
        /// rest and in the turns, none at full speed, where a hand swinging forward would
        /// outrun the walk; squared so that the amplitude's own rate of change also vanishes
        /// there (with A₀ small enough, a human that keeps every point within `speed_mps`).
        #[default]
        WithinSpeed,
        /// A = A₀·v/v_peak: the swing grows with the walking speed, as measured in human gait; at
        /// full speed the forward-swinging hand moves faster than the walk.
        WithSpeed,
    }

    /// How long a turn at a corner of the path lasts.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum TurnRule {
        /// `turn_time_s`, whatever the body's points do in it.
        #[default]
        Fixed,
        /// At least `turn_time_s`, lengthened (to the whole millisecond) to the shortest turn in
        /// which no point of the body moves faster than `point_speed_max_mps` (default
        /// `speed_mps`): the turn's angular rate bounded by the speed the walk leaves over the
        /// reach of the farthest point. It must fit within the
        /// slowing and starting ramps of the speed profile (twice v/a), which the lap time sets;
        /// where it cannot, loading the file says so.
        WithinSpeed,
    }

    /// Named arm postures (both arms alike unless an arm names its own).
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum PosePreset {
        /// The joint angles of `[pose] left` and `right` (all zero by default: hanging).
        #[default]
        Custom,
        /// Arms hanging at the sides (every angle 0): the anthropometric table's standing posture.
        Hanging,
        /// Carrying: upper arms hanging, elbows bent 90° so the forearms point forward.
        Carrying,
        /// Reaching forward: arms straight and horizontal in front (shoulder flexion 90°).
        Reaching,
    }

    impl PosePreset {
        /// The name used in human files.
        pub fn name(self) -> &'static str {
            match self {
                PosePreset::Custom => "custom",
                PosePreset::Hanging => "hanging",
                PosePreset::Carrying => "carrying",
                PosePreset::Reaching => "reaching",
            }
        }

        /// The preset's four angles (flexion, abduction, rotation, elbow) \[rad\]; all zero
        /// for `custom` and `hanging`.
        pub fn angles(self) -> [f64; 4] {
            let (flexion, elbow) = match self {
                PosePreset::Custom | PosePreset::Hanging => (0.0, 0.0),
                PosePreset::Carrying => (0.0, std::f64::consts::FRAC_PI_2),
                PosePreset::Reaching => (std::f64::consts::FRAC_PI_2, 0.0),
            };
            [flexion, 0.0, 0.0, elbow]
        }
    }

    /// `[motion]`: a closed path walked lap after lap, or a stationary human.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
    pub enum Motion {
        /// Walk a closed polyline: one trapezoidal speed profile per side, a turn at every corner.
        Path {
            /// Corners (x, y) in the robot base frame \[m\]; the last must equal the first.
            corners_m: Vec<[f64; 2]>,
            /// Peak walking speed on every side [m/s].
            speed_mps: f64,
            /// Time of one lap \[s\].
            lap_time_s: f64,
            /// Duration of the turn at each corner \[s\], centred on the corner.
            turn_time_s: f64,
            /// Time offset into the lap at t = 0 \[s\].
            #[serde(default)]
            start_time_s: f64,
            /// Translation (x, y) of the whole path in the base frame \[m\], e.g. to move the
            /// rectangle along its long axis without editing its corners.
            #[serde(default)]
            offset_m: [f64; 2],
            /// Where the body faces: this angle to the walker's left of the direction of
            /// travel (counter-clockwise seen from above) \[rad\].
            #[serde(default)]
            heading_offset_rad: f64,
            /// Which point of the body walks the path: the torso axis walks this far to the
            /// walker's left of the path line \[m\] (the path is walked by the point that far to
            /// the right of the torso axis); on a counter-clockwise lap, towards its inside.
            #[serde(default)]
            lateral_offset_m: f64,
            /// How long each turn lasts: `turn_time_s` (`fixed`, the default) or as long as
            /// keeping every body point within `point_speed_max_mps` needs (`within-speed`).
            #[serde(default)]
            turn: TurnRule,
            /// The speed a `within-speed` turn keeps every body point within [m/s] (default:
            /// `speed_mps`; e.g. 1.6, ISO/TS 15066's walking speed, for a human who walks slower).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            point_speed_max_mps: Option<f64>,
            /// Why this human may move a point of his body faster than the v_h the supervisor
            /// assumes (`run` and `validate` refuse such a human without it).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            exceeds_v_h: Option<String>,
            /// How long he stands at the corners \[s\]: one value for every corner, or one per
            /// corner (corner i starts side i), 0 for none; the lap lasts `lap_time_s` plus them.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            dwell_s: Option<Dwell>,
            /// `[motion.clip]`: the limbs of a recorded clip while the body walks the path (its
            /// arms replace `[pose]`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            clip: Option<PathClip>,
        },
        /// Play a recorded clip (BVH or DeepMimic) as recorded, its root's motion included.
        Recorded {
            /// The clip file (`.bvh`, or a DeepMimic `.txt`), relative to this file.
            file: String,
            /// Metres per length unit of the file.
            #[serde(default = "one")]
            unit_m: f64,
            /// The file's up axis.
            #[serde(default = "up_y")]
            up: crate::human::clip::Up,
            /// Where the clip's origin stands (x, y) in the robot base frame \[m\] (its ground on
            /// the floor).
            origin_m: [f64; 2],
            /// The clip's x axis turned this far from the base x axis (counter-clockwise seen
            /// from above) \[rad\].
            heading_rad: f64,
            /// Clip time at t = 0 \[s\].
            #[serde(default)]
            start_time_s: f64,
            /// After the last frame: `loop`, `hold` or `bounce` (default: `loop` for a clip whose
            /// last frame meets its first, DeepMimic's `"Loop": "wrap"`, else `hold`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            after: Option<crate::human::recorded::After>,
            /// The root's horizontal motion: `recorded` (the default: as the clip has it) or
            /// `in-place` (left out: the clip played on the spot where it begins).
            #[serde(default)]
            root: crate::human::recorded::RootMotion,
            /// Only frames `[first, last]` of the file (counted from 0), e.g. to leave out a
            /// recording's broken end.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            frames: Option<[usize; 2]>,
            /// Low-pass filter: each frame averaged over the frames within this many seconds on
            /// either side (a triangle), to spread a recording's jump \[s\]; 0 (the default): as
            /// recorded.
            #[serde(default)]
            smooth_s: f64,
            /// The capsules' lengths: the body's (`body`, the default) or the clip's (`clip`).
            #[serde(default)]
            lengths: crate::human::recorded::Lengths,
            /// Which joints of the clip the capsules hang from (defaults: CMU's names for a BVH,
            /// DeepMimic's humanoid).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            joints: Option<JointNames>,
            /// Why this human may move a point of his body faster than the supervisor's v_h.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            exceeds_v_h: Option<String>,
        },
        /// Stand still.
        Stationary {
            /// Body position (x, y) in the robot base frame \[m\].
            position_m: [f64; 2],
            /// Facing direction: angle of the body's x axis from the base x axis \[rad\].
            heading_rad: f64,
            /// Why this human may move a point of his body faster than the supervisor's v_h.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            exceeds_v_h: Option<String>,
        },
    }

    fn one() -> f64 {
        1.0
    }

    fn up_y() -> crate::human::clip::Up {
        crate::human::clip::Up::Y
    }

    /// `[motion.clip]` of a path: a clip whose limbs the walking body carries.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct PathClip {
        /// The clip file (`.bvh`, or a DeepMimic `.txt`), relative to this file.
        pub file: String,
        /// Metres per length unit of the file.
        #[serde(default = "one")]
        pub unit_m: f64,
        /// The file's up axis.
        #[serde(default = "up_y")]
        pub up: crate::human::clip::Up,
        /// The capsules' lengths: the body's (`body`, the default) or the clip's (`clip`).
        #[serde(default)]
        pub lengths: crate::human::recorded::Lengths,
        /// Which joints of the clip the capsules hang from.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub joints: Option<JointNames>,
        /// How the clip's phase follows the walk: `distance` (the default: time-warped to the
        /// walking speed, a whole number of the clip's cycles per lap) or `time` (its own speed).
        #[serde(default)]
        pub timing: crate::human::recorded::ClipTiming,
        /// Only frames `[first, last]` of the file (counted from 0).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub frames: Option<[usize; 2]>,
        /// Low-pass filter half width \[s\] (see `[motion] smooth_s` of a recorded motion).
        #[serde(default)]
        pub smooth_s: f64,
    }

    /// `joints`: the clip's joint for each point the capsules hang from (any left out takes its
    /// default).
    #[derive(Debug, Clone, Default, PartialEq, Eq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct JointNames {
        /// The torso's lower end.
        pub hips: Option<String>,
        /// The torso's upper end, where the head sits.
        pub neck: Option<String>,
        /// The joint whose frame gives the head's up direction.
        pub head: Option<String>,
        /// Left shoulder (the upper arm's upper end).
        pub left_shoulder: Option<String>,
        /// Left elbow.
        pub left_elbow: Option<String>,
        /// Left wrist (the forearm's direction; the hand's start).
        pub left_wrist: Option<String>,
        /// Right shoulder.
        pub right_shoulder: Option<String>,
        /// Right elbow.
        pub right_elbow: Option<String>,
        /// Right wrist.
        pub right_wrist: Option<String>,
    }

    impl JointNames {
        /// The names given, in the order of `recorded::POINTS`.
        pub fn given(&self) -> [Option<&str>; 9] {
            [
                &self.hips,
                &self.neck,
                &self.head,
                &self.left_shoulder,
                &self.left_elbow,
                &self.left_wrist,
                &self.right_shoulder,
                &self.right_elbow,
                &self.right_wrist,
            ]
            .map(|n| n.as_deref())
        }
    }

    /// `motion.dwell_s`: one pause for every corner, or one per corner.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(untagged)]
    pub enum Dwell {
        /// The same at every corner \[s\].
        All(f64),
        /// One per corner, in the order of `corners_m` (its repeated last corner excluded) \[s\].
        PerCorner(Vec<f64>),
    }
}

/// The clip of a human file, mapped to its body: `[motion] type = "recorded"` (played as
/// recorded, `played` its placement) or a path's `[motion.clip]`; None without either. Errors
/// name the human file's key (an unknown joint among the clip's, a clip without the joints the
/// capsules need) or the clip file's line, frame or key.
fn load_recorded(
    path: &Path,
    s: &spec::HumanFile,
    motion: &Motion,
    played: Option<super::recorded::Placement>,
    dims: super::recorded::BodyDims,
    swing: &Option<GaitSwing>,
) -> Result<Option<std::sync::Arc<super::recorded::RecordedBody>>> {
    use super::clip::{Clip, ClipFormat};
    use super::recorded::{After, Placement, RecordedBody, CMU_JOINTS, DEEPMIMIC_JOINTS, POINTS};
    let bad = |key: &str, msg: String| Error::invalid(path, key, msg);
    let (file, unit_m, up, lengths, joints, frames, smooth_s, placement, key) = match (&s.motion, motion) {
        (spec::Motion::Recorded { file, unit_m, up, lengths, joints, frames, smooth_s, .. }, _) => {
            (file, *unit_m, *up, *lengths, joints, frames, *smooth_s, played.expect("set with the motion"), "motion")
        }
        (spec::Motion::Path { clip: Some(c), .. }, Motion::Path(p)) => (
            &c.file,
            c.unit_m,
            c.up,
            c.lengths,
            &c.joints,
            &c.frames,
            c.smooth_s,
            Placement::OnPath { timing: c.timing, cycles_per_lap: 1.0, perimeter: p.perimeter() },
            "motion.clip",
        ),
        _ => return Ok(None),
    };
    if swing.is_some() {
        return Err(bad(
            "pose.swing.amplitude_rad",
            "is set, but a clip moves the arms; allowed: 0 with a clip".into(),
        ));
    }
    if !(unit_m.is_finite() && unit_m > 0.0) {
        return Err(bad(&format!("{key}.unit_m"), format!("is {unit_m}; allowed: metres per unit of the file, > 0")));
    }
    let clip_file = path.parent().unwrap_or(Path::new(".")).join(file);
    let mut clip = Clip::from_file(&clip_file, unit_m, up)
        .map_err(|e| bad(&format!("{key}.file"), format!("names a clip that cannot be used: {e}")))?;
    if let Some([first, last]) = *frames {
        let n = clip.frames.len();
        if !(first < last && last < n) {
            return Err(bad(
                &format!("{key}.frames"),
                format!(
                    "is [{first}, {last}]; allowed: [first, last] with first < last <= {} ({} has {n} frames)",
                    n - 1,
                    clip_file.display()
                ),
            ));
        }
        clip.frames = clip.frames[first..=last].to_vec();
        // A part of a clip does not meet its start again.
        clip.wraps &= first == 0 && last == n - 1;
    }
    if !(smooth_s.is_finite() && (0.0..=10.0).contains(&smooth_s)) {
        return Err(bad(&format!("{key}.smooth_s"), format!("is {smooth_s}; allowed: a half width in [0, 10] s")));
    }
    let clip = clip.smoothed(smooth_s);
    let defaults = match clip.format {
        ClipFormat::Bvh => CMU_JOINTS,
        ClipFormat::DeepMimic => DEEPMIMIC_JOINTS,
    };
    let given = joints.as_ref().map(|j| j.given()).unwrap_or([None; 9]);
    let mut indices = [0usize; 9];
    for (k, point) in POINTS.iter().enumerate() {
        let name = given[k].unwrap_or(defaults[k]);
        indices[k] = clip.joint(name).ok_or_else(|| {
            let what = if given[k].is_some() { "names" } else { "is left out, and its default is" };
            bad(
                &format!("{key}.joints.{point}"),
                format!(
                    "{what} the joint {name:?}, which {} does not have; allowed: one of its joints ({})",
                    clip_file.display(),
                    clip.joint_names()
                ),
            )
        })?;
    }
    let placement = match placement {
        Placement::AsRecorded { origin, heading, start, in_place, .. } => {
            let after = match &s.motion {
                spec::Motion::Recorded { after: Some(a), .. } => *a,
                _ if clip.wraps => After::Loop,
                _ => After::Hold,
            };
            Placement::AsRecorded { origin, heading, start, after, in_place }
        }
        on_path => on_path,
    };
    RecordedBody::new(clip, clip_file, indices, placement, lengths, dims)
        .map(|b| Some(std::sync::Arc::new(b)))
        .map_err(|m| bad(&format!("{key}.joints"), m))
}

/// The people `[cell] others` of the human file at `path` names, loaded (relative to its folder):
/// each a person of his own, on the same floor, at most [`super::pose::MAX_PEOPLE`] in all.
fn load_others(path: &Path, primary: &HumanModel) -> Result<Vec<HumanModel>> {
    let Some(cell) = &primary.spec.cell else { return Ok(Vec::new()) };
    let max = super::pose::MAX_PEOPLE;
    if cell.others.is_empty() || cell.others.len() + 1 > max {
        return Err(Error::invalid(
            path,
            "cell.others",
            format!(
                "names {} files; allowed: 1 to {} other people (a cell holds at most {max})",
                cell.others.len(),
                max - 1
            ),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut others = Vec::with_capacity(cell.others.len());
    for (i, name) in cell.others.iter().enumerate() {
        let key = format!("cell.others[{i}]");
        let file = dir.join(name);
        let other = HumanModel::from_file(&file)
            .map_err(|e| Error::invalid(path, &key, format!("names a file that cannot be used: {e}")))?;
        if !other.others.is_empty() {
            return Err(Error::invalid(
                path,
                &key,
                format!("names {}, which names others of its own; allowed: people without [cell]", file.display()),
            ));
        }
        if other.floor_z != primary.floor_z {
            return Err(Error::invalid(
                path,
                &key,
                format!(
                    "names {} on a floor {} m below the base, and this file's is {} m; allowed: one floor \
                     (human.table_height_m) for everyone in the cell",
                    file.display(),
                    -other.floor_z,
                    -primary.floor_z
                ),
            ));
        }
        others.push(other);
    }
    Ok(others)
}

/// An arm joint angle as a function of time \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AngleFn {
    /// Constant.
    Constant(f64),
    /// `offset + amplitude·sin(omega t + phase)`.
    Sine {
        /// \[rad\]
        offset: f64,
        /// \[rad\]
        amplitude: f64,
        /// [rad/s]
        omega: f64,
        /// \[rad\]
        phase: f64,
    },
}

impl AngleFn {
    /// Angle at time `t` \[s\].
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            AngleFn::Constant(a) => a,
            AngleFn::Sine { offset, amplitude, omega, phase } => offset + amplitude * (omega * t + phase).sin(),
        }
    }

    /// This function plus a constant `c` \[rad\].
    pub fn plus(self, c: f64) -> AngleFn {
        match self {
            AngleFn::Constant(a) => AngleFn::Constant(a + c),
            AngleFn::Sine { offset, amplitude, omega, phase } => {
                AngleFn::Sine { offset: offset + c, amplitude, omega, phase }
            }
        }
    }

    /// Largest |d angle / dt| [rad/s].
    pub fn max_rate(&self) -> f64 {
        match *self {
            AngleFn::Constant(_) => 0.0,
            AngleFn::Sine { amplitude, omega, .. } => amplitude.abs() * omega,
        }
    }
}

/// A gait arm swing ([`spec::Swing`]): shoulder flexion ±A(v)·sin(phase_per_m·s + phase) for
/// the distance s walked in the lap and the walking speed v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitSwing {
    /// A₀ \[rad\].
    pub amplitude: f64,
    /// Phase advance per metre walked [rad/m] (a whole number of cycles per lap).
    pub phase_per_m: f64,
    /// Phase at the lap's start \[rad\].
    pub phase: f64,
    /// How A follows the walking speed.
    pub coupling: spec::SwingCoupling,
    /// The speed profile's peak [m/s].
    pub peak_speed: f64,
}

impl GaitSwing {
    /// The left arm's swing angle \[rad\] (the right arm's is its negative) for the body walking
    /// at `speed` [m/s], `walked` \[m\] into the lap.
    pub fn angle(&self, walked: f64, speed: f64) -> f64 {
        let share = (speed / self.peak_speed).clamp(0.0, 1.0);
        let amplitude = match self.coupling {
            spec::SwingCoupling::WithinSpeed => self.amplitude * (1.0 - share) * (1.0 - share),
            spec::SwingCoupling::WithSpeed => self.amplitude * share,
        };
        amplitude * (self.phase_per_m * walked + self.phase).sin()
    }
}

/// The four joint-angle functions of one arm: flexion, abduction, rotation, elbow.
pub type ArmFns = [AngleFn; 4];

/// The validated, immutable human model.
#[derive(Debug, Clone)]
pub struct HumanModel {
    /// Human-readable name.
    pub name: String,
    /// Floor height in the robot base frame \[m\] (= −table height).
    pub floor_z: f64,
    /// Torso capsule (bottom z, top z, radius) above the floor \[m\].
    pub torso: (f64, f64, f64),
    /// Head capsule (bottom z, top z, radius) above the floor \[m\].
    pub head: (f64, f64, f64),
    /// Shoulder joint centre offset (lateral y, height z) \[m\].
    pub shoulder: (f64, f64),
    /// Upper arm (length, radius) \[m\].
    pub upper_arm: (f64, f64),
    /// Forearm with hand (length, radius) \[m\].
    pub forearm_hand: (f64, f64),
    /// Arm joint-angle functions: left, right.
    pub arms: [ArmFns; 2],
    /// The motion of the body.
    pub motion: Motion,
    /// The arms' gait swing while walking, if they swing.
    pub swing: Option<GaitSwing>,
    /// Why he may move faster than the supervisor's v_h (`motion.exceeds_v_h`), if he may.
    pub exceeds_v_h: Option<String>,
    /// The file spec the model was built from.
    pub spec: spec::HumanFile,
    /// Shoulder, elbow and hand of each arm in the body frame, for an arm whose four angles
    /// are constant (computed once when the model is built; the model is never changed after).
    pub(super) fixed_arms: [Option<ArmPoints>; 2],
    /// The other people in the cell (`[cell] others`), each a model of his own (with none).
    pub others: Vec<HumanModel>,
    /// A recorded clip driving the body (`[motion] type = "recorded"`, or `[motion.clip]` on a
    /// path), if one does.
    pub recorded: Option<std::sync::Arc<super::recorded::RecordedBody>>,
}

/// Shoulder, elbow and hand end points of one arm in the body frame \[m\].
pub(super) type ArmPoints = (Vec3, Vec3, Vec3);

impl HumanModel {
    /// Loads and validates a human file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let file: spec::HumanFile = read_toml(path)?;
        Self::from_spec(path, file)
    }

    /// Parses and validates human TOML text; `path` is used in messages only.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let file: spec::HumanFile = crate::error::parse_toml(path, text)?;
        Self::from_spec(path, file)
    }

    /// The 95th-percentile operator shipped with the crate (`humans/operator-p95.toml`), loaded
    /// once per process (its `within-speed` turn is fitted when it is built).
    pub fn operator_p95() -> Self {
        static P95: std::sync::OnceLock<HumanModel> = std::sync::OnceLock::new();
        P95.get_or_init(|| {
            let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/humans/operator-p95.toml"));
            Self::from_toml_str(path, include_str!("../../humans/operator-p95.toml"))
                .expect("the shipped humans/operator-p95.toml is valid")
        })
        .clone()
    }

    /// The human file `s` with its cell scaled by `scale` about the robot's base axis: a path's
    /// corners and offset, or a standing position. In a larger cell (`scale` > 1) the lap and
    /// start times grow with it, so the person walks the paper's peak speed and no faster; in a
    /// smaller one they stay and the walk slows by `scale` (the paper's speed profile does not
    /// fit the shorter sides), its accelerations with it, its turns as drawn (a `within-speed`
    /// turn keeps the drawn speed bound). The body, its turns and pauses are not scaled. `key` (the experiment's) is named in a refusal: a recorded
    /// clip's positions are the recording's, and the other people of a `[cell]` have files of
    /// their own.
    pub fn scale_cell(file: &Path, key: &str, mut s: spec::HumanFile, scale: f64) -> Result<spec::HumanFile> {
        if s.cell.as_ref().is_some_and(|c| !c.others.is_empty()) {
            return Err(Error::invalid(
                file,
                key,
                "scales one person's cell, and this human file names others ([cell] others); allowed: a human \
                 file of one person, or no scaling",
            ));
        }
        match &mut s.motion {
            spec::Motion::Path {
                corners_m,
                lap_time_s,
                start_time_s,
                offset_m,
                speed_mps,
                point_speed_max_mps,
                ..
            } => {
                for c in corners_m.iter_mut().chain(std::iter::once(offset_m)) {
                    *c = [c[0] * scale, c[1] * scale];
                }
                let time = scale.max(1.0);
                *lap_time_s *= time;
                *start_time_s *= time;
                if scale < 1.0 {
                    point_speed_max_mps.get_or_insert(*speed_mps);
                    *speed_mps *= scale;
                }
            }
            spec::Motion::Stationary { position_m, .. } => *position_m = [position_m[0] * scale, position_m[1] * scale],
            spec::Motion::Recorded { .. } => {
                return Err(Error::invalid(
                    file,
                    key,
                    "scales a walked path or a standing position, and this human plays a recorded clip (its \
                     positions are the recording's); allowed: a path or stationary human, or no scaling",
                ))
            }
        }
        Ok(s)
    }

    /// Validates a parsed file.
    pub fn from_spec(path: &Path, s: spec::HumanFile) -> Result<Self> {
        let bad = |key: &str, msg: String| Error::invalid(path, key, msg);
        let positive = |key: &str, v: f64| -> Result<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(key, format!("is {v}, allowed: a finite value > 0")))
            }
        };
        let finite = |key: &str, v: f64| -> Result<f64> {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(key, format!("is {v}, allowed: a finite number")))
            }
        };
        let table_height = finite("human.table_height_m", s.human.table_height_m)?;
        let b = &s.body;
        let vertical = |key: &str, c: &spec::VerticalCapsule| -> Result<(f64, f64, f64)> {
            let lo = finite(&format!("{key}.bottom_z_m"), c.bottom_z_m)?;
            let hi = finite(&format!("{key}.top_z_m"), c.top_z_m)?;
            if hi < lo {
                return Err(bad(
                    &format!("{key}.top_z_m"),
                    format!("is {hi} below bottom_z_m {lo}; allowed: top_z_m >= bottom_z_m"),
                ));
            }
            Ok((lo, hi, positive(&format!("{key}.radius_m"), c.radius_m)?))
        };
        let torso = vertical("body.torso", &b.torso)?;
        let head = vertical("body.head", &b.head)?;
        let limb = |key: &str, l: &spec::Limb| -> Result<(f64, f64)> {
            Ok((positive(&format!("{key}.length_m"), l.length_m)?, positive(&format!("{key}.radius_m"), l.radius_m)?))
        };
        let upper_arm = limb("body.upper_arm", &b.upper_arm)?;
        let forearm_hand = limb("body.forearm_hand", &b.forearm_hand)?;
        let shoulder = (finite("body.shoulder_y_m", b.shoulder_y_m)?, finite("body.shoulder_z_m", b.shoulder_z_m)?);

        let angle = |key: String, a: &spec::Angle| -> Result<AngleFn> {
            match *a {
                spec::Angle::Constant(v) => Ok(AngleFn::Constant(finite(&key, v)?)),
                spec::Angle::Sine { offset_rad, amplitude_rad, period_s, phase_rad } => Ok(AngleFn::Sine {
                    offset: finite(&format!("{key}.offset_rad"), offset_rad)?,
                    amplitude: finite(&format!("{key}.amplitude_rad"), amplitude_rad)?,
                    omega: 2.0 * PI / positive(&format!("{key}.period_s"), period_s)?,
                    phase: finite(&format!("{key}.phase_rad"), phase_rad)?,
                }),
            }
        };
        // Each arm: its preset's angles (its own preset, or the pose's), plus its own angles.
        let arm = |side: &str, a: &spec::Arm| -> Result<ArmFns> {
            let base = a.preset.resolve(s.pose.preset).angles();
            let own = [a.shoulder_flexion, a.shoulder_abduction, a.shoulder_rotation, a.elbow_flexion];
            let names = ["shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion"];
            let mut fns = [AngleFn::Constant(0.0); 4];
            for k in 0..4 {
                fns[k] = angle(format!("pose.{side}.{}", names[k]), &own[k])?.plus(base[k]);
            }
            Ok(fns)
        };
        let arms = [arm("left", &s.pose.left)?, arm("right", &s.pose.right)?];

        let mut played: Option<super::recorded::Placement> = None;
        let (motion, turn, exceeds_v_h) = match &s.motion {
            spec::Motion::Recorded { origin_m, heading_rad, start_time_s, after, exceeds_v_h, root, .. } => {
                let (x, y) = (finite("motion.origin_m[0]", origin_m[0])?, finite("motion.origin_m[1]", origin_m[1])?);
                let heading = finite("motion.heading_rad", *heading_rad)?;
                played = Some(super::recorded::Placement::AsRecorded {
                    origin: [x, y],
                    heading,
                    start: finite("motion.start_time_s", *start_time_s)?,
                    // Resolved with the clip (its default depends on whether it wraps).
                    after: after.unwrap_or(super::recorded::After::Hold),
                    in_place: *root == super::recorded::RootMotion::InPlace,
                });
                (Motion::Stationary { x, y, heading }, spec::TurnRule::Fixed, exceeds_v_h)
            }
            spec::Motion::Stationary { position_m, heading_rad, exceeds_v_h } => (
                Motion::Stationary {
                    x: finite("motion.position_m[0]", position_m[0])?,
                    y: finite("motion.position_m[1]", position_m[1])?,
                    heading: finite("motion.heading_rad", *heading_rad)?,
                },
                spec::TurnRule::Fixed,
                exceeds_v_h,
            ),
            spec::Motion::Path {
                corners_m,
                speed_mps,
                lap_time_s,
                turn_time_s,
                start_time_s,
                offset_m,
                heading_offset_rad,
                lateral_offset_m,
                turn,
                point_speed_max_mps,
                exceeds_v_h,
                dwell_s,
                clip: _,
            } => {
                let dx = finite("motion.offset_m[0]", offset_m[0])?;
                let dy = finite("motion.offset_m[1]", offset_m[1])?;
                let corners: Vec<[f64; 2]> = corners_m.iter().map(|c| [c[0] + dx, c[1] + dy]).collect();
                let mut p = PathMotion::new(path, &corners, *speed_mps, *lap_time_s, *turn_time_s, *start_time_s)?;
                p.heading_offset = finite("motion.heading_offset_rad", *heading_offset_rad)?;
                p.lateral_offset = finite("motion.lateral_offset_m", *lateral_offset_m)?;
                p.point_speed_max = match point_speed_max_mps {
                    Some(v) if !(v.is_finite() && *v >= *speed_mps) => {
                        return Err(bad(
                            "motion.point_speed_max_mps",
                            format!("is {v}; allowed: a finite speed >= speed_mps = {speed_mps} m/s"),
                        ))
                    }
                    Some(v) => *v,
                    None => *speed_mps,
                };
                let corners_n = p.sides.len();
                p.dwell = match dwell_s {
                    None => vec![0.0; corners_n],
                    Some(spec::Dwell::All(d)) => vec![*d; corners_n],
                    Some(spec::Dwell::PerCorner(v)) if v.len() != corners_n => {
                        return Err(bad(
                            "motion.dwell_s",
                            format!(
                                "has {} values; allowed: one number for every corner, or one per corner ({corners_n}: \
                                 corners_m without its repeated last corner)",
                                v.len()
                            ),
                        ))
                    }
                    Some(spec::Dwell::PerCorner(v)) => v.clone(),
                };
                if let Some(i) = p.dwell.iter().position(|d| !(d.is_finite() && (0.0..=3600.0).contains(d))) {
                    return Err(bad(
                        &format!("motion.dwell_s[{i}]"),
                        format!("is {}; allowed: a finite time in [0, 3600] s", p.dwell[i]),
                    ));
                }
                (Motion::Path(p), *turn, exceeds_v_h)
            }
        };
        if let Some(reason) = exceeds_v_h.as_ref().filter(|r| r.trim().is_empty()) {
            return Err(bad(
                "motion.exceeds_v_h",
                format!("is {reason:?}; allowed: a sentence saying why this human may move faster than v_h"),
            ));
        }
        let sw = &s.pose.swing;
        finite("pose.swing.amplitude_rad", sw.amplitude_rad)?;
        positive("pose.swing.stride_m", sw.stride_m)?;
        finite("pose.swing.phase_rad", sw.phase_rad)?;
        let swing = match (&motion, sw.amplitude_rad == 0.0) {
            (_, true) => None,
            (Motion::Stationary { .. }, false) => {
                return Err(bad(
                    "pose.swing.amplitude_rad",
                    format!(
                        "is {}, but a stationary human does not walk; allowed: 0 (swing the arms with \
                         sinusoidal joint angles instead)",
                        sw.amplitude_rad
                    ),
                ))
            }
            (Motion::Path(p), false) => {
                let cycles = (p.perimeter() / sw.stride_m).round().max(1.0);
                Some(GaitSwing {
                    amplitude: sw.amplitude_rad,
                    phase_per_m: 2.0 * PI * cycles / p.perimeter(),
                    phase: sw.phase_rad,
                    coupling: sw.coupling,
                    peak_speed: p.speed,
                })
            }
        };
        let body_dims = super::recorded::BodyDims {
            torso: torso.1 - torso.0,
            head: (head.0 - torso.1, head.1 - torso.1),
            upper_arm: upper_arm.0,
            forearm_hand: forearm_hand.0,
            hip_height: torso.0,
            radii: [torso.2, head.2, upper_arm.1, upper_arm.1, forearm_hand.1, forearm_hand.1],
        };
        let recorded = load_recorded(path, &s, &motion, played, body_dims, &swing)?;
        let mut model = HumanModel {
            name: s.human.name.clone(),
            floor_z: -table_height,
            torso,
            head,
            shoulder,
            upper_arm,
            forearm_hand,
            arms,
            motion,
            swing,
            exceeds_v_h: exceeds_v_h.clone(),
            spec: s,
            fixed_arms: [None, None],
            others: Vec::new(),
            recorded,
        };
        model.fixed_arms = std::array::from_fn(|i| model.constant_arm_points(i));
        if turn == spec::TurnRule::WithinSpeed {
            model.fit_turn().map_err(|m| bad("motion.turn", m))?;
        }
        model.others = load_others(path, &model)?;
        Ok(model)
    }

    /// Why some person of the cell may move faster than the supervisor's v_h: each declaration
    /// (`motion.exceeds_v_h`), with whose when several people are in the cell; None when nobody
    /// declares one.
    pub fn exceeds_v_h_reasons(&self) -> Option<String> {
        let reasons: Vec<String> = self
            .people()
            .enumerate()
            .filter_map(|(i, p)| p.exceeds_v_h.as_ref().map(|r| (i, r)))
            .map(|(i, r)| if self.others.is_empty() { r.clone() } else { format!("person {}: {r}", i + 1) })
            .collect();
        (!reasons.is_empty()).then(|| reasons.join("; "))
    }

    /// Radii of the six capsules \[m\], in the order of [`HUMAN_CAPSULE_NAMES`].
    pub fn radii(&self) -> [f64; N_HUMAN_CAPSULES] {
        [self.torso.2, self.head.2, self.upper_arm.1, self.upper_arm.1, self.forearm_hand.1, self.forearm_hand.1]
    }
}
