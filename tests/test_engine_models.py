"""Every stiffness model, friction law and rigid-body treatment in compiled form, against
independent solve_ivp references built on the foundation's MeshCycle (tests/reference/ivp.py)."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn as gd
from geardyn.friction import Arctan, ContactConditions, Coulomb, KelleyLemanski, NoFriction
from geardyn.models import NLTV, Filter, Ground
from geardyn.solvers import DoPri5, Record
from geardyn.stiffness import FourierSeries, Rectangular, Sampled
from reference.ivp import one_dof, two_dof

BASE = gd.GearPair.vaishya_singh_2001().replace(
    speed_rpm=3000.0, damping_ratio=0.03, face_width=0.02
)
TIGHT = DoPri5(rtol=1e-12, atol=1e-22)
CYC = 2


def _x0(pair):
    return (1.01 * pair.normal_load / pair.mean_stiffness, 0.02)


def _fourier_model():
    a, b = Rectangular().fourier(4, BASE.contact_ratio)
    return FourierSeries(mean=a[0], a=a[1:], b=b[1:])


def _sampled_model():
    tau = np.arange(24) / 24
    return Sampled(5.6e8 + 1.2e8 * np.cos(2 * np.pi * tau) + 0.3e8 * np.sin(6 * np.pi * tau))


@pytest.mark.parametrize(
    "stiffness, law",
    [
        (Rectangular(), Coulomb(0.1)),
        (_fourier_model(), Arctan(0.1, 0.05)),
        (_sampled_model(), Arctan(0.08, 0.02)),
        (Rectangular(), KelleyLemanski()),
        (_fourier_model(), NoFriction()),
    ],
    ids=["rect-coulomb", "fourier-arctan", "sampled-arctan", "rect-kl", "fourier-none"],
)
def test_ltv_every_stiffness_model_and_friction_law(stiffness, law):
    """LTV (eq. 7) with each stiffness model (Rectangular, FourierSeries, Sampled) and each
    friction law, compiled, equals an independent DOP853 solution (rtol 1e-11)."""
    pair = BASE.replace(stiffness=stiffness, friction=law)
    x0 = _x0(pair)
    ref = one_dof(pair, CYC, x0)
    tr = gd.simulate(
        pair, model="ltv", cycles=CYC, solver=TIGHT, initial=x0, record=Record(samples_per_cycle=0)
    )
    scale = pair.normal_load / pair.mean_stiffness
    assert abs(tr.final_state[0] - ref[0]) < 1e-9 * scale


@pytest.mark.parametrize("stiffness", [Rectangular(), _sampled_model()], ids=["rect", "sampled"])
def test_nltv_project_against_reference(stiffness):
    """NLTV "project" (eq. 22 with the vibratory velocities of the elastic mode shape) with
    arctan friction equals an independent DOP853 solution of eq. 7 whose friction is
    evaluated by MeshCycle.friction_term(t, theta_p', theta_g')."""
    pair = BASE.replace(stiffness=stiffness, friction=Arctan(0.1, 0.05))
    x0 = _x0(pair)
    ref = one_dof(pair, CYC, x0, nltv=True)
    tr = gd.simulate(
        pair, model="nltv", cycles=CYC, solver=TIGHT, initial=x0, record=Record(samples_per_cycle=0)
    )
    assert abs(tr.final_state[0] - ref[0]) < 1e-9 * pair.normal_load / pair.mean_stiffness


def test_nltv_filter_against_two_dof_reference():
    """NLTV "filter": eqs. 4-5 integrated in the two angles by DOP853 with the analog
    Butterworth high-pass of scipy.signal.butter (tf2ss) on the rigid-body velocity equals
    geardyn's realisation (H(s)/s on the rigid-body acceleration, in modal coordinates)."""
    pair = BASE.replace(friction=Arctan(0.1, 0.3), speed_rpm=600.0)
    d0 = pair.normal_load / pair.mean_stiffness
    ref_d, ref_v = two_dof(pair, CYC, d0, rigid="filter", order=4, cutoff=0.1)
    tr = gd.simulate(
        pair,
        model=NLTV(Filter(order=4, cutoff=0.1)),
        cycles=CYC,
        solver=TIGHT,
        initial=(d0, 0.0),
        record=Record(samples_per_cycle=0),
    )
    assert abs(tr.final_state[0] - ref_d) < 1e-8 * d0
    # and the rigid-body velocity mattered: "project" is different at this low speed
    proj = gd.simulate(
        pair,
        model="nltv",
        cycles=CYC,
        solver=TIGHT,
        initial=(d0, 0.0),
        record=Record(samples_per_cycle=0),
    )
    assert abs(proj.final_state[0] - ref_d) > 1e-6 * d0


def test_nltv_ground_against_two_dof_reference():
    """NLTV "ground": eqs. 4-5 in the two angles with a torsional spring on the gear and
    modal damping of the rigid-body coordinate, by DOP853, equal geardyn's modal form."""
    pair = BASE.replace(friction=Arctan(0.1, 0.3), speed_rpm=600.0)
    d0 = pair.normal_load / pair.mean_stiffness
    rb = Ground(stiffness=3000.0, damping_ratio=0.3)
    mr = (
        pair.inertia_pinion / pair.base_radius_pinion**2
        + pair.inertia_gear / pair.base_radius_gear**2
    )
    kt, ct, cr = rb.spring(pair.mesh_frequency_hz, mr, pair.base_radius_gear)
    tr = gd.simulate(
        pair,
        model=NLTV(rb),
        cycles=CYC,
        solver=TIGHT,
        initial=(d0, 0.0),
        record=Record(samples_per_cycle=0),
    )
    # geardyn pre-twists the spring by the mean kinematic friction torque it carries
    cyc = gd.mesh_cycle(pair)
    t = (np.arange(20000) + 0.5) / 20000 * cyc.t_c
    tfp, tfg = cyc.friction_torques(t)
    q_rigid = np.mean(tfp / pair.base_radius_pinion + tfg / pair.base_radius_gear)
    thg0 = pair.base_radius_gear * q_rigid / kt
    assert abs(thg0) > 1e-4
    ref_d, _ = two_dof(pair, CYC, d0, rigid="ground", kt=kt, cr=cr, thg0=thg0)
    assert abs(tr.final_state[0] - ref_d) < 1e-7 * d0


def test_kelley_lemanski_nltv_matches_the_python_law():
    """NLTV with the Kelley-Lemanski law (paper eq. 1; discontinuous at V_s = 0, treated
    with events like Coulomb): while a pair slips, the compiled friction coefficient at the
    recorded samples equals KelleyLemanski.mu evaluated by the foundation at the same
    sliding velocity and contact conditions."""
    pair = BASE.replace(friction=KelleyLemanski(), speed_rpm=1500.0)
    tr = gd.simulate(pair, model="nltv", cycles=6, record=Record(samples_per_cycle=256, cycles=2))
    assert tr.status == "ok" and tr.n_events >= 6
    cyc = gd.mesh_cycle(pair)
    c = cyc.contact(tr.phase * cyc.t_c)
    vs = tr.sliding_velocity
    cond = ContactConditions(
        c.load / pair.face_width,
        c.xi_p * pair.omega_pinion + c.xi_g * pair.omega_gear,
        c.xi_p + c.xi_g,
    )
    mu_ref = pair.friction.mu(np.nan_to_num(vs), cond)
    slipping = c.in_contact & (np.abs(np.nan_to_num(vs)) > 1e-6)
    np.testing.assert_allclose(tr.mu[slipping], mu_ref[slipping], rtol=1e-12, atol=1e-15)


def test_unsupported_models_raise():
    """A stiffness model or friction law without a compiled form raises ParameterError
    naming the pair field, before any work."""

    from geardyn.stiffness import StiffnessModel

    class Custom(StiffnessModel):
        model = "custom"

        def values(self, phase, contact_ratio):
            return np.full(np.shape(phase), 5e8)

        def breakpoints(self, contact_ratio):
            return (0.0,)

        def fourier(self, harmonics, contact_ratio):
            a = np.zeros(harmonics + 1)
            a[0] = 5e8
            return a, np.zeros(harmonics + 1)

        def to_dict(self):
            return {"model": "custom"}

    with pytest.raises(gd.ParameterError) as err:
        gd.simulate(BASE.replace(stiffness=Custom()), cycles=1)
    assert err.value.field == "GearPair.stiffness"
