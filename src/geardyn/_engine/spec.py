"""What one engine run does, as one object: :class:`RunSpec` (private).

The verbs (:func:`geardyn.simulate`, the sweep analyses) validate their arguments and
build a :class:`RunSpec`; packing, the kernel call and unpacking read it, so every layer of
the engine takes the same few arguments (pairs, spec, starts).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..models import Model
from ..solvers import Record, Solver, SteadyState

__all__ = ["RunSpec"]


@dataclass(frozen=True)
class RunSpec:
    """The model, the scheme and the run control of a batch (the same for every pair).

    Attributes
    ----------
    model : Model
        LTV or NLTV with its rigid-body treatment.
    solver : Solver
        RK4 or DoPri5 with its options.
    steady : SteadyState or None
        Stop a point once it is periodic; None runs the whole budget.
    record : Record
        What to keep of the time history.
    cycles : int
        Mesh-cycle budget per point (>= 1).
    divergence : float or None
        Divergence threshold, m; None: the default of each pair (1000 x its
        :attr:`~geardyn.GearPair.deflection_scale`).
    event_tol : float
        Time tolerance of located friction events, s.
    """

    model: Model
    solver: Solver
    steady: SteadyState | None
    record: Record
    cycles: int
    divergence: float | None = None
    event_tol: float = 1e-12

    def with_control(self, steady: SteadyState | None, record: Record, cycles: int) -> RunSpec:
        """The same run with another steady-state test, record and cycle budget."""
        return dataclasses.replace(self, steady=steady, record=record, cycles=cycles)

    def settings(self) -> dict[str, Any]:
        """The run-control settings a Trajectory records (the threshold is added per pair)."""
        return {
            "cycles": self.cycles,
            "steady_state": None if self.steady is None else repr(self.steady),
            "record": repr(self.record),
            "event_tol": self.event_tol,
        }
