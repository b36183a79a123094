"""Per-point analyses that a sweep evaluates over a grid of gear pairs.

An analysis is a small frozen object carrying its settings. It declares the data
variables it produces (:meth:`Analysis.variables`) and evaluates them for a batch of
pairs (:meth:`Analysis.compute`), returning one value per pair (plus any extra
dimension it declares, e.g. harmonic order). Status variables hold
:class:`~geardyn.status.Status` values; the sweep stores them as small integer codes.

Built-in analyses are selected by name in :func:`geardyn.sweep` (``"mesh"``, ...) or
passed as instances to change their settings. Users can add their own by subclassing.
"""

from __future__ import annotations

import abc
import dataclasses
import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ._model.pair import GearPair
from .codes import FloquetKind, ModelCode
from .errors import ParameterError
from .models import RIGID_BODIES, Project
from .solvers import SOLVERS, DoPri5
from .status import Status

__all__ = [
    "Analysis",
    "Variable",
    "Mesh",
    "Floquet",
    "Harmonics",
    "LTV",
    "NLTV",
    "by_name",
    "register",
]

#: Floquet kinds, in the order of their codes (:class:`geardyn.codes.FloquetKind`)
KINDS = FloquetKind.labels()


@dataclass(frozen=True)
class Variable:
    """A data variable produced by an analysis.

    Attributes
    ----------
    dtype : str
        ``"float64"``; ``"status"`` for a :class:`~geardyn.status.Status`; ``"code"`` for
        another categorical value with names ``categories``. Categorical values are
        stored as int8 codes (-1: not computed yet) with CF ``flag_values`` /
        ``flag_meanings`` attributes.
    units : str
        Units (CF style, e.g. ``"m"``, ``"Hz"``, ``"dB"``, ``"1"``).
    description : str
        Long name.
    extra_dims : tuple of (name, values)
        Dimensions beyond the sweep axes, e.g. ``(("harmonic", [0, 1, 2, 3]),)``.
    categories : tuple of str
        Names of the codes of a categorical variable.
    """

    dtype: str = "float64"
    units: str = ""
    description: str = ""
    extra_dims: tuple[tuple[str, tuple[float, ...]], ...] = ()
    categories: tuple[str, ...] = ()


class Analysis(abc.ABC):
    """Base class of sweep analyses.

    Contract: :meth:`compute` takes a sequence of pairs and returns, for every name
    of :meth:`variables`, an array of shape ``(len(pairs),) + extra`` (status and code
    variables as arrays of strings). It must not raise for a numerically failing
    point: report that point's status instead. Results must not depend on how the
    pairs are batched.
    """

    name: ClassVar[str]

    @abc.abstractmethod
    def variables(self) -> dict[str, Variable]:
        """Variables produced, by name."""

    @abc.abstractmethod
    def compute(self, pairs: Sequence[GearPair]) -> dict[str, np.ndarray]:
        """Evaluate the analysis for every pair of a batch."""

    def settings(self) -> dict[str, Any]:
        """Settings for provenance (the dataclass fields by default)."""
        if dataclasses.is_dataclass(self):
            return {"analysis": self.name, **dataclasses.asdict(self)}
        return {"analysis": self.name}


@dataclass(frozen=True)
class Mesh(Analysis):
    """Mesh-cycle quantities of each pair (cheap; no dynamics).

    Variables: ``natural_frequency_hz`` (Hz), ``mesh_frequency_hz`` (Hz),
    ``mean_stiffness`` (N/m), ``mean_friction_term`` (N), ``frequency_ratio``
    (mesh / natural frequency).
    """

    name: ClassVar[str] = "mesh"

    def variables(self):
        return {
            "natural_frequency_hz": Variable(units="Hz", description="sqrt(k_mean/m_e)/2pi"),
            "mesh_frequency_hz": Variable(units="Hz", description="tooth-mesh frequency"),
            "mean_stiffness": Variable(units="N m-1", description="mean mesh stiffness"),
            "mean_friction_term": Variable(units="N", description="mean friction term of eq. 7"),
            "frequency_ratio": Variable(units="1", description="mesh / natural frequency"),
        }

    def compute(self, pairs):
        from ._model.fourier import mesh_fourier

        fn = np.array([p.natural_frequency_hz for p in pairs])
        fm = np.array([p.mesh_frequency_hz for p in pairs])
        return {
            "natural_frequency_hz": fn,
            "mesh_frequency_hz": fm,
            "mean_stiffness": np.array([p.mean_stiffness for p in pairs]),
            "mean_friction_term": np.array(
                [mesh_fourier(p, 0, samples=4096).friction[0][0] for p in pairs]
            ),
            "frequency_ratio": fm / fn,
        }


@dataclass(frozen=True)
class Floquet(Analysis):
    """Exact Floquet stability of the LTV model (:func:`geardyn.floquet_many`).

    Variables: ``spectral_radius`` (largest |multiplier|), ``kind`` (stable,
    period_doubling, saddle_node, complex, failed), ``status_floquet`` ("ok" where the
    multipliers were computed; the stability itself is in ``kind``).
    """

    name: ClassVar[str] = "floquet"

    def variables(self):
        return {
            "spectral_radius": Variable(units="1", description="largest |Floquet multiplier|"),
            "kind": Variable(dtype="code", categories=KINDS, description="Floquet kind"),
            "status_floquet": Variable(dtype="status", description="Floquet analysis status"),
        }

    def compute(self, pairs):
        from ._ltv.floquet import floquet_many

        b = floquet_many(list(pairs))
        kind = np.asarray(b.kind).astype(object)
        failed = kind == FloquetKind.FAILED.label
        status = np.where(failed, Status.FAILED.value, Status.OK.value).astype(object)
        return {"spectral_radius": b.spectral_radius, "kind": kind, "status_floquet": status}


@dataclass(frozen=True)
class Harmonics(Analysis):
    """Exact periodic LTV response (:func:`geardyn.periodic_many`): harmonics and p2p.

    Variables: ``amplitude`` (m, extra dimension ``harmonic`` = 0..harmonics; 0 is the
    mean), ``p2p_exact`` (m), ``status_harmonics`` ("ok", "unstable" where the periodic
    solution exists but is unstable, "failed").
    """

    harmonics: int = 3
    name: ClassVar[str] = "harmonics"

    def __post_init__(self) -> None:
        from .errors import check_int

        object.__setattr__(
            self, "harmonics", check_int("Harmonics.harmonics", self.harmonics, lo=1)
        )

    def variables(self):
        h = tuple(float(i) for i in range(self.harmonics + 1))
        return {
            "amplitude": Variable(
                units="m", description="harmonic amplitude of delta", extra_dims=(("harmonic", h),)
            ),
            "p2p_exact": Variable(units="m", description="peak-to-peak of the exact periodic DTE"),
            "status_harmonics": Variable(dtype="status", description="periodic solution status"),
        }

    def compute(self, pairs):
        from ._ltv.floquet import periodic_many

        b = periodic_many(list(pairs), harmonics=self.harmonics)
        return {
            "amplitude": b.amplitudes,
            "p2p_exact": b.peak_to_peak,
            "status_harmonics": np.asarray(b.status).astype(object),
        }


@dataclass(frozen=True)
class _TimeIntegration(Analysis):
    """Peak-to-peak DTE by time integration on the compiled engine.

    Parameters
    ----------
    cycles : int
        Mesh-cycle budget per point (default 300).
    steady_state : bool
        Stop a point once its response repeats with the mesh period or twice the mesh
        period (a sub-harmonic steady state), to ``steady_rtol`` (default True).
    steady_rtol : float
        Relative tolerance of the steady-state test.
    p2p_cycles : int
        Peak-to-peak over this many final cycles (default 2: a period-doubled response
        counts fully).
    solver : str
        Integration scheme, a name of :data:`geardyn.solvers.SOLVERS` ("rk4", "dopri5").
    rtol : float
        Relative tolerance of ``"dopri5"``.
    initial : {"static", "periodic", "shooting"}
        ``"static"`` (default, as the paper): start at rest at the static deflection.
        ``"periodic"``: start where the exact LTV periodic solution is Floquet-stable at
        its periodic state (:func:`geardyn.periodic_many`), else at the static deflection.
        The steady state reached is the same for the LTV model; lightly damped points
        then need a few cycles instead of hundreds. For the NLTV model it is a start
        close to its steady state wherever friction is a small perturbation.
        ``"shooting"``: as ``"periodic"``, then refine the start to the model's own
        periodic orbit by a chord-Newton iteration on the one-cycle map (Jacobian: the
        exact LTV monodromy), keep it only if the orbit's own multipliers (finite
        differences) show it stable, and run the steady-state integration from there
        (needs ``steady_state``; NLTV with ``rigid_body="project"`` only). See
        ``geardyn._engine._shoot``.
    """

    cycles: int = 300
    steady_state: bool = True
    steady_rtol: float = 1e-6
    p2p_cycles: int = 2
    solver: str = DoPri5.name
    rtol: float = 1e-6
    initial: str = "static"
    model: ClassVar[str]

    def __post_init__(self) -> None:
        from .errors import check_int, check_real

        n = type(self).__name__
        object.__setattr__(self, "cycles", check_int(f"{n}.cycles", self.cycles, lo=1))
        object.__setattr__(self, "p2p_cycles", check_int(f"{n}.p2p_cycles", self.p2p_cycles, lo=1))
        object.__setattr__(
            self,
            "steady_rtol",
            check_real(
                f"{n}.steady_rtol", self.steady_rtol, lo=0, hi=1, lo_open=True, hi_open=True
            ),
        )
        object.__setattr__(self, "rtol", check_real(f"{n}.rtol", self.rtol, lo=1e-14, hi=0.1))
        if not isinstance(self.solver, str) or self.solver not in SOLVERS:
            raise ParameterError(f"{n}.solver", self.solver, f"one of {list(SOLVERS)}")
        if not isinstance(self.steady_state, bool):
            raise ParameterError(f"{n}.steady_state", self.steady_state, "true or false")
        if self.initial not in ("static", "periodic", "shooting"):
            raise ParameterError(f"{n}.initial", self.initial, "'static', 'periodic' or 'shooting'")
        if self.initial == "shooting" and not self.steady_state:
            raise ParameterError(
                f"{n}.initial", self.initial, "'static' or 'periodic' without steady_state"
            )

    def _suffix(self) -> str:
        return self.name

    def variables(self):
        sfx = self._suffix()
        return {
            f"p2p_{sfx}": Variable(units="m", description=f"peak-to-peak DTE, {sfx.upper()} model"),
            f"cycles_{sfx}": Variable(units="1", description="mesh cycles integrated"),
            f"status_{sfx}": Variable(dtype="status", description=f"{sfx.upper()} run status"),
        }

    def _run_kwargs(self) -> dict[str, Any]:
        from .solvers import Record, SteadyState

        cls = SOLVERS[self.solver]
        solver = cls(rtol=self.rtol) if cls is DoPri5 else cls()
        return {
            "cycles": self.cycles,
            "solver": solver,
            "steady_state": (
                SteadyState(rtol=self.steady_rtol, max_period=2) if self.steady_state else None
            ),
            "record": Record(samples_per_cycle=0),
        }

    def _extra_kwargs(self) -> dict[str, Any]:
        return {}

    def _initial(self, pairs: list[GearPair]):
        """Per-pair starts: the stable exact LTV periodic state, else the static state."""
        if self.initial == "static":
            return "static"
        return list(_periodic_starts(tuple(pairs)))

    def _shooting_runs(self, pairs: list[GearPair]):
        from ._engine.shoot import periodic_runs
        from ._ltv import batch as _batch
        from .models import make_model

        kw = self._run_kwargs()
        m11, m12, m21, m22, *_, tc = _batch.floquet_arrays(pairs)
        jac = np.stack([np.stack([m11, m12 * tc], -1), np.stack([m21 / tc, m22], -1)], -2)
        model = make_model(self.model, self._extra_kwargs().get("rigid_body"))
        trajs, _ = periodic_runs(pairs, model, kw["solver"], kw["steady_state"], self.cycles,
                                 self._initial(pairs), jac)  # fmt: skip
        return trajs

    def compute(self, pairs):
        from ._engine.simulation import simulate_many

        pairs = list(pairs)
        if self.initial == "shooting":
            trajs = self._shooting_runs(pairs)
        else:
            trajs = simulate_many(pairs, model=self.model, initial=self._initial(pairs),
                                  **self._run_kwargs(), **self._extra_kwargs())  # fmt: skip
        sfx = self._suffix()
        return {
            f"p2p_{sfx}": np.array([t.peak_to_peak(cycles=self.p2p_cycles) for t in trajs]),
            f"cycles_{sfx}": np.array([float(t.cycles) for t in trajs]),
            f"status_{sfx}": np.array([str(t.status) for t in trajs], dtype=object),
        }


@functools.lru_cache(maxsize=2)  # the LTV and NLTV analyses of one sweep block share it
def _periodic_starts(pairs: tuple[GearPair, ...]) -> tuple[tuple[float, float], ...]:
    from ._engine.pack import initial_state
    from ._ltv.floquet import periodic_many
    from ._model.mesh import MeshCycle

    pb = periodic_many(list(pairs))
    out = []
    for p, st, x0 in zip(pairs, pb.status, pb.initial_state, strict=True):
        ok = st == Status.OK and bool(np.all(np.isfinite(x0)))
        out.append((float(x0[0]), float(x0[1])) if ok else initial_state(p, MeshCycle(p)))
    return tuple(out)


@dataclass(frozen=True)
class LTV(_TimeIntegration):
    """LTV peak-to-peak by time integration: ``p2p_ltv`` (m), ``cycles_ltv``, ``status_ltv``.

    A point that grows without bound stops with status "diverged"; its ``p2p_ltv`` is
    the peak-to-peak reached by then (large, not a steady value).
    """

    name: ClassVar[str] = "ltv"
    model: ClassVar[str] = ModelCode.LTV.label


@dataclass(frozen=True)
class NLTV(_TimeIntegration):
    """NLTV peak-to-peak by time integration: ``p2p_nltv`` (m), ``cycles_nltv``,
    ``status_nltv``; ``rigid_body`` a name of :data:`geardyn.models.RIGID_BODIES`, as in
    :func:`geardyn.simulate` (default "project").
    """

    rigid_body: str = Project.name
    name: ClassVar[str] = "nltv"
    model: ClassVar[str] = ModelCode.NLTV.label

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.rigid_body, str) or self.rigid_body not in RIGID_BODIES:
            raise ParameterError("NLTV.rigid_body", self.rigid_body, f"one of {list(RIGID_BODIES)}")
        if self.initial == "shooting" and self.rigid_body != Project.name:
            raise ParameterError(
                "NLTV.initial", self.initial, "'static' or 'periodic' unless rigid_body='project'"
            )

    def _extra_kwargs(self):
        return {"rigid_body": self.rigid_body}


_REGISTRY: dict[str, type[Analysis]] = {}


def register(cls: type[Analysis]) -> type[Analysis]:
    """Register an analysis class under its ``name`` (usable by name in sweeps)."""
    _REGISTRY[cls.name] = cls
    return cls


for _cls in (Mesh, Floquet, Harmonics, LTV, NLTV):
    register(_cls)


def by_name(spec: str | Analysis, **settings: Any) -> Analysis:
    """An analysis instance from a name (with optional settings) or an instance."""
    if isinstance(spec, Analysis):
        if settings:
            raise ParameterError("analysis settings", settings, "none for an Analysis instance")
        return spec
    if isinstance(spec, str) and spec in _REGISTRY:
        cls = _REGISTRY[spec]
        known = (
            {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
        )
        for key in settings:
            if key not in known:
                raise ParameterError(
                    f"settings.{spec}.{key}",
                    settings[key],
                    f"a setting of {spec!r}: {sorted(known)}",
                )
        return cls(**settings)
    raise ParameterError("sweep(analyses)", spec, f"an Analysis or one of {sorted(_REGISTRY)}")
