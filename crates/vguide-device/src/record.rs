//! The one tick record and its one column list, shared by `vguide simulate`'s CSV, the MCAP
//! state message, `vguide log export` and the session's live snapshot: the same names and
//! units everywhere.

use vguide_core::path::{Point, Vector};

/// One column: its name, unit and meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// Name, as in the CSV header and the JSON state message.
    pub name: &'static str,
    /// SI unit (`"1"` for flags).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

const fn col(name: &'static str, unit: &'static str, description: &'static str) -> Column {
    Column {
        name,
        unit,
        description,
    }
}

/// Number of columns.
pub const COLUMN_COUNT: usize = 52;

/// Every column, in order.
pub const COLUMNS: [Column; COLUMN_COUNT] = [
    col("t", "s", "time since the session started"),
    col("xm_x", "m", "master (tool tip) position, x"),
    col("xm_y", "m", "master position, y"),
    col("xm_z", "m", "master position, z"),
    col("vm_x", "m/s", "master velocity, x"),
    col("vm_y", "m/s", "master velocity, y"),
    col("vm_z", "m/s", "master velocity, z"),
    col("xp_x", "m", "proxy position, x"),
    col("xp_y", "m", "proxy position, y"),
    col("xp_z", "m", "proxy position, z"),
    col("vp_x", "m/s", "proxy velocity, x"),
    col("vp_y", "m/s", "proxy velocity, y"),
    col("vp_z", "m/s", "proxy velocity, z"),
    col("fcm_x", "N", "force sent to the device, x"),
    col("fcm_y", "N", "force sent to the device, y"),
    col("fcm_z", "N", "force sent to the device, z"),
    col(
        "fctrl_x",
        "N",
        "force the controller asked for (before the supervisor), x",
    ),
    col("fctrl_y", "N", "force the controller asked for, y"),
    col("fctrl_z", "N", "force the controller asked for, z"),
    col(
        "fh_x",
        "N",
        "hand force where measured or simulated (NaN otherwise), x",
    ),
    col("fh_y", "N", "hand force, y"),
    col("fh_z", "N", "hand force, z"),
    col("s", "m", "tracked arclength s* of the nearest path point"),
    col("v_d", "m/s", "desired speed v_d at s*"),
    col("speed", "m/s", "master speed |v_m|"),
    col("speed_err", "m/s", "speed error |v_m| - v_d"),
    col("path_dist", "m", "distance from the tool point to the path"),
    col(
        "saturated",
        "1",
        "1 where the controller's force limit clipped the force",
    ),
    col("fault", "1", "1 once a fault has latched (force is zero)"),
    col(
        "period_us",
        "us",
        "time since the previous tick (NaN on the first)",
    ),
    col(
        "compute_us",
        "us",
        "time this tick took (NaN where not measured)",
    ),
    col(
        "sample_age_us",
        "us",
        "age of the device sample this tick used, on vguide's clock (a CRTK device: since it arrived)",
    ),
    col(
        "rtt_us",
        "us",
        "newest round trip of a force command over the device's link (NaN where not measured)",
    ),
    col(
        "e_obs",
        "J",
        "passivity observer: energy the device has put into the controller (negative: the loop generated energy)",
    ),
    col(
        "pc_damping",
        "N*s/m",
        "passivity controller's damping this tick (0 when it did not act)",
    ),
    col(
        "tank_j",
        "J",
        "energy the active fixture's tank holds after the tick (NaN without a tank)",
    ),
    col(
        "pc_scale",
        "",
        "passivity controller's force scale this tick (1 when it did not act)",
    ),
    col("xs_x", "m", "slave position (NaN without a slave), x"),
    col("xs_y", "m", "slave position (NaN without a slave), y"),
    col("xs_z", "m", "slave position (NaN without a slave), z"),
    col("vs_x", "m/s", "slave velocity, x"),
    col("vs_y", "m/s", "slave velocity, y"),
    col("vs_z", "m/s", "slave velocity, z"),
    col(
        "xsd_x",
        "m",
        "slave set-point: the filtered, scaled proxy, x",
    ),
    col(
        "xsd_y",
        "m",
        "slave set-point: the filtered, scaled proxy, y",
    ),
    col(
        "xsd_z",
        "m",
        "slave set-point: the filtered, scaled proxy, z",
    ),
    col(
        "fs_x",
        "N",
        "contact force on the slave from its environment, x",
    ),
    col(
        "fs_y",
        "N",
        "contact force on the slave from its environment, y",
    ),
    col(
        "fs_z",
        "N",
        "contact force on the slave from its environment, z",
    ),
    col(
        "fg_x",
        "N",
        "gravity compensation added to the controller's force before the supervisor, x",
    ),
    col("fg_y", "N", "gravity compensation, y"),
    col("fg_z", "N", "gravity compensation, z"),
];

/// One servo tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Seconds since the session started.
    pub t: f64,
    /// Master position, m.
    pub xm: Point,
    /// Master velocity, m/s.
    pub vm: Vector,
    /// Proxy position, m.
    pub xp: Point,
    /// Proxy velocity, m/s.
    pub vp: Vector,
    /// Force sent to the device (after the supervisor), N.
    pub fcm: Vector,
    /// Force the controller asked for, N.
    pub f_requested: Vector,
    /// Hand force where known (NaN otherwise), N.
    pub fh: Vector,
    /// Tracked arclength, m.
    pub s: f64,
    /// Desired speed, m/s.
    pub v_d: f64,
    /// Distance from the tool point to the path, m.
    pub path_dist: f64,
    /// The controller's force limit clipped the force.
    pub saturated: bool,
    /// A fault has latched.
    pub fault: bool,
    /// Time since the previous tick, µs (NaN on the first).
    pub period_us: f64,
    /// Time this tick took, µs (NaN where not measured).
    pub compute_us: f64,
    /// Age of the device sample used, µs.
    pub sample_age_us: f64,
    /// Newest round trip of a force command, µs (NaN where not measured).
    pub rtt_us: f64,
    /// The passivity observer's energy, J.
    pub e_obs: f64,
    /// The passivity controller's damping, N·s/m.
    pub pc_damping: f64,
    /// What the energy tank holds, J (NaN without a tank).
    pub tank_j: f64,
    /// The passivity controller's force scale.
    pub pc_scale: f64,
    /// The slave, where one is configured (NaN otherwise).
    pub slave: SlaveRecord,
    /// The gravity compensation added to the controller's force, N (zero when off).
    pub fg: Vector,
}

/// A slave's state in one tick (teleoperation; NaN without a slave).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveRecord {
    /// Slave position, m.
    pub xs: Point,
    /// Slave velocity, m/s.
    pub vs: Vector,
    /// Its set-point, m.
    pub xsd: Point,
    /// Contact force on it from its environment, N.
    pub fs: Vector,
}

impl SlaveRecord {
    /// No slave: every value NaN.
    pub const NONE: SlaveRecord = SlaveRecord {
        xs: Point::new(f64::NAN, f64::NAN, f64::NAN),
        vs: Vector::new(f64::NAN, f64::NAN, f64::NAN),
        xsd: Point::new(f64::NAN, f64::NAN, f64::NAN),
        fs: Vector::new(f64::NAN, f64::NAN, f64::NAN),
    };
}

impl Default for TickRecord {
    fn default() -> Self {
        Self::from_values(&[f64::NAN; COLUMN_COUNT])
    }
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

impl TickRecord {
    /// Master speed `|v_m|`, m/s.
    pub fn speed(&self) -> f64 {
        self.vm.norm()
    }

    /// The values in [`COLUMNS`] order (flags as 0/1).
    pub fn values(&self) -> [f64; COLUMN_COUNT] {
        let v3 = |v: &Vector| [v.x, v.y, v.z];
        let mut out = [0.0; COLUMN_COUNT];
        out[0] = self.t;
        let vectors = [
            self.xm.coords,
            self.vm,
            self.xp.coords,
            self.vp,
            self.fcm,
            self.f_requested,
            self.fh,
        ];
        for (i, v) in vectors.iter().enumerate() {
            out[1 + 3 * i..4 + 3 * i].copy_from_slice(&v3(v));
        }
        let speed = self.speed();
        let slave = [
            self.slave.xs.coords,
            self.slave.vs,
            self.slave.xsd.coords,
            self.slave.fs,
        ];
        for (i, v) in slave.iter().chain([&self.fg]).enumerate() {
            out[37 + 3 * i..40 + 3 * i].copy_from_slice(&v3(v));
        }
        out[22..37].copy_from_slice(&[
            self.s,
            self.v_d,
            speed,
            speed - self.v_d,
            self.path_dist,
            flag(self.saturated),
            flag(self.fault),
            self.period_us,
            self.compute_us,
            self.sample_age_us,
            self.rtt_us,
            self.e_obs,
            self.pc_damping,
            self.tank_j,
            self.pc_scale,
        ]);
        out
    }

    /// The record back from [`values`](Self::values) (the derived columns are recomputed).
    pub fn from_values(v: &[f64; COLUMN_COUNT]) -> Self {
        let v3 = |i: usize| Vector::new(v[i], v[i + 1], v[i + 2]);
        Self {
            t: v[0],
            xm: v3(1).into(),
            vm: v3(4),
            xp: v3(7).into(),
            vp: v3(10),
            fcm: v3(13),
            f_requested: v3(16),
            fh: v3(19),
            s: v[22],
            v_d: v[23],
            path_dist: v[26],
            saturated: v[27] != 0.0 && !v[27].is_nan(),
            fault: v[28] != 0.0 && !v[28].is_nan(),
            period_us: v[29],
            compute_us: v[30],
            sample_age_us: v[31],
            rtt_us: v[32],
            e_obs: v[33],
            pc_damping: v[34],
            tank_j: v[35],
            pc_scale: v[36],
            slave: SlaveRecord {
                xs: v3(37).into(),
                vs: v3(40),
                xsd: v3(43).into(),
                fs: v3(46),
            },
            fg: v3(49),
        }
    }
}

/// The index of a column by name.
pub fn column_index(name: &str) -> Option<usize> {
    COLUMNS.iter().position(|c| c.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_and_derive_speed_error() {
        let r = TickRecord {
            t: 1.5,
            xm: Point::new(1.0, 2.0, 3.0),
            vm: Vector::new(0.3, 0.4, 0.0),
            xp: Point::new(4.0, 5.0, 6.0),
            vp: Vector::new(7.0, 8.0, 9.0),
            fcm: Vector::new(0.1, 0.2, 0.3),
            f_requested: Vector::new(0.4, 0.5, 0.6),
            fh: Vector::new(-1.0, -2.0, -3.0),
            s: 0.25,
            v_d: 0.2,
            path_dist: 0.001,
            saturated: true,
            fault: false,
            period_us: 1000.0,
            compute_us: f64::NAN,
            sample_age_us: 120.0,
            rtt_us: 850.0,
            e_obs: -0.25,
            pc_damping: 3.0,
            tank_j: 0.125,
            pc_scale: 0.5,
            slave: SlaveRecord {
                xs: Point::new(0.01, 0.02, 0.03),
                vs: Vector::new(0.1, 0.0, 0.0),
                xsd: Point::new(0.011, 0.02, 0.03),
                fs: Vector::new(0.0, 0.0, -1.0),
            },
            fg: Vector::new(0.0, 0.0, 0.3),
        };
        let v = r.values();
        assert_eq!(v[column_index("speed").unwrap()], 0.5);
        assert!((v[column_index("speed_err").unwrap()] - 0.3).abs() < 1e-15);
        assert_eq!(v[column_index("fctrl_y").unwrap()], 0.5);
        assert_eq!(v[column_index("fh_z").unwrap()], -3.0);
        assert_eq!(v[column_index("saturated").unwrap()], 1.0);
        assert_eq!(v[column_index("sample_age_us").unwrap()], 120.0);
        assert_eq!(v[column_index("rtt_us").unwrap()], 850.0);
        assert_eq!(v[column_index("e_obs").unwrap()], -0.25);
        assert_eq!(v[column_index("pc_damping").unwrap()], 3.0);
        assert_eq!(v[column_index("tank_j").unwrap()], 0.125);
        assert_eq!(v[column_index("pc_scale").unwrap()], 0.5);
        assert_eq!(v[column_index("xs_y").unwrap()], 0.02);
        assert_eq!(v[column_index("xsd_x").unwrap()], 0.011);
        assert_eq!(v[column_index("fs_z").unwrap()], -1.0);
        assert_eq!(v[column_index("fg_z").unwrap()], 0.3);
        let back = TickRecord::from_values(&v);
        assert!(back.compute_us.is_nan());
        assert_eq!(
            TickRecord {
                compute_us: 0.0,
                ..back
            },
            TickRecord {
                compute_us: 0.0,
                ..r
            }
        );
        let names: std::collections::HashSet<_> = COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(names.len(), COLUMN_COUNT, "column names are unique");
    }
}
