#!/usr/bin/python3
"""rospy peers for tests/rospy_peers.rs, with message classes built by genmsg/genpy from the
crate's msg/ folder (ROS's own serialization and MD5 sums, not ours).

  ambf_peer.py MSG_DIR client NS ROOT EFFORTS_JSON
      Plays AMBF's Python client against `serve`: measures the State rate idle, while
      commanding (TYPE_FORCE efforts in AMBF's order, publish_joint_positions set) and after
      the commands stop (the 0.5 s watchdog), then engages lock-step (n_skip_steps = 5) and
      toggles the step clock 10 times. Prints one line `RESULT JSON`.

  ambf_peer.py MSG_DIR ambf NS ROOT NAMES_JSON Q_JSON NAN_FROM NAN_TO
      Plays AMBF for the AMBF plant: publishes the root's RigidBodyState at 1 kHz with the
      joints NAMES (in that order) at positions Q, velocities 0, sim_step counting; messages
      NAN_FROM <= k < NAN_TO carry a NaN position. Joint names are left out of the first 20
      messages (AMBF fills them in only every so many writes). Prints `CMD JSON` for every
      command received (names and efforts as rospy decoded them); stops when stdin closes.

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


def rate(stamps, since, until):
    n = sum(1 for t in stamps if since <= t < until)
    return n / (until - since)


def client(msg_dir, ns, root, efforts):
    State = message_class(msg_dir, "ambf_msgs/RigidBodyState")
    Cmd = message_class(msg_dir, "ambf_msgs/RigidBodyCmd")
    WorldCmd = message_class(msg_dir, "ambf_msgs/WorldCmd")
    rospy.init_node("ambf_client_peer", disable_signals=True)
    lock = threading.Lock()
    stamps, last = [], {}

    def on_state(m):
        with lock:
            stamps.append(time.monotonic())
            last["m"] = m

    base = ns.rstrip("/") + "/" + root
    rospy.Subscriber(base + "/State", State, on_state, queue_size=2000)
    cmd_pub = rospy.Publisher(base + "/Command", Cmd, queue_size=10)
    world_pub = rospy.Publisher(ns.rstrip("/") + "/World/Command", WorldCmd, queue_size=10)
    deadline = time.monotonic() + 20
    while not stamps and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)  # our publishers connect
    t0 = time.monotonic()
    time.sleep(1.0)
    idle = rate(stamps, t0, t0 + 1.0)
    with lock:
        names = list(last["m"].joint_names)
        positions_before = len(last["m"].joint_positions)
    cmd = Cmd()
    cmd.joint_cmds = efforts
    cmd.joint_cmds_types = [0] * len(efforts)
    cmd.publish_joint_positions = True
    t1 = time.monotonic()
    while time.monotonic() < t1 + 1.0:
        cmd_pub.publish(cmd)
        time.sleep(0.01)
    t2 = time.monotonic()
    commanded = rate(stamps, t1 + 0.2, t2)
    with lock:
        positions_after = len(last["m"].joint_positions)
    time.sleep(1.2)
    after_watchdog = rate(stamps, t2 + 0.7, t2 + 1.2)

    w = WorldCmd()
    w.enable_step_throttling = True
    w.n_skip_steps = 5
    w.step_clock = False
    world_pub.publish(w)
    time.sleep(0.3)
    increments = []
    for _ in range(10):
        with lock:
            before = last["m"].sim_step
        w.step_clock = not w.step_clock
        world_pub.publish(w)
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            with lock:
                now = last["m"].sim_step
            if now != before:
                time.sleep(0.05)  # anything more would be a second batch
                with lock:
                    now = last["m"].sim_step
                break
            time.sleep(0.001)
        increments.append(now - before)
    w.enable_step_throttling = False
    world_pub.publish(w)
    time.sleep(0.2)
    print("RESULT " + json.dumps({
        "idle_hz": idle, "commanded_hz": commanded, "after_watchdog_hz": after_watchdog,
        "names": names, "positions_before": positions_before,
        "positions_after": positions_after, "increments": increments,
    }), flush=True)


def ambf(msg_dir, ns, root, names, q, nan_from, nan_to):
    State = message_class(msg_dir, "ambf_msgs/RigidBodyState")
    Cmd = message_class(msg_dir, "ambf_msgs/RigidBodyCmd")
    rospy.init_node("fake_ambf", disable_signals=True)
    base = ns.rstrip("/") + "/" + root
    pub = rospy.Publisher(base + "/State", State, queue_size=100)

    def on_cmd(c):
        print("CMD " + json.dumps({"names": names, "efforts": list(c.joint_cmds),
                                   "positions_flag": bool(c.publish_joint_positions)}),
              flush=True)

    rospy.Subscriber(base + "/Command", Cmd, on_cmd, queue_size=100)
    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    print("READY", flush=True)
    k = 0
    next_t = time.monotonic()
    while not stop.is_set() and not rospy.is_shutdown():
        m = State()
        m.sim_step = k
        m.sim_time = k * 1e-3
        m.name.data = root
        if k >= 20:
            m.joint_names = names
            pos = list(q)
            if nan_from <= k < nan_to:
                pos[0] = math.nan
            m.joint_positions = pos
            m.joint_velocities = [0.0] * len(q)
            m.joint_efforts = [0.0] * len(q)
        pub.publish(m)
        k += 1
        next_t += 1e-3
        time.sleep(max(0.0, next_t - time.monotonic()))


def main():
    msg_dir, role = sys.argv[1], sys.argv[2]
    if role == "client":
        client(msg_dir, sys.argv[3], sys.argv[4], json.loads(sys.argv[5]))
    elif role == "ambf":
        ambf(msg_dir, sys.argv[3], sys.argv[4], json.loads(sys.argv[5]),
             json.loads(sys.argv[6]), int(sys.argv[7]), int(sys.argv[8]))
    else:
        sys.exit("unknown role " + role)


if __name__ == "__main__":
    main()
