//! Human model: lap timing, speed bound, turns, hand-computed positions, workspace predicate,
//! anthropometric dimensions, posture presets (per arm, with added angles), the path, heading
//! and lateral offsets (on the literal file), the
//! default file as the literal one with the identified values, and rejection of bad files.

mod common;

use std::f64::consts::PI;
use std::path::Path;

use safezones::human::{HumanModel, Motion};

/// The literal scenario, whose geometry and timing the hand computations below assume.
const P95: &str = include_str!("../humans/operator-p95-literal.toml");

fn literal() -> HumanModel {
    HumanModel::from_toml_str(Path::new("humans/operator-p95-literal.toml"), P95).unwrap()
}
const R_WS: f64 = 0.855;

fn path_of(m: &HumanModel) -> &safezones::human::PathMotion {
    match &m.motion {
        Motion::Path(p) => p,
        _ => panic!("the default human walks a path"),
    }
}

#[test]
fn lap_time_is_ten_seconds_and_the_path_closes() {
    let m = literal();
    let p = path_of(&m);
    let total: f64 = p.sides.iter().map(|s| s.duration).sum();
    assert!((total - 10.0).abs() < 1e-12, "lap time {total}");
    for t in [0.0, 1.3, 4.7, 8.9] {
        let (a, b) = (m.motion.body_at(t), m.motion.body_at(t + 10.0));
        assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9, "position repeats after a lap at t = {t}");
        assert!(((b.heading - a.heading) - 2.0 * PI).abs() < 1e-9, "one full turn per lap");
    }
    // Continuity at every corner (no jump where one side ends and the next starts).
    for s in &p.sides {
        let (a, b) = (m.motion.body_at(s.t_start - 1e-9), m.motion.body_at(s.t_start + 1e-9));
        assert!((a.x - b.x).hypot(a.y - b.y) < 1e-6 && (a.heading - b.heading).abs() < 1e-6);
    }
}

#[test]
fn every_side_peaks_at_the_human_speed() {
    let m = literal();
    let p = path_of(&m);
    assert_eq!(p.sides.len(), 4);
    for (k, s) in p.sides.iter().enumerate() {
        let n = 2000;
        let peak = (0..=n)
            .map(|i| {
                let b = m.motion.body_at(s.t_start + s.duration * i as f64 / n as f64);
                b.vx.hypot(b.vy)
            })
            .fold(0.0, f64::max);
        assert!((peak - 1.6).abs() < 1e-12, "side {k}: peak speed {peak}");
    }
}

#[test]
fn no_capsule_point_exceeds_the_human_speed() {
    let m = literal();
    let mut worst: f64 = 0.0;
    for i in 0..20_000 {
        worst = worst.max(m.max_point_speed(i as f64 * 1e-3));
    }
    // 1e-6: the central-difference error of the velocity estimate.
    assert!(worst <= 1.6 + 1e-6, "fastest capsule point: {worst} m/s");
    assert!(worst > 1.5, "the bound is meaningful: the body does reach ~1.6 m/s ({worst})");
}

#[test]
fn heading_turns_by_a_quarter_at_each_corner() {
    let m = literal();
    let p = path_of(&m);
    let mid = |s: &safezones::human::motion::Side| m.motion.body_at(s.t_start + s.duration / 2.0);
    let headings: Vec<f64> = p.sides.iter().map(|s| mid(s).heading).collect();
    assert!((headings[0] - PI / 2.0).abs() < 1e-12, "the far side is walked towards +y");
    for k in 1..4 {
        assert!((headings[k] - headings[k - 1] - PI / 2.0).abs() < 1e-12, "corner {k}");
    }
    // The turn takes 0.6 s centred on the corner, at a constant rate.
    let c = p.sides[1].t_start;
    let rate = m.motion.body_at(c).heading_rate;
    assert!((rate - (PI / 2.0) / 0.6).abs() < 1e-12, "turn rate {rate}");
    assert_eq!(m.motion.body_at(c - 0.31).heading_rate, 0.0);
    assert_eq!(m.motion.body_at(c + 0.31).heading_rate, 0.0);
}

#[test]
fn positions_match_hand_computed_values() {
    let m = literal();
    // Perimeter 2(4 + 1.71) = 11.42 m; a = 4 v² / (v T − P) = 10.24 / 4.58; ramp v/a.
    let a = 10.24 / 4.58;
    let ramp = 1.6 / a;
    let t_far = 1.71 / 1.6 + ramp;
    let t_long = 4.0 / 1.6 + ramp;
    let cases = [
        (0.0, 3.145, -0.855),
        (ramp, 3.145, -0.855 + 0.5 * 1.6 * ramp),
        (t_far / 2.0, 3.145, 0.0),
        (t_far, 3.145, 0.855),
        (t_far + t_long / 2.0, 1.145, 0.855),
        (t_far + t_long + t_far / 2.0, -0.855, 0.0),
        (2.0 * t_far + t_long + t_long / 2.0, 1.145, -0.855),
        (10.0 + t_far / 2.0, 3.145, 0.0),
    ];
    for (t, x, y) in cases {
        let b = m.motion.body_at(t);
        assert!((b.x - x).abs() < 1e-12 && (b.y - y).abs() < 1e-12, "t = {t}: ({}, {}) vs ({x}, {y})", b.x, b.y);
    }
    // The torso stands on the floor 0.80 m below the robot base.
    let s = m.state_at(0.0);
    assert!((s.capsules()[0].segment.a.z - (1.0 - 0.8)).abs() < 1e-12);
}

#[test]
fn workspace_predicate_is_true_on_the_near_sides_only() {
    let m = literal();
    let p = path_of(&m);
    let inside = |t: f64| HumanModel::in_workspace(&m.state_at(t), R_WS);
    let s = &p.sides;
    assert!(!inside(s[0].t_start + s[0].duration / 2.0), "far side");
    // Side 1 runs from x = 3.145 to −0.855 at y = 0.855: beside the base (x = 0) after 3.145 m.
    let (v, ramp) = (p.speed, p.speed / p.acceleration);
    let beside = s[1].t_start + ramp + (3.145 - 0.5 * v * ramp) / v;
    assert!(m.motion.body_at(beside).x.abs() < 1e-12);
    assert!(inside(beside), "near long side, beside the base");
    assert!(inside(s[2].t_start + s[2].duration / 2.0), "near end, behind the base");
    // Side 3 runs back from x = −0.855 at y = −0.855: beside the base after 0.855 m (in cruise).
    let beside = s[3].t_start + ramp + (0.855 - 0.5 * v * ramp) / v;
    assert!(m.motion.body_at(beside).x.abs() < 1e-12);
    assert!(inside(beside), "other long side, beside the base");
    assert!(!inside(s[3].t_start + s[3].duration * 0.8), "other long side, far end");
    // Whole far side out: the closest capsule stays ~2.1 m beyond the workspace.
    for i in 0..=100 {
        assert!(!inside(s[0].t_start + s[0].duration * i as f64 / 100.0));
    }
}

#[test]
fn capsule_dimensions_follow_the_anthropometric_table() {
    let table: toml::Value = toml::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/anthropometry_british_19_65.toml"))
            .unwrap(),
    )
    .unwrap();
    let p95 = |dim: &str| table[dim]["men"]["p95"].as_integer().unwrap() as f64 / 1000.0;
    let (h, sh, ssh, hh) = (p95("stature"), p95("sitting_height"), p95("sitting_shoulder_height"), p95("hip_height"));
    let (bd, cd, lse, lef) = (
        p95("shoulder_breadth_bideltoid"),
        p95("chest_bust_depth"),
        p95("shoulder_elbow_length"),
        p95("elbow_fingertip_length"),
    );
    let (hl, hb, eye) = (p95("head_length"), p95("hand_breadth"), p95("eye_height"));
    let d = 0.030; // A2: elbow joint centre inside the olecranon
    let hs = h - (sh - ssh); // A1
    let r_t = cd / 2.0;
    let r_u = (bd / 2.0 - r_t) / 2.0;
    let z_elbow = hs - lse + d;
    let r_f = hb / 2.0;
    let r_h = hl / 2.0;
    let chin = h - 2.0 * (h - eye); // A3
    let m = literal();
    let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() < 1e-12, "{what}: model {a}, table {b}");
    close(m.torso.0, hh, "torso bottom = hip height");
    close(m.torso.1, hs, "torso top = shoulder height");
    close(m.torso.2, r_t, "torso radius = chest depth / 2");
    close(m.head.2, r_h, "head radius = head length / 2");
    close(m.head.1, h - r_h, "head top cap reaches the stature");
    close(m.head.0, chin + r_h, "head bottom cap reaches the chin");
    close(m.shoulder.0, bd / 2.0 - r_u, "shoulder y");
    close(m.shoulder.1, hs - r_u, "shoulder z");
    close(m.upper_arm.1, r_u, "upper arm radius");
    close(m.shoulder.1 - m.upper_arm.0, z_elbow, "elbow height");
    close(m.forearm_hand.1, r_f, "forearm radius = hand breadth / 2");
    close(z_elbow - m.forearm_hand.0, z_elbow - (lef - d) + r_f, "hand end point one radius above the fingertip");
    // Outer faces of the hanging arms span the bideltoid breadth.
    let s = m.state_at(0.0);
    let width = (s.capsules()[2].segment.a - s.capsules()[3].segment.a).norm() + 2.0 * r_u;
    close(width, bd, "shoulder width");
}

#[test]
fn a_stationary_human_can_be_expressed() {
    let text = P95.replace(
        "type = \"path\"\ncorners_m = [[3.145, -0.855], [3.145, 0.855], [-0.855, 0.855], [-0.855, -0.855], [3.145, -0.855]]\n",
        "type = \"stationary\"\nposition_m = [0.5, 0.2]\nheading_rad = 3.0\n",
    );
    let text = text
        .replace("offset_m = [0.0, 0.0]\n", "")
        .replace("speed_mps = 1.6\nlap_time_s = 10.0\n", "")
        .replace("turn_time_s = 0.6\n", "");
    let m = HumanModel::from_toml_str(Path::new("humans/still.toml"), &text).unwrap();
    let (a, b) = (m.state_at(0.0), m.state_at(7.5));
    assert_eq!(a.capsules(), b.capsules());
    assert_eq!((a.body().x, a.body().y), (0.5, 0.2));
    assert!(HumanModel::in_workspace(&a, R_WS));
    assert_eq!(m.max_point_speed(3.0), 0.0);
}

fn load_err(text: &str) -> String {
    HumanModel::from_toml_str(Path::new("humans/broken.toml"), text).unwrap_err().to_string()
}

#[test]
fn bad_human_files_fail_clearly() {
    let err = load_err(&P95.replace("table_height_m = 0.80", "table_height_m = 0.80\nheight_m = 1.8"));
    assert!(
        err.contains("humans/broken.toml") && err.contains("unknown field `height_m`") && err.contains("line"),
        "{err}"
    );

    let err = load_err(&P95.replace("[-0.855, -0.855], [3.145, -0.855]]", "[-0.855, -0.855]]"));
    assert!(err.contains("motion.corners_m") && err.contains("not closed"), "{err}");

    let err = load_err(&P95.replace("[-0.855, 0.855], [-0.855, -0.855]", "[-0.855, 0.855], [-0.855, 0.855]"));
    assert!(err.contains("motion.corners_m[3]") && err.contains("zero length"), "{err}");

    let err = load_err(&P95.replace(
        "corners_m = [[3.145, -0.855], [3.145, 0.855], [-0.855, 0.855], [-0.855, -0.855], [3.145, -0.855]]",
        "corners_m = [[0.0, 0.0], [4.0, 0.0], [8.0, 0.0], [0.0, 0.0]]",
    ));
    assert!(err.contains("motion.corners_m") && err.contains("U-turn"), "{err}");

    let err = load_err(&P95.replace(
        "upper_arm = { length_m = 0.30875, radius_m = 0.05625 }",
        "upper_arm = { length_m = 0.30875, radius_m = -0.05625 }",
    ));
    assert!(err.contains("body.upper_arm.radius_m") && err.contains("> 0"), "{err}");

    let err = load_err(&P95.replace("lap_time_s = 10.0", "lap_time_s = 6.0"));
    assert!(err.contains("motion.lap_time_s"), "{err}");

    let err = load_err(&P95.replace("turn_time_s = 0.6", "turn_time_s = 2.0"));
    assert!(err.contains("motion.turn_time_s"), "{err}");
}

fn with_preset(preset: &str) -> HumanModel {
    // The file lists all-zero angles, which a preset may replace.
    let text = P95.replace("preset = \"custom\"", &format!("preset = \"{preset}\""));
    assert_ne!(text, P95, "the human file names its preset");
    HumanModel::from_toml_str(Path::new("humans/preset.toml"), &text).unwrap()
}

#[test]
fn posture_presets_place_the_arms_as_named() {
    let hanging = with_preset("hanging").state_at(0.0);
    assert_eq!(hanging.capsules(), literal().state_at(0.0).capsules(), "hanging is the all-zero pose");
    // Body frame of the stationary-at-start human: heading from the path; compare in it.
    let (c, s) = (hanging.body().heading.cos(), hanging.body().heading.sin());
    let forward = |v: safezones::Vec3| v.x * c + v.y * s;
    for (name, upper_forward, forearm_forward) in [("carrying", 0.0, 0.4325), ("reaching", 0.30875, 0.4325)] {
        let h = with_preset(name).state_at(0.0);
        for k in [2, 3] {
            let upper = h.capsules()[k].segment.b - h.capsules()[k].segment.a;
            let forearm = h.capsules()[k + 2].segment.b - h.capsules()[k + 2].segment.a;
            assert!((forward(upper) - upper_forward).abs() < 1e-9, "{name}: upper arm {upper:?}");
            assert!((forward(forearm) - forearm_forward).abs() < 1e-9, "{name}: forearm {forearm:?}");
            assert!(forearm.z.abs() < 1e-9, "{name}: the forearm is horizontal");
        }
    }
    // Extended arms sweep faster in the turns than the 1.6 m/s the supervisor assumes.
    let fastest = |m: &HumanModel| (0..10_000).map(|i| m.max_point_speed(i as f64 * 1e-3)).fold(0.0, f64::max);
    let (carrying, reaching) = (fastest(&with_preset("carrying")), fastest(&with_preset("reaching")));
    assert!(reaching > carrying && carrying > 1.6 + 1e-3, "carrying {carrying} m/s, reaching {reaching} m/s");
    println!("fastest point over one lap: carrying {carrying:.3} m/s, reaching {reaching:.3} m/s");
    let err = load_err(&P95.replace("preset = \"custom\"", "preset = \"waving\""));
    assert!(err.contains("waving") && err.contains("reaching"), "{err}");
    let err = load_err(
        &P95.replace("left = { shoulder_flexion = 0.0,", "left = { preset = \"waving\", shoulder_flexion = 0.0,"),
    );
    assert!(err.contains("waving") && err.contains("same"), "{err}");
}

/// A human from the literal file with `edits` (pairs of text to replace) applied.
fn edited(edits: &[(&str, &str)]) -> HumanModel {
    let mut text = P95.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "the literal file holds {from:?}");
        text = text.replace(from, to);
    }
    HumanModel::from_toml_str(Path::new("humans/edited.toml"), &text).unwrap()
}

#[test]
fn an_arm_adds_its_own_angles_to_its_preset_and_may_take_a_preset_of_its_own() {
    let carrying = edited(&[("preset = \"custom\"", "preset = \"carrying\"")]);
    // Carrying, the left (robot-side) forearm turned 0.4 rad outward about the upper arm.
    let turned = edited(&[
        ("preset = \"custom\"", "preset = \"carrying\""),
        (
            "left = { shoulder_flexion = 0.0, shoulder_abduction = 0.0, shoulder_rotation = 0.0,",
            "left = { shoulder_flexion = 0.0, shoulder_abduction = 0.0, shoulder_rotation = 0.4,",
        ),
    ]);
    // Left arm reaching, the right one carrying (the pose's preset).
    let mixed = edited(&[
        ("preset = \"custom\"", "preset = \"carrying\""),
        ("left = { shoulder_flexion = 0.0,", "left = { preset = \"reaching\", shoulder_flexion = 0.0,"),
    ]);
    let reaching = edited(&[("preset = \"custom\"", "preset = \"reaching\"")]);
    for t in [0.0, 1.7, 4.2] {
        let (c, u, m, r) = (carrying.state_at(t), turned.state_at(t), mixed.state_at(t), reaching.state_at(t));
        // Body frame: forward and left unit vectors.
        let (cos, sin) = (c.body().heading.cos(), c.body().heading.sin());
        let (fwd, left) = (|v: safezones::Vec3| v.x * cos + v.y * sin, |v: safezones::Vec3| -v.x * sin + v.y * cos);
        let forearm =
            |s: &safezones::human::HumanState, k: usize| s.capsules()[k].segment.b - s.capsules()[k].segment.a;
        let f = forearm(&u, 4);
        assert!(
            (fwd(f) - 0.4325 * 0.4f64.cos()).abs() < 1e-9 && (left(f) - 0.4325 * 0.4f64.sin()).abs() < 1e-9,
            "{f:?}"
        );
        // The upper arm and the right arm stay as carried.
        assert_eq!(u.capsules()[2], c.capsules()[2]);
        assert_eq!((u.capsules()[3], u.capsules()[5]), (c.capsules()[3], c.capsules()[5]));
        assert_eq!((m.capsules()[2], m.capsules()[4]), (r.capsules()[2], r.capsules()[4]), "left as reaching");
        assert_eq!((m.capsules()[3], m.capsules()[5]), (c.capsules()[3], c.capsules()[5]), "right as carrying");
    }
}

#[test]
fn the_heading_offset_turns_the_body_and_the_lateral_offset_moves_it_towards_the_inside() {
    let base = literal();
    let turned = edited(&[("offset_m = [0.0, 0.0]", "offset_m = [0.0, 0.0]\nheading_offset_rad = 0.5")]);
    let inside = edited(&[("offset_m = [0.0, 0.0]", "offset_m = [0.0, 0.0]\nlateral_offset_m = 0.1")]);
    for i in 0..2000 {
        let t = i as f64 * 0.01;
        let (a, h, l) = (base.motion.body_at(t), turned.motion.body_at(t), inside.motion.body_at(t));
        assert_eq!((h.x, h.y), (a.x, a.y), "t = {t}: the heading offset moves nothing");
        assert!((h.heading - a.heading - 0.5).abs() < 1e-12, "t = {t}");
        // 0.1 m to the walker's left of the path point, whatever the heading (turns included).
        let (dx, dy) = (l.x - a.x, l.y - a.y);
        assert!((dx + 0.1 * a.heading.sin()).abs() < 1e-12 && (dy - 0.1 * a.heading.cos()).abs() < 1e-12, "t = {t}");
        // Its velocity is the derivative of its position (one-sided: the turn rate jumps where
        // a turn begins or ends, and the rate there is that of one side).
        let h = 1e-7;
        let (b, c) = (inside.motion.body_at(t - h), inside.motion.body_at(t + h));
        let matches = |p: &safezones::human::BodyState, s: f64| {
            (l.vx - s * (p.x - l.x) / h).abs() < 1e-4 && (l.vy - s * (p.y - l.y) / h).abs() < 1e-4
        };
        assert!(matches(&c, 1.0) || matches(&b, -1.0), "t = {t}: v = ({}, {})", l.vx, l.vy);
    }
    // On the counter-clockwise lap the walker's left is the inside: between the turns the torso
    // axis runs on the rectangle inset by 0.1 m (long sides at |y| = r_ws − 0.1, the near side
    // at x = −r_ws + 0.1); in a turn it swings about the path point.
    let (x0, x1, y1) = (-R_WS + 0.1, 3.145 - 0.1, R_WS - 0.1);
    let mut straight = 0;
    for i in 0..1000 {
        let b = inside.motion.body_at(i as f64 * 0.01);
        if b.heading_rate == 0.0 {
            straight += 1;
            let off = (b.x - x0).abs().min((b.x - x1).abs()).min((b.y.abs() - y1).abs());
            assert!(off < 1e-9 && b.x >= x0 - 1e-9 && b.x <= x1 + 1e-9 && b.y.abs() <= y1 + 1e-9, "{b:?}");
        }
    }
    assert!(straight > 700, "{straight} instants between turns");
    for key in ["heading_offset_rad", "lateral_offset_m"] {
        let err = load_err(&P95.replace("offset_m = [0.0, 0.0]", &format!("offset_m = [0.0, 0.0]\n{key} = nan")));
        assert!(err.contains(&format!("motion.{key}")) && err.contains("finite"), "{err}");
    }
}

#[test]
fn an_offset_moves_the_whole_path_and_nothing_else() {
    let base = literal();
    let text = P95.replace("offset_m = [0.0, 0.0]", "offset_m = [-0.25, 0.1]");
    assert_ne!(text, P95, "the literal file states its offset");
    let moved = HumanModel::from_toml_str(Path::new("humans/moved.toml"), &text).unwrap();
    for i in 0..2000 {
        let t = i as f64 * 0.01;
        let (a, b) = (base.state_at(t), moved.state_at(t));
        assert!(
            (b.body().x - a.body().x + 0.25).abs() < 1e-12 && (b.body().y - a.body().y - 0.1).abs() < 1e-12,
            "t = {t}"
        );
        assert_eq!(
            (a.body().heading, a.body().vx, a.body().vy),
            (b.body().heading, b.body().vx, b.body().vy),
            "t = {t}"
        );
        for (ca, cb) in a.capsules().iter().zip(b.capsules()) {
            let d = cb.segment.a - ca.segment.a;
            assert!((d.x + 0.25).abs() < 1e-12 && (d.y - 0.1).abs() < 1e-12 && d.z.abs() < 1e-12, "t = {t}");
        }
    }
    let err = load_err(&P95.replace("offset_m = [0.0, 0.0]", "offset_m = [nan, 0.0]"));
    assert!(err.contains("motion.offset_m[0]") && err.contains("finite"), "{err}");
}

#[test]
fn the_carrying_human_is_the_literal_one_with_the_first_identifications_values() {
    // Exactly the three values the first identification chose (docs/src/identification.md;
    // tests/identify.rs reads them back from results/identify); the staged
    // identification's default is checked in tests/identify_staged.rs.
    let text = P95
        .replace("preset = \"custom\"", "preset = \"carrying\"")
        .replace("offset_m = [0.0, 0.0]", "offset_m = [-0.25, 0.0]")
        .replace("turn_time_s = 0.6\n", "turn_time_s = 0.6\nstart_time_s = 2.0\n");
    let expected = HumanModel::from_toml_str(Path::new("humans/identified.toml"), &text).unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("humans/operator-p95-carrying.toml");
    let default = HumanModel::from_file(&file).unwrap();
    for i in 0..2000 {
        let t = i as f64 * 0.01;
        assert_eq!(default.state_at(t), expected.state_at(t), "t = {t}");
    }
    assert_eq!(default.floor_z, literal().floor_z);
}

/// The v_h contract: `validate` refuses a human who moves faster than the supervisor's v_h (an arm
/// swinging at 1 Hz, hand ~2.9 m/s), naming both files, the keys, the speed, the capsule and when;
/// with `motion.exceeds_v_h` saying why, the same human is accepted with a warning carrying the
/// reason; the literal human walking at v_h with hanging arms passes silently (the 0.1 %
/// resolution). The manifest records the check.
#[test]
fn validate_refuses_a_human_faster_than_v_h_unless_his_file_says_why() {
    let dir = common::temp_dir("fast-arms");
    let literal =
        std::fs::read_to_string(std::path::Path::new(common::ROOT).join("humans/operator-p95-literal.toml")).unwrap();
    let swinging = literal.replace(
        "left = { shoulder_flexion = 0.0,",
        "left = { shoulder_flexion = { offset_rad = 0.0, amplitude_rad = 0.6, period_s = 1.0 },",
    );
    assert_ne!(swinging, literal);
    let declared =
        swinging.replace("lap_time_s = 10.0\n", "lap_time_s = 10.0\nexceeds_v_h = \"a test's swinging arm\"\n");
    assert_ne!(declared, swinging);
    for (name, text, outcome) in
        [("literal", &literal, "silent"), ("swinging", &swinging, "refused"), ("declared", &declared, "warns")]
    {
        let human = dir.join(format!("{name}.toml"));
        std::fs::write(&human, text).unwrap();
        let experiment = dir.join(format!("exp-{name}.toml"));
        let smoke = common::smoke_text();
        let exp = smoke.replace(&format!("{}/humans/operator-p95.toml", common::ROOT), &human.display().to_string());
        assert_ne!(exp, smoke, "the smoke experiment names the default human");
        std::fs::write(&experiment, exp).unwrap();
        let o = common::bin().arg("validate").arg(&experiment).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        if outcome == "refused" {
            assert_eq!(o.status.code(), Some(2), "{name}: {err}");
            for part in [
                &human.display().to_string(),
                &experiment.display().to_string(),
                "key `motion.exceeds_v_h`",
                "supervisor.human_speed_mps = 1.6 m/s",
                "forearm-hand-left capsule",
                "s a run can see",
            ] {
                assert!(err.contains(part), "{part} missing from {err}");
            }
            let speed: f64 = err.split(" capsule at ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
            assert!(speed > 2.5, "{err}");
            continue;
        }
        assert!(o.status.success(), "{name}: {err}");
        let warning = err.lines().find(|l| l.starts_with("warning:"));
        assert_eq!(warning.is_some(), outcome == "warns", "{name}: {err}");
        if let Some(w) = warning {
            for part in [&human.display().to_string(), "supervisor.human_speed_mps = 1.6 m/s", "a test's swinging arm"]
            {
                assert!(w.contains(part), "{part} missing from {w}");
            }
        }
        // The manifest (validate prints it) records the check either way.
        let manifest: toml::Table = toml::from_str(&String::from_utf8_lossy(&o.stdout)).unwrap();
        let record = manifest["human_speed"].as_table().unwrap_or_else(|| panic!("{name}: no [human_speed]"));
        assert_eq!(record["faster_than_v_h"].as_bool(), Some(outcome == "warns"), "{name}: {record:?}");
        assert_eq!(record["v_h_mps"].as_float(), Some(1.6));
        assert_eq!(record.get("exceeds_v_h").and_then(|v| v.as_str()).is_some(), outcome == "warns", "{record:?}");
    }
}

/// Every human file the project ships obeys the v_h contract (1.6 m/s) over a lap, or declares
/// why not (`motion.exceeds_v_h`).
#[test]
fn every_shipped_human_obeys_v_h_or_says_why() {
    let files = common::files_with_extension(&std::path::Path::new(common::ROOT).join("humans"), "toml");
    assert!(files.len() >= 9, "{files:?}");
    for f in files {
        let m = HumanModel::from_file(&f).unwrap();
        let (fastest, at) = m.fastest_point_ever();
        assert!(
            fastest <= 1.6 * 1.001 || m.exceeds_v_h.is_some(),
            "{}: {fastest} m/s at {at} s, undeclared",
            f.display()
        );
        if m.exceeds_v_h.is_some() {
            assert!(fastest > 1.6 * 1.001, "{}: declared faster than v_h but is not ({fastest} m/s)", f.display());
        }
    }
}

/// A `within-speed` turn keeps every body point within the walking speed and is the shortest
/// such turn in whole milliseconds: a millisecond less, with any of the heading-rate shapes
/// tried, is too fast somewhere; where the file's 0.6 s already keeps within it, it is kept.
#[test]
fn a_within_speed_turn_is_the_shortest_that_keeps_every_point_within_the_speed() {
    use safezones::human::TurnShape;
    let reaching = literal_text_with(&[
        ("preset = \"custom\"", "preset = \"reaching\""),
        ("lap_time_s = 10.0\n", "lap_time_s = 10.0\nheading_offset_rad = 0.5235987755982988\n"),
    ]);
    let within = reaching.replace("turn_time_s = 0.6\n", "turn_time_s = 0.6\nturn = \"within-speed\"\n");
    assert_ne!(within, reaching);
    let fixed = HumanModel::from_toml_str(Path::new("reaching.toml"), &reaching).unwrap();
    assert!(fixed.fastest_point_ever().0 > 2.0, "reaching arms in 0.6 s turns outrun v_h");
    let m = HumanModel::from_toml_str(Path::new("within.toml"), &within).unwrap();
    let p = path_of(&m);
    let turn = p.turn_time;
    assert!(turn > 0.6 && turn <= 2.0 * p.ramp_time(), "turn {turn}");
    assert_eq!((turn * 1000.0).round() / 1000.0, turn, "whole milliseconds: {turn}");
    let (fastest, _) = m.fastest_point_ever();
    assert!(fastest <= 1.6 * (1.0 + 1e-6), "{fastest}");
    for beta in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let mut shorter = m.clone();
        if let Motion::Path(q) = &mut shorter.motion {
            (q.turn_time, q.turn_shape) = (turn - 1e-3, TurnShape::Headroom(beta));
        }
        assert!(shorter.fastest_point_ever().0 > 1.6 * (1.0 + 1e-6), "beta {beta}: a shorter turn keeps within");
    }
    // Hanging arms already keep within v_h in the literal 0.6 s turn: it is kept.
    let hanging = literal_text_with(&[]).replace("turn_time_s = 0.6\n", "turn_time_s = 0.6\nturn = \"within-speed\"\n");
    let h = HumanModel::from_toml_str(Path::new("hanging.toml"), &hanging).unwrap();
    assert_eq!(path_of(&h).turn_time, 0.6);
    // Reaching arms facing the direction of travel cannot turn within v_h inside the ramps: a
    // clear error naming the key.
    let ahead = within.replace("heading_offset_rad = 0.5235987755982988", "heading_offset_rad = 0.0");
    let err = HumanModel::from_toml_str(Path::new("ahead.toml"), &ahead).unwrap_err().to_string();
    assert!(
        err.contains("key `motion.turn`")
            && err.contains("no turn from turn_time_s = 0.6 s")
            && err.contains("m/s at best"),
        "{err}"
    );
}

/// The gait swing: the arms swing in opposition, by the walking speed's coupling: `within-speed`
/// swings most at rest and not at all at full speed (and keeps every point within 1.6 m/s at
/// 0.25 rad), `with-speed` the other way round (and outruns v_h); the phase advances a whole
/// number of cycles per lap.
#[test]
fn the_gait_swing_follows_the_walking_speed() {
    let suite = |f: &str| HumanModel::from_file(&Path::new(common::ROOT).join("humans/suite").join(f)).unwrap();
    let (within, with) = (suite("arm-swing.toml"), suite("arm-swing-gait.toml"));
    let (gw, gs) = (within.swing.unwrap(), with.swing.unwrap());
    // The amplitude over a cycle of the phase, at a walking speed.
    let amplitude = |g: &safezones::human::model::GaitSwing, v: f64| {
        let cycle = 2.0 * PI / g.phase_per_m;
        (0..=400).map(|i| g.angle(cycle * i as f64 / 400.0, v).abs()).fold(0.0, f64::max)
    };
    assert!((amplitude(&gw, 0.0) - 0.25).abs() < 1e-4 && amplitude(&gw, 1.6) == 0.0);
    assert!((amplitude(&gw, 0.8) - 0.25 * 0.25).abs() < 1e-4, "(1 - v/v_peak)^2");
    assert!(amplitude(&gs, 0.0) == 0.0 && (amplitude(&gs, 1.6) - 0.35).abs() < 1e-4);
    assert!((amplitude(&gs, 0.8) - 0.35 * 0.5).abs() < 1e-4, "v/v_peak");
    // Seven cycles per 11.42 m lap (1.6 m strides, rounded): the swing repeats every lap.
    let perimeter = 2.0 * (4.0 + 1.71);
    assert!((gs.phase_per_m * perimeter - 7.0 * 2.0 * PI).abs() < 1e-9);
    assert!(within.fastest_point_ever().0 <= 1.6 * 1.001);
    assert!(with.fastest_point_ever().0 > 2.5);
    // In opposition: the left hand forward while the right is back (mid-side, at full speed).
    let s = with.state_at(2.6);
    assert!(s.body().walk_speed_mps > 1.59);
    let (l, r) =
        (s.capsules()[4].segment.b - s.capsules()[2].segment.a, s.capsules()[5].segment.b - s.capsules()[3].segment.a);
    let fwd = |d: safezones::Vec3| d.x * s.body().heading.cos() + d.y * s.body().heading.sin();
    let bent = 0.4325 * 0.2f64.sin();
    assert!((fwd(l) - bent) * (fwd(r) - bent) < 0.0, "{} {}", fwd(l), fwd(r));
}

/// The literal file with text replacements.
fn literal_text_with(edits: &[(&str, &str)]) -> String {
    let mut text = P95.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    text
}

/// `motion.dwell_s`: the body stands still at its corner for the dwell (arms still working),
/// walks on from where it stopped, and the motion repeats after the lap plus the dwells; a
/// dwell of 0 changes nothing, to the bit.
#[test]
fn a_dwell_holds_the_body_at_its_corner_and_lengthens_the_lap() {
    let bench =
        HumanModel::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/humans/suite/bench.toml"))).unwrap();
    let safezones::human::Motion::Path(p) = &bench.motion else { panic!("a path") };
    assert_eq!(p.dwell, vec![0.0, 0.0, 10.0, 0.0]);
    assert_eq!(bench.lap_time(), p.lap_time + 10.0);
    let arrive = p.sides[2].t_start;
    let at_corner = bench.motion.body_at(arrive);
    for k in 1..100 {
        let t = arrive + 0.1 * k as f64;
        let b = bench.motion.body_at(t);
        assert_eq!((b.x, b.y, b.heading), (at_corner.x, at_corner.y, at_corner.heading), "t = {t}");
        assert_eq!((b.vx, b.vy, b.heading_rate), (0.0, 0.0, 0.0));
    }
    // The arms work on: the hands move while the body stands.
    let (h1, h2) = (bench.state_at(arrive + 2.0), bench.state_at(arrive + 2.5));
    assert_ne!(h1.capsules()[4].segment.b, h2.capsules()[4].segment.b);
    // After the dwell the walk goes on where it stopped, 10 s later; a lap later all repeats.
    let after = bench.motion.body_at(arrive + 10.0 + 0.7);
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/humans/suite/bench.toml")).unwrap();
    let walking = HumanModel::from_toml_str(
        Path::new("humans/walking.toml"),
        &text.replace("dwell_s = [0.0, 0.0, 10.0, 0.0]", "dwell_s = 0.0"),
    )
    .unwrap();
    let plain =
        HumanModel::from_toml_str(Path::new("humans/plain.toml"), &text.replace("dwell_s = [0.0, 0.0, 10.0, 0.0]", ""))
            .unwrap();
    let w = walking.motion.body_at(arrive + 0.7);
    assert!((after.x - w.x).abs() < 1e-9 && (after.y - w.y).abs() < 1e-9);
    let period = bench.lap_time();
    for t in [0.3, 5.0, 9.0, 17.0] {
        let (a, b) = (bench.motion.body_at(t), bench.motion.body_at(t + period));
        assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9, "t = {t}");
        assert_eq!(walking.motion.body_at(t), plain.motion.body_at(t), "a dwell of 0 is none, to the bit");
    }
    // One value per corner or one for all; anything else is refused naming the key.
    let e =
        HumanModel::from_toml_str(Path::new("humans/bad.toml"), &text.replace("[0.0, 0.0, 10.0, 0.0]", "[1.0, 2.0]"))
            .unwrap_err()
            .to_string();
    assert!(e.contains("motion.dwell_s") && e.contains("one per corner (4"), "{e}");
}
