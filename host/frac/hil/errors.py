"""Errors of the HIL harness. Every one is a ``ValueError`` with a one-line message (the CLI prints it)."""

from __future__ import annotations


class HilError(ValueError):
    """A HIL run that cannot be set up or cannot go on; one line, no traceback at the CLI."""


class BusError(HilError):
    """The CAN interface cannot be opened or used (missing interface, no SocketCAN, not CAN FD)."""


class EcuError(HilError):
    """The ECU binary is missing, does not start, or exited during the run."""


class HilTimeoutError(HilError):
    """The ECU did not answer a control cycle in time (lockstep)."""


class SpecError(HilError):
    """A ``--fault`` or ``--tester`` specification that cannot be parsed."""
