//! The run log: one row per control step in one row-major buffer sized for the run before it
//! starts (in memory, or streamed to a file for a long run: [`crate::log_storage`]), with
//! named columns; written as CSV.
use crate::log_storage::LogStorage;
use ambf_spatial::{Vec3, Vec6};
use std::io::Write;
use std::path::Path;

/// One step's values.
pub struct Row<'a> {
    /// Time of the measurement (s).
    pub t: f64,
    /// Measured joint positions (rad or m, model order).
    pub q: &'a [f64],
    /// Measured joint velocities (rad/s or m/s).
    pub qd: &'a [f64],
    /// Commanded effort (before latency).
    pub tau: &'a [f64],
    /// Desired joint positions (the joint reference, or the start configuration).
    pub q_des: &'a [f64],
    /// Desired tool-origin position (m, world).
    pub x_des: Vec3,
    /// Tool-origin position (m, world).
    pub x: Vec3,
    /// Desired tool-origin velocity (m/s, world).
    pub v_des: Vec3,
    /// Tool-origin velocity (m/s, world).
    pub v: Vec3,
    /// |log(R_desᵀ R)| (rad).
    pub orientation_error: f64,
    /// Sum of the active disturbance forces (world).
    pub f_ext: Vec3,
    /// Sum of the obstacles' contact forces on the robot (world).
    pub f_contact: Vec3,
    /// Simulated F/T sensor at the tool: `[f; n]`, world axes, moment about the tool origin.
    pub sensor: Vec6,
    /// Commanded task wrench of Cartesian impedance (zero for joint controllers).
    pub f_task: Vec6,
    /// The safe output replaced the control law this step.
    pub safe: bool,
    /// At least one effort was clamped to its limit this step.
    pub saturated: bool,
}

/// Column offsets of the named groups.
#[derive(Clone, Debug)]
pub struct Columns {
    /// The number of joints.
    pub n: usize,
    /// The joint names, model order.
    pub names: Vec<String>,
}

impl Columns {
    /// The time column `t`.
    pub const T: usize = 0;
    /// The column of joint k's position `q[…]`.
    pub fn q(&self, k: usize) -> usize {
        1 + k
    }
    /// The column of joint k's velocity `qd[…]`.
    pub fn qd(&self, k: usize) -> usize {
        1 + self.n + k
    }
    /// The column of joint k's commanded effort `tau[…]`.
    pub fn tau(&self, k: usize) -> usize {
        1 + 2 * self.n + k
    }
    /// The column of joint k's desired position `q_des[…]`.
    pub fn q_des(&self, k: usize) -> usize {
        1 + 3 * self.n + k
    }
    fn base(&self) -> usize {
        1 + 4 * self.n
    }
    /// The column of the desired tool position along axis a (0 = x, 1 = y, 2 = z).
    pub fn x_des(&self, a: usize) -> usize {
        self.base() + a
    }
    /// The column of the tool position along axis a.
    pub fn x(&self, a: usize) -> usize {
        self.base() + 3 + a
    }
    /// The column of the desired tool velocity along axis a.
    pub fn v_des(&self, a: usize) -> usize {
        self.base() + 6 + a
    }
    /// The column of the tool velocity along axis a.
    pub fn v(&self, a: usize) -> usize {
        self.base() + 9 + a
    }
    /// The column `pos_err`: |x_des − x| (m).
    pub fn pos_err(&self) -> usize {
        self.base() + 12
    }
    /// The column `orient_err` (rad).
    pub fn orient_err(&self) -> usize {
        self.base() + 13
    }
    /// The column `q_err`: the largest |q_des − q| over the joints.
    pub fn q_err(&self) -> usize {
        self.base() + 14
    }
    /// The column of the disturbance force along axis a (N).
    pub fn f_ext(&self, a: usize) -> usize {
        self.base() + 15 + a
    }
    /// The column of the contact force along axis a (N).
    pub fn f_contact(&self, a: usize) -> usize {
        self.base() + 18 + a
    }
    /// The column of sensor component a (0–2 force in N, 3–5 moment in N·m).
    pub fn sensor(&self, a: usize) -> usize {
        self.base() + 21 + a
    }
    /// The column of task-wrench component a (0–2 force in N, 3–5 moment in N·m).
    pub fn f_task(&self, a: usize) -> usize {
        self.base() + 27 + a
    }
    /// The column `safe` (1 when the safe output acted).
    pub fn safe(&self) -> usize {
        self.base() + 33
    }
    /// The column `saturated` (1 when an effort was clamped).
    pub fn saturated(&self) -> usize {
        self.base() + 34
    }
    /// The number of columns.
    pub fn count(&self) -> usize {
        self.base() + 35
    }
}

/// The log of a run.
#[derive(Clone, Debug)]
pub struct Log {
    /// Where each value is in a row.
    pub cols: Columns,
    /// The CSV header: one name per column.
    pub header: Vec<String>,
    data: LogStorage,
    rows: usize,
    /// One row being assembled (the storage takes whole rows).
    scratch: Vec<f64>,
}

impl Log {
    /// An empty log in memory for a model with these joint names.
    pub fn new(joint_names: &[String]) -> Log {
        let mut log = Log::header_only(joint_names);
        log.data = LogStorage::Memory(Vec::new());
        log
    }

    /// A log with room for `rows` rows, all of it reserved here: in memory up to
    /// [`crate::log_storage::IN_MEMORY_LOG_BYTES`], else in a temporary file (an error, before
    /// anything is allocated, past [`crate::log_storage::MAX_LOG_BYTES`] or without room on
    /// the disk).
    pub fn for_rows(joint_names: &[String], rows: usize) -> Result<Log, String> {
        let mut log = Log::header_only(joint_names);
        let values = rows
            .checked_mul(log.width())
            .ok_or_else(|| format!("the log would hold {rows} rows, more than a run may log"))?;
        log.data = LogStorage::for_values(values)?;
        Ok(log)
    }

    /// The same with the values in `storage` (empty).
    pub fn with_storage(joint_names: &[String], storage: LogStorage) -> Log {
        let mut log = Log::header_only(joint_names);
        log.data = storage;
        log
    }

    /// Whether the values are streamed to a file (a long run) rather than held in memory.
    pub fn is_file_backed(&self) -> bool {
        self.data.is_file()
    }

    fn header_only(joint_names: &[String]) -> Log {
        let n = joint_names.len();
        let cols = Columns {
            n,
            names: joint_names.to_vec(),
        };
        let mut header = vec!["t".to_string()];
        for group in ["q", "qd", "tau", "q_des"] {
            header.extend(joint_names.iter().map(|j| format!("{group}[{j}]")));
        }
        header.extend(
            [
                "x_des", "y_des", "z_des", "x", "y", "z", "vx_des", "vy_des", "vz_des", "vx", "vy",
                "vz",
            ]
            .iter()
            .map(|s| s.to_string()),
        );
        header.extend(
            [
                "pos_err",
                "orient_err",
                "q_err",
                "fext_x",
                "fext_y",
                "fext_z",
                "fcontact_x",
                "fcontact_y",
                "fcontact_z",
                "sensor_fx",
                "sensor_fy",
                "sensor_fz",
                "sensor_nx",
                "sensor_ny",
                "sensor_nz",
                "ftask_x",
                "ftask_y",
                "ftask_z",
                "ftask_nx",
                "ftask_ny",
                "ftask_nz",
                "safe",
                "saturated",
            ]
            .iter()
            .map(|s| s.to_string()),
        );
        debug_assert_eq!(header.len(), cols.count());
        let width = cols.count();
        Log {
            data: LogStorage::Memory(Vec::new()),
            cols,
            header,
            rows: 0,
            scratch: Vec::with_capacity(width),
        }
    }

    /// The number of columns.
    pub fn width(&self) -> usize {
        self.cols.count()
    }
    /// The number of rows pushed.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Row r (panics when r ≥ [`Log::rows`]).
    pub fn row(&self, r: usize) -> &[f64] {
        let w = self.width();
        &self.data.values()[r * w..(r + 1) * w]
    }
    /// One column as a vector.
    pub fn column(&self, c: usize) -> Vec<f64> {
        let w = self.width();
        self.data.values()[c..].iter().step_by(w).copied().collect()
    }
    /// The value at row r, column c.
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data.values()[r * self.width() + c]
    }
    /// The logged state of row r: (t, q, q̇), model order (panics when r ≥ [`Log::rows`]).
    pub fn state(&self, r: usize) -> (f64, Vec<f64>, Vec<f64>) {
        let n = self.cols.n;
        let q = (0..n).map(|k| self.get(r, self.cols.q(k))).collect();
        let qd = (0..n).map(|k| self.get(r, self.cols.qd(k))).collect();
        (self.get(r, Columns::T), q, qd)
    }
    /// Index of a column by header name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Appends one row (no allocation while within the rows reserved by [`Log::for_rows`]; an
    /// error only when a file-backed log must grow past them and the disk is full).
    pub fn push(&mut self, r: Row) -> Result<(), String> {
        let d = &mut self.scratch;
        d.clear();
        d.push(r.t);
        d.extend_from_slice(r.q);
        d.extend_from_slice(r.qd);
        d.extend_from_slice(r.tau);
        d.extend_from_slice(r.q_des);
        d.extend_from_slice(r.x_des.as_slice());
        d.extend_from_slice(r.x.as_slice());
        d.extend_from_slice(r.v_des.as_slice());
        d.extend_from_slice(r.v.as_slice());
        d.push((r.x_des - r.x).norm());
        d.push(r.orientation_error);
        let q_err = r
            .q_des
            .iter()
            .zip(r.q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        d.push(q_err);
        d.extend_from_slice(r.f_ext.as_slice());
        d.extend_from_slice(r.f_contact.as_slice());
        d.extend_from_slice(r.sensor.as_slice());
        d.extend_from_slice(r.f_task.as_slice());
        d.push(f64::from(u8::from(r.safe)));
        d.push(f64::from(u8::from(r.saturated)));
        self.data.extend(&self.scratch)?;
        self.rows += 1;
        Ok(())
    }

    /// Writes the log as CSV with a header line, completely or not at all
    /// ([`crate::output_file`]); the error names the file.
    pub fn write_csv(&self, path: &Path) -> Result<(), String> {
        crate::output_file::write_with(path, |w| self.csv_into(w))
    }

    fn csv_into(&self, w: &mut impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", self.header.join(","))?;
        let width = self.width();
        for row in self.data.values().chunks_exact(width) {
            for (k, v) in row.iter().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                if k + 2 >= width {
                    write!(w, "{}", *v as u8)?;
                } else {
                    write!(w, "{v:e}")?;
                }
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_spatial::{Vec3, Vec6};

    fn fill(log: &mut Log, rows: usize) {
        for k in 0..rows {
            let x = k as f64 * 1e-3;
            let q = [x, -x, 0.5 * x];
            let qd = [1.0, 2.0, x.sin()];
            log.push(Row {
                t: x,
                q: &q,
                qd: &qd,
                tau: &[x.cos(), 0.0, -1.0],
                q_des: &[0.0; 3],
                x_des: Vec3::new(x, 0.0, 1.0),
                x: Vec3::new(0.0, x, 1.0),
                v_des: Vec3::zeros(),
                v: Vec3::new(1.0, 0.0, 0.0),
                orientation_error: x * x,
                f_ext: Vec3::zeros(),
                f_contact: Vec3::new(0.0, 0.0, x),
                sensor: Vec6::repeat(x),
                f_task: Vec6::zeros(),
                safe: k % 7 == 0,
                saturated: k % 5 == 0,
            })
            .expect("room");
        }
    }

    /// A log streamed to a file (grown past its reservation) reads and writes exactly as the
    /// same log in memory.
    #[test]
    fn a_file_backed_log_equals_the_same_log_in_memory() {
        let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let mut memory = Log::new(&names);
        let storage = LogStorage::in_file(std::env::temp_dir(), 10).expect("a temporary file");
        let mut file = Log::with_storage(&names, storage);
        assert!(file.is_file_backed() && !memory.is_file_backed());
        fill(&mut memory, 500);
        fill(&mut file, 500);
        assert_eq!(file.rows(), 500);
        assert_eq!(file.row(321), memory.row(321));
        assert_eq!(
            file.column(file.cols.q_err()),
            memory.column(memory.cols.q_err())
        );
        assert_eq!(file.state(499), memory.state(499));
        let dir = std::env::temp_dir().join(format!("ambf-log-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        memory.write_csv(&dir.join("memory.csv")).unwrap();
        file.write_csv(&dir.join("file.csv")).unwrap();
        let (a, b) = (
            std::fs::read(dir.join("memory.csv")).unwrap(),
            std::fs::read(dir.join("file.csv")).unwrap(),
        );
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 501);
        assert!(a == b, "the two CSVs differ");
    }

    #[test]
    fn a_run_too_long_to_log_is_refused_before_allocating() {
        let names: Vec<String> = ["a"].map(String::from).to_vec();
        let e = Log::for_rows(&names, 1 << 40).unwrap_err();
        assert!(e.contains("more than the 256 GB a run may log"), "{e}");
        let e = Log::for_rows(&names, usize::MAX / 2).unwrap_err();
        assert!(e.contains("more than a run may log"), "{e}");
    }
}
