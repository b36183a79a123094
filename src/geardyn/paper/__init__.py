"""The paper's figures and tables as code.

One module per reproduced figure, ``figNN.py``, each defining

``SPEC``
    a :class:`FigureSpec` (number, title, what the paper states about the figure);
``build(quick: bool) -> FigureOutput``
    computes the data (an ``xarray.Dataset``), draws the matplotlib figure and
    writes a caption saying what was computed and how.

Modules are discovered by name, so adding a figure means adding one file.
:func:`run_figure` writes ``figNN.png``, ``figNN.nc`` (the data) and ``figNN.txt``
(the caption) into a folder. :mod:`geardyn.paper.table2` holds the printed values of the
paper's Table 2, which :func:`run_all` shows beside geardyn's.
"""

from ._runner import FigureOutput, FigureSpec, available, run_all, run_figure, run_table2

__all__ = ["FigureOutput", "FigureSpec", "available", "run_all", "run_figure", "run_table2"]
