//! The messages' CDR bytes against the layout written out by hand from the XCDR1 rules
//! (each primitive aligned to its own size, from the start of the payload; strings as a
//! u32 length that counts the NUL, the bytes, the NUL): what any ROS 2 peer decodes.

use byteorder::LittleEndian;
use ros2_client::dds::rustdds::cdr_encoding;
use vguide_crtk::msg::{
    Header, OperatingState, Pose, PoseStamped, Quaternion, Time, Vector3, Wrench, WrenchStamped,
};

/// An XCDR1 little-endian writer, independent of the encoder under test.
#[derive(Default)]
struct Cdr(Vec<u8>);

impl Cdr {
    fn align(&mut self, n: usize) {
        while self.0.len() % n != 0 {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend(v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.0.extend(v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.0.extend(v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend(s.as_bytes());
        self.0.push(0);
    }
    fn bool(&mut self, b: bool) {
        self.0.push(u8::from(b));
    }
    fn header(&mut self, h: &Header) {
        self.i32(h.stamp.sec);
        self.u32(h.stamp.nanosec);
        self.string(&h.frame_id);
    }
}

fn header() -> Header {
    Header {
        stamp: Time {
            sec: 1_765_000_000,
            nanosec: 123_456_789,
        },
        frame_id: "base".into(),
    }
}

#[test]
fn pose_stamped_encodes_as_ros2_does() {
    let m = PoseStamped {
        header: header(),
        pose: Pose {
            position: Vector3 {
                x: 0.05,
                y: -0.01,
                z: 0.002,
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.6,
                w: 0.8,
            },
        },
    };
    let mut want = Cdr::default();
    want.header(&m.header);
    for v in [0.05, -0.01, 0.002, 0.0, 0.0, 0.6, 0.8] {
        want.f64(v);
    }
    let got = cdr_encoding::to_vec::<_, LittleEndian>(&m).unwrap();
    assert_eq!(got, want.0);
    // sec, nanosec, length 5, "base\0" end at byte 17; 7 bytes of padding bring the
    // first float64 to byte 24.
    assert_eq!(got.len(), 8 + 4 + 5 + 7 + 7 * 8);
    assert_eq!(&got[17..24], &[0; 7]);
    let (back, _) = cdr_encoding::from_bytes::<PoseStamped, LittleEndian>(&got).unwrap();
    assert_eq!(back, m);
}

#[test]
fn wrench_stamped_and_operating_state_encode_as_ros2_does() {
    let w = WrenchStamped {
        header: header(),
        wrench: Wrench {
            force: Vector3 {
                x: 0.1,
                y: 0.2,
                z: -0.3,
            },
            torque: Vector3::default(),
        },
    };
    let mut want = Cdr::default();
    want.header(&w.header);
    for v in [0.1, 0.2, -0.3, 0.0, 0.0, 0.0] {
        want.f64(v);
    }
    assert_eq!(cdr_encoding::to_vec::<_, LittleEndian>(&w).unwrap(), want.0);

    let s = OperatingState {
        header: header(),
        state: "ENABLED".into(),
        is_homed: true,
        is_busy: false,
    };
    let mut want = Cdr::default();
    want.header(&s.header);
    want.string("ENABLED");
    want.bool(true);
    want.bool(false);
    assert_eq!(cdr_encoding::to_vec::<_, LittleEndian>(&s).unwrap(), want.0);
}
