"""The gear-pair model: what a pair is and what its mesh cycle does (private).

=======================  ==================================================================
module                   holds
=======================  ==================================================================
``pair``                 :class:`GearPair` (frozen, validated) and the paper's preset
``mesh``                 :class:`MeshCycle`: contact positions, load sharing, sliding velocity
``transmission_error``   :class:`StaticTE`, the unloaded static transmission error (m)
``fourier``              :func:`mesh_fourier`: Fourier coefficients of k, c, epsilon, friction
``series``               Fourier-series arithmetic shared by the model objects
``spectrum``             :class:`Spectrum`, amplitude spectra of mesh-periodic signals
``io``                   ``to_dataset`` / ``from_dataset`` for the result dataclasses
``validate``             argument checks shared by the analyses (pairs, frequency grids)
=======================  ==================================================================

Imports only the layer below (``errors``, ``status``, ``codes``) and the option modules
``friction`` and ``stiffness``.
"""
