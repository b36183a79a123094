"""Harmonic balance of the LTV model and Hill-type stability (private).

=================  ========================================================================
module             holds
=================  ========================================================================
``hill``           Galerkin (harmonic-balance) matrices of the LTV operator
``hbm``            :func:`harmonic_balance` and :class:`HarmonicBalance`
``subharmonic``    :func:`subharmonic_determinant`: the period-doubling determinant
=================  ========================================================================

Imports ``_model`` and the layers below it.
"""
