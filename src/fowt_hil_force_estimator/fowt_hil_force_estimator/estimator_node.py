"""``force_estimator`` node: load cell + encoders -> the aerodynamic load F_wt,n (one per turbine).

Driven by ``load_cell/wrench`` samples: each is paired with the encoder sample
(``robot/joint_states``) of the same stamp (the simulated rig stamps both alike), or, when the
two come from separate clocks (a real Net F/T box), with the encoders interpolated linearly to
the load-cell stamp; a load-cell sample whose encoders do not arrive within ``max_wait`` is
processed with the latest ones and counted. Publishes ``aero/wrench`` (frame ``wtN_platform``,
force.x = Fx, torque.y = My) carrying the load-cell stamp. ``~/tare`` (std_srvs/Trigger) takes the
bias at neutral in still air. Refuses to start without an identification file, naming the command
that makes one. Core: :class:`fowt_hil_force_estimator.estimator.ForceEstimator`.
"""
from __future__ import annotations

import collections
import dataclasses
import math
import sys
import threading

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from fowt_hil_dynamics import names
from fowt_hil_dynamics.rosutil import (
    ConfigurationError,
    DiagnosticsReporter,
    NodeParam,
    SampleLoop,
    declare_parameters,
    run_node,
    set_stamp,
    stamp_to_ns,
    turbine_prefix,
)

from .estimator import ForceEstimator, load_cell_arm
from .identification_file import IDENTIFY_COMMAND, read_identification
from .rig_parameters import rig_config
from .settings import load_settings
from .tare import TareAccumulator

PARAMS = [
    NodeParam('identification_file', '', 'identification YAML (M_n, K_n, F_0) made by '
              f'`{IDENTIFY_COMMAND}`; required'),
    NodeParam('settings_file', '', 'estimator settings YAML (filters, tare); empty = shipped'),
    NodeParam('geometry_file', '', 'rig geometry YAML; empty = the rig parameters\' or shipped'),
    NodeParam('rig_parameters_file', '', 'params file describing the rig (its rig_sim section), '
              'to check that the identification belongs to it; empty = geometry and filters only'),
    NodeParam('max_wait', 0.02, 's of load-cell stamps to wait for the matching encoder sample',
              min=0.0, max=1.0),
    NodeParam('max_force', 580.0, 'N, |load-cell force| beyond this is rejected', min=0.0),
    NodeParam('max_torque', 20.0, 'N m, |load-cell torque| beyond this is rejected', min=0.0),
    NodeParam('tare_timeout', 10.0, 's (wall) allowed for the tare window to fill', min=0.1),
    NodeParam('mass_matrix_scale', 1.0, 'verification aid: factor on the identified M_n (1 = as '
              'identified; 0.95 leaves 5 % of the rotor-nacelle inertia uncompensated)',
              min=0.5, max=1.5),
]


class ForceEstimatorNode(Node):
    def __init__(self, **kwargs):
        super().__init__('force_estimator', **kwargs)
        p = declare_parameters(self, PARAMS)
        self.prefix = turbine_prefix(self)
        if not p['identification_file']:
            raise ConfigurationError(
                f'parameter identification_file is empty: identify the rig first with '
                f'`{IDENTIFY_COMMAND} --namespace /{self.prefix}` (scripts/run_farm.sh does it)')
        try:
            self.settings = load_settings(p['settings_file'] or None)
            identification = read_identification(p['identification_file'])
            config, geometry = rig_config(p['rig_parameters_file'], self.prefix,
                                          self.settings.filter, p['geometry_file'] or None)
        except (OSError, ValueError) as exc:
            raise ConfigurationError(f'force_estimator: {exc}') from None
        if p['mass_matrix_scale'] != 1.0:
            identification = dataclasses.replace(
                identification, m_n=identification.m_n * p['mass_matrix_scale'])
            self.get_logger().warn(f'M_n scaled by {p["mass_matrix_scale"]} (verification aid)')
        self.core = ForceEstimator.from_identification(
            identification, self.settings.filter, load_cell_arm(geometry.turbine))
        mismatch = identification.mismatch(config)
        if mismatch:
            self.get_logger().warn(mismatch)
        self._limits = (p['max_force'], p['max_torque'])
        self._max_wait = round(p['max_wait'] * 1e9)
        self._joints = list(names.joint_names(self.prefix))
        self._frame = names.load_cell_frame(self.prefix)
        self._encoders: collections.deque = collections.deque(maxlen=256)  # (stamp, x, beta)
        self._pending: collections.deque = collections.deque()              # (stamp, wrench)
        self._lock = threading.Lock()
        self._tare: TareAccumulator | None = None
        self._tare_done = threading.Event()
        self._tare_timeout = p['tare_timeout']
        self.processed = 0
        self.interpolated = 0
        self.encoder_late = 0
        self.rejected = 0
        self.errors = 0

        self._out_frame = names.platform_frame(self.prefix)
        self.sample_loop = SampleLoop(self)
        self._pub = self.sample_loop.create_publisher(WrenchStamped, names.AERO_WRENCH)
        self.create_service(Trigger, '~/tare', self._on_tare)
        self.diagnostics = DiagnosticsReporter(self, 'force_estimator', self._diagnose)
        self.sample_loop.add_subscription(WrenchStamped, names.LOAD_CELL_WRENCH, self._on_wrench)
        self.sample_loop.add_subscription(JointState, names.ROBOT_JOINT_STATES, self._on_joints)
        self.sample_loop.start()
        self.get_logger().info(f'identification {p["identification_file"]} ({identification.date})')

    # --- 1 kHz path (sample loop thread) -------------------------------------------------------
    def _on_joints(self, msg: JointState) -> None:
        if msg.name != self._joints or len(msg.position) != 2 or not (
                math.isfinite(msg.position[0]) and math.isfinite(msg.position[1])):
            self.rejected += 1
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self._encoders and stamp <= self._encoders[-1][0]:
            self.rejected += 1  # duplicate or out of order
            return
        self._encoders.append((stamp, msg.position[0], msg.position[1]))
        while self._pending and self._pending[0][0] <= stamp:
            self._process(*self._pending.popleft())

    def _on_wrench(self, msg: WrenchStamped) -> None:
        f, t = msg.wrench.force, msg.wrench.torque
        wrench = (f.x, f.y, f.z, t.x, t.y, t.z)
        if msg.header.frame_id != self._frame or not (
                all(abs(v) <= self._limits[0] for v in wrench[:3])
                and all(abs(v) <= self._limits[1] for v in wrench[3:])):  # NaN fails too
            self.rejected += 1
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self._encoders and self._encoders[-1][0] >= stamp:
            self._process(stamp, wrench)
            return
        self._pending.append((stamp, wrench))
        while self._pending and stamp - self._pending[0][0] > self._max_wait:
            self.encoder_late += 1  # encoders did not come: go on with the latest ones
            self._process(*self._pending.popleft())

    def _encoder_at(self, stamp: int):
        """Encoder position at ``stamp``: exact, interpolated, or the latest one (counted)."""
        enc = self._encoders
        if not enc:
            return None
        if enc[-1][0] < stamp:
            return enc[-1][1], enc[-1][2]
        for i in range(len(enc) - 1, -1, -1):
            s, x, b = enc[i]
            if s == stamp:
                return x, b
            if s < stamp:
                s1, x1, b1 = enc[i + 1]
                w = (stamp - s) / (s1 - s)
                self.interpolated += 1
                return x + w * (x1 - x), b + w * (b1 - b)
        return enc[0][1], enc[0][2]  # older than the whole history: the oldest one

    def _process(self, stamp: int, wrench) -> None:
        q_a = self._encoder_at(stamp)
        if q_a is None:
            return
        with self._lock:
            tare = self._tare
            if tare is not None:
                if tare.add(wrench, q_a):
                    self._tare_done.set()
            try:
                fx, my = self.core.process(wrench, q_a)
            except ValueError:
                self.errors += 1
                return
        self.processed += 1
        out = WrenchStamped()  # a new message per sample: publish() hands it over
        set_stamp(out.header.stamp, stamp)
        out.header.frame_id = self._out_frame
        out.wrench.force.x, out.wrench.torque.y = fx, my
        self._pub.publish(out)

    # --- services (executor thread) ------------------------------------------------------------
    def _on_tare(self, request, response):
        tare = self.settings.tare
        n = round(tare.duration_s * self.settings.filter.sample_rate_hz)
        self._tare_done.clear()
        with self._lock:
            self._tare = TareAccumulator(n, tare.neutral_tolerance)
        ok = self._tare_done.wait(self._tare_timeout)
        with self._lock:
            accumulator, self._tare = self._tare, None
            if not ok:
                response.success = False
                response.message = f'tare window of {n} samples not filled in ' \
                                   f'{self._tare_timeout} s: are load-cell samples arriving?'
                return response
            try:
                bias = accumulator.bias()
            except ValueError as exc:
                response.success, response.message = False, f'tare refused: {exc}'
                return response
            self.core.set_bias(bias)
        response.success = True
        response.message = 'bias ' + ', '.join(f'{v:.4f}' for v in bias)
        self.get_logger().info(f'tare: {response.message}')
        return response

    def _diagnose(self):
        level = DiagnosticStatus.WARN if (self.encoder_late or self.errors) else DiagnosticStatus.OK
        return level, 'ok' if level == DiagnosticStatus.OK else 'late encoders or bad input', {
            'processed': self.processed, 'interpolated': self.interpolated,
            'encoder_late': self.encoder_late, 'rejected': self.rejected, 'errors': self.errors}


def main(args=None) -> int:
    return run_node(ForceEstimatorNode, args)


if __name__ == '__main__':
    sys.exit(main())
