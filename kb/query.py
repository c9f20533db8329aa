"""Untrusted Prolog goals about a scene, through the sandbox of kb/sandbox.pl.

The goal is text; it travels to Prolog as a query input and is read there (with its variable
names), checked against a whitelist and by library(sandbox), and run in a temporary module that
holds only the scene's paper facts and the categories' knowledge, read-only (knowledge_predicate/1:
the size ranges stated for the model in use, the limits of furniture, the category table's
hierarchy and words), under time, inference, stack, answer-count and answer-size limits.  Nothing
here formats user text into a goal.  The caller states the ranges first (the service does:
server/teaching.py, ``Models.state_active_ranges``); a scene of no objects asks the knowledge only.
"""

from __future__ import annotations

import contextvars
import json
import threading
import time
from dataclasses import asdict, dataclass
from typing import Any

from qsn3d.kb import prolog
from qsn3d.kb.scene_format import validate_scene


@dataclass(frozen=True)
class QueryLimits:
    """How much one untrusted goal may use."""

    time: float = 2.0             # seconds (call_with_time_limit)
    inferences: int = 5_000_000   # call_with_inference_limit
    answers: int = 100            # answers kept; more set "truncated"
    cells: int = 200_000          # size of all kept answers (term_size/2)
    stack: int = 64_000_000       # bytes, the stack limit of the goal's thread
    text: int = 4_000             # characters of goal text
    json_chars: int = 1_000_000   # characters of the answers as JSON


class QueryError(ValueError):
    """The goal was refused or stopped; ``kind`` says why (syntax, refused, time_limit,
    inference_limit, resource, too_large, error, busy)."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class FairSlots:
    """At most ``size`` goals at once, shared fairly between clients: while ``n`` clients have goals
    running or waiting, a client may start one only while it runs fewer than ``ceil(size / n)``, so
    one client's slow goals cannot keep the others waiting for more than one goal's time limit."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._running: dict[str, int] = {}    # client -> goals running
        self._waiting: dict[str, int] = {}    # client -> goals waiting for a slot
        self._changed = threading.Condition()

    def _may_start(self, client: str) -> bool:
        if sum(self._running.values()) >= self.size:
            return False
        clients = len(set(self._running) | set(self._waiting) | {client})
        return self._running.get(client, 0) < -(-self.size // clients)

    def acquire(self, client: str, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self._changed:
            self._waiting[client] = self._waiting.get(client, 0) + 1
            try:
                while not self._may_start(client):
                    left = deadline - time.monotonic()
                    if left <= 0:
                        return False
                    self._changed.wait(left)
                self._running[client] = self._running.get(client, 0) + 1
                return True
            finally:
                self._waiting[client] -= 1
                if not self._waiting[client]:
                    del self._waiting[client]
                self._changed.notify_all()   # fewer clients waiting: another's share may have grown

    def release(self, client: str) -> None:
        with self._changed:
            self._running[client] -= 1
            if not self._running[client]:
                del self._running[client]
            self._changed.notify_all()


# A few goals at a time: each may use its whole time limit, and the service must stay responsive.
_slots = FairSlots(4)
# The keys whose scene's facts kb/sandbox.pl was handed (it remembers at most 512, oldest forgotten first):
# a goal about one of them sends only the key (no scene to check, convert and derive facts from again).
_handed: dict[str, None] = {}
_handed_lock = threading.Lock()
_HANDED_MOST = 512
# Whom the goals of this context are for (the service sets it per request: a token or an address).
client: contextvars.ContextVar[str] = contextvars.ContextVar("qsn3d_query_client", default="")



def run_query(goal: str, scene: dict[str, Any], limits: QueryLimits | None = None, key: str | None = None
              ) -> dict[str, Any]:
    """``{"bindings": [{"Var": value, ...}, ...], "truncated": bool}`` for the goal text ``goal``
    against the facts of ``scene``; raises :class:`QueryError` when it is refused or cut off.

    ``key`` names the scene's content (the same key must never name another scene; the service's
    stored scenes never change under their id): its facts are derived once and remembered."""
    limits = limits or QueryLimits()
    if not isinstance(goal, str):
        raise QueryError("syntax", "the goal must be a string of Prolog text")
    if len(goal) > limits.text:
        raise QueryError("too_large", f"the goal text is longer than {limits.text} characters")
    handed = key is not None and key in _handed
    checked = None if handed else validate_scene(scene)
    prolog_limits = {k: v for k, v in asdict(limits).items() if k != "json_chars"}
    caller = client.get()
    if not _slots.acquire(caller, timeout=limits.time * 2 + 1):
        raise QueryError("busy", "too many goals are running; try again")
    try:
        answer = _sandbox(goal, key, checked, prolog_limits)
        if answer is not None and answer["Status"] == "no_scene":     # forgotten there meanwhile
            answer = _sandbox(goal, key, validate_scene(scene), prolog_limits)
    finally:
        _slots.release(caller)
    if key is not None and not handed:
        with _handed_lock:
            _handed[key] = None
            if len(_handed) > _HANDED_MOST:
                del _handed[next(iter(_handed))]
    if answer is None:  # sandbox_query/7 is det; failing would be a bug of ours
        raise QueryError("error", "the sandbox could not run the goal")
    if answer["Status"] != "ok":
        raise QueryError(str(answer["Status"]), str(answer["Message"]))
    bindings = [dict(binding) for binding in answer["Answers"]]
    if len(json.dumps(bindings, default=str)) > limits.json_chars:
        raise QueryError("too_large", f"the answers are longer than {limits.json_chars} characters as JSON")
    truncated = answer["Truncated"]
    return {"bindings": bindings, "truncated": truncated is True or truncated == "true"}


def _sandbox(goal: str, key: str | None, scene: dict[str, Any] | None, limits: dict[str, Any]
             ) -> dict[str, Any] | None:
    return prolog.query_once(
        "qsn3d_sandbox:sandbox_query(Text, Key, Scene, Limits, Status, Answers, Truncated, Message)",
        Text=goal, Key=key, Scene=scene, Limits=limits)
