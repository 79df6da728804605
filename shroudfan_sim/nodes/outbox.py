"""sim_node's publications at their own times: sim_node integrates a publish period at once
and then has the period's state and every sensor sample delivered in it; at a real-time
factor the Outbox holds each message until the wall clock reaches its sim time (the state of
t at t, a sensor sample at its sample time plus its latency), instead of putting them all on
the wire together at the start of the period (an IMU at 200 Hz arrived in pairs, 5-17 ms
late or early against its 2.5 ms latency).  Running as fast as possible (real-time factor 0)
or outside a period's publications (repeats of a waiting state), a message goes at once.

Publishers are wrapped (``wrap``): ``publish(msg)`` serialises a message to be held (the
nodes reuse their message objects) and keeps it with the due time set by ``at``."""

from __future__ import annotations

import functools
import heapq
import itertools
import threading


class Outbox:
    def __init__(self, pacer, wake=None):
        self.pacer = pacer
        self.wake = wake  # a threading.Event set when a message is held (the loop re-times)
        self.when = None  # wall time (pacer's clock) the next publications are due, or None
        self._held = []
        self._seq = itertools.count()
        self._lock = threading.Lock()

    def at(self, sim_time):
        """The publications from now on are due at ``sim_time`` (None: at once)."""
        self.when = None if sim_time is None else self.pacer.due(sim_time)

    def wrap(self, pub):
        return _Held(self, pub)

    def publish(self, pub, msg):
        when = self.when
        if when is None or when <= self.pacer.clock():
            pub.publish(msg)
            return
        if not isinstance(msg, (bytes, bytearray)):
            from rclpy.serialization import serialize_message

            msg = serialize_message(msg)
        with self._lock:
            heapq.heappush(self._held, (when, next(self._seq), pub, bytes(msg)))
        if self.wake is not None:
            self.wake.set()

    def flush(self, everything=False):
        """Publish what is due (everything: all held, in order)."""
        if not self._held:  # nothing held (as fast as possible): no clock read, no lock
            return
        now = self.pacer.clock()
        while True:
            with self._lock:
                if not self._held or (not everything and self._held[0][0] > now):
                    return
                _, _, pub, data = heapq.heappop(self._held)
            pub.publish(data)

    def due_in(self):
        """Wall seconds until the next held message is due (inf: none held)."""
        with self._lock:
            if not self._held:
                return float("inf")
            return self._held[0][0] - self.pacer.clock()

    def clear(self):
        with self._lock:
            self._held.clear()


class _Held:
    """A publisher whose publish goes through an Outbox (the rest passes through)."""

    def __init__(self, outbox, pub):
        self._outbox, self._pub = outbox, pub
        self.publish = functools.partial(outbox.publish, pub)  # publish(msg), one call less

    def __getattr__(self, name):
        return getattr(self._pub, name)
