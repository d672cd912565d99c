//! Capsules for a URDF robot: each safety capsule's radius sized to enclose the collision
//! meshes of the links it lists (`encloses`), with its end points where the robot file puts
//! them (`safezones robot fit-capsules`).
//!
//! A capsule's end points hang from joint frames and its links from their own frames, so the
//! distance from a mesh vertex to the capsule's axis can change with the joints between them.
//! The end points' offsets in their frames are chosen to make the capsule small (Nelder–Mead
//! on the capsule's volume, from the frames' origins, over 64 of the configurations), rounded
//! to the millimetre; the radius is then the largest vertex distance over q = 0 and
//! [`FIT_CONFIGURATIONS`] seeded configurations within the joint limits, rounded up to the next
//! millimetre. A capsule whose ends and links hang from one rigid body is enclosing at every
//! configuration; one across a joint at the sampled ones (the fit test checks fresh ones).

use std::path::{Path, PathBuf};

use super::model::{spec, RobotModel};
use super::urdf::rpy;
use super::{forward_kinematics, FramePoses};
use crate::error::{Error, Result};
use crate::math::{JointVec, Vec3};
use crate::rng::Rng;

/// Configurations besides q = 0 at which the radius is measured.
pub const FIT_CONFIGURATIONS: usize = 512;

/// The seed of those configurations.
pub const FIT_SEED: u64 = 15066;

/// The collision geometry of one link as points in the frame of the joint that carries it.
#[derive(Debug, Clone)]
pub struct LinkPoints {
    /// URDF link name.
    pub link: String,
    /// The joint frame (0 = base, 1..=n) the link hangs from.
    pub frame: usize,
    /// Vertices in that frame \[m\].
    pub vertices: Vec<Vec3>,
    /// Volume enclosed by the link's meshes \[m³\] (signed tetrahedra; boxes exactly).
    pub volume: f64,
}

/// One fitted capsule: its radius and how much larger than its meshes it is.
#[derive(Debug, Clone)]
pub struct FittedCapsule {
    /// Capsule name.
    pub name: String,
    /// The links it encloses.
    pub links: Vec<String>,
    /// Vertices it encloses.
    pub vertices: usize,
    /// Fitted radius \[m\] (rounded up to the millimetre).
    pub radius: f64,
    /// Fitted end-point offsets in their frames \[m\] (rounded to the millimetre).
    pub offsets: [Vec3; 2],
    /// Sum of the links' mesh volumes \[m³\].
    pub mesh_volume: f64,
    /// The capsule's volume at q = 0 \[m³\] (its axis length does not change with q unless its
    /// ends hang from frames a joint separates).
    pub capsule_volume: f64,
}

impl FittedCapsule {
    /// Capsule volume over mesh volume.
    pub fn volume_ratio(&self) -> f64 {
        self.capsule_volume / self.mesh_volume
    }
}

/// The file a URDF mesh address names: `package://<package>/<path>` is looked up as the
/// longest tail of `<path>` that exists below the URDF's folder or one of its parents (the
/// nearest first); a plain path is relative to the URDF's folder; `file://` is absolute.
pub fn resolve_mesh(urdf: &Path, address: &str) -> Option<PathBuf> {
    let folder = urdf.parent().unwrap_or(Path::new("."));
    if let Some(path) = address.strip_prefix("file://") {
        return Some(PathBuf::from(path)).filter(|p| p.is_file());
    }
    let Some(rest) = address.strip_prefix("package://") else {
        return Some(folder.join(address)).filter(|p| p.is_file());
    };
    let parts: Vec<&str> = rest.split('/').filter(|p| !p.is_empty()).collect();
    for root in folder.ancestors() {
        for start in 0..parts.len() {
            let candidate = parts[start..].iter().fold(root.to_path_buf(), |p, part| p.join(part));
            if candidate.is_file() {
                return Some(candidate);
            }
        }
    }
    None
}

/// Vertices and enclosed volume of a mesh file (STL, COLLADA or OBJ, by its extension),
/// scaled per axis. A COLLADA file's `<unit>` and node transforms are applied; one whose
/// `<up_axis>` is not Z_UP (ROS's convention) is refused rather than read turned.
fn read_mesh(path: &Path, scale: Vec3) -> Result<(Vec<Vec3>, f64)> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    let bytes = std::fs::read(path).map_err(Error::io(path, "cannot read"))?;
    let parse = |message: String| Error::Parse { file: path.to_path_buf(), message };
    let loader = mesh_loader::Loader::default();
    let scene = match ext.as_str() {
        "stl" => loader.load_stl_from_slice(&bytes, path).map_err(|e| parse(format!("not an STL mesh: {e}")))?,
        "dae" => {
            let text = String::from_utf8_lossy(&bytes);
            if let Some(axis) = text
                .split("<up_axis>")
                .nth(1)
                .and_then(|rest| rest.split("</up_axis>").next())
                .map(str::trim)
                .filter(|axis| *axis != "Z_UP")
            {
                return Err(parse(format!("<up_axis> is {axis}; allowed: Z_UP (the URDF convention)")));
            }
            loader.load_collada_from_slice(&bytes, path).map_err(|e| parse(format!("not a COLLADA mesh: {e}")))?
        }
        "obj" => loader.load_obj_from_slice(&bytes, path).map_err(|e| parse(format!("not an OBJ mesh: {e}")))?,
        other => {
            return Err(parse(format!(
                "has extension {other:?}; allowed: a mesh in STL (.stl), COLLADA (.dae) or OBJ (.obj)"
            )))
        }
    };
    let (mut vertices, mut volume) = (Vec::new(), 0.0);
    for mesh in &scene.meshes {
        let first = vertices.len();
        vertices.extend(
            mesh.vertices.iter().map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64).component_mul(&scale)),
        );
        let at = |i: u32| vertices[first + i as usize];
        volume += mesh
            .faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(at);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum::<f64>();
    }
    if vertices.is_empty() {
        return Err(parse("holds no vertex; allowed: a mesh with at least one face".into()));
    }
    Ok((vertices, volume.abs()))
}

/// Sides of the polygon standing for a circle of a primitive.
const CIRCLE_SIDES: usize = 64;

/// The vertices of a polygon circumscribing the circle of `radius` in the plane z = `z` (so
/// every point of the circle lies inside it).
fn circle(radius: f64, z: f64) -> impl Iterator<Item = Vec3> {
    let outer = radius / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
    (0..CIRCLE_SIDES).map(move |k| {
        let a = 2.0 * std::f64::consts::PI * k as f64 / CIRCLE_SIDES as f64;
        Vec3::new(outer * a.cos(), outer * a.sin(), z)
    })
}

/// Points whose convex hull contains the sphere of `radius` about `centre`: latitude rings of
/// circumscribing polygons, pushed out by the rings' angular spacing (under 0.8 % outside the
/// sphere).
fn sphere(radius: f64, centre: Vec3) -> impl Iterator<Item = Vec3> {
    const RINGS: usize = 16;
    let half_step = std::f64::consts::PI / (2 * RINGS) as f64;
    let outer = radius / half_step.cos();
    (0..=RINGS).flat_map(move |k| {
        let polar = std::f64::consts::PI * k as f64 / RINGS as f64;
        circle(outer * polar.sin(), outer * polar.cos()).map(move |p| p + centre)
    })
}

/// The vertices (in the geometry's frame) and volume of a URDF primitive: box, cylinder
/// (axis z), sphere or capsule (axis z); the curved ones as points whose hull contains them.
fn primitive(geometry: &urdf_rs::Geometry) -> Option<(Vec<Vec3>, f64)> {
    use std::f64::consts::PI;
    Some(match geometry {
        urdf_rs::Geometry::Box { size } => {
            let h = Vec3::from(size.0) / 2.0;
            let corners = (0..8).map(|k| {
                Vec3::new(h.x, h.y, h.z).component_mul(&Vec3::from_fn(|i, _| if k >> i & 1 == 1 { 1.0 } else { -1.0 }))
            });
            (corners.collect(), 8.0 * h.x * h.y * h.z)
        }
        urdf_rs::Geometry::Cylinder { radius, length } => (
            circle(*radius, -length / 2.0).chain(circle(*radius, length / 2.0)).collect(),
            PI * radius * radius * length,
        ),
        urdf_rs::Geometry::Sphere { radius } => {
            (sphere(*radius, Vec3::zeros()).collect(), 4.0 / 3.0 * PI * radius.powi(3))
        }
        urdf_rs::Geometry::Capsule { radius, length } => (
            sphere(*radius, Vec3::new(0.0, 0.0, -length / 2.0))
                .chain(sphere(*radius, Vec3::new(0.0, 0.0, length / 2.0)))
                .collect(),
            PI * radius * radius * (length + 4.0 / 3.0 * radius),
        ),
        urdf_rs::Geometry::Mesh { .. } => return None,
    })
}

/// The collision geometry of every link a capsule of `robot_file` encloses, in the frames
/// of the joints that carry them.
pub fn link_points(robot_file: &Path, model: &RobotModel) -> Result<Vec<LinkPoints>> {
    let u = model.spec.urdf.as_ref().ok_or_else(|| {
        Error::invalid(robot_file, "urdf", "is missing; allowed: capsules are fitted for a robot read from a URDF")
    })?;
    let urdf_file = super::urdf::urdf_path(robot_file, u);
    let (urdf, frames) = super::urdf::links_by_frame(robot_file, u)?;
    let wanted: Vec<&String> = model.spec.capsule.iter().flat_map(|c| &c.encloses).collect();
    let mut out = Vec::new();
    for (frame, links) in frames.iter().enumerate() {
        for (name, rot, pos) in links.iter().filter(|(name, _, _)| wanted.contains(&name)) {
            let link = urdf.links.iter().find(|l| &l.name == name).expect("a link of the URDF");
            let mut points = LinkPoints { link: name.clone(), frame, vertices: Vec::new(), volume: 0.0 };
            // A link without collision geometry is enclosed by its visual geometry (the body
            // the capsule must hold is there all the same).
            let elements: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = if link.collision.is_empty() {
                link.visual.iter().map(|v| (&v.origin, &v.geometry)).collect()
            } else {
                link.collision.iter().map(|c| (&c.origin, &c.geometry)).collect()
            };
            for (origin, geometry) in elements {
                let (r_c, p_c) = (rot * rpy(origin.rpy.0), pos + rot * Vec3::from(origin.xyz.0));
                let (local, volume) = match geometry {
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let path = resolve_mesh(&urdf_file, filename).ok_or_else(|| {
                            Error::invalid(
                                &urdf_file,
                                format!("link {name:?} mesh"),
                                format!("{filename:?} names no file below the URDF's folder or its parents"),
                            )
                        })?;
                        read_mesh(&path, scale.as_ref().map_or(Vec3::repeat(1.0), |s| Vec3::from(s.0)))?
                    }
                    other => primitive(other).expect("every geometry but a mesh is a primitive"),
                };
                points.vertices.extend(local.iter().map(|v| p_c + r_c * v));
                points.volume += volume;
            }
            if points.vertices.is_empty() {
                return Err(Error::invalid(
                    &urdf_file,
                    format!("link {name:?}"),
                    "has no collision or visual geometry; allowed: a capsule encloses links with geometry",
                ));
            }
            out.push(points);
        }
    }
    Ok(out)
}

/// q = 0, then `count` configurations uniform within the joint limits (clipped to ±π), seeded.
pub fn configurations(model: &RobotModel, count: usize, seed: u64) -> Vec<JointVec> {
    let mut rng = Rng::new(seed);
    let l = &model.limits;
    let n = model.dof();
    let draw = |rng: &mut Rng| {
        JointVec::from_fn(|i, _| {
            if i < n {
                rng.uniform(l.q_min[i].max(-std::f64::consts::PI), l.q_max[i].min(std::f64::consts::PI))
            } else {
                0.0
            }
        })
    };
    std::iter::once(JointVec::zeros()).chain((0..count).map(|_| draw(&mut rng))).collect()
}

/// The largest distance from a vertex of `links` to the segment between `ends` (frame and
/// offset) at `poses` \[m\].
pub fn farthest_vertex(poses: &FramePoses, ends: [(usize, Vec3); 2], links: &[&LinkPoints]) -> f64 {
    let [a, b] = ends.map(|(f, o)| poses.pos[f] + poses.rot[f] * o);
    let segment = crate::geometry::Segment::new(a, b);
    links
        .iter()
        .flat_map(|l| l.vertices.iter().map(|v| poses.pos[l.frame] + poses.rot[l.frame] * v))
        .map(|p| segment.distance_to_point(&p))
        .fold(0.0, f64::max)
}

/// Volume of a capsule of `radius` around an axis of `length` \[m³\].
fn capsule_volume(radius: f64, length: f64) -> f64 {
    std::f64::consts::PI * radius * radius * (length + 4.0 / 3.0 * radius)
}

/// Nelder–Mead minimisation of `f` from `x0` with initial steps `step`, `iterations` at most.
fn nelder_mead<const N: usize>(f: impl Fn(&[f64; N]) -> f64, x0: [f64; N], step: f64, iterations: usize) -> [f64; N] {
    let mut simplex: Vec<([f64; N], f64)> = (0..=N)
        .map(|i| {
            let mut x = x0;
            if i > 0 {
                x[i - 1] += step;
            }
            (x, f(&x))
        })
        .collect();
    let along = |a: &[f64; N], b: &[f64; N], t: f64| -> [f64; N] { std::array::from_fn(|i| a[i] + t * (b[i] - a[i])) };
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let centroid: [f64; N] = std::array::from_fn(|i| simplex[..N].iter().map(|p| p.0[i]).sum::<f64>() / N as f64);
        let worst = simplex[N];
        let reflected = along(&centroid, &worst.0, -1.0);
        let fr = f(&reflected);
        if fr < simplex[0].1 {
            let expanded = along(&centroid, &worst.0, -2.0);
            let fe = f(&expanded);
            simplex[N] = if fe < fr { (expanded, fe) } else { (reflected, fr) };
        } else if fr < simplex[N - 1].1 {
            simplex[N] = (reflected, fr);
        } else {
            let contracted = along(&centroid, &worst.0, 0.5);
            let fc = f(&contracted);
            if fc < worst.1 {
                simplex[N] = (contracted, fc);
            } else {
                let best = simplex[0].0;
                for p in simplex.iter_mut().skip(1) {
                    p.0 = along(&best, &p.0, 0.5);
                    p.1 = f(&p.0);
                }
            }
        }
        let spread = simplex.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) - simplex[0].1;
        if spread.abs() < 1e-12 {
            break;
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex[0].0
}

/// Rounds to the millimetre.
fn mm(x: f64) -> f64 {
    // + 0.0 turns a −0 into 0.
    (x * 1000.0).round() / 1000.0 + 0.0
}

/// The vertices of the convex hull of `points` (a subset of them, unchanged), or all of them
/// when the hull cannot be built (fewer than four points, or a flat set). The farthest point
/// of a set from a segment is a vertex of its hull (the distance is convex), so a search
/// over the hull finds what a search over every point finds, on far fewer points.
fn hull_vertices(points: &[Vec3]) -> Vec<Vec3> {
    let p: Vec<parry3d_f64::math::Vector3> =
        points.iter().map(|v| parry3d_f64::math::Vector3::new(v.x, v.y, v.z)).collect();
    match parry3d_f64::transformation::try_convex_hull(&p) {
        Ok((hull, _)) if hull.len() >= 4 => hull.iter().map(|v| Vec3::new(v.x, v.y, v.z)).collect(),
        _ => points.to_vec(),
    }
}

/// Fits every capsule that lists links; the others are returned unchanged. The end offsets
/// are searched over the links' hull vertices; the radius is measured over every vertex.
pub fn fit_capsules(robot_file: &Path, model: &RobotModel) -> Result<Vec<FittedCapsule>> {
    let points = link_points(robot_file, model)?;
    let hulls: Vec<LinkPoints> =
        points.iter().map(|l| LinkPoints { vertices: hull_vertices(&l.vertices), ..l.clone() }).collect();
    let configs = configurations(model, FIT_CONFIGURATIONS, FIT_SEED);
    let poses: Vec<FramePoses> = configs.iter().map(|q| forward_kinematics(model, q)).collect();
    let search = &poses[..64.min(poses.len())];
    let mut fitted = Vec::new();
    for c in &model.capsules {
        let spec = &model.spec.capsule[fitted.len()];
        let links: Vec<&LinkPoints> = points.iter().filter(|p| spec.encloses.contains(&p.link)).collect();
        let hull: Vec<&LinkPoints> = hulls.iter().filter(|p| spec.encloses.contains(&p.link)).collect();
        let (frames, given) = ([c.a.frame, c.b.frame], [c.a.offset, c.b.offset]);
        let ends = |x: &[f64; 6]| [(frames[0], Vec3::new(x[0], x[1], x[2])), (frames[1], Vec3::new(x[3], x[4], x[5]))];
        let length = |e: [(usize, Vec3); 2]| {
            let [a, b] = e.map(|(f, o)| poses[0].pos[f] + poses[0].rot[f] * o);
            (b - a).norm()
        };
        let (radius, offsets, vertices, mesh_volume) = if links.is_empty() {
            (c.radius, given, 0, 0.0)
        } else {
            let volume = |x: &[f64; 6]| {
                let r = search.iter().map(|p| farthest_vertex(p, ends(x), &hull)).fold(0.0, f64::max);
                capsule_volume(r, length(ends(x)))
            };
            // From the frames' origins, whatever the file holds: the fit is a function of the
            // frames and the meshes alone (fitting twice changes nothing).
            let x = nelder_mead(volume, [0.0; 6], 0.05, 2000).map(mm);
            let farthest = poses.iter().map(|p| farthest_vertex(p, ends(&x), &links)).fold(0.0, f64::max);
            let offsets = [Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5])];
            (
                (farthest * 1000.0).ceil() / 1000.0,
                offsets,
                links.iter().map(|l| l.vertices.len()).sum(),
                links.iter().map(|l| l.volume).sum(),
            )
        };
        let length = length([(frames[0], offsets[0]), (frames[1], offsets[1])]);
        fitted.push(FittedCapsule {
            name: c.name.clone(),
            links: spec.encloses.clone(),
            vertices,
            radius,
            offsets,
            mesh_volume,
            capsule_volume: capsule_volume(radius, length),
        });
    }
    Ok(fitted)
}

/// `text` (a robot file) with each `[[capsule]]`'s `radius_m = …`, `a = …` and `b = …` lines
/// set to the fit (the ends' frames as `file` names them), every other line (comments
/// included) as it was.
pub fn with_fit(path: &Path, text: &str, file: &spec::RobotFile, fitted: &[FittedCapsule]) -> Result<String> {
    let mut out = String::with_capacity(text.len());
    let mut capsule: Option<usize> = None;
    let mut seen = 0;
    let mut set = vec![[false; 3]; fitted.len()];
    let key_of = |line: &str| -> Option<usize> {
        ["radius_m", "a", "b"]
            .iter()
            .position(|k| line.strip_prefix(k).is_some_and(|rest| rest.trim_start().starts_with('=')))
    };
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            capsule = trimmed.starts_with("[[capsule]]").then(|| {
                seen += 1;
                seen - 1
            });
        }
        match (capsule, key_of(trimmed)) {
            (Some(k), Some(which)) if k < fitted.len() => {
                let indent = &line[..line.len() - trimmed.len()];
                let f = &fitted[k];
                let value = match which {
                    0 => format!("radius_m = {}", f.radius),
                    end => {
                        let (name, at) = if end == 1 { ("a", &file.capsule[k].a) } else { ("b", &file.capsule[k].b) };
                        let o = f.offsets[end - 1];
                        format!("{name} = {{ frame = \"{}\", offset_m = [{:?}, {:?}, {:?}] }}", at.frame, o.x, o.y, o.z)
                    }
                };
                out.push_str(&format!("{indent}{value}\n"));
                set[k][which] = true;
            }
            _ => out.push_str(line),
        }
    }
    if let Some((k, which)) = set.iter().enumerate().find_map(|(k, s)| s.iter().position(|x| !x).map(|w| (k, w))) {
        let key = ["radius_m", "a", "b"][which];
        return Err(Error::invalid(
            path,
            format!("capsule[{k}].{key}"),
            format!("no `{key} = …` line of its own to set; allowed: one line per key in each [[capsule]]"),
        ));
    }
    Ok(out)
}

/// The fit as a table (Markdown).
pub fn fit_table(fitted: &[FittedCapsule]) -> String {
    let mut t = String::from("| capsule | links | vertices | radius [m] | mesh volume [l] | capsule volume [l] | ratio |\n|---|---|---:|---:|---:|---:|---:|\n");
    for f in fitted {
        if f.links.is_empty() {
            t.push_str(&format!("| {} | (none: as given) | 0 | {} | | | |\n", f.name, f.radius));
        } else {
            t.push_str(&format!(
                "| {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.1} |\n",
                f.name,
                f.links.join(", "),
                f.vertices,
                f.radius,
                f.mesh_volume * 1e3,
                f.capsule_volume * 1e3,
                f.volume_ratio()
            ));
        }
    }
    t
}

/// The capsules of a URDF robot file that list no links keep their radius; the fit needs at
/// least one that does.
pub fn check_fittable(path: &Path, file: &spec::RobotFile) -> Result<()> {
    if file.capsule.iter().all(|c| c.encloses.is_empty()) {
        return Err(Error::invalid(
            path,
            "capsule",
            "no capsule lists `encloses`; allowed: the URDF links each capsule encloses",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_a_quadratics_minimum() {
        let x = nelder_mead(|x: &[f64; 2]| (x[0] - 0.3).powi(2) + 2.0 * (x[1] + 0.1).powi(2), [0.0, 0.0], 0.05, 500);
        assert!((x[0] - 0.3).abs() < 1e-5 && (x[1] + 0.1).abs() < 1e-5, "{x:?}");
    }
}
