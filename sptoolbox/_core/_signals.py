"""Which interrupt the process received, for code whose C extensions turn it into an ordinary error.

CasADi's integrators catch a KeyboardInterrupt raised in the middle of a step and report it as a RuntimeError
("rhs failed: KeyboardInterrupt") or even as a SystemError. Without this record a Ctrl-C or a SIGTERM during an
observer simulation became "the observer diverged", and the command went on to exit 0 with a false verdict.
The CLI's handlers note the signal here; code that catches RuntimeError around such a call re-raises the
interrupt with :func:`reraise_if_interrupted`. Standard library only.
"""

from __future__ import annotations

__all__ = ["Terminated", "note", "received", "reraise_if_interrupted", "clear"]

_received: str | None = None


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM, so that it unwinds like Ctrl-C: temporary files removed, worker
    processes ended (a KeyboardInterrupt, so the same ``finally`` and ``except BaseException`` clean-ups run)."""


def note(signame: str) -> None:
    """Record that ``signame`` (``"SIGINT"`` or ``"SIGTERM"``) arrived."""
    global _received
    _received = signame


def received() -> str | None:
    """The signal recorded since the last :func:`clear`, or None."""
    return _received


def clear() -> None:
    """Forget the recorded signal (the CLI does so when a command starts)."""
    global _received
    _received = None


def reraise_if_interrupted(exc: BaseException | None = None) -> None:
    """Raise the recorded interrupt (:class:`Terminated` for SIGTERM, KeyboardInterrupt for SIGINT), if any.

    Called where an error is caught that may be an interrupt in disguise, before treating it as a failure.
    """
    if _received is None:
        return
    error = Terminated() if _received == "SIGTERM" else KeyboardInterrupt()
    raise error from exc
