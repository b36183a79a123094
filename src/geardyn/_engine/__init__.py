"""The compiled, batched time-integration engine (private).

=================  ========================================================================
module             holds
=================  ========================================================================
``kernels``        numba kernels: right-hand side, RK4 and Dormand-Prince 5(4), friction and
                   contact events, variational runs (the monodromy with saltation matrices)
``spec``           :class:`RunSpec`: model, solver and run control of one batch
``pack``           GearPair + RunSpec -> the flat arrays the kernels read
``run``            the batch runner: pack, call the kernel, unpack into trajectories
``shoot``          periodic orbits by shooting on the one-cycle map (accelerated starts)
``simulation``     the verbs :func:`simulate` and :func:`simulate_many`
``exact``          ``solvers.Exact()``: the exact contact solution (``_ltv.contact``) as a
                   :class:`Trajectory`
``response``       :func:`frequency_response`: run-up / run-down continuation over speed
``trajectory``     the result :class:`Trajectory` and :func:`l_delta`
=================  ========================================================================

Imports ``_model``, the option modules (``models``, ``solvers``, ``friction``,
``stiffness``), ``_ltv.contact`` (same layer) and the layers below them; never ``_sweep``
or ``plots``.
"""
