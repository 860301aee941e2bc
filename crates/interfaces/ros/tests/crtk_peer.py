#!/usr/bin/python3
"""A rospy CRTK client for tests/crtk_serve.rs, with message classes built by genmsg/genpy
from the crate's msg/ folder (ROS's own serialization and MD5 sums), doing what dVRK client
code does with an arm (the CRTK Python client's calls: state_command latched, servo_jf
without joint names, operating_state events):

  crtk_peer.py MSG_DIR NS
      1. reads operating_state (must be DISABLED) and sends servo_jf while disabled;
      2. enable, then home, each waited for on operating_state (home: is_homed, not busy);
      3. use_gravity_compensation true; once at rest (|q̇| < 1e-4), servo_jf zeros at 500 Hz
         for 1 s: the drift;
      4. spatial/servo_cf +2 N along z for 0.1 s: the tool's z displacement (measured_cp);
      5. the stream stops: after 1 s the arm holds (velocities of measured_js);
      6. servo_jp by name, in reverse order, the first joint 0.1 rad from home: the error
         after 3 s;
      7. a malformed servo_jf (wrong count), then disable: the efforts of measured_js.
      Prints one line `RESULT JSON`.

Needs ROS_MASTER_URI and ROS_IP in the environment, and Debian's python3-rospy/genpy.
"""

import json
import math
import os
import sys
import threading
import time

import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rospy_echo import message_class  # noqa: E402


def main(msg_dir, ns):
    JointState = message_class(msg_dir, "sensor_msgs/JointState")
    PoseStamped = message_class(msg_dir, "geometry_msgs/PoseStamped")
    WrenchStamped = message_class(msg_dir, "geometry_msgs/WrenchStamped")
    Bool = message_class(msg_dir, "std_msgs/Bool")
    OperatingState = message_class(msg_dir, "crtk_msgs/OperatingState")
    StringStamped = message_class(msg_dir, "crtk_msgs/StringStamped")
    rospy.init_node("crtk_client_peer", disable_signals=True)
    lock = threading.Lock()
    last = {}
    event = threading.Event()

    def keep(key):
        def cb(m):
            with lock:
                last[key] = m
            if key == "os":
                event.set()

        return cb

    t = lambda leaf: ns.rstrip("/") + "/" + leaf  # noqa: E731
    rospy.Subscriber(t("operating_state"), OperatingState, keep("os"))
    rospy.Subscriber(t("measured_js"), JointState, keep("js"), queue_size=1)
    rospy.Subscriber(t("measured_cp"), PoseStamped, keep("cp"), queue_size=1)
    rospy.Subscriber(t("setpoint_js"), JointState, keep("sp"), queue_size=1)
    state_command = rospy.Publisher(t("state_command"), StringStamped, latch=True, queue_size=10)
    servo_jf = rospy.Publisher(t("servo_jf"), JointState, queue_size=10)
    servo_jp = rospy.Publisher(t("servo_jp"), JointState, queue_size=10)
    servo_cf = rospy.Publisher(t("spatial/servo_cf"), WrenchStamped, queue_size=10)
    gravity = rospy.Publisher(t("use_gravity_compensation"), Bool, latch=True, queue_size=1)

    def get(key):
        with lock:
            return last.get(key)

    deadline = time.monotonic() + 20
    while (get("os") is None or get("js") is None) and time.monotonic() < deadline:
        time.sleep(0.01)
    # The server connects to our publishers: what is published before is lost, so wait
    # until each has its subscriber (rospy counts the connections).
    for pub in (state_command, servo_jf, servo_jp, servo_cf, gravity):
        while pub.get_num_connections() == 0 and time.monotonic() < deadline + 10:
            time.sleep(0.01)
    time.sleep(0.1)
    result = {"initial_state": get("os").state, "names": list(get("js").name)}
    q_start = list(get("js").position)
    n = len(q_start)

    def effort(values, names=()):
        m = JointState()
        m.header.stamp = rospy.Time.now()
        m.name = list(names)
        m.effort = list(values)
        return m

    # 1. Disabled: servo_jf is refused, the arm sends no effort.
    for _ in range(20):
        servo_jf.publish(effort([1.0] * n))
        time.sleep(0.005)
    result["disabled_efforts"] = list(get("js").effort)

    def command(word, done, timeout=15.0):
        event.clear()
        m = StringStamped()
        m.header.stamp = rospy.Time.now()
        m.string = word
        state_command.publish(m)
        start = time.monotonic()
        while time.monotonic() - start < timeout:
            event.wait(0.1)
            event.clear()
            if done(get("os")):
                return time.monotonic() - start
        return None

    result["enable_s"] = command("enable", lambda s: s.state == "ENABLED")
    saw_busy = []

    def homed(s):
        if s.is_busy:
            saw_busy.append(True)
        return s.state == "ENABLED" and s.is_homed and not s.is_busy

    result["home_s"] = command("home", homed)
    result["saw_busy"] = bool(saw_busy)

    # 3. servo_jf zeros with the arm's gravity compensation: it holds.
    gravity.publish(Bool(data=True))
    time.sleep(0.2)
    start = time.monotonic()
    while max(abs(v) for v in get("js").velocity) > 1e-4 and time.monotonic() - start < 5:
        time.sleep(0.01)
    result["rest_velocity"] = max(abs(v) for v in get("js").velocity)
    q0 = list(get("js").position)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:
        servo_jf.publish(effort([0.0] * n))
        time.sleep(0.002)
    q1 = list(get("js").position)
    result["hold_drift"] = max(abs(a - b) for a, b in zip(q0, q1))

    # 4. A spatial wrench along +z lifts the tool.
    z0 = get("cp").pose.position.z
    t0 = time.monotonic()
    while time.monotonic() - t0 < 0.1:
        w = WrenchStamped()
        w.header.stamp = rospy.Time.now()
        w.wrench.force.z = 2.0
        servo_cf.publish(w)
        time.sleep(0.002)
    result["wrench_dz"] = get("cp").pose.position.z - z0

    # 5. The stream stops: the server holds the arm within its 0.5 s timeout.
    time.sleep(1.5)
    result["velocity_after_stop"] = max(abs(v) for v in get("js").velocity)

    # 6. servo_jp by name, in reverse order.
    names = list(result["names"])
    home = list(get("sp").position)
    target = list(home)
    target[0] += 0.1
    m = JointState()
    m.header.stamp = rospy.Time.now()
    m.name = names[::-1]
    m.position = target[::-1]
    servo_jp.publish(m)
    time.sleep(3.0)
    q = list(get("js").position)
    result["servo_jp_error"] = max(abs(a - b) for a, b in zip(q, target))

    # 7. A command that does not fit, then disable.
    servo_jf.publish(effort([0.0] * (n + 1)))
    time.sleep(0.1)
    result["disable_s"] = command("disable", lambda s: s.state == "DISABLED")
    time.sleep(0.1)
    result["disabled_after"] = list(get("js").effort)
    result["final_state"] = get("os").state
    print("RESULT " + json.dumps(result), flush=True)
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
