#!/usr/bin/python3
"""Records a robot of the real AMBF 2.0 in lock-step, one row per 1 ms physics step, under
constant joint efforts: the recordings in crates/simulation/tests/data were made with it.

Start a rosmaster and AMBF first (headless, fixed 1 ms step), e.g.

    rosmaster --core -p 11411 &      # ROS_MASTER_URI=http://127.0.0.1:11411 ROS_IP=127.0.0.1
    ambf_simulator -g false -t true -p 1000 -a models/blender-kuka.yaml \
        [--plugins .../libambf_force_solver_iterations.so]   # Bullet's solver iterations
    PYTHONPATH=<AMBF build>/devel/lib/python3/dist-packages \
        /usr/bin/python3 scripts/ambf_record.py out.csv --efforts 0.5,-0.4,0.3,0.2,-0.1,0.05,0.02

(Debian's rospy; AMBF's generated ambf_msgs). Protocol:
  * WorldCmd enable_step_throttling = true, n_skip_steps = 1, one step_clock toggle per step;
  * once the throttle holds, two world resets one step apart (a reset puts the bodies back at
    their ADF pose, not AMBF's velocity cache);
  * the command read at the toggle that publishes row k acts over (t_k, t_k+1]; the first step
    (0 -> 0.001) has zero effort, the constant efforts act from the second step on;
  * AMBF takes body commands off the ROS queue in its 1 kHz publisher thread, so each command
    is published a few ms (--cmd-delay) before the toggle that must read it;
  * every toggle must advance AMBF's sim_step by exactly one, or the recording stops.

Output: `t,q_<joint>...,qd_<joint>...,tau_<joint>...` in AMBF's publish order, t = 0.001 ...,
q as float32 with 9 significant digits, qd AMBF's published backward difference, tau the
efforts that act over the next step.
"""
import argparse
import sys
import threading
import time

import numpy as np
import rospy
from ambf_msgs.msg import RigidBodyCmd, RigidBodyState, WorldCmd
from std_msgs.msg import Empty

DT = 0.001


class Recorder:
    def __init__(self, ns, cmd_delay):
        self.cmd_delay = cmd_delay
        self.cv = threading.Condition()
        self.latest = None
        self.clock = False
        self.world_pub = rospy.Publisher('/ambf/env/World/Command', WorldCmd, queue_size=10)
        self.reset_pub = rospy.Publisher('/ambf/env/World/Command/Reset', Empty, queue_size=1)
        self.body_pub = rospy.Publisher(ns + '/Command', RigidBodyCmd, queue_size=10)
        self.sub = rospy.Subscriber(ns + '/State', RigidBodyState, self._cb,
                                    queue_size=100, tcp_nodelay=True)

    def _cb(self, msg):
        with self.cv:
            if self.latest is None or msg.sim_step != self.latest.sim_step:
                self.latest = msg
                self.cv.notify_all()

    def wait_state(self, after_step=None, timeout=5.0):
        """The first state whose sim_step differs from after_step (any state if None)."""
        deadline = time.monotonic() + timeout
        with self.cv:
            while self.latest is None or (after_step is not None
                                          and self.latest.sim_step == after_step):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RuntimeError('no new state after sim_step %s' % after_step)
                self.cv.wait(left)
            return self.latest

    def send_world(self):
        m = WorldCmd()
        m.enable_step_throttling = True
        m.step_clock = self.clock
        m.n_skip_steps = 1
        self.world_pub.publish(m)

    def send_body(self, efforts):
        m = RigidBodyCmd()
        m.header.stamp = rospy.Time.now()
        m.cartesian_cmd_type = RigidBodyCmd.TYPE_FORCE  # zero wrench
        m.pose.orientation.w = 1.0
        m.joint_cmds = [float(e) for e in efforts]
        m.joint_cmds_types = [RigidBodyCmd.TYPE_FORCE] * len(efforts)
        m.publish_joint_names = True
        m.publish_joint_positions = True
        self.body_pub.publish(m)

    def toggle(self, efforts):
        """Publish the body command, let AMBF take it, toggle the clock once, return the state
        published at this toggle (sim_step must advance by exactly one)."""
        last = self.wait_state().sim_step
        self.send_body(efforts)
        time.sleep(self.cmd_delay)
        self.clock = not self.clock
        self.send_world()
        msg = self.wait_state(after_step=last)
        if msg.sim_step != last + 1:
            raise RuntimeError('sim_step jumped %d -> %d' % (last, msg.sim_step))
        return msg


def wait_connections(pubs, timeout=30.0):
    deadline = time.monotonic() + timeout
    while any(p.get_num_connections() < 1 for p in pubs):
        if time.monotonic() > deadline:
            raise RuntimeError('AMBF did not subscribe to %s' %
                               [p.name for p in pubs if p.get_num_connections() < 1])
        time.sleep(0.05)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out')
    ap.add_argument('--steps', type=int, default=1500)
    ap.add_argument('--cmd-delay', type=float, default=0.004,
                    help='seconds between a body command and the toggle that reads it')
    ap.add_argument('--ns', default='/ambf/env/base',
                    help="the robot's root body namespace (its State and Command topics)")
    ap.add_argument('--efforts', default='',
                    help='comma-separated joint efforts in AMBF order (default: all zero)')
    ap.add_argument('--debug', help='also write sim_step, sim_time, AMBF joint_velocities')
    args = ap.parse_args()

    rospy.init_node('ambf_force_recorder', anonymous=True, disable_signals=True)
    rec = Recorder(args.ns, args.cmd_delay)

    # AMBF free-runs until the throttle engages; its body publishes at 50 Hz until commanded.
    first = rec.wait_state(timeout=60.0)
    n = len(first.joint_positions)
    tau = [float(x) for x in args.efforts.split(',')] if args.efforts else [0.0] * n
    if len(tau) != n:
        raise RuntimeError('%d efforts for %d joints' % (len(tau), n))
    zero = [0.0] * n
    wait_connections([rec.world_pub, rec.reset_pub, rec.body_pub])
    time.sleep(0.5)
    rec.send_body(zero)

    # Engage the throttle (clock stays False): AMBF blocks after its next step.
    t0 = time.monotonic()
    last_step, last_change = rec.latest.sim_step, time.monotonic()
    while True:
        rec.send_world()
        rec.send_body(zero)
        time.sleep(0.02)
        s = rec.latest.sim_step
        if s != last_step:
            last_step, last_change = s, time.monotonic()
        elif time.monotonic() - last_change > 0.3:
            break
        if time.monotonic() - t0 > 20:
            raise RuntimeError('throttle did not engage')
    names = list(rec.latest.joint_names)
    if len(names) != n:
        raise RuntimeError('the state names %d joints, has %d positions' % (len(names), n))
    print('throttle engaged at sim_step %d, sim_time %.6f' % (last_step, rec.latest.sim_time),
          file=sys.stderr)

    # Two resets one step apart. The reset flag is taken at the next toggle; the loop pass
    # after it resets (clearing the forces just read) and the pass after that steps.
    for i in range(2):
        rec.reset_pub.publish(Empty())
        time.sleep(0.05)
        m = rec.toggle(zero)
        print('reset %d toggle: sim_step %d sim_time %.6f q[0] %.9g' %
              (i + 1, m.sim_step, m.sim_time, m.joint_positions[0]), file=sys.stderr)
    # AMBF now has stepped 0 -> 0.001 from the ADF pose with zero effort and blocks.

    rows, dbg = [], []
    t_wall = time.monotonic()
    for k in range(1, args.steps + 1):
        m = rec.toggle(tau)  # publishes row k, reads tau for (t_k, t_k+1]
        if list(m.joint_names) and list(m.joint_names) != names:
            raise RuntimeError('joint order changed at row %d' % k)
        rows.append(np.array(m.joint_positions, dtype=np.float32))
        dbg.append((m.sim_step, m.sim_time, list(m.joint_velocities)))
    print('%d steps in %.1f s wall' % (args.steps, time.monotonic() - t_wall), file=sys.stderr)

    # Leave AMBF free-running and zero the efforts (it is stopped by its PID afterwards).
    rec.send_body(zero)
    m = WorldCmd()
    rec.world_pub.publish(m)
    time.sleep(0.1)

    q = np.vstack(rows)
    # qd: AMBF's own joint_velocities, its backward difference (q_k - q_k-1) / dt computed in
    # double from Bullet's hinge angles (afJoint::getVelocity), published as float32. Row 1 is 0:
    # the step before the second reset left the same q_1 in AMBF's cache.
    qd = np.array([v for (_, _, v) in dbg], dtype=np.float32)
    fd = np.zeros_like(q)
    fd[1:] = (q[1:] - q[:-1]) / np.float32(DT)  # the same from the float32 q, as a check
    err = float(np.abs(qd - fd).max())
    print('max |AMBF qd - float32 backward difference| = %.3e rad/s' % err, file=sys.stderr)
    if err > 1e-3:
        raise RuntimeError('AMBF joint_velocities do not match the backward difference')
    g = lambda v: '%.9g' % float(v)
    with open(args.out, 'w') as f:
        f.write(','.join(['t'] + ['q_' + n for n in names] + ['qd_' + n for n in names]
                         + ['tau_' + n for n in names]) + '\n')
        for k in range(len(rows)):
            f.write(','.join(['%.6f' % ((k + 1) * DT)] + [g(v) for v in q[k]]
                             + [g(v) for v in qd[k]] + [g(v) for v in tau]) + '\n')
    if args.debug:
        with open(args.debug, 'w') as f:
            f.write('row,sim_step,sim_time,' + ','.join('ambf_qd_' + n for n in names) + '\n')
            for k, (s, st, v) in enumerate(dbg):
                f.write('%d,%d,%.6f,%s\n' % (k + 1, s, st, ','.join(g(x) for x in v)))
    print('wrote %s' % args.out, file=sys.stderr)
    rospy.signal_shutdown('done')


if __name__ == '__main__':
    main()
