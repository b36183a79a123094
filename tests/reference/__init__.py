"""Reference solutions of the test suite, independent of geardyn's solvers.

Each module computes the answer a test compares geardyn with, by a different method from
the one under test. They use only geardyn's foundation (``GearPair`` and ``MeshCycle``,
which evaluate k, c, eps, loads, contact positions and friction as functions of time), plus
numpy and scipy. Tests import them as ``from reference.<module> import ...`` (pytest puts
``tests/`` on ``sys.path``, as this package sits next to the test files).

=================  ====================================  ===========================================
module             reference                             derived from
=================  ====================================  ===========================================
``exact_ltv``      :class:`ExactLTV`: exact periodic     constant coefficients on each segment of
                   and transient LTV solution,           the mesh cycle; state augmented with (1, t,
                   monodromy matrix, waveforms           cos, sin) so that each segment is one
                                                         matrix exponential (C. F. Van Loan, IEEE
                                                         Trans. Autom. Control 23, 1978; Moler & Van
                                                         Loan, SIAM Review 45, 2003)
``exact_coulomb``  :class:`ExactCoulombProject`: exact   matrix exponentials of (delta, delta', 1,
                   piecewise NLTV solution, Coulomb      t) while sliding; closed-form held solution
                   friction, "project", with its events  of the Filippov sliding mode (A. F.
                                                         Filippov, Differential Equations with
                                                         Discontinuous Righthand Sides, 1988, ch. 2
                                                         §4); events by Brent's method
``ivp``            :func:`one_dof`, :func:`two_dof`:     the paper's eqs. 4, 5, 7 and 22 written out
                   plain ``scipy.integrate.solve_ivp``   again: one DOF in delta, or two DOF in the
                   (DOP853) runs, segment by segment     angles with the Butterworth filter of
                                                         ``scipy.signal.butter``/``tf2ss`` or the
                                                         ground spring
=================  ====================================  ===========================================

The tests' own small closed forms (a damped oscillator under harmonic excitation in
``test_engine.py``, the Meissner monodromy in ``test_floquet.py``) stay next to the test
they check, each with its source. ``tests/_sweep_helpers.py`` is not a reference: it holds
test analyses for the sweep tests (importable by the resume test's subprocess).
"""
