//! `safezones robot new`: a complete robot file from a URDF, every value the URDF lacks derived
//! by a written rule and marked so in the file (docs/src/robots.md).
//!
//! The rules, in the order the file is made:
//! - **Chain**: `base` the URDF's root link unless given; `flange` the child link of the last
//!   moving joint on the base's longest chain of moving joints (locked joints do not move),
//!   unless given. Position, velocity and torque limits are the URDF's (a continuous joint one
//!   turn, ±π).
//! - **Acceleration** `ddq_max`: a maker's figure when given; else the acceleration half the
//!   joint's torque limit gives its largest own inertia M_jj over the fit's configurations (the
//!   other half left to gravity and coupling), at most the velocity limit reached in 0.1 s,
//!   to two significant figures down. Jerk 500·ddq_max (the Panda's datasheet ratio,
//!   7500 / 15), torque rate 1000 N·m/s: the harness uses neither.
//! - **Capsules**: the chain's two longest links between consecutive joints (joint origins'
//!   distance) are the upper arm and the forearm; the links before the upper arm form the base
//!   capsule, those after the forearm the wrist capsule (to the flange). Each encloses the URDF
//!   links carried by its frames (collision geometry, else visual), fitted by `fit-capsules`.
//! - **Self-collision pairs**: the non-adjacent pairs (1, 3), (1, 4), (2, 4), each kept unless
//!   it overlaps at 90 % of the fit's configurations or more (a compact arm's capsules may
//!   overlap where its links cannot collide, and a pair that always overlaps leaves the task
//!   generator nothing).
//! - **Table**: the base's plane z = 0; capsules 2–4 kept above it, each unless it is below at
//!   90 % of those configurations or more.
//! - **Reach**: the farthest horizontal flange distance from the base axis over the joint
//!   ranges (2048 seeded configurations, then a coordinate search from the best), up to the
//!   millimetre.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use super::capsule_fit::{configurations, fit_capsules, FIT_CONFIGURATIONS, FIT_SEED};
use super::model::spec;
use super::{crba, forward_kinematics, CrbaData, RobotModel};
use crate::error::{Error, Result};
use crate::geometry::{capsule_clearance, Capsule};
use crate::math::JointVec;

/// What `robot new` is asked for.
#[derive(Debug, Clone, Default)]
pub struct NewRobot {
    /// The URDF file.
    pub urdf: PathBuf,
    /// The robot file to write (its `[urdf] file` is relative to its folder).
    pub out: PathBuf,
    /// The chain's base link (default: the URDF's root).
    pub base: Option<String>,
    /// The flange link (default: the last moving link of the longest chain).
    pub flange: Option<String>,
    /// Joints held fixed, with their values \[rad or m\].
    pub lock: BTreeMap<String, f64>,
    /// A maker's acceleration limits, one per joint \[rad/s²\].
    pub ddq_max: Option<Vec<f64>>,
    /// The robot's name (default: the URDF's).
    pub name: Option<String>,
}

/// The values a robot file is written from.
struct Draft {
    name: String,
    source: String,
    urdf_file: String,
    base: String,
    flange: String,
    lock: BTreeMap<String, f64>,
    reach: f64,
    reach_rule: &'static str,
    ddq: Vec<f64>,
    ddq_rule: String,
    /// Per capsule: name, end frames, radius, end offsets, enclosed links.
    capsules: Vec<(String, [String; 2], f64, [[f64; 3]; 2], Vec<String>)>,
    pairs: Vec<[usize; 2]>,
    pairs_note: String,
    table_capsules: Vec<usize>,
    table_note: String,
}

fn list(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "))
}

impl Draft {
    fn render(&self) -> String {
        let n = self.ddq.len();
        let mut s = String::new();
        let w = &mut s;
        let _ =
            writeln!(w, "# {}: written by `safezones robot new` from {} (docs/src/robots.md).", self.name, self.source);
        let _ =
            writeln!(w, "# Marks: [U] from the URDF; [D] derived by the rule beside it; [C] a choice the URDF leaves");
        let _ =
            writeln!(w, "# open. Replace a [D] or [C] value with a maker's figure when there is one (limits the URDF");
        let _ =
            writeln!(w, "# gives are replaced with limits.override_source). Frames: frame k is the URDF link after");
        let _ = writeln!(w, "# moving joint k turned so its z axis is the joint axis; frame0 is the base link.\n");
        let _ = writeln!(
            w,
            "[robot]\nname = {:?}\ngravity_mps2 = 9.81{:>49}",
            self.name, "# [C] ROS's and Pinocchio's value"
        );
        let _ = writeln!(w, "reach_m = {}{:>40} {}\n", self.reach, "# [D]", self.reach_rule);
        let _ = writeln!(w, "[urdf]{:>60}", "# [U] chain, inertials and the q, dq, tau limits");
        let _ =
            writeln!(w, "file = {:?}\nbase_link = {:?}\nflange_link = {:?}", self.urdf_file, self.base, self.flange);
        if !self.lock.is_empty() {
            let locks: Vec<String> = self.lock.iter().map(|(j, v)| format!("{j:?} = {v:?}")).collect();
            let _ = writeln!(w, "lock = {{ {} }}", locks.join(", "));
        }
        let _ = writeln!(w, "\n[limits]\n# {}", self.ddq_rule);
        let _ = writeln!(w, "ddq_max_radps2 = {}", list(&self.ddq));
        let _ = writeln!(w, "# [C] jerk: 500 x ddq_max (the Panda datasheet's ratio); torque rate: 1000 N·m/s. The");
        let _ = writeln!(w, "# harness uses neither.");
        let jerk: Vec<f64> = self.ddq.iter().map(|a| a * 500.0).collect();
        let _ = writeln!(w, "dddq_max_radps3 = {}\ndtau_max_nmps = {}\n", list(&jerk), list(&vec![1000.0; n]));
        let _ = writeln!(w, "[friction]{:>40}", "# [C] none identified");
        let zeros = list(&vec![0.0; n]);
        let _ = writeln!(w, "phi1_nm = {zeros}\nphi2_sprad = {zeros}\nphi3_radps = {zeros}\n");
        let _ = writeln!(w, "# [D] Four capsules: the two longest links between consecutive joints are the upper arm");
        let _ =
            writeln!(w, "# and the forearm, the links before them the base, after them the wrist. Each encloses its");
        let _ = writeln!(w, "# links' collision geometry (else visual); radius_m and the offsets are written by");
        let _ = writeln!(w, "# `safezones robot fit-capsules`.");
        for (name, frames, radius, offsets, encloses) in &self.capsules {
            let _ = writeln!(w, "[[capsule]]\nname = {name:?}\nradius_m = {radius}");
            for (end, (frame, o)) in ["a", "b"].iter().zip(frames.iter().zip(offsets)) {
                let _ = writeln!(w, "{end} = {{ frame = {frame:?}, offset_m = {} }}", list(o));
            }
            let names: Vec<String> = encloses.iter().map(|l| format!("{l:?}")).collect();
            let _ = writeln!(w, "encloses = [{}]\n", names.join(", "));
        }
        let _ = writeln!(w, "[collision]\n# [D] {}", self.pairs_note);
        let pairs: Vec<String> = self.pairs.iter().map(|p| format!("[{}, {}]", p[0], p[1])).collect();
        let _ = writeln!(w, "self_collision_pairs = [{}]", pairs.join(", "));
        let _ = writeln!(w, "# [D] {}", self.table_note);
        let table: Vec<String> = self.table_capsules.iter().map(|k| k.to_string()).collect();
        let _ = writeln!(w, "table_z_m = 0.0\ntable_capsules = [{}]", table.join(", "));
        s
    }
}

/// `to` relative to the folder `from` (both made absolute first).
fn relative(to: &Path, from: &Path) -> Result<String> {
    let abs = |p: &Path| std::path::absolute(p).map_err(Error::io(p, "cannot resolve"));
    let (to, from) = (abs(to)?, abs(from)?);
    let (t, f): (Vec<Component>, Vec<Component>) = (to.components().collect(), from.components().collect());
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    Ok(out.to_string_lossy().replace('\\', "/"))
}

/// The URDF's root link: the one link no joint has as its child.
fn root_link(file: &Path, urdf: &urdf_rs::Robot) -> Result<String> {
    let roots: Vec<&str> = urdf
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !urdf.joints.iter().any(|j| j.child.link == *l))
        .collect();
    match roots.as_slice() {
        [one] => Ok(one.to_string()),
        _ => Err(Error::invalid(
            file,
            "--base",
            format!("is needed: the URDF has root links {roots:?}; allowed: one of them"),
        )),
    }
}

/// The child link of the last moving joint on the longest chain of moving joints below `base`
/// (fixed and locked joints do not count); two different longest chains are refused.
fn default_flange(file: &Path, urdf: &urdf_rs::Robot, base: &str, lock: &BTreeMap<String, f64>) -> Result<String> {
    // (moving joints below, the last moving link of that chain)
    fn best(
        urdf: &urdf_rs::Robot,
        link: &str,
        lock: &BTreeMap<String, f64>,
    ) -> std::result::Result<(usize, Option<String>), Vec<String>> {
        let mut found: (usize, Option<String>) = (0, None);
        for j in urdf.joints.iter().filter(|j| j.parent.link == link) {
            let moving = j.joint_type != urdf_rs::JointType::Fixed && !lock.contains_key(&j.name);
            let (below, last) = best(urdf, &j.child.link, lock)?;
            let count = below + usize::from(moving);
            let last = last.or_else(|| moving.then(|| j.child.link.clone()));
            if count > found.0 {
                found = (count, last);
            } else if count == found.0 && count > 0 && last != found.1 {
                return Err(vec![found.1.clone().unwrap_or_default(), last.unwrap_or_default()]);
            }
        }
        Ok(found)
    }
    match best(urdf, base, lock) {
        Ok((n, Some(link))) if n > 0 => Ok(link),
        Ok(_) => Err(Error::invalid(
            file,
            "--base",
            format!("{base:?} has no moving joint below it; allowed: a link above the arm"),
        )),
        Err(tied) => Err(Error::invalid(
            file,
            "--flange",
            format!(
                "is needed: two chains of as many moving joints end at {:?} and {:?}; allowed: a link of the chain \
                 (or lock the joints of the other branch with --lock JOINT=VALUE)",
                tied[0], tied[1]
            ),
        )),
    }
}

/// Rounds `x` > 0 down to two significant figures.
fn two_figures_down(x: f64) -> f64 {
    let scale = 10f64.powi(x.log10().floor() as i32 - 1);
    (x / scale).floor() * scale
}

/// The farthest horizontal flange distance from the base axis over the joint ranges: the best
/// of 2048 seeded configurations, then a coordinate search from it within the limits.
fn reach(model: &RobotModel) -> f64 {
    let horizontal = |q: &JointVec| {
        let p = forward_kinematics(model, q).flange_position();
        p.x.hypot(p.y)
    };
    let configs = configurations(model, 2048, FIT_SEED);
    let mut q = *configs.iter().max_by(|a, b| horizontal(a).total_cmp(&horizontal(b))).expect("q = 0 at least");
    let mut best = horizontal(&q);
    let l = &model.limits;
    let mut step = 0.2;
    while step > 1e-5 {
        let mut improved = false;
        for j in 0..model.dof() {
            for sign in [1.0, -1.0] {
                let mut t = q;
                t[j] = (t[j] + sign * step).clamp(l.q_min[j], l.q_max[j]);
                let h = horizontal(&t);
                if h > best {
                    (q, best, improved) = (t, h, true);
                }
            }
        }
        if !improved {
            step /= 2.0;
        }
    }
    best
}

/// Writes nothing: the robot file `new` describes, as text, and the fitted capsules' table.
pub fn new_robot(opts: &NewRobot) -> Result<(String, String)> {
    let urdf = urdf_rs::read_file(&opts.urdf)
        .map_err(|e| Error::Parse { file: opts.urdf.clone(), message: format!("cannot be read as a URDF: {e}") })?;
    let base = match &opts.base {
        Some(b) => b.clone(),
        None => root_link(&opts.urdf, &urdf)?,
    };
    let flange = match &opts.flange {
        Some(f) => f.clone(),
        None => default_flange(&opts.urdf, &urdf, &base, &opts.lock)?,
    };
    let folder = opts.out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let urdf_file = relative(&opts.urdf, folder)?;
    // Named as the [urdf] file is, relative to the robot file: the text does not depend on where
    // the command ran.
    let source = format!("{urdf_file} (base {base:?}, flange {flange:?})");
    let name = opts.name.clone().unwrap_or_else(|| urdf.name.clone());
    let load = |text: &str| RobotModel::from_toml_str(&opts.out, text);

    // A first draft: the chain's joint count and its frames' links.
    let u = spec::Urdf {
        file: urdf_file.clone(),
        base_link: base.clone(),
        flange_link: flange.clone(),
        lock: opts.lock.clone(),
    };
    let chain = super::urdf::chain(&opts.out, &u)?;
    let n = chain.joints.len();
    if n < 3 {
        return Err(Error::invalid(
            &opts.urdf,
            "--flange",
            format!("gives a chain of {n} moving joints ({base} → {flange}); allowed: at least 3 (four capsules along an arm)"),
        ));
    }
    let (_, frames) = super::urdf::links_by_frame(&opts.out, &u)?;
    let has_geometry =
        |link: &str| urdf.links.iter().any(|l| l.name == link && !(l.collision.is_empty() && l.visual.is_empty()));
    let links_of = |range: std::ops::Range<usize>| -> Vec<String> {
        frames[range].iter().flatten().map(|(l, _, _)| l.clone()).filter(|l| has_geometry(l)).collect()
    };
    // Links between consecutive joints k → k+1 (k = 1..n-1): the two longest.
    let mut by_length: Vec<(usize, f64)> = (1..n).map(|k| (k, chain.joints[k].origin.norm())).collect();
    by_length.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    let (a, b) = {
        let (x, y) = (by_length[0].0, by_length[1].0);
        (x.min(y), x.max(y))
    };
    let frame = |k: usize| if k > n { "flange".to_string() } else { format!("frame{k}") };
    let groups = [
        ("base", [0, a], 0..a),
        ("upper-arm", [a, b], a..b),
        ("forearm", [b, b + 1], b..b + 1),
        ("wrist", [b + 1, n + 1], b + 1..n + 1),
    ];
    let mut draft = Draft {
        name,
        source,
        urdf_file,
        base,
        flange,
        lock: opts.lock.clone(),
        reach: 0.06,
        reach_rule: "the farthest horizontal flange distance from the base axis over the joint ranges",
        ddq: vec![1.0; n],
        ddq_rule: String::new(),
        capsules: groups
            .iter()
            .map(|(name, [f0, f1], range)| {
                (name.to_string(), [frame(*f0), frame(*f1)], 0.05, [[0.0; 3]; 2], links_of(range.clone()))
            })
            .collect(),
        pairs: Vec::new(),
        pairs_note: String::new(),
        table_capsules: Vec::new(),
        table_note: String::new(),
    };
    if let Some((k, _)) = draft.capsules.iter().enumerate().find(|(_, c)| c.4.is_empty()) {
        return Err(Error::invalid(
            &opts.urdf,
            format!("links of capsule {} ({})", k + 1, draft.capsules[k].0),
            "have no collision or visual geometry; allowed: an arm whose links have geometry".to_string(),
        ));
    }
    let model = load(&draft.render())?;

    // Limits the URDF lacks, and the reach.
    let configs = configurations(&model, FIT_CONFIGURATIONS, FIT_SEED);
    match &opts.ddq_max {
        Some(v) if v.len() == n => {
            draft.ddq = v.clone();
            draft.ddq_rule = "[D] ddq_max: the maker's figure given to `robot new --ddq-max`".into();
        }
        Some(v) => {
            return Err(Error::invalid(
                &opts.out,
                "--ddq-max",
                format!("has {} values; allowed: one per joint ({n})", v.len()),
            ))
        }
        None => {
            let mut data = CrbaData::default();
            let mut inertia = vec![0.0f64; n];
            for q in &configs {
                let m = crba(&model, &mut data, q);
                for (j, i) in inertia.iter_mut().enumerate() {
                    *i = i.max(m[(j, j)]);
                }
            }
            let l = &model.limits;
            draft.ddq =
                (0..n).map(|j| two_figures_down((0.5 * l.tau_max[j] / inertia[j]).min(l.dq_max[j] / 0.1))).collect();
            draft.ddq_rule =
                "[D] ddq_max: half the torque limit over the joint's largest own inertia M_jj, at most dq_max \
                              reached in 0.1 s, two figures down"
                    .into();
        }
    }
    draft.reach = (reach(&model) * 1000.0).ceil() / 1000.0;
    let model = load(&draft.render())?;

    // The capsules, fitted.
    let fitted = fit_capsules(&opts.out, &model)?;
    for (c, f) in draft.capsules.iter_mut().zip(&fitted) {
        c.2 = f.radius;
        c.3 = f.offsets.map(|o| [o.x, o.y, o.z]);
    }
    let model = load(&draft.render())?;

    // Pairs and the table, judged over the fit's configurations.
    let capsules_at = |q: &JointVec| {
        let segs = super::capsule_segments(&model, &forward_kinematics(&model, q));
        std::array::from_fn::<Capsule, 4, _>(|k| Capsule::new(segs[k], model.capsules[k].radius))
    };
    let at: Vec<[Capsule; 4]> = configs.iter().map(capsules_at).collect();
    let share = |f: &dyn Fn(&[Capsule; 4]) -> bool| at.iter().filter(|c| f(c)).count() as f64 / at.len() as f64;
    let (mut kept, mut left) = (Vec::new(), Vec::new());
    for [i, j] in [[1, 3], [1, 4], [2, 4]] {
        let clear = share(&|c| capsule_clearance(&c[i - 1], &c[j - 1]) > 0.0);
        if clear >= 0.1 {
            kept.push([i, j])
        } else {
            left.push(format!("({i}, {j}) clear at {:.0} %", clear * 100.0))
        }
    }
    draft.pairs = kept;
    draft.pairs_note = format!(
        "the non-adjacent pairs, each kept unless it overlaps at 90 % of {} configurations or more{}",
        configs.len(),
        if left.is_empty() { String::new() } else { format!("; left out: {}", left.join(", ")) }
    );
    let mut left = Vec::new();
    for k in 2..=4 {
        let above = share(&|c| c[k - 1].segment.a.z.min(c[k - 1].segment.b.z) - c[k - 1].radius > 0.0);
        if above >= 0.1 {
            draft.table_capsules.push(k)
        } else {
            left.push(format!("{k} above at {:.0} %", above * 100.0))
        }
    }
    draft.table_note = format!(
        "the base's plane; capsules 2-4 kept above it unless one is below at 90 % of those configurations or more{}",
        if left.is_empty() { String::new() } else { format!("; left out: {}", left.join(", ")) }
    );
    let text = draft.render();
    load(&text)?;
    Ok((text, super::capsule_fit::fit_table(&fitted)))
}
