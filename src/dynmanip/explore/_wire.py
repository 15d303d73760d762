"""Malformed websocket messages from a client: ignored and logged, the connection kept.

viser (1.1) reads each client's messages in ``viser.infra._infra._message_consumer``::

    while True:
        raw = await websocket.recv()
        assert isinstance(raw, bytes)
        message = message_class.deserialize(raw)
        handle_message(message)

so a text frame, bytes that are not msgpack, or msgpack naming no known
message type raises out of the loop and viser closes that client's
connection (the server and the other clients carry on).  It offers no hook
for this, and it looks the function up by its module-level name each time a
client connects, so :func:`install` puts :func:`tolerant_consumer` -- the
same loop, with the decoding in a ``try`` -- in its place: a malformed frame
is logged on one line and skipped, and the same connection goes on working.

A message that decodes but carries values of the wrong type (a slider value
``"abc"``, a property the control does not have) fails later, inside viser's
handler, which runs as an asyncio task; :func:`install` also gives viser's
event loop an exception handler that logs such a failure on one line
instead of a traceback.  Values that pass viser's casts (NaN, out of range)
reach the explorer, which clips or ignores them (see :mod:`._app`).

When viser's consumer is not the function described here (another viser
version), :func:`install` changes nothing and says so: malformed frames then
close the connection that sent them, as viser does.
"""

from __future__ import annotations

import asyncio
import inspect
import logging

__all__ = ["MAX_LOGGED", "install", "tolerant_consumer"]

log = logging.getLogger("dynmanip.explore")

MAX_LOGGED = 20
"""Malformed messages logged per connection; later ones are counted, not logged."""

_PARAMETERS = ["websocket", "handle_message", "message_class"]


def _describe(exc: BaseException) -> str:
    text = " ".join(str(exc).split())[:200]
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _log_loop_exception(loop, context) -> None:
    """Event-loop exception handler: one line, no traceback (a client's message, usually)."""
    exc = context.get("exception")
    task = context.get("future") or context.get("task")
    where = ""
    if task is not None and hasattr(task, "get_coro"):
        where = f" in {getattr(task.get_coro(), '__qualname__', 'a task')}"
    what = _describe(exc) if exc is not None else context.get("message", "unknown error")
    log.warning("ignored a message that could not be applied%s (%s)", where, what)


async def tolerant_consumer(websocket, handle_message, message_class) -> None:
    """viser's message loop for one client, skipping (and logging) malformed messages."""
    loop = asyncio.get_running_loop()
    if loop.get_exception_handler() is not _log_loop_exception:
        loop.set_exception_handler(_log_loop_exception)
    bad = 0
    while True:
        raw = await websocket.recv()
        try:
            if not isinstance(raw, bytes):
                raise TypeError(f"a text frame of {len(raw)} characters, not a binary one")
            message = message_class.deserialize(raw)
        except Exception as exc:  # any decoding failure: not msgpack, unknown type, bad fields
            bad += 1
            if bad <= MAX_LOGGED:
                log.warning(
                    "ignored a malformed message from a client (%s)%s",
                    _describe(exc),
                    "; further ones from this connection are not logged"
                    if bad == MAX_LOGGED
                    else "",
                )
            continue
        handle_message(message)


tolerant_consumer._dynmanip_tolerant = True  # type: ignore[attr-defined]


def install() -> bool:
    """Put :func:`tolerant_consumer` in place of viser's message loop.

    Returns
    -------
    bool
        True when it is in place (now or before); False when viser's loop is
        not the one this module replaces, so nothing was changed.
    """
    try:
        from viser.infra import _infra
    except ImportError:
        return False
    current = getattr(_infra, "_message_consumer", None)
    if getattr(current, "_dynmanip_tolerant", False):
        return True
    try:
        params = list(inspect.signature(current).parameters)
    except (TypeError, ValueError):
        params = []
    if not inspect.iscoroutinefunction(current) or params != _PARAMETERS:
        log.warning(
            "this viser version reads client messages differently: a malformed message "
            "will close the connection that sent it (the server and other pages carry on)"
        )
        return False
    _infra._message_consumer = tolerant_consumer
    return True
