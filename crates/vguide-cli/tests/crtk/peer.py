"""A CRTK device written against Eclipse Cyclone DDS (the `cyclonedds` package), with its
own IDL definitions of the ROS 2 message types: an implementation of DDS, CDR and the ROS 2
naming that shares no code with vguide's (RustDDS). vguide's tests run it as the device,
or as a watcher of vguide's published state.

    python3 peer.py MODE --domain N --namespace /arm --seconds S --out result.json

Modes:
  guide      publish measured_cp / measured_cv / operating_state ENABLED at 500 Hz from a
             simulated mass pushed by a 0.2 N hand and by the servo_cf it receives
  stop       as guide, but stop publishing after --event seconds
  fault      as guide, but report FAULT after --event seconds
  disabled   as guide, but report DISABLED after --event seconds
  malformed  as guide, and at --event seconds also publish bad samples on measured_cp:
             one of another layout under the same type name, one with an oversized
             frame_id, one with a NaN position
  watch      read vguide's state (--namespace is vguide's state namespace)
"""

import argparse
import json
import math
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, sequence, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header
    twist: Twist


@dataclass
class Wrench(IdlStruct, typename="geometry_msgs::msg::dds_::Wrench_"):
    force: Vector3
    torque: Vector3


@dataclass
class WrenchStamped(IdlStruct, typename="geometry_msgs::msg::dds_::WrenchStamped_"):
    header: Header
    wrench: Wrench


@dataclass
class OperatingState(IdlStruct, typename="crtk_msgs::msg::dds_::OperatingState_"):
    header: Header
    state: str
    is_homed: bool
    is_busy: bool


@dataclass
class StringStamped(IdlStruct, typename="crtk_msgs::msg::dds_::StringStamped_"):
    header: Header
    string: str


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64


@dataclass
class PathMsg(IdlStruct, typename="nav_msgs::msg::dds_::Path_"):
    header: Header
    poses: sequence[PoseStamped]


# A different layout under PoseStamped's type name: a malformed sample for vguide.
@dataclass
class WrongPoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    count: int32


RELIABLE = Qos(
    Policy.Reliability.Reliable(duration(milliseconds=100)),
    Policy.History.KeepAll,
    Policy.Durability.Volatile,
)


def now_header(frame="base"):
    t = time.time()
    return Header(Time(int(t), int((t % 1) * 1e9)), frame)


def stamp_s(h):
    return h.stamp.sec + h.stamp.nanosec * 1e-9


class Device:
    """A 0.2 kg point mass with 3 N s/m of damping, pushed round a 5 cm circle by a 0.2 N
    tangential hand, and by the force vguide commands."""

    def __init__(self):
        self.x = [0.05, 0.0, 0.0]
        self.v = [0.0, 0.0, 0.0]

    def step(self, force, dt):
        r = math.hypot(self.x[0], self.x[1]) or 1.0
        hand = [-0.2 * self.x[1] / r, 0.2 * self.x[0] / r, 0.0]
        for i in range(3):
            a = (force[i] + hand[i] - 3.0 * self.v[i]) / 0.2
            self.v[i] += a * dt
            self.x[i] += self.v[i] * dt


def topic(dp, ns, base, ty):
    return Topic(dp, f"rt{ns}/{base}", ty)


def run_device(args, dp):
    ns = args.namespace
    cp = DataWriter(dp, topic(dp, ns, "measured_cp", PoseStamped), qos=RELIABLE)
    cv = DataWriter(dp, topic(dp, ns, "measured_cv", TwistStamped), qos=RELIABLE)
    st = DataWriter(dp, topic(dp, ns, "operating_state", OperatingState), qos=RELIABLE)
    cf = DataReader(dp, topic(dp, ns, "servo_cf", WrenchStamped), qos=RELIABLE)
    commands = DataReader(dp, topic(dp, ns, "state_command", StringStamped), qos=RELIABLE)
    bad_sent = 0
    if args.mode == "malformed":
        wrong_dp = DomainParticipant(args.domain)
        wrong = DataWriter(wrong_dp, Topic(wrong_dp, f"rt{ns}/measured_cp", WrongPoseStamped), qos=RELIABLE)
    device = Device()
    force = [0.0, 0.0, 0.0]
    received = []
    state, event_at, stopped = "ENABLED", None, False
    t0 = time.time()
    last_state = 0.0
    while time.time() - t0 < args.seconds:
        t = time.time() - t0
        for m in cf.take(N=100):
            if not isinstance(m, WrenchStamped):
                continue
            f = [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
            received.append({"t": t, "stamp": stamp_s(m.header), "f": f})
            if all(math.isfinite(c) for c in f):
                force = f
        commands.take(N=100)
        if event_at is None and args.event is not None and t >= args.event:
            event_at = t
            if args.mode == "stop":
                stopped = True
            elif args.mode == "fault":
                state = "FAULT"
            elif args.mode == "disabled":
                state = "DISABLED"
            elif args.mode == "malformed":
                wrong.write(WrongPoseStamped(7))
                big = PoseStamped(now_header("x" * 10000), Pose(Point(*device.x), Quaternion(0, 0, 0, 1)))
                cp.write(big)
                nan = PoseStamped(now_header(), Pose(Point(math.nan, 0, 0), Quaternion(0, 0, 0, 1)))
                cp.write(nan)
                bad_sent = 3
            last_state = -1.0
        applied = force if state == "ENABLED" else [0.0, 0.0, 0.0]
        device.step(applied, 0.002)
        if not stopped:
            h = now_header()
            cp.write(PoseStamped(h, Pose(Point(*device.x), Quaternion(0, 0, 0, 1))))
            cv.write(TwistStamped(h, Twist(Vector3(*device.v), Vector3(0, 0, 0))))
            if t - last_state >= 0.1:
                st.write(OperatingState(now_header(), state, True, False))
                last_state = t
        time.sleep(0.002)
    # Keep listening briefly for the commands of a session ending after us.
    end = time.time() + args.linger
    while time.time() < end:
        for m in cf.take(N=100):
            if isinstance(m, WrenchStamped):
                f = [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
                received.append({"t": time.time() - t0, "stamp": stamp_s(m.header), "f": f})
        time.sleep(0.002)
    return {"received": received, "event_at": event_at, "bad_sent": bad_sent}


def run_watch(args, dp):
    ns = args.namespace
    readers = {
        "proxy": DataReader(dp, topic(dp, ns, "proxy", PoseStamped), qos=RELIABLE),
        "master": DataReader(dp, topic(dp, ns, "master", PoseStamped), qos=RELIABLE),
        "fixture_cf": DataReader(dp, topic(dp, ns, "fixture_cf", WrenchStamped), qos=RELIABLE),
        "s": DataReader(dp, topic(dp, ns, "s", Float64), qos=RELIABLE),
        "v_d": DataReader(dp, topic(dp, ns, "v_d", Float64), qos=RELIABLE),
        "path": DataReader(dp, topic(dp, ns, "path", PathMsg), qos=RELIABLE),
        "operating_state": DataReader(dp, topic(dp, ns, "operating_state", OperatingState), qos=RELIABLE),
    }
    out = {k: [] for k in readers}
    t0 = time.time()
    while time.time() - t0 < args.seconds:
        for name, r in readers.items():
            for m in r.take(N=100):
                if isinstance(m, PoseStamped):
                    p = m.pose.position
                    out[name].append([p.x, p.y, p.z])
                elif isinstance(m, WrenchStamped):
                    f = m.wrench.force
                    out[name].append([f.x, f.y, f.z])
                elif isinstance(m, Float64):
                    out[name].append(m.data)
                elif isinstance(m, PathMsg):
                    out[name].append([[q.pose.position.x, q.pose.position.y, q.pose.position.z] for q in m.poses])
                elif isinstance(m, OperatingState):
                    out[name].append(m.state)
        time.sleep(0.005)
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["guide", "stop", "fault", "disabled", "malformed", "watch"])
    p.add_argument("--domain", type=int, default=0)
    p.add_argument("--namespace", default="/arm")
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--event", type=float, default=None)
    p.add_argument("--linger", type=float, default=1.0)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    dp = DomainParticipant(args.domain)
    result = run_watch(args, dp) if args.mode == "watch" else run_device(args, dp)
    with open(args.out, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main()
