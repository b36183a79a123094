"""Periodic orbits and their monodromy on the compiled engine.

References, none of them from the code under test:

* the exact LTV solution (closed-form segment propagators, ``geardyn.floquet`` /
  ``geardyn.periodic_response``, themselves checked against ``tests/reference/exact_ltv``
  and DOP853 in test_floquet.py): the orbit and its multipliers of the LTV model, and of
  the NLTV model without friction, whose equations are then the same;
* central finite differences of the map (the engine run without variational equations):
  the monodromy with smooth friction; with Coulomb friction, the differences step over
  the located reversal, so they contain the jump of the vector field that the saltation
  matrix S = I + (f+ - f-) n^T / (n^T f- + dg/dt) (Leine & Nijmeijer 2004, eq. 7.31)
  accounts for -- and the monodromy without it disagrees;
* central finite differences of the right-hand side ``_state_py`` (the plain Python of the
  kernel): the Jacobian ``A`` the variational equations integrate, in every friction
  mode including Filippov sticking;
* long plain runs: a stable orbit is where a run settles; an unstable one is left.
"""

import math

import numpy as np
import pytest

import geardyn
from geardyn import friction, solvers
from geardyn._engine import kernels as K
from geardyn._engine.pack import pack, variational
from geardyn._engine.spec import RunSpec
from geardyn._orbits.orbit import periodic_orbit, periodic_orbits
from geardyn._orbits.shooting import MapProblem
from geardyn.models import make_model

TIGHT = solvers.DoPri5(rtol=1e-12, atol=1e-18)


def _batch(pair, model="nltv", rigid_body=None, solver=TIGHT, cycles=1):
    mdl = make_model(model, rigid_body)
    spec = RunSpec(mdl, solver, None, solvers.Record(samples_per_cycle=0), cycles)
    return pack([pair], spec, None)


# ------------------------------------------------------------- the Jacobian A of the RHS
def _rhs(b, t, x, modes):
    """(dx (nx), A (nx, nx)) of the kernel's right-hand side at local time t."""
    v = variational(b)
    p, ip, seg, kf, ef, fp, flt = (a[0] for a in (v.P, v.IP, v.SEG, v.KF, v.EF, v.FP, v.FLT))
    nx = int(ip[K.Q_NX])
    tau = t / p[K.P_TC]
    j = int(np.searchsorted(seg[: ip[K.Q_NSEG], K.F_T1], tau))
    xa = np.concatenate([x, np.eye(nx).ravel()])
    dx = np.zeros(nx + nx * nx)
    aux = np.zeros(K.NA + 3 * nx)
    cf = K._coeffs_py(t, j, p, ip, seg, kf, ef)
    K._state_py(xa, dx, j, p, ip, seg, fp, flt, np.asarray(modes, np.int64), aux, cf)
    return dx[:nx].copy(), dx[nx:].reshape(nx, nx), aux


def _fd_rhs(b, t, x, modes, scale):
    nx = x.size
    cols = []
    for c in range(nx):
        h = 1e-6 * scale[c]
        e = np.zeros(nx)
        e[c] = h
        cols.append((_rhs(b, t, x + e, modes)[0] - _rhs(b, t, x - e, modes)[0]) / (2 * h))
    return np.column_stack(cols)


STICK, POS, NEG, UNC = (int(m) for m in (K._MODE_STICK, K._MODE_POSITIVE, K._MODE_NEGATIVE,
                                          K._MODE_UNCLASSIFIED))  # fmt: skip


@pytest.mark.parametrize("rigid_body", ["project", "ground", "filter"])
@pytest.mark.parametrize(
    "law, modes",
    [
        (friction.Arctan(mu0=0.1, v0=0.05), (UNC, UNC)),
        (friction.Coulomb(mu0=0.1), (POS, NEG)),
        (friction.Coulomb(mu0=0.1), (STICK, POS)),
        (friction.Coulomb(mu0=0.1), (NEG, STICK)),
        (friction.Coulomb(mu0=0.1), (STICK, STICK)),
        (friction.KelleyLemanski(), (POS, NEG)),
        (friction.KelleyLemanski(), (STICK, NEG)),
    ],
)
def test_rhs_jacobian_matches_finite_differences(baseline, rigid_body, law, modes):
    """A of the variational equations against central differences of _state_py, modes held
    (at t = 0.1 t_c two tooth pairs are in contact)."""
    if modes == (STICK, STICK) and rigid_body == "project":
        pytest.skip("one velocity cannot hold two sliding velocities at zero")
    pair = baseline.replace(friction=law, face_width=0.02)
    b = _batch(pair, rigid_body=rigid_body)
    nx = int(b.IP[0, K.Q_NX])
    rng = np.random.default_rng(3)
    dref = b.P[0, K.P_DREF]
    vref = dref * b.P[0, K.P_VREF]
    scale = np.full(nx, vref)
    scale[0] = dref
    if rigid_body == "ground":
        scale[2] = dref
    x = b.X0[0].copy() + rng.normal(size=nx) * scale * 0.3
    t = 0.1 * b.P[0, K.P_TC]
    _, a, _ = _rhs(b, t, x, modes)
    fd = _fd_rhs(b, t, x, modes, scale)
    # compare in scaled units, relative to the largest entry
    sa = a * scale[None, :] / scale[:, None]
    sf = fd * scale[None, :] / scale[:, None]
    err = np.max(np.abs(sa - sf)) / np.max(np.abs(sf))
    assert err < 1e-7, (err, a, fd)
    if STICK in modes:  # the held friction depends on the state: A differs from no friction
        b0 = _batch(baseline.replace(friction=friction.NoFriction()), rigid_body=rigid_body)
        _, a0, _ = _rhs(b0, t, x, (UNC, UNC))
        assert np.max(np.abs((a - a0) * scale[None, :] / scale[:, None])) > 1e-3 * np.max(
            np.abs(sa)
        )


# ------------------------------------------------------------------ LTV: exact reference
@pytest.mark.parametrize("f_mesh", [625.0, 1590.0, 2400.0])
def test_ltv_orbit_equals_exact_periodic_response(baseline, at, f_mesh):
    """LTV model: state, multipliers and p2p equal the exact segment solution to 1e-10."""
    pair = at(baseline, f_mesh)
    orb = periodic_orbit(pair, model="ltv", solver=TIGHT)
    ex = geardyn.periodic_response(pair, samples=2048)
    flo = geardyn.floquet(pair)
    assert orb.status == "ok"
    np.testing.assert_allclose(orb.state[0], ex.delta[0], rtol=1e-10)
    np.testing.assert_allclose(orb.state[1], ex.delta_dot[0], rtol=1e-10,
                               atol=1e-10 * np.max(np.abs(ex.delta_dot)))  # fmt: skip
    mu = np.sort_complex(orb.multipliers)
    np.testing.assert_allclose(mu, np.sort_complex(flo.multipliers), rtol=1e-10)
    np.testing.assert_allclose(orb.spectral_radius, flo.spectral_radius, rtol=1e-10)
    assert orb.kind == flo.kind
    assert orb.stable == flo.stable
    assert orb.verdict == ("stable_orbit" if flo.stable else "unstable_orbit")
    np.testing.assert_allclose(orb.peak_to_peak, ex.peak_to_peak, rtol=1e-9)


def test_frictionless_nltv_orbit_equals_exact(baseline, at):
    """mu0 = 0: the NLTV equations ("project"; "filter", whose rigid body then stays at
    rest) are the LTV ones. ("ground" is not: its spring couples delta to the rigid body.)"""
    pair = at(baseline, 1590.0, friction=friction.NoFriction())
    flo = geardyn.floquet(pair)
    ex = geardyn.periodic_response(pair)
    for rb in ("project", "filter"):
        orb = periodic_orbit(pair, rigid_body=rb, solver=TIGHT)
        assert orb.status == "ok"
        np.testing.assert_allclose(orb.state[0], ex.delta[0], rtol=1e-10)
        # the elastic multipliers are the exact ones (the filter adds its own)
        mu = orb.multipliers
        for m in flo.multipliers:
            assert np.min(np.abs(mu - m)) < 1e-10 * abs(m)


# ------------------------------------------------------ NLTV: finite differences of the map
def _fd_map(prob, x, rel=1e-6):
    m = x.size
    sc = prob.scale[0]
    cols = []
    for c in range(m):
        h = rel * sc[c]
        xs = np.array([x, x])
        xs[0, c] += h
        xs[1, c] -= h
        px, _, st, *_ = prob.evaluate(xs, np.array([0, 0]), jacobian=False)
        assert np.all(st == 0)
        cols.append((px[0] - px[1]) / (2 * h))
    return np.column_stack(cols)


def _scaled_err(prob, jac, fd):
    sc = prob.scale[0]
    sj = jac * sc[None, :] / sc[:, None]
    sf = fd * sc[None, :] / sc[:, None]
    return np.max(np.abs(sj - sf)) / np.max(np.abs(sf))


@pytest.mark.parametrize("rigid_body", ["project", "ground", "filter"])
def test_arctan_monodromy_matches_finite_differences(baseline, at, rigid_body):
    """Smooth friction: the variational monodromy is the derivative of the map (1e-7)."""
    pair = at(baseline, 1590.0, friction=friction.Arctan(mu0=0.1, v0=0.01))
    orb = periodic_orbit(pair, rigid_body=rigid_body, solver=TIGHT)
    b = _batch(pair, rigid_body=rigid_body)
    prob = MapProblem(b, int(TIGHT.scheme))
    _, jac, st, *_ = prob.evaluate(orb.state[None, :], np.array([0]))
    assert st[0] == 0
    fd = _fd_map(prob, orb.state, rel=1e-5)
    assert _scaled_err(prob, jac[0], fd) < 1e-7
    mu_fd = np.linalg.eigvals(fd)
    assert np.max(np.abs(np.sort_complex(mu_fd) - np.sort_complex(orb.multipliers))) < 1e-7


@pytest.mark.parametrize("rigid_body", ["project", "ground", "filter"])
def test_coulomb_monodromy_needs_the_saltation_matrix(baseline, at, rigid_body):
    """Coulomb friction: with the saltation matrix at the located reversal the monodromy
    agrees with finite differences that step over it (1e-6); without it, it does not."""
    pair = at(baseline, 1590.0, friction=friction.Coulomb(mu0=0.1))
    orb = periodic_orbit(pair, rigid_body=rigid_body, solver=TIGHT)
    b = _batch(pair, rigid_body=rigid_body)
    prob = MapProblem(b, int(TIGHT.scheme))
    x = orb.state
    _, jac, st, *_ = prob.evaluate(x[None, :], np.array([0]))
    bad = MapProblem(b, int(TIGHT.scheme), saltation=False)
    _, jac_bad, *_ = bad.evaluate(x[None, :], np.array([0]))
    fd = _fd_map(prob, x)
    assert _scaled_err(prob, jac[0], fd) < 1e-6
    assert _scaled_err(prob, jac_bad[0], fd) > 1e-3
    # and the stability verdict depends on it here: |mu| = 1.007 with, not without
    rho_bad = np.max(np.abs(np.linalg.eigvals(jac_bad[0])))
    assert abs(rho_bad - orb.spectral_radius) > 1e-3


def test_arctan_converges_to_coulomb(baseline, at):
    """Arctan with v0 -> 0 tends to the Coulomb orbit and multipliers; the observed order
    of the error in v0 is about 1 (the smoothed law differs from the sign function on a
    band of width ~v0 around the reversal, crossed in a time ~v0)."""
    base = at(baseline, 1590.0)
    cou = periodic_orbit(base.replace(friction=friction.Coulomb(mu0=0.1)), solver=TIGHT)
    v0s = [1e-2, 1e-3, 1e-4]
    errs = []
    for v0 in v0s:
        o = periodic_orbit(base.replace(friction=friction.Arctan(mu0=0.1, v0=v0)), solver=TIGHT)
        assert o.status == "ok"
        errs.append(abs(o.spectral_radius - cou.spectral_radius))
    rates = np.log10(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] < 1e-4 * cou.spectral_radius
    assert np.all(rates > 0.7), (errs, rates)


# ----------------------------------------------------------- against long plain runs
def test_stable_orbit_is_where_a_long_run_settles(baseline, at):
    """A stable NLTV orbit equals the end of a long plain run to 1e-9 (scaled state)."""
    pair = at(baseline, 900.0, friction=friction.Coulomb(mu0=0.1))
    orb = periodic_orbit(pair, solver=TIGHT)
    assert orb.verdict == "stable_orbit"
    cycles = int(math.ceil(math.log(1e-13) / math.log(orb.spectral_radius)))
    run = geardyn.simulate(pair, cycles=cycles, solver=TIGHT, record=solvers.Record(0))
    dref = pair.deflection_scale
    wn = math.sqrt(pair.mean_stiffness / pair.equivalent_mass)
    err = np.abs(run.final_state[:2] - orb.state) / np.array([dref, dref * wn])
    assert np.max(err) < 1e-9, err


def test_unstable_orbits_are_left_by_long_runs(baseline, at):
    """Centre of the saddle-node zone of Figure 13 (Gamma = 1.46, 1490 rpm, zeta = 0.001,
    LTV multiplier 1.20): the NLTV period-1 orbit is unstable (|mu| 1.16) and a 5000-cycle
    run from rest diverges."""
    pair = baseline.replace(contact_ratio=1.46, speed_rpm=1490.0, damping_ratio=0.001,
                            static_te=geardyn.StaticTE())  # fmt: skip
    orb = periodic_orbit(pair)
    assert orb.verdict == "unstable_orbit" and orb.kind == "saddle_node"
    assert 1.1 < orb.spectral_radius < geardyn.floquet(pair).spectral_radius
    run = geardyn.simulate(pair, cycles=5000, record=solvers.Record(0))
    assert run.status == "diverged"


def test_period_doubled_orbit_bounds_the_1590_hz_point(baseline, at):
    """1590 Hz, zeta = 0.01, Coulomb: the period-1 orbit is unstable (|mu| = 1.007, down
    from the LTV 1.032, a real multiplier below -1); a long run from rest leaves it for a
    stable period-2 orbit, which Newton finds from the run's end and which the run then
    approaches at the rate of its multipliers."""
    pair = at(baseline, 1590.0)
    p1 = periodic_orbit(pair)
    assert p1.verdict == "unstable_orbit" and p1.kind == "period_doubling"
    assert 1.0 < p1.spectral_radius < geardyn.floquet(pair).spectral_radius
    run = geardyn.simulate(pair, cycles=3000, record=solvers.Record(0))
    assert run.status == "ok"
    p2 = periodic_orbit(pair, period=2, initial=run.final_state)
    assert p2.verdict == "stable_orbit" and p2.period == 2
    assert p2.peak_to_peak > 10 * p1.peak_to_peak
    # and the run converges to it: continued with the orbit's own tolerance, it is within
    # 1e-9 of it (scaled state) once rho^(n/2) has shrunk the distance below that
    p2 = periodic_orbit(pair, period=2, initial=run.final_state, solver=TIGHT)
    more = geardyn.simulate(pair, cycles=4000, solver=TIGHT, record=solvers.Record(0),
                            initial=run.final_state)  # fmt: skip
    wn = math.sqrt(pair.mean_stiffness / pair.equivalent_mass)
    scale = pair.deflection_scale * np.array([1.0, wn])
    assert np.max(np.abs(more.final_state - p2.state) / scale) < 1e-9


# -------------------------------------------------------------------- batches, results
def test_batch_one_status_per_point(baseline, at):
    """A point whose integration fails does not spoil the others, and the batch gives the
    numbers of single calls."""
    pairs = [at(baseline, f) for f in (700.0, 1590.0, 2000.0)]
    tiny = solvers.DoPri5(rtol=1e-11, atol=1e-17, max_steps=100_000)
    out = periodic_orbits(pairs, solver=tiny)
    single = [periodic_orbit(p, solver=tiny) for p in pairs]
    for o, s in zip(out, single, strict=True):
        assert o.status == s.status
        np.testing.assert_array_equal(o.state, s.state)
    # a point with a start that diverges at once: not found, the others found
    starts = [(0.0, 0.0), (1e3, 0.0), (0.0, 0.0)]
    out = periodic_orbits(pairs, initial=starts, divergence=1.0)
    assert [o.status for o in out] == ["ok", "not_found", "ok"]
    assert out[1].verdict == "no_orbit" and math.isnan(out[1].peak_to_peak)
    assert "diverges" in out[1].message


def test_orbit_roundtrip_and_view(baseline, tmp_path):
    orb = periodic_orbit(baseline.replace(friction=friction.Coulomb(mu0=0.1)))
    path = tmp_path / "orbit.nc"
    orb.to_dataset().to_netcdf(path)
    import xarray as xr

    back = geardyn.PeriodicOrbit.from_dataset(xr.open_dataset(path))
    np.testing.assert_array_equal(back.state, orb.state)
    np.testing.assert_array_equal(back.multipliers, orb.multipliers)
    assert back.verdict == orb.verdict and back.status == orb.status
    assert orb.time.size == 256 and orb.sliding_velocity.shape == (256, 2)
    sp = orb.spectrum()
    assert sp.at_orders([1.0])[0] > 0
    tq = orb.trajectory.friction_torques[0]
    assert tq.shape == orb.time.shape
    with pytest.raises(geardyn.ParameterError, match="trajectory"):
        back.trajectory  # noqa: B018


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(period=0), "period"),
        (dict(tol=0.0), "tol"),
        (dict(initial="rest"), "initial"),
        (dict(initial=(1.0, 2.0, 3.0)), "initial"),
        (dict(solver="rk4"), "solver"),
        (dict(model="ltv", rigid_body="ground"), "rigid_body"),
        (dict(samples_per_cycle=2), "samples_per_cycle"),
        (dict(max_evaluations=0), "max_evaluations"),
    ],
)
def test_bad_inputs_name_the_field(baseline, kw, field):
    with pytest.raises(geardyn.ParameterError, match=field):
        periodic_orbit(baseline, **kw)


def test_orbit_sweep_analysis(baseline, tmp_path):
    """The sweep analysis gives the verbs' numbers per point, stores its variables and
    reads them back; a search from a long run turns the 1590 Hz verdict to stable."""
    import xarray as xr

    f = [900.0, 1590.0]
    rpm = [baseline.speed_for_mesh_frequency(x) for x in f]
    an = geardyn.analyses.Orbit(search_cycles=3000)
    store = tmp_path / "orb.zarr"
    ds = geardyn.sweep(baseline, ["floquet", an], speed_rpm=rpm, store=store, progress=False)
    single = [
        periodic_orbit(baseline.replace(speed_rpm=r), solver=an.solver, tol=an.tol,
                       max_evaluations=an.max_evaluations, search_cycles=3000)
        for r in rpm
    ]  # fmt: skip
    assert list(ds.orbit_verdict.values) == [o.verdict for o in single]
    assert list(ds.orbit_verdict.values) == ["stable_orbit", "stable_orbit"]
    np.testing.assert_array_equal(ds.orbit_spectral_radius.values,
                                  [o.spectral_radius for o in single])  # fmt: skip
    np.testing.assert_array_equal(ds.orbit_period.values, [1.0, 2.0])
    np.testing.assert_array_equal(ds.orbit_stable.values, [1.0, 1.0])
    assert ds.orbit_p2p.attrs["units"] == "m"
    back = geardyn.open_sweep(store)
    assert list(back.orbit_verdict.values) == list(ds.orbit_verdict.values)
    assert isinstance(back, xr.Dataset)
    with pytest.raises(geardyn.ParameterError, match="Orbit.search_cycles"):
        geardyn.analyses.Orbit(search_cycles=-1)
