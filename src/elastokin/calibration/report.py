"""The calibration report: residuals before and after as a figure, and the tables, as one HTML page.

Needs matplotlib (the ``[plot]`` extra), imported here only.
"""

from __future__ import annotations

import base64
import html
import io
import math

import numpy as np

from .measurements import POSE_COLUMNS
from .result import CalibrationResult

#: Display scale and unit of each component (translations µm, rotations µrad).
DISPLAY = {c: ((1e3, "µm") if c in ("x", "y", "z") else (math.pi / 180 * 1e6, "µrad")) for c in POSE_COLUMNS}


def residual_figure(result: CalibrationResult):
    """Residual of every measurement before and after calibration, one panel per measured component.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    comps = list(result.residuals_before.rms)
    fig = Figure(figsize=(9, 1.8 * len(comps) + 0.6), layout="constrained")
    axes = fig.subplots(len(comps), 1, sharex=True, squeeze=False)[:, 0]
    for ax, comp in zip(axes, comps):
        j = POSE_COLUMNS.index(comp)
        k, unit = DISPLAY[comp]
        rows = np.arange(1, len(result.residuals_before.values) + 1)
        ax.plot(rows, k * result.residuals_before.values[:, j], "o", ms=3, color="0.6", label="nominal model")
        ax.plot(rows, k * result.residuals_after.values[:, j], "o", ms=3, color="C0", label="calibrated")
        ax.axhline(0.0, color="0.3", lw=0.5)
        ax.set_ylabel(f"{comp} [{unit}]")
    axes[0].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("measurement row")
    fig.suptitle("model − measurement")
    return fig


def report_html(result: CalibrationResult) -> str:
    """A self-contained HTML page: residual table and figure, parameter table, identifiability."""
    fig = residual_figure(result)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    png = base64.b64encode(buf.getvalue()).decode("ascii")
    e = html.escape
    res_rows = "".join(
        f"<tr><td>{c} [{DISPLAY[c][1]}]</td>"
        + "".join(
            f"<td>{DISPLAY[c][0] * v:.4g}</td>"
            for v in (
                result.residuals_before.rms[c],
                result.residuals_after.rms[c],
                result.residuals_before.max[c],
                result.residuals_after.max[c],
            )
        )
        + "</tr>"
        for c in result.residuals_before.rms
    )
    par_rows = "".join(
        f"<tr><td>{e(p.name)}</td><td>{e(p.unit)}</td><td>{p.nominal:.8g}</td><td>{p.identified:.8g}</td>"
        f"<td>{p.change:+.4g}</td><td>{p.sigma:.2g}</td></tr>"
        for p in result.parameters
    )
    held = "".join(f"<li>{e(u)}</li>" for u in result.unidentifiable)
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>Calibration of {e(result.platform.name)}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}} td,th{{padding:0 .6em;text-align:right}}
td:first-child{{text-align:left}}</style></head><body>
<h1>Calibration: {e(result.platform.name)}</h1>
<p>{e(result.platform.description)}. Model {e(result.model)}, {result.n_measured} measured components,
converged: {result.converged} ({e(result.message)}).</p>
<h2>Residuals (model − measurement)</h2>
<table><tr><th></th><th>RMS before</th><th>RMS after</th><th>max before</th><th>max after</th></tr>{res_rows}</table>
<img alt="residuals before and after" src="data:image/png;base64,{png}">
<h2>Identifiability</h2>
<p>Condition number of the identified directions: {result.condition_number:.4g}.
Combinations held at nominal (coefficients in units of each parameter's prior scale):</p><ul>{held}</ul>
<h2>Parameters</h2>
<table><tr><th>name</th><th>unit</th><th>nominal</th><th>identified</th><th>change</th><th>1σ</th></tr>{par_rows}</table>
</body></html>
"""
