"""OS real-time hardening of the master's loop, opt-in, each step reported.

:class:`Hardening` holds what was asked for; :meth:`Hardening.apply` tries each
item on the calling thread (the master's) and records whether the OS applied
or refused it, with the reason (``EPERM`` without CAP_SYS_NICE or an rtprio
limit, ``EINVAL`` for a CPU that does not exist, "not supported" off Linux).
Nothing is refused silently: each outcome is logged (a refusal as a warning)
and listed in the run's summary under ``realtime.hardening``.
:meth:`Hardening.restore` undoes what was applied when the loop ends.

Items:

* ``scheduler`` ``fifo``/``rr`` with ``priority`` 1..99: ``os.sched_setscheduler``;
* ``lock_memory``: ``mlockall(MCL_CURRENT | MCL_FUTURE)`` through libc (no page
  faults in the loop);
* ``cpus``: ``os.sched_setaffinity`` (pin the master to these CPUs);
* ``freeze_gc``: ``gc.freeze()`` then ``gc.disable()`` during the loop (no
  collector pauses; reference counting still frees acyclic garbage).
"""

from __future__ import annotations

import ctypes
import errno
import gc
import logging
import os
from dataclasses import dataclass

log = logging.getLogger("cosim.master")

SCHEDULERS = ("fifo", "rr")
_MCL_CURRENT, _MCL_FUTURE = 1, 2


@dataclass
class Outcome:
    """One hardening item: what was asked, whether the OS applied it, and why not."""

    item: str
    requested: str
    applied: bool
    reason: str | None = None

    def as_dict(self) -> dict:
        return {"item": self.item, "requested": self.requested, "applied": self.applied,
                "reason": self.reason}

    def __str__(self) -> str:
        return (f"{self.item} {self.requested}: " +
                ("applied" if self.applied else f"refused ({self.reason})"))


def _why(e: OSError) -> str:
    name = errno.errorcode.get(e.errno, str(e.errno)) if e.errno else "error"
    hint = {errno.EPERM: "; needs CAP_SYS_NICE/CAP_IPC_LOCK or limits (ulimit -r / -l)"}
    return f"{name}: {e.strerror or e}{hint.get(e.errno, '')}"


def _libc():
    return ctypes.CDLL(None, use_errno=True)


class Hardening:
    """Requested hardening (None/False: not asked for)."""

    def __init__(self, priority: int | None = None, scheduler: str = "fifo",
                 lock_memory: bool = False, cpus: list[int] | None = None,
                 freeze_gc: bool = False):
        if scheduler not in SCHEDULERS:
            raise ValueError(f"unknown scheduler '{scheduler}', expected fifo or rr")
        self.priority, self.scheduler = priority, scheduler
        self.lock_memory, self.cpus, self.freeze_gc = lock_memory, cpus, freeze_gc
        self.outcomes: list[Outcome] = []
        self._undo: list = []

    def requested(self) -> bool:
        return bool(self.priority or self.lock_memory or self.cpus or self.freeze_gc)

    def apply(self) -> list[Outcome]:
        """Try every requested item now; returns (and keeps) the outcomes."""
        self.restore()
        self.outcomes = []
        if self.priority:
            self._try("scheduler", f"{self.scheduler} {self.priority}", self._scheduler)
        if self.lock_memory:
            self._try("lock_memory", "mlockall", self._mlock)
        if self.cpus:
            self._try("cpus", ",".join(map(str, self.cpus)), self._affinity)
        if self.freeze_gc:
            self._try("freeze_gc", "gc.freeze + gc.disable", self._gc)
        for o in self.outcomes:
            (log.info if o.applied else log.warning)("real-time hardening: %s", o)
        return self.outcomes

    def _try(self, item: str, requested: str, action) -> None:
        try:
            undo = action()
        except OSError as e:
            self.outcomes.append(Outcome(item, requested, False, _why(e)))
        except (AttributeError, NotImplementedError):
            self.outcomes.append(Outcome(item, requested, False, "not supported on this OS"))
        else:
            self._undo.append(undo)
            self.outcomes.append(Outcome(item, requested, True))

    def _scheduler(self):
        policy = os.SCHED_FIFO if self.scheduler == "fifo" else os.SCHED_RR
        old = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, policy, os.sched_param(self.priority))
        return lambda: os.sched_setscheduler(0, old[0], old[1])

    def _mlock(self):
        libc = _libc()
        if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0:
            e = ctypes.get_errno()
            raise OSError(e, os.strerror(e))
        return libc.munlockall

    def _affinity(self):
        old = os.sched_getaffinity(0)
        os.sched_setaffinity(0, self.cpus)
        return lambda: os.sched_setaffinity(0, old)

    def _gc(self):
        was = gc.isenabled()
        gc.freeze()
        gc.disable()

        def undo():
            if was:
                gc.enable()
            gc.unfreeze()
        return undo

    def restore(self) -> None:
        """Undo what :meth:`apply` applied (latest first)."""
        while self._undo:
            undo = self._undo.pop()
            try:
                undo()
            except OSError as e:  # e.g. a priority we may lower but not raise back
                log.warning("real-time hardening: could not undo: %s", _why(e))

    def report(self) -> list[dict]:
        return [o.as_dict() for o in self.outcomes]
