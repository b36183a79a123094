"""Periodic orbits of the time-integration models and their exact stability (private).

=================  ========================================================================
module             holds
=================  ========================================================================
``saltation``      saltation matrices: how a perturbation passes a switching surface
``shooting``       the P-cycle map with its Jacobian on the engine; damped Newton
``orbit``          :class:`PeriodicOrbit`, :func:`periodic_orbit`, :func:`periodic_orbits`
=================  ========================================================================

The monodromy matrix of a non-smooth periodic orbit is the product, in time order, of the
flow Jacobians of its smooth pieces and of one saltation matrix per state-dependent switch
(docs/conventions.md §9.2). The engine integrates it with the state
(``geardyn._engine.kernels``: variational runs); ``saltation`` is the same formula in
numpy, for any state dimension, used by the tests as the reference.

Imports the layers up to ``_engine``; imported by ``analyses`` and above.
"""
