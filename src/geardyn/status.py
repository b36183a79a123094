"""Per-run status codes.

A numerical failure is never a silent NaN or an exception that stops a sweep: every
run returns one of these, with a message saying what to try. Files store statuses as
codes in the order of the members (see :mod:`geardyn.datasets`).
"""

from __future__ import annotations

from enum import StrEnum

from .codes import StatusCode

__all__ = ["Status"]


class Status(StrEnum):
    """Outcome of one run (compares equal to its string value).

    The statuses are the one list of status names; :attr:`code` is the integer the
    kernels return and files store (:class:`geardyn.codes.StatusCode`).
    """

    OK = "ok"
    #: the response grew past the divergence threshold (parametric instability or resonance)
    DIVERGED = "diverged"
    #: the response had not settled by the end of the budget: a steady state was requested
    #: but successive cycles did not agree, or the peak-to-peak was still growing (by more
    #: than 0.1 % per cycle over the last 8 cycles; see :func:`geardyn.simulate`)
    NOT_CONVERGED = "not_converged"
    #: the periodic solution exists but is unstable (Floquet multiplier outside the unit circle)
    UNSTABLE = "unstable"
    #: anything else (non-finite numbers, solver breakdown)
    FAILED = "failed"
    #: no periodic orbit near the start (Newton's line search or a singular Jacobian stopped)
    NOT_FOUND = "not_found"

    @property
    def hint(self) -> str:
        """What to try when a run ends with this status."""
        return _HINTS[self]

    @property
    def code(self) -> StatusCode:
        """The status as an integer code."""
        return StatusCode[self.name]

    @classmethod
    def from_code(cls, code: int) -> Status:
        """The status of an integer code (as returned by the kernels)."""
        return cls[StatusCode(code).name]


_HINTS = {
    Status.OK: "",
    Status.DIVERGED: "the point is likely parametrically unstable or resonant; check "
    "geardyn.floquet(pair) or add damping",
    Status.NOT_CONVERGED: "raise the cycle budget, or loosen the steady-state tolerance if "
    "one was set",
    Status.UNSTABLE: "a Floquet multiplier lies outside the unit circle; the periodic "
    "response is not what a simulation would settle to",
    Status.FAILED: "the solver broke down; the run's message says what to try",
    Status.NOT_FOUND: "start from another state (initial=, e.g. the final_state of a long "
    "simulate run) or look for an orbit of another period (period=2 past a period doubling)",
}
