"""Order check of a stream's sample stamps (no rclpy): what every sample input does first.

Every 1 kHz stream carries the rig's stamps (integer ns on its 1 ms grid), strictly increasing.
:class:`StampGate` accepts a stamp that moves the stream forward by at most ``horizon_ns`` and
rejects, counting each reason:

- ``duplicate``: the stamp last accepted again;
- ``out_of_order``: an earlier stamp (a replay, or a foreign stream);
- ``far``: more than ``horizon_ns`` ahead of the last one (far from the rig's clock).

A single far stamp never moves the stream, so one corrupt message cannot lock an input out of
the real samples. A stream that goes on from a far stamp (``confirm`` consecutive far stamps,
each within the horizon of the one before) is a rig that restarted on a new clock: the gate
follows it (counted in ``jumps``) and the caller sees the jump as a gap. Streams never jump
back: a rig's clock starts at the wall time of its start.
"""
from __future__ import annotations

REASONS = ('duplicate', 'out_of_order', 'far')
DEFAULT_HORIZON_NS = 20_000_000
"""20 ms: the largest gap a 1 kHz input bridges (the dynamics node's default ``max_gap_samples``
in time)."""


class StampGate:
    """See module docstring. ``last`` is the last accepted stamp (None before the first)."""

    def __init__(self, horizon_ns: int = DEFAULT_HORIZON_NS, confirm: int = 2):
        if horizon_ns <= 0 or confirm < 1:
            raise ValueError(f'horizon_ns must be > 0 and confirm >= 1, got {horizon_ns}, '
                             f'{confirm}')
        self.horizon_ns = int(horizon_ns)
        self.confirm = int(confirm)
        self.last: int | None = None
        self.rejected = dict.fromkeys(REASONS, 0)
        self.jumps = 0
        self._far: int | None = None   # last far stamp seen, and how many in a row
        self._far_run = 0

    def reset(self) -> None:
        """Forget the stream: the next stamp is accepted whatever it is."""
        self.last = None
        self._far = None
        self._far_run = 0

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    def check(self, stamp: int) -> bool:
        """True if ``stamp`` (ns) is accepted (and becomes ``last``)."""
        last = self.last
        if last is None or 0 < stamp - last <= self.horizon_ns:
            self.last = stamp
            self._far = None
            return True
        if stamp <= last:
            self.rejected['duplicate' if stamp == last else 'out_of_order'] += 1
            return False
        far = self._far
        self._far_run = self._far_run + 1 if (
            far is not None and 0 < stamp - far <= self.horizon_ns) else 1
        self._far = stamp
        if self._far_run >= self.confirm:
            self.jumps += 1
            self.last = stamp
            self._far = None
            return True
        self.rejected['far'] += 1
        return False
