//! Bad robot files fail with a message naming the file, the key and what is allowed.

use std::path::Path;

use safezones::robot::RobotModel;

const PANDA: &str = include_str!("../robots/panda.toml");

fn load(text: &str) -> Result<RobotModel, String> {
    RobotModel::from_toml_str(Path::new("robots/broken.toml"), text).map_err(|e| e.to_string())
}

#[test]
fn shipped_panda_loads() {
    let m = RobotModel::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda.toml"))).unwrap();
    assert_eq!(m.capsules.len(), 4);
    assert_eq!(m.links[0].mass, 4.970684);
}

#[test]
fn unknown_key_is_rejected() {
    let text = PANDA.replace("gravity_mps2 = 9.80665", "gravity_mps2 = 9.80665\ngravity_direction = 1");
    let err = load(&text).unwrap_err();
    assert!(err.contains("robots/broken.toml"), "{err}");
    assert!(err.contains("gravity_direction"), "{err}");
    assert!(err.contains("unknown field"), "{err}");
    assert!(err.contains("line"), "names the line: {err}");
}

#[test]
fn negative_mass_is_rejected() {
    let text = PANDA.replacen("mass_kg = 0.646926", "mass_kg = -0.646926", 1);
    let err = load(&text).unwrap_err();
    assert!(err.contains("robots/broken.toml"), "{err}");
    assert!(err.contains("link[1].mass_kg"), "{err}");
    assert!(err.contains("> 0"), "says what is allowed: {err}");
}

#[test]
fn inverted_position_limits_are_rejected() {
    let text = PANDA.replace("q_min_rad        = [-2.8973, -1.7628", "q_min_rad        = [-2.8973, 1.7628");
    let err = load(&text).unwrap_err();
    assert!(err.contains("robots/broken.toml"), "{err}");
    assert!(err.contains("limits.q_min_rad[1]"), "{err}");
    assert!(err.contains("q_min_rad < q_max_rad"), "{err}");
}

#[test]
fn non_physical_inertia_is_rejected() {
    // Izz far above Ixx + Iyy violates the triangle inequality.
    let text = PANDA.replace(
        "[0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433]",
        "[0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.05433]",
    );
    let err = load(&text).unwrap_err();
    assert!(err.contains("link[5].inertia_com_kgm2") && err.contains("triangle"), "{err}");
    let text = PANDA.replace("[0.012516, -0.000428", "[-0.012516, -0.000428");
    let err = load(&text).unwrap_err();
    assert!(err.contains("link[6].inertia_com_kgm2") && err.contains("positive definite"), "{err}");
}

#[test]
fn wrong_array_length_and_bad_frame_are_rejected() {
    let err = load(
        &PANDA.replace("tau_max_nm       = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]", "tau_max_nm = [87.0, 12.0]"),
    )
    .unwrap_err();
    assert!(err.contains("tau_max_nm") && err.contains("invalid length 2, expected an array of length 7"), "{err}");
    let err = load(&PANDA.replacen("frame = \"frame4\"", "frame = \"frame9\"", 1)).unwrap_err();
    assert!(err.contains("capsule[1].b.frame") && err.contains("flange"), "{err}");
    let err = load(&PANDA.replace("radius_m = 0.060", "radius_m = -0.06")).unwrap_err();
    assert!(err.contains("capsule[2].radius_m"), "{err}");
}
