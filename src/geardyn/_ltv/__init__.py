"""Exact solution of the linear time-varying (LTV) model (private).

=================  ========================================================================
module             holds
=================  ========================================================================
``cycle``          the LTV equation over one mesh cycle in phase units (:class:`LTVCycle`)
``transfer``       closed-form segment propagators (matrix exponentials, forced terms)
``propagators``    segment solvers: closed form, quadrature, Magnus; Fourier forcing
``periodic``       chaining of segment maps over the cycle; periodic state; extrema
``kernel``         the compiled (numba) single-pair path of the exact solution
``batch``          vectorised paths for many pairs at once (Floquet maps, zones)
``floquet``        the verbs and results: :func:`floquet`, :func:`periodic_response`,
                   :func:`ltv_response`, the ``*_many`` batches, :func:`floquet_zones`
``contact``        the exact piecewise solution of the backlash (contact-loss) model:
                   :func:`~geardyn._ltv.contact.exact_contact_run`; both flanks' geometry
                   and friction torques (docs/conventions.md §9.1)
=================  ========================================================================

Imports ``_model`` and the layers below it; never ``_engine``, ``_sweep`` or ``plots``.
"""
