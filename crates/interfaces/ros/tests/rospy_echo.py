#!/usr/bin/python3
"""A rospy peer for tests/rospy_roundtrip.rs: subscribes to topics and echoes each message back.

Usage: rospy_echo.py MSG_DIR TYPE IN_TOPIC OUT_TOPIC [TYPE IN_TOPIC OUT_TOPIC ...]

For each TYPE (e.g. ambf_msgs/RigidBodyCmd) it builds the rospy message class from the
.msg files under MSG_DIR with genmsg and genpy (so the class, its MD5 sum and its
serialization are ROS's, not ours), subscribes to IN_TOPIC and republishes every message
it receives, as rospy decoded it, on OUT_TOPIC. For each message it also prints one line
`GOT TYPE JSON` with the fields rospy decoded. It prints `READY` once subscribed, and stops
when its standard input closes or after --timeout seconds (default 60).

Needs ROS_MASTER_URI (and ROS_IP or ROS_HOSTNAME) in the environment, and Debian's
python3-rospy and python3-genpy (scripts/setup_ros.sh installs them).
"""

import json
import os
import sys
import threading

import genmsg
import genmsg.msg_loader
import genpy
import genpy.dynamic
import rospy


def message_class(msg_dir, type_name):
    """The genpy class of TYPE, generated from the definitions under msg_dir."""
    search_path = {}
    for package in os.listdir(msg_dir):
        folders = set()
        for folder, _dirs, files in os.walk(os.path.join(msg_dir, package)):
            if any(f.endswith(".msg") for f in files):
                folders.add(folder)
        if folders:
            search_path[package] = sorted(folders)
    package, name = type_name.split("/")
    context = genmsg.MsgContext.create_default()
    path = genmsg.msg_loader.get_msg_file(package, name, search_path)
    spec = genmsg.msg_loader.load_msg_from_file(context, path, type_name)
    genmsg.msg_loader.load_depends(context, spec, search_path)
    full_text = genmsg.compute_full_text(context, spec)
    return genpy.dynamic.generate_dynamic(type_name, full_text)[type_name]


def plain(value):
    """A decoded rospy message as JSON-ready values (time as {secs, nsecs})."""
    if isinstance(value, (genpy.Time, genpy.Duration)):
        return {"secs": value.secs, "nsecs": value.nsecs}
    if hasattr(value, "__slots__") and hasattr(value, "_slot_types"):
        return {slot: plain(getattr(value, slot)) for slot in value.__slots__}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value


def main(argv):
    timeout = 60.0
    if "--timeout" in argv:
        i = argv.index("--timeout")
        timeout = float(argv[i + 1])
        del argv[i : i + 2]
    msg_dir, routes = argv[0], argv[1:]
    if not routes or len(routes) % 3:
        print(__doc__, file=sys.stderr)
        return 2

    rospy.init_node("ambf_force_rospy_echo", disable_signals=True)
    keep = []  # the publishers and subscribers stay alive until the end
    out_lock = threading.Lock()
    for i in range(0, len(routes), 3):
        type_name, in_topic, out_topic = routes[i : i + 3]
        cls = message_class(msg_dir, type_name)
        publisher = rospy.Publisher(out_topic, cls, queue_size=10)

        def echo(msg, type_name=type_name, publisher=publisher):
            with out_lock:
                print(f"GOT {type_name} {json.dumps(plain(msg))}", flush=True)
            publisher.publish(msg)

        subscriber = rospy.Subscriber(in_topic, cls, echo, queue_size=10)
        keep.append((publisher, subscriber))
        print(f"ROUTE {type_name} {cls._md5sum} {in_topic} -> {out_topic}", flush=True)
    print("READY", flush=True)

    stdin_closed = threading.Event()

    def watch_stdin():
        sys.stdin.read()
        stdin_closed.set()

    threading.Thread(target=watch_stdin, daemon=True).start()
    stdin_closed.wait(timeout)
    rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
