"""Discovery and output of the paper figures (see the package docstring)."""

from __future__ import annotations

import importlib
import pkgutil
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import datasets
from ..errors import ParameterError

_NAME = re.compile(r"^fig(\d\d)$")


@dataclass(frozen=True)
class FigureSpec:
    """What a figure module reproduces.

    Attributes
    ----------
    number : int
        Figure number in the paper.
    title : str
        Short title.
    paper_says : str
        What the paper reports about this figure, in geardyn's words, shown next
        to the reproduction so that a reader can compare.
    """

    number: int
    title: str
    paper_says: str


@dataclass
class FigureOutput:
    """A reproduced figure: the matplotlib figure, its data and its caption."""

    figure: Any
    data: Any
    caption: str
    extra_files: dict[str, str] = field(default_factory=dict)


def available() -> dict[int, str]:
    """Figure number -> module name of every reproduced figure."""
    from .. import paper

    out = {}
    for info in pkgutil.iter_modules(paper.__path__):
        m = _NAME.match(info.name)
        if m:
            out[int(m.group(1))] = f"{paper.__name__}.{info.name}"
    return dict(sorted(out.items()))


def _module(number: int):
    figs = available()
    if number not in figs:
        raise ParameterError("paper figure", number, f"one of {sorted(figs)}")
    return importlib.import_module(figs[number])


def spec(number: int) -> FigureSpec:
    """The :class:`FigureSpec` of figure ``number``."""
    return _module(number).SPEC


def run_figure(number: int, out_dir: str | Path, *, quick: bool = False) -> dict[str, Path]:
    """Compute and write figure ``number``: PNG, NetCDF data and caption text.

    Parameters
    ----------
    number : int
        Figure number (see :func:`available`).
    out_dir : path
        Folder to write into (created if missing).
    quick : bool
        Coarser grids and fewer cycles, for demos; the caption says so.

    Returns
    -------
    dict
        ``{"png": path, "data": path, "caption": path}``.
    """
    mod = _module(number)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result: FigureOutput = mod.build(quick=quick)
    stem = out_dir / f"fig{number:02d}"
    paths = {
        "png": stem.with_suffix(".png"),
        "data": stem.with_suffix(".nc"),
        "caption": stem.with_suffix(".txt"),
    }
    result.figure.savefig(paths["png"], dpi=130)
    data = result.data
    data.attrs.update(datasets.global_attrs(f"Figure {number}: {mod.SPEC.title}",
                                            f"geardyn.paper.fig{number:02d}"))  # fmt: skip
    data.attrs["caption"] = result.caption
    data.to_netcdf(paths["data"], engine="scipy")
    caption = result.caption + ("\n(quick settings: coarser grids)" if quick else "")
    paths["caption"].write_text(caption + "\n")
    for name, text in result.extra_files.items():
        p = out_dir / name
        p.write_text(text)
        paths[name] = p
    return paths


def run_table2(out_dir: str | Path) -> dict[str, Path]:
    """Write the baseline's Fourier coefficients (the paper's Table 2) as text and CSV."""
    from .. import GearPair, mesh_fourier

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pair = GearPair.vaishya_singh_2001()
    mf = mesh_fourier(pair, harmonics=3)
    txt = out_dir / "table2.txt"
    txt.write_text(mf.table() + "\n")
    csv = out_dir / "table2.csv"
    rows = [
        "harmonic,a_k_MN_per_m,b_k_MN_per_m,a_c_Ns_per_m,b_c_Ns_per_m,a_eps_um,b_eps_um,a_f_N,b_f_N"
    ]
    for i in range(mf.harmonics + 1):
        vals = []
        for (a, b), s in (
            (mf.stiffness, 1e-6),
            (mf.damping, 1.0),
            (mf.static_te, 1e6),
            (mf.friction, 1.0),
        ):
            vals += [a[i] * s, b[i] * s]
        rows.append(",".join([str(i)] + [f"{v:.6g}" for v in vals]))
    csv.write_text("\n".join(rows) + "\n")
    return {"txt": txt, "csv": csv}


def _table2_html() -> str:
    import html

    from .. import GearPair, mesh_fourier
    from .table2 import PRINTED, SCALE

    mf = mesh_fourier(GearPair.vaishya_singh_2001(), harmonics=3)
    names = ("stiffness", "damping", "static_te", "friction")
    cols = [(getattr(mf, q), SCALE[q]) for q in names]
    head = "".join(
        f"<th>{html.escape(h)}</th>"
        for h in ("harmonic", "a_k", "b_k", "a_c", "b_c", "a_eps", "b_eps", "a_f", "b_f")
    )
    rows = []
    for i in range(4):
        ours = []
        for (a, b), sc in cols:
            ours += [a[i] * sc, None if i == 0 else b[i] * sc]
        cells = []
        printed = [v for q in names for v in PRINTED[q][i]]
        for o, pr in zip(ours, printed, strict=True):
            if o is None:
                cells.append("<td></td>")
            else:
                cells.append(f"<td>{o:.4g}<br><span class=p>{pr:.4g}</span></td>")
        rows.append(f"<tr><td>{'mean' if i == 0 else i}</td>{''.join(cells)}</tr>")
    return (
        "<table><tr>" + head + "</tr>" + "".join(rows) + "</table>"
        "<p class=note>Each cell: geardyn (top) and the paper's Table 2 (below, grey; minus "
        "signs lost in print restored). Units: MN/m, N s/m, &micro;m, N. The damping column "
        "is computed with the text's &zeta; = 0.01; the printed column corresponds to &zeta; "
        "&asymp; 0.0165 (see README).</p>"
    )


def run_all(
    out_dir: str | Path, *, quick: bool = False, numbers: list[int] | None = None, echo=print
) -> tuple[Path, list[int]]:
    """Every reproduced figure and Table 2 into ``out_dir``, with an ``index.html``.

    The index shows each figure beside what the paper states about it. A figure that
    fails is reported in the index and in the returned list; the others still run.

    Returns
    -------
    (index path, numbers of the figures that failed)
    """
    import html

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    run_table2(out_dir)
    echo(f"wrote {out_dir / 'table2.txt'}")
    sections = []
    failed: list[int] = []
    for n in numbers or list(available()):
        try:
            paths = run_figure(n, out_dir, quick=quick)
        except Exception as exc:  # noqa: BLE001 - one failing figure must not hide the others
            echo(f"figure {n}: FAILED ({type(exc).__name__}: {exc})")
            failed.append(n)
            sections.append(
                f"<section><h2>Figure {n}</h2><p class=err>failed: "
                f"{html.escape(type(exc).__name__ + ': ' + str(exc))}</p></section>"
            )
            continue
        echo(f"figure {n}: wrote {paths['png']}")
        sp = spec(n)
        caption = paths["caption"].read_text()
        sections.append(
            f"<section><h2>Figure {n}: {html.escape(sp.title)}</h2><div class=row>"
            f"<img src='{paths['png'].name}' alt='figure {n}'>"
            f"<div class=text><h3>geardyn</h3><p>{html.escape(caption)}</p>"
            f"<h3>The paper</h3><p>{html.escape(sp.paper_says)}</p>"
            f"<p class=files>data: <a href='{paths['data'].name}'>{paths['data'].name}</a>"
            f"</p></div></div></section>"
        )
    from .. import __version__

    page = (
        "<!doctype html><html><head><meta charset=utf-8><title>geardyn: reproduced figures"
        "</title><style>body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}"
        ".row{display:flex;gap:1.5em;align-items:flex-start}img{max-width:60%;border:1px solid"
        " #ccc}.text{flex:1}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:"
        "4px 8px;text-align:right}.p{color:#888}.note,.files{font-size:90%;color:#555}.err{"
        "color:#b00}</style></head><body>"
        f"<h1>Vaishya &amp; Singh (2001) reproduced by geardyn {html.escape(__version__)}</h1>"
        f"<p>{'Quick settings (coarse grids): ' if quick else ''}each figure is regenerated "
        "from the model by <code>geardyn paper</code>; its data are in the NetCDF file next to "
        "it.</p><section><h2>Table 2: Fourier coefficients of the mesh parameters</h2>"
        + _table2_html()
        + "</section>"
        + "".join(sections)
        + "</body></html>"
    )
    index = out_dir / "index.html"
    index.write_text(page)
    return index, failed
