#!/usr/bin/python3
"""Print the ROS 1 MD5 sum of every .msg file in a message tree, as genmsg computes it.

Usage: ros_msg_md5.py [ROOT] [--only PKG,PKG,...]

ROOT (default: crates/interfaces/ros/msg of this repository) holds one folder per ROS
package; every .msg file below a package's folder (at any depth, so both PKG/Type.msg and
Debian's /usr/share/PKG/msg/Type.msg layouts work) is a message of that package. With
--only, only those packages are printed (the others are still used to resolve
dependencies). Prints one line per message, sorted: `PKG/Type MD5`.

Run it with Debian's interpreter (/usr/bin/python3) and python3-genmsg installed
(scripts/setup_ros.sh installs it). Exit status: 0 on success, 2 if genmsg cannot be
imported, 1 on a message that does not load.
"""

import os
import sys

try:
    import genmsg
    import genmsg.msg_loader
except ImportError as err:  # the caller tells "not installed" from "wrong sums" by the code
    print(f"genmsg is not importable by {sys.executable}: {err}", file=sys.stderr)
    sys.exit(2)


def message_files(package_dir):
    """(type name, path) of every .msg file below package_dir."""
    found = []
    for folder, _dirs, files in os.walk(package_dir):
        for name in files:
            if name.endswith(".msg"):
                found.append((name[: -len(".msg")], os.path.join(folder, name)))
    return found


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.join(here, "..", "crates", "interfaces", "ros", "msg")
    only = None
    args = list(argv)
    while args:
        arg = args.pop(0)
        if arg == "--only":
            only = set(args.pop(0).split(","))
        else:
            root = arg
    root = os.path.abspath(root)

    # genmsg resolves `pkg/Type` through a map from package name to the folders holding
    # its .msg files.
    search_path = {}
    messages = []
    for package in sorted(os.listdir(root)):
        package_dir = os.path.join(root, package)
        if not os.path.isdir(package_dir):
            continue
        files = message_files(package_dir)
        if not files:
            continue
        search_path[package] = sorted({os.path.dirname(p) for _, p in files})
        if only is None or package in only:
            messages.extend((package, name, path) for name, path in files)
    if only is not None:
        missing = only - {package for package, _, _ in messages}
        if missing:
            print(f"no messages for {sorted(missing)} under {root}", file=sys.stderr)
            return 1

    context = genmsg.MsgContext.create_default()
    lines = []
    for package, name, path in messages:
        full_name = f"{package}/{name}"
        try:
            spec = genmsg.msg_loader.load_msg_from_file(context, path, full_name)
            genmsg.msg_loader.load_depends(context, spec, search_path)
            lines.append(f"{full_name} {genmsg.compute_md5(context, spec)}")
        except Exception as err:  # report which file, then fail
            print(f"{path}: {err}", file=sys.stderr)
            return 1
    for line in sorted(lines):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
