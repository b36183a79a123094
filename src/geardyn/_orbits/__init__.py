"""Periodic orbits of the non-smooth models and their exact stability (private; growing).

=================  ========================================================================
module             holds
=================  ========================================================================
``saltation``      saltation matrices: how a perturbation passes a switching surface
=================  ========================================================================

The monodromy matrix of a non-smooth periodic orbit is the product, in time order, of the
flow Jacobians of its smooth pieces and of one saltation matrix per state-dependent switch
(docs/conventions.md, section 9.2). Written for an n-dimensional state.

Imports the layers up to ``_engine``; imported by ``analyses`` and above.
"""
