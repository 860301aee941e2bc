#!/usr/bin/python3
"""Prints the mass and principal inertia AMBF 2.0 itself uses for every body it publishes
(`RigidBodyState.mass`, `.pInertia`): the reference of crates/description/tests/ambf_inertia.rs.

Start a rosmaster and AMBF on one robot file first (headless; a fresh rosmaster per file, so
that no earlier robot's topics linger), e.g.

    rosmaster --core -p 11533 &      # ROS_MASTER_URI=http://127.0.0.1:11533 ROS_IP=127.0.0.1
    ambf_simulator -g false -t true -p 1000 -a models/blender-psm.yaml
    PYTHONPATH=<AMBF build>/devel/lib/python3/dist-packages \\
        /usr/bin/python3 scripts/ambf_pinertia.py psm

Output: one line per body with a mass, `ROBOT BODY mass ix iy iz` (repr precision), and a
`#` line for each topic that sent nothing within the timeout.
"""
import sys

import rospy
from ambf_msgs.msg import RigidBodyState


def main():
    robot = sys.argv[1] if len(sys.argv) > 1 else "robot"
    rospy.init_node("ambf_pinertia", anonymous=True)
    topics = sorted(t for t, ty in rospy.get_published_topics()
                    if ty.endswith("RigidBodyState") and "Plane" not in t)
    for t in topics:
        try:
            m = rospy.wait_for_message(t, RigidBodyState, timeout=3)
        except rospy.exceptions.ROSException:
            print("#", robot, "no message on", t)
            continue
        if m.mass > 0:
            print(robot, m.name.data, repr(m.mass), repr(m.pInertia.x), repr(m.pInertia.y),
                  repr(m.pInertia.z))


if __name__ == "__main__":
    main()
