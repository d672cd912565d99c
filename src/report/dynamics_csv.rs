//! `safezones dynamics`: a CSV of joint states in, eq. (8) torques, gravity, friction, the
//! flange position and the mass matrix out, one row per state, one column per joint of the
//! robot.

use std::path::Path;

use crate::error::{Error, Result};
use crate::math::JointVec;
use crate::robot::{
    crba, forward_kinematics, friction_torque, gravity_vector, inverse_dynamics, CrbaData, RneaData, RobotModel,
};

/// One input row of `safezones dynamics`: a joint state and acceleration.
pub struct StateRow {
    /// Positions \[rad\].
    pub q: JointVec,
    /// Velocities \[rad/s\].
    pub dq: JointVec,
    /// Accelerations \[rad/s²\].
    pub ddq: JointVec,
}

/// Reads a CSV of states of an `n`-joint robot with a header naming q1..qn, dq1..dqn,
/// ddq1..ddqn (any order, other columns ignored); a bad cell is an error naming the line and
/// the column.
pub fn read_states(path: &Path, n: usize) -> Result<Vec<StateRow>> {
    let parse_err = |message: String| Error::Parse { file: path.to_path_buf(), message };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| parse_err(format!("cannot read: {e}")))?;
    let headers = reader.headers().map_err(|e| parse_err(format!("line 1: {e}")))?.clone();
    let mut columns = [vec![0usize; n], vec![0usize; n], vec![0usize; n]];
    for (group, prefix) in columns.iter_mut().zip(["q", "dq", "ddq"]) {
        for (j, column) in group.iter_mut().enumerate() {
            let name = format!("{prefix}{}", j + 1);
            *column = headers.iter().position(|h| h == name).ok_or_else(|| {
                parse_err(format!(
                    "line 1: missing column `{name}`; the header must name q1..q{n}, dq1..dq{n}, ddq1..ddq{n} (the \
                     robot has {n} joints)"
                ))
            })?;
        }
    }
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| parse_err(format!("line {line}: {e}")))?;
        if record.len() != headers.len() {
            return Err(parse_err(format!("line {line}: {} fields, the header has {}", record.len(), headers.len())));
        }
        let mut groups = [JointVec::zeros(); 3];
        for g in 0..3 {
            for j in 0..n {
                let col = columns[g][j];
                let cell = &record[col];
                groups[g][j] = cell.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    parse_err(format!("line {line}: column `{}`: `{cell}` is not a finite number", &headers[col]))
                })?;
            }
        }
        rows.push(StateRow { q: groups[0], dq: groups[1], ddq: groups[2] });
    }
    Ok(rows)
}

/// The output CSV for `rows`: tau1..n, g1..n, friction1..n, flange_x/y/z, then the mass
/// matrix row by row (m{i}_{j}, 1-based), in `{:e}` notation.
pub fn dynamics_csv(model: &RobotModel, rows: &[StateRow]) -> String {
    let mut text = String::new();
    let n = model.dof();
    let names = ["tau", "g", "friction"];
    let mut header: Vec<String> = names.iter().flat_map(|p| (1..=n).map(move |j| format!("{p}{j}"))).collect();
    header.extend(["flange_x", "flange_y", "flange_z"].map(String::from));
    header.extend((1..=n).flat_map(|i| (1..=n).map(move |j| format!("m{i}_{j}"))));
    text.push_str(&header.join(","));
    text.push('\n');
    let mut data = RneaData::default();
    let mut crba_data = CrbaData::default();
    for row in rows {
        let tau = inverse_dynamics(model, &mut data, &row.q, &row.dq, &row.ddq);
        let g = gravity_vector(model, &mut data, &row.q);
        let f = friction_torque(model, &row.dq);
        let p = forward_kinematics(model, &row.q).flange_position();
        let m = crba(model, &mut crba_data, &row.q);
        let joints = |v: &JointVec| v.iter().take(n).copied().collect::<Vec<f64>>();
        let mass: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| m[(i, j)]).collect();
        let cells: Vec<String> = [joints(&tau), joints(&g), joints(&f), p.iter().copied().collect(), mass]
            .concat()
            .iter()
            .map(|v| format!("{v:e}"))
            .collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}
