//! The shipped URDF arms' safety capsules are the fit to their collision meshes: every mesh
//! vertex lies inside its capsule at configurations the fit never saw, the capsules are not
//! grossly larger than the meshes, and fitting again changes nothing.
use std::path::{Path, PathBuf};

use safezones::robot::capsule_fit::{configurations, farthest_vertex, fit_capsules, link_points, FIT_SEED};
use safezones::robot::{forward_kinematics, RobotModel};

fn robot(name: &str) -> (PathBuf, RobotModel) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots").join(name);
    let model = RobotModel::from_file(&path).unwrap();
    (path, model)
}

fn check_arm(name: &str, max_ratio: f64) {
    let (path, model) = robot(name);
    let points = link_points(&path, &model).unwrap();
    // Fresh configurations (another seed than the fit's), the joint limits' corners among them.
    let mut configs = configurations(&model, 400, FIT_SEED + 1);
    let n = model.dof();
    configs.push(safezones::JointVec::from_fn(|i, _| {
        if i < n {
            model.limits.q_min[i].max(-std::f64::consts::PI)
        } else {
            0.0
        }
    }));
    configs.push(safezones::JointVec::from_fn(|i, _| {
        if i < n {
            model.limits.q_max[i].min(std::f64::consts::PI)
        } else {
            0.0
        }
    }));
    for (k, (c, spec)) in model.capsules.iter().zip(&model.spec.capsule).enumerate() {
        let links: Vec<_> = points.iter().filter(|p| spec.encloses.contains(&p.link)).collect();
        assert!(!links.is_empty() && links.iter().all(|l| !l.vertices.is_empty()), "{name} capsule {k}");
        let ends = [(c.a.frame, c.a.offset), (c.b.frame, c.b.offset)];
        for q in &configs {
            let farthest = farthest_vertex(&forward_kinematics(&model, q), ends, &links);
            assert!(
                farthest <= c.radius,
                "{name} {}: a vertex {farthest} m from the axis, radius {} m at {q:?}",
                c.name,
                c.radius
            );
        }
    }
    let fitted = fit_capsules(&path, &model).unwrap();
    for (f, c) in fitted.iter().zip(&model.capsules) {
        // The committed file is the fit (run `safezones robot fit-capsules` after a change).
        assert_eq!((f.radius, f.offsets), (c.radius, [c.a.offset, c.b.offset]), "{name} {}", f.name);
        println!("{name} {}: radius {} m, capsule / mesh volume {:.1}", f.name, f.radius, f.volume_ratio());
        assert!(
            f.volume_ratio() > 1.0 && f.volume_ratio() <= max_ratio,
            "{name} {}: ratio {}",
            f.name,
            f.volume_ratio()
        );
    }
}

/// Capsules of the UR5: at most 4× the volume of their meshes (2.3–3.0 when fitted).
#[test]
fn the_ur5_capsules_enclose_their_meshes() {
    check_arm("ur5.toml", 4.0);
}

/// Capsules of the xArm7: at most 10× (2.8–7.8 when fitted: the base capsule holds link 1's
/// and link 2's housings, the wrist capsule links 5–7 across two joints).
#[test]
fn the_xarm7_capsules_enclose_their_meshes() {
    check_arm("xarm7.toml", 10.0);
}

/// Cube vertices of side 10 (units) centred on the origin and its 12 outward triangles.
fn cube() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let v: Vec<[f64; 3]> = (0..8).map(|k| [0, 1, 2].map(|i| if k >> i & 1 == 1 { 5.0 } else { -5.0 })).collect();
    // Faces of the cube by vertex bits, each as two triangles wound outwards.
    let f = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, f)
}

fn collada_cube(unit_m: f64, up: &str) -> String {
    let (v, f) = cube();
    let positions: Vec<String> = v.iter().flatten().map(|x| x.to_string()).collect();
    let indices: Vec<String> = f.iter().flatten().map(|i| i.to_string()).collect();
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="cm" meter="{unit_m}"/><up_axis>{up}</up_axis></asset>
  <library_geometries><geometry id="cube" name="cube"><mesh>
    <source id="cube-pos"><float_array id="cube-pos-array" count="24">{}</float_array>
      <technique_common><accessor source="#cube-pos-array" count="8" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
    <triangles count="12"><input semantic="VERTEX" source="#cube-vtx" offset="0"/><p>{}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="n"><instance_geometry url="#cube"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        positions.join(" "),
        indices.join(" ")
    )
}

fn obj_cube(scale: f64) -> String {
    let (v, f) = cube();
    let mut s = String::new();
    for p in &v {
        s += &format!("v {} {} {}\n", p[0] * scale, p[1] * scale, p[2] * scale);
    }
    for t in &f {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// A one-link robot whose link `l1` has the collision `geometry`, with `files` beside its URDF.
fn primitive_robot(name: &str, geometry: &str, files: &[(&str, String)]) -> (PathBuf, Result<RobotModel, String>) {
    let dir = std::env::temp_dir().join(format!("safezones-fit-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (file, text) in files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let urdf = format!(
        r#"<?xml version="1.0"?>
<robot name="one">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry>{geometry}</geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="2" effort="40"/></joint>
  <joint name="tipj" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0 0 0.2"/></joint>
</robot>"#
    );
    std::fs::write(dir.join("one.urdf"), urdf).unwrap();
    let capsule = |name: &str, a: &str, b: &str, encloses: &str| {
        format!(
            "[[capsule]]\nname = \"{name}\"\nradius_m = 0.05\na = {{ frame = \"{a}\", offset_m = [0.0, 0.0, 0.0] }}\n\
             b = {{ frame = \"{b}\", offset_m = [0.0, 0.0, 0.0] }}\n{encloses}\n"
        )
    };
    let toml = format!(
        "[robot]\nname = \"one\"\ngravity_mps2 = 9.81\nreach_m = 0.1\n\n[urdf]\nfile = \"one.urdf\"\n\
         base_link = \"base\"\nflange_link = \"tip\"\n\n[limits]\nddq_max_radps2 = [10.0]\n\
         dddq_max_radps3 = [1000.0]\ndtau_max_nmps = [1000.0]\n\n[friction]\nphi1_nm = [0.0]\n\
         phi2_sprad = [0.0]\nphi3_radps = [0.0]\n\n{}{}{}{}\n[collision]\nself_collision_pairs = []\n\
         table_z_m = -1.0\ntable_capsules = []\n",
        capsule("l1", "frame1", "flange", "encloses = [\"l1\"]"),
        capsule("b", "frame0", "frame0", ""),
        capsule("c", "frame1", "frame1", ""),
        capsule("d", "flange", "flange", ""),
    );
    let path = dir.join("one.toml");
    std::fs::write(&path, toml).unwrap();
    let model = RobotModel::from_file(&path).map_err(|e| e.to_string());
    (path, model)
}

/// The geometry of link l1 as the fitter reads it: its volume, and its farthest point from the
/// l1's axis through the origin of the geometry (frame 1's z from 0 to 0.2 m).
fn read(name: &str, geometry: &str, files: &[(&str, String)]) -> Result<(f64, f64), String> {
    let (path, model) = primitive_robot(name, geometry, files);
    let model = model?;
    let points = link_points(&path, &model).map_err(|e| e.to_string())?;
    let l1: Vec<_> = points.iter().filter(|p| p.link == "l1").collect();
    let poses = forward_kinematics(&model, &safezones::JointVec::zeros());
    let ends = [(1, safezones::Vec3::zeros()), (1, safezones::Vec3::new(0.0, 0.0, 0.2))];
    Ok((l1[0].volume, farthest_vertex(&poses, ends, &l1)))
}

/// URDF primitives (the Unitree Z1's collision geometry is cylinders) are read as points whose
/// hull contains them: never inside the true surface, and less than 1 % outside it.
#[test]
fn urdf_primitives_are_enclosed_conservatively() {
    let pi = std::f64::consts::PI;
    let (volume, farthest) = read("cylinder", r#"<cylinder radius="0.05" length="0.2"/>"#, &[]).unwrap();
    assert!((volume - pi * 0.05 * 0.05 * 0.2).abs() < 1e-15, "{volume}");
    assert!((0.05..0.05 * 1.01).contains(&farthest), "{farthest}");
    // A sphere of 0.04 m about (0, 0, 0.1): 0.04 m from the axis at most.
    let (volume, farthest) = read("sphere", r#"<sphere radius="0.04"/>"#, &[]).unwrap();
    assert!((volume - 4.0 / 3.0 * pi * 0.04f64.powi(3)).abs() < 1e-15, "{volume}");
    assert!((0.04..0.04 * 1.01).contains(&farthest), "{farthest}");
    let (volume, farthest) = read("box", r#"<box size="0.1 0.2 0.1"/>"#, &[]).unwrap();
    assert!((volume - 0.002).abs() < 1e-15 && (farthest - 0.05f64.hypot(0.1)).abs() < 1e-15, "{volume} {farthest}");
}

/// COLLADA (the Kinova j2s6s200's meshes; `<unit>` applied) and OBJ meshes are read like STL;
/// a COLLADA file that is not Z-up, or another format, is refused naming the file.
#[test]
fn collada_and_obj_meshes_are_read() {
    // A cube of 10 cm given in centimetres: 1e-3 m³, its corners 5·√2 cm from the axis.
    let corner = 0.05 * 2f64.sqrt();
    let (volume, farthest) =
        read("dae", r#"<mesh filename="cube.dae"/>"#, &[("cube.dae", collada_cube(0.01, "Z_UP"))]).unwrap();
    assert!((volume - 1e-3).abs() < 1e-9 && (farthest - corner).abs() < 1e-7, "{volume} {farthest}");
    let (volume, farthest) =
        read("obj", r#"<mesh filename="cube.obj" scale="0.01 0.01 0.01"/>"#, &[("cube.obj", obj_cube(1.0))]).unwrap();
    assert!((volume - 1e-3).abs() < 1e-9 && (farthest - corner).abs() < 1e-7, "{volume} {farthest}");
    let err = read("dae-y", r#"<mesh filename="cube.dae"/>"#, &[("cube.dae", collada_cube(0.01, "Y_UP"))]).unwrap_err();
    assert!(err.contains("cube.dae") && err.contains("Y_UP") && err.contains("Z_UP"), "{err}");
    let err = read("ply", r#"<mesh filename="cube.ply"/>"#, &[("cube.ply", "ply".into())]).unwrap_err();
    assert!(err.contains("cube.ply") && err.contains("allowed: a mesh in STL"), "{err}");
}
