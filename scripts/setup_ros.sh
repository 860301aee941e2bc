#!/usr/bin/env bash
# Installs what the ROS 1 layer (crates/interfaces/ros) needs to build and to be tested, from
# Debian 12's own packages; idempotent: does nothing when everything is already there.
#
#   build:  libssl-dev, pkg-config       roslibrust's XML-RPC client links OpenSSL
#   tests:  python3-genmsg               scripts/ros_msg_md5.py, the MD5 reference
#           python3-genpy, python3-rospy  tests/rospy_echo.py, the rospy peer
#           python3-rosmaster            rosmaster --core, the master of the round trip
#           ros-std-msgs, ros-geometry-msgs, ros-sensor-msgs
#                                        ROS's installed .msg files, which our copies are
#                                        checked against (tests/md5_genmsg.rs)
#
# Needs root (or sudo) and Debian's apt; elsewhere it says what to install and fails.
# The Rust crate itself needs no ROS at all: its message types are generated from the
# .msg files in crates/interfaces/ros/msg at build time.
set -euo pipefail

packages=(
    libssl-dev pkg-config
    python3-genmsg python3-genpy python3-rospy python3-rosmaster
    ros-std-msgs ros-geometry-msgs ros-sensor-msgs
)

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
        missing+=("$p")
    fi
done
if ((${#missing[@]} == 0)); then
    echo "setup_ros.sh: all ROS packages are installed"
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "setup_ros.sh: no apt-get here; install the Debian packages ${missing[*]} (or their equivalents)" >&2
    exit 1
fi
sudo=()
if ((EUID != 0)); then
    if command -v sudo >/dev/null 2>&1; then
        sudo=(sudo)
    else
        echo "setup_ros.sh: need root to install ${missing[*]}" >&2
        exit 1
    fi
fi

echo "setup_ros.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq "${missing[@]}"

/usr/bin/python3 -c 'import genmsg, genpy, rospy, rosmaster' \
    || { echo "setup_ros.sh: Debian's python3 still cannot import the ROS modules" >&2; exit 1; }
echo "setup_ros.sh: done"
