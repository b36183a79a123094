"""Equations of motion for time integration: the LTV and NLTV models.

Small frozen objects that *describe* a model; the compiled engine
(:func:`geardyn.simulate`) integrates them. Notation of ``docs/conventions.md`` §4-5:
``delta = R_p theta_p - R_g theta_g`` (dynamic transmission error, m),
``m_e = J_p J_g / J_b``, ``J_b = J_g R_p^2 + J_p R_g^2``, and for tooth pair ``i``
the contact positions ``xi_p,i``, ``xi_g,i = L - xi_p,i`` on the line of action.

:class:`LTV` (paper eqs. 6, 7)
    ``m_e delta'' + c(t)(delta' - eps') + k(t)(delta - eps) = N + f(t)`` with the friction
    term ``f = sum_i mu_i N_i w_i``, ``w_i = (J_g R_p xi_p,i + J_p R_g xi_g,i) / J_b``, and
    ``mu_i = mu(V_s,i)`` evaluated at the *kinematic* sliding velocity
    ``V_s,i = xi_g,i Omega_g - xi_p,i Omega_p``: friction is an explicit function of time.

:class:`NLTV` (paper eqs. 4, 5, 22)
    The same mesh force and loads, but ``mu_i`` is evaluated at the instantaneous sliding
    velocity including the vibratory angular velocities,
    ``V_s,i = xi_g,i (Omega_g + theta_g') - xi_p,i (Omega_p + theta_p')``. Writing the two
    angles in modal coordinates -- ``delta`` and the rigid-body coordinate ``s`` (arc length
    on the base circles, ``theta_p = a_p delta + s / R_p``, ``theta_g = -a_g delta + s / R_g``
    with ``a_p = J_g R_p / J_b``, ``a_g = J_p R_g / J_b``) -- gives exactly

    ``V_s,i = V_kin,i - w_i delta' - r_i s'``, ``r_i = xi_p,i / R_p - xi_g,i / R_g``,

    ``m_e delta'' = N + sum mu_i N_i w_i - k(delta - eps) - c(delta' - eps')``,

    ``M_r s'' = sum mu_i N_i r_i``, ``M_r = J_p / R_p^2 + J_g / R_g^2``.

    Eqs. 4-5 with input torque ``T_p`` and load torque ``T_g = T_p R_g / R_p`` are these two
    equations; the second says that friction losses decelerate the free rigid-body mode
    without bound (``sum mu_i N_i r_i = -P_friction / (R_p Omega_p) <= 0`` on average). The
    ``rigid_body`` option says what to do about it:

    :class:`Project`
        ``s' = 0``: the vibratory velocities follow the elastic mode shape,
        ``theta_p' = a_p delta'``, ``theta_g' = -a_g delta'``; one equation in ``delta``.
    :class:`Filter`
        the rigid-body velocity is kept but high-pass filtered before it enters eq. 22:
        ``V_s,i = V_kin,i - w_i delta' - r_i y`` with ``y = H(s) s'``, ``H`` a Butterworth
        high-pass of order ``order`` and cut-off ``cutoff * f_mesh``. The filter is a
        continuous-time system integrated with the other states (``H(s)/s`` acting on the
        rigid-body acceleration, so that the unbounded drift never has to be stored).
    :class:`Ground`
        a torsional spring (and a dashpot) from the gear to ground makes the system positive
        definite: the spring torque ``-k_t theta_g - c_t theta_g'`` enters both modal
        equations, and ``s'`` enters eq. 22 unfiltered.

    With ``mu = 0`` all three are the LTV equation (``f = 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from .codes import ModelCode, RigidBodyCode
from .errors import ParameterError, check_int, check_real, from_registry

__all__ = [
    "Model",
    "LTV",
    "NLTV",
    "RigidBody",
    "Project",
    "Filter",
    "Ground",
    "make_model",
    "make_rigid_body",
    "butterworth_coefficients",
    "MODELS",
    "RIGID_BODIES",
]


class RigidBody:
    """Base class of the rigid-body treatments of the NLTV model.

    ``name`` is the treatment's word in the API and in files (a key of
    :data:`RIGID_BODIES`), ``code`` its code in the compiled engine.
    """

    name: ClassVar[str]
    code: ClassVar[RigidBodyCode]


@dataclass(frozen=True)
class Project(RigidBody):
    """Vibratory velocities from ``delta'`` by the elastic mode shape (one DOF)."""

    name: ClassVar[str] = RigidBodyCode.PROJECT.label
    code: ClassVar[RigidBodyCode] = RigidBodyCode.PROJECT


@dataclass(frozen=True)
class Filter(RigidBody):
    """Rigid-body velocity kept, high-pass filtered before the sliding velocity.

    Parameters
    ----------
    order : int
        Order ``n`` of the Butterworth high-pass, 1..8 (default 4). Order >= 2 removes a
        velocity ramp (constant mean deceleration) completely in steady state.
    cutoff : float
        Cut-off frequency as a fraction of the mesh frequency, in (0, 0.5] (default 0.05).
        The phase lead at mesh harmonic ``h`` is about ``a_1 cutoff / h`` rad
        (``a_1 = 2.61`` for order 4) and the start-up transient decays like
        ``exp(-2 pi cutoff sin(pi / 2n) f_mesh t)``.
    """

    order: int = 4
    cutoff: float = 0.05
    name: ClassVar[str] = RigidBodyCode.FILTER.label
    code: ClassVar[RigidBodyCode] = RigidBodyCode.FILTER

    def __post_init__(self) -> None:
        n = check_int("Filter.order", self.order, lo=1)
        if n > 8:
            raise ParameterError("Filter.order", self.order, "an integer in [1, 8]")
        object.__setattr__(self, "order", n)
        c = check_real("Filter.cutoff", self.cutoff, lo=0.0, hi=0.5, lo_open=True)
        object.__setattr__(self, "cutoff", c)


@dataclass(frozen=True)
class Ground(RigidBody):
    """A torsional spring from the gear to ground, with damping of the rigid-body mode.

    The spring torque ``-k_t theta_g`` on the gear (``theta_g`` its vibratory angle) makes
    the 2-DOF system positive definite: the rigid-body mode becomes a low "ground" mode of
    frequency ``sqrt(k_t / (M_r R_g^2)) / 2 pi``.

    Parameters
    ----------
    stiffness : float or None
        Spring stiffness ``k_t``, N m/rad, > 0. ``None`` (default) chooses it so that the
        ground mode has the frequency ``frequency_ratio * f_mesh``:
        ``k_t = (2 pi frequency_ratio f_mesh)^2 M_r R_g^2``.
    frequency_ratio : float
        Used when ``stiffness`` is None, in (0, 0.5] (default 0.05).
    damping_ratio : float
        Damping ratio of the ground mode, in [0, 1) (default 0.5). Without damping the
        start-up transient of the ground mode never dies (and no steady state exists).
    damper : {"rigid_body", "gear"}
        ``"rigid_body"`` (default): the damping force ``-c_r s'``,
        ``c_r = 2 zeta_t omega_t M_r``, acts on the rigid-body coordinate only -- a modal
        damper that leaves the elastic (mesh) mode untouched. ``"gear"``: a physical
        dashpot ``-c_t theta_g'`` in parallel with the spring, ``c_t = 2 zeta_t omega_t
        M_r R_g^2``; it also damps the elastic vibration of the gear and adds
        ``c_t a_g^2`` to the mesh damping (``a_g = J_p R_g / J_b``), which changes the
        response near resonance by several per cent.

    Notes
    -----
    The spring couples into the elastic mode through ``theta_g = -a_g delta + s / R_g``
    and stiffens it by about ``k_t a_g^2`` (1e-4 of the mesh stiffness for the baseline at
    the default ratio). It starts pre-twisted by the mean (kinematic) friction torque it
    has to carry, so that only a small start-up transient is left.
    """

    stiffness: float | None = None
    frequency_ratio: float = 0.05
    damping_ratio: float = 0.5
    damper: str = "rigid_body"
    name: ClassVar[str] = RigidBodyCode.GROUND.label
    code: ClassVar[RigidBodyCode] = RigidBodyCode.GROUND

    def __post_init__(self) -> None:
        if self.stiffness is not None:
            k = check_real("Ground.stiffness", self.stiffness, lo=0.0, lo_open=True)
            object.__setattr__(self, "stiffness", k)
        r = check_real("Ground.frequency_ratio", self.frequency_ratio, lo=0.0, hi=0.5, lo_open=True)
        object.__setattr__(self, "frequency_ratio", r)
        z = check_real("Ground.damping_ratio", self.damping_ratio, lo=0.0, hi=1.0, hi_open=True)
        object.__setattr__(self, "damping_ratio", z)
        if self.damper not in ("rigid_body", "gear"):
            raise ParameterError("Ground.damper", self.damper, "'rigid_body' or 'gear'")

    def spring(self, mesh_frequency_hz: float, rigid_mass: float, radius_gear: float):
        """(k_t N m/rad, c_t N m s/rad on the gear, c_r N s/m on the rigid-body coordinate)
        for a pair with the given mesh frequency, rigid-body mass ``M_r`` (kg) and gear base
        radius (m)."""
        jr = rigid_mass * radius_gear**2
        if self.stiffness is None:
            kt = (2.0 * math.pi * self.frequency_ratio * mesh_frequency_hz) ** 2 * jr
        else:
            kt = self.stiffness
        wt = math.sqrt(kt / jr)
        c = 2.0 * self.damping_ratio * wt
        if self.damper == "gear":
            return kt, c * jr, 0.0
        return kt, 0.0, c * rigid_mass


class Model:
    """Base class of the time-integration models (``name``: a key of :data:`MODELS`)."""

    name: ClassVar[str]
    code: ClassVar[ModelCode]


@dataclass(frozen=True)
class LTV(Model):
    """Linear time-varying model: friction from the kinematic sliding velocity (eq. 6/7)."""

    name: ClassVar[str] = ModelCode.LTV.label
    code: ClassVar[ModelCode] = ModelCode.LTV

    @property
    def label(self) -> str:
        return self.name


@dataclass(frozen=True)
class NLTV(Model):
    """Non-linear time-varying model: friction from the instantaneous sliding velocity.

    Parameters
    ----------
    rigid_body : RigidBody
        :class:`Project` (default), :class:`Filter` or :class:`Ground`.
    """

    rigid_body: RigidBody = Project()
    name: ClassVar[str] = ModelCode.NLTV.label
    code: ClassVar[ModelCode] = ModelCode.NLTV

    def __post_init__(self) -> None:
        if not isinstance(self.rigid_body, RigidBody):
            raise ParameterError(
                "NLTV.rigid_body", self.rigid_body, "Project(), Filter(...) or Ground(...)"
            )

    @property
    def label(self) -> str:
        return f"nltv/{self.rigid_body.name}"


#: The models by name ("ltv", "nltv"): the one list of model names.
MODELS: dict[str, type[Model]] = {cls.name: cls for cls in (LTV, NLTV)}
#: The rigid-body treatments by name ("project", "filter", "ground"): the one list of their
#: names (command line, analyses, stored trajectories).
RIGID_BODIES: dict[str, type[RigidBody]] = {cls.name: cls for cls in (Project, Filter, Ground)}


def make_model(model: str | Model = "nltv", rigid_body: str | RigidBody | None = None) -> Model:
    """The model object for ``model`` (a name of :data:`MODELS` or a :class:`Model`) and
    ``rigid_body`` (a name of :data:`RIGID_BODIES` or a :class:`RigidBody`).

    Raises
    ------
    ParameterError
        Unknown names, or ``rigid_body`` given with the LTV model (it has no rigid-body
        motion to treat).
    """
    if isinstance(model, Model):
        if rigid_body is not None:
            if not isinstance(model, NLTV):
                raise ParameterError(
                    "rigid_body", rigid_body, "None for the LTV model", "only NLTV has it"
                )
            return NLTV(rigid_body=make_rigid_body(rigid_body))
        return model
    if model == LTV.name:
        if rigid_body is not None:
            raise ParameterError(
                "rigid_body",
                rigid_body,
                "None for model='ltv'",
                "the LTV model has no rigid-body motion to treat",
            )
        return LTV()
    if model == NLTV.name:
        return NLTV(rigid_body=make_rigid_body("project" if rigid_body is None else rigid_body))
    raise ParameterError("model", model, f"one of {list(MODELS)} or a geardyn.models.Model")


def make_rigid_body(spec: str | RigidBody | Any, field: str = "rigid_body") -> RigidBody:
    """A rigid-body treatment from an object, a name (:data:`RIGID_BODIES`) or a mapping
    ``{"name": ..., **options}`` (as in a sweep file)."""
    return from_registry(spec, RIGID_BODIES, RigidBody, field)


def butterworth_coefficients(order: int) -> tuple[float, ...]:
    """Coefficients ``beta_0 .. beta_{n-1}`` of the normalised Butterworth polynomial
    ``B(s) = s^n + beta_{n-1} s^{n-1} + ... + beta_0`` (cut-off 1 rad/s)."""
    import numpy as np

    n = check_int("order", order, lo=1)
    k = np.arange(1, n + 1)
    poles = np.exp(1j * np.pi * (2 * k + n - 1) / (2 * n))
    coef = np.real(np.poly(poles))  # highest power first, coef[0] = 1
    return tuple(float(c) for c in coef[::-1][:n])
