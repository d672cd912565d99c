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
