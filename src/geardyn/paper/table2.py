"""The paper's Table 2 as printed: Fourier coefficients of the baseline's mesh parameters.

Vaishya & Singh (J. Sound Vib. 2001), Table 2: the mean and harmonics 1-3 of the mesh
stiffness k, the viscous damping c, the static transmission error eps and the friction term
f of eq. 7, for the baseline pair (:meth:`geardyn.GearPair.vaishya_singh_2001`). This is the
one copy of the printed numbers in geardyn: the paper report (``geardyn paper``, its
``index.html``) shows them beside geardyn's values, and the tests compare with them.

The values are as printed, in the printed units (:data:`UNITS`), with one correction: the
print lost the minus sign of a_k2 (printed 34.1). The closed form of the rectangular
stiffness (eq. 13b) makes a_k2 proportional to sin(4 pi (Gamma - 1)) = sin(4 pi 0.433) < 0,
and geardyn computes -34.2 MN/m; every other printed sign agrees with geardyn's. The sine
coefficient of the mean, blank in the print, is stored as 0.

Table 2's damping column corresponds to a damping ratio of about 0.0165, not to the text's
0.01 (``docs/conventions.md`` §7); it is stored as printed.
"""

from __future__ import annotations

__all__ = ["PRINTED", "UNITS", "SCALE"]

#: quantity -> ((a_0, b_0), (a_1, b_1), (a_2, b_2), (a_3, b_3)) as printed, signs restored,
#: in :data:`UNITS` (a: cosine, b: sine coefficient of harmonic i of the mesh frequency)
PRINTED: dict[str, tuple[tuple[float, float], ...]] = {
    "stiffness": ((556.7, 0.0), (37.4, 175.0), (-34.1, 15.2), (29.1, 39.9)),
    "damping": ((518.2, 0.0), (17.4, 81.5), (-15.9, 7.08), (13.5, 18.6)),
    "static_te": ((0.0, 0.0), (0.356, 1.75), (0.063, -0.048), (0.077, 0.123)),
    "friction": ((-12.9, 0.0), (-223.0, 34.3), (70.7, 164.0), (20.5, -15.2)),
}

#: quantity -> printed unit
UNITS: dict[str, str] = {
    "stiffness": "MN/m",
    "damping": "N s/m",
    "static_te": "um",
    "friction": "N",
}

#: quantity -> factor from SI (N/m, N s/m, m, N) to the printed unit
SCALE: dict[str, float] = {"stiffness": 1e-6, "damping": 1.0, "static_te": 1e6, "friction": 1.0}
