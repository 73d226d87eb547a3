"""Figures and the self-contained HTML report of ``elastokin reproduce``.

:func:`write_report` takes the data of :func:`elastokin.reproduce.reproduce` and writes into a
directory: ``report.html`` (figures embedded, opens offline), each figure as PNG and SVG, every
number as ``results.json`` and the tables as CSV.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
from pathlib import Path

import numpy as np

from ._json import json_default
from . import report_beyond
from .reproduce import HIGHLIGHT_UM

COLUMN_LABELS = {
    "paper_elastokinematic": "paper, elastokinematic",
    "paper_fea": "paper, FEA (ANSYS, small deflection)",
    "linear": "LinearModel (c_s = 150.25 mm/N)",
    "linear_free_sliders": "LinearModel (c_s = ∞)",
    "rigid": "RigidModel",
    "nonlinear_equilibrium": "NonlinearModel, equilibrium IK",
    "nonlinear_free_sliders": "NonlinearModel, free-sliders IK",
    "calculix_linear": "CalculiX, linear",
    "calculix_nlgeom": "CalculiX, NLGEOM",
}
SHORT_LABELS = {
    "paper_elastokinematic": "paper EK",
    "paper_fea": "paper FEA",
    "linear": "linear",
    "linear_free_sliders": "linear c_s=∞",
    "rigid": "rigid",
    "nonlinear_equilibrium": "nonlinear eq.",
    "nonlinear_free_sliders": "nonlinear free",
    "calculix_linear": "CalculiX lin.",
    "calculix_nlgeom": "CalculiX NLGEOM",
}
LEG_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# -------------------------------------------------------------------------------------------
# figures (each returns (name, figure, caption))
# -------------------------------------------------------------------------------------------
def _table2_reference(rows) -> tuple[str, str]:
    """The large-deflection reference column of Table II and its evidence."""
    if "calculix_nlgeom" in rows[0]:
        return "calculix_nlgeom", "independent"
    return "nonlinear_free_sliders", "model-vs-model"


def figure_table2(results):
    plt = _plt()
    rows = results["table2"]
    ref_name, evidence = _table2_reference(rows)
    cols = [c for c in COLUMN_LABELS if c in rows[0] and c != ref_name]
    fig, ax = plt.subplots(figsize=(9, 5))
    width = 0.8 / len(cols)
    for j, c in enumerate(cols):
        dev = [1e3 * np.abs(np.subtract(r[c], r[ref_name])).max() for r in rows]
        ax.bar(np.arange(5) + (j - len(cols) / 2) * width, np.maximum(dev, 1e-4), width, label=COLUMN_LABELS[c])
    ax.set_yscale("log")
    ax.axhline(HIGHLIGHT_UM, color="k", lw=0.8, ls="--")
    ax.set_xticks(range(5), ["x=6", "y=6", "z=6", "(3,3,3) mm", "(3°,3°,3°)"])
    ax.set_ylabel(f"max |Δs| vs {COLUMN_LABELS[ref_name]} [µm]")
    ax.set_xlabel("Table II pose")
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=7, frameon=False)
    caption = (
        f"[{evidence}] Table II: largest deviation of each column's six actuator inputs from the "
        f"large-deflection reference ({COLUMN_LABELS[ref_name]}), µm, log scale; dashed line "
        f"{HIGHLIGHT_UM:g} µm."
        + ("" if evidence == "independent" else " No CalculiX results in this run: the reference is one of our models.")
    )
    return "table2_deviation", fig, caption


def figure_forward_check(results):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    own = []
    for ax, entry in zip(axes, results["forward_check"]):
        throughs = list(entry["error_um"])
        names = list(entry["inputs"])
        width = 0.8 / len(throughs)
        for j, t in enumerate(throughs):
            x = np.arange(len(names)) + (j - len(throughs) / 2 + 0.5) * width
            kinds = [entry["evidence"][t][n] for n in names]
            vals = [max(entry["error_um"][t][n], 1e-4) for n in names]
            keep = [k for k, kind in enumerate(kinds) if kind != "self-consistency"]
            own += [entry["error_um"][t][n] for n, kind in zip(names, kinds) if kind == "self-consistency"]
            hatch = "" if t.startswith("calculix") else "//"
            ax.bar(
                x[keep],
                np.take(vals, keep),
                width,
                hatch=hatch,
                color=f"C{j}",
                label=f"through {t.replace('_', ' ')} ({'independent' if not hatch else 'model-vs-model'})",
            )
        ax.set_yscale("log")
        ax.set_xticks(range(len(names)), [SHORT_LABELS[n] for n in names], fontsize=7, rotation=20)
        ax.set_xlabel("inputs from")
        ax.set_title(f"commanded {entry['axis']} = 6 mm")
        ax.set_ylabel("position error of P reached [µm]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    caption = (
        "Forward check (paper Figs. 6–7): the inputs each model computes for x = 6 mm and y = 6 mm, "
        "driven through a forward analysis (sliders held, platform free); bars: distance of the "
        "reached P from the commanded one, µm, log scale. [independent] solid bars: through CalculiX. "
        "[model-vs-model] hatched bars: through the nonlinear model. The nonlinear model's own inputs "
        "through itself are not drawn: that is its solver tolerance [self-consistency], "
        f"≤ {max(own, default=0.0):.1e} µm."
    )
    return "forward_check", fig, caption


def figure_circle_track(results):
    plt = _plt()
    c = results["circle"]
    cmd = np.array(c["commanded"])
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    ax.plot(cmd[:, 0], cmd[:, 1], "k-", lw=1, label="commanded (r = 6 mm)")
    scale = 100.0
    err = np.array(c["reached"]["linear"]) - cmd
    mag = cmd + scale * err
    ax.plot(
        *np.vstack([mag, mag[:1]]).T,
        color="C3",
        lw=1.2,
        ls="--",
        label=f"linear inputs through the nonlinear model, ×{scale:g} [model-vs-model]",
    )
    for name, colour in (("linear", "C3"), ("nonlinear", "C0")):
        fea = (c.get("calculix_nlgeom") or {}).get(name)
        if fea:
            a = np.radians(fea["angle_deg"])
            r = c["radius_mm"]
            pts = np.c_[r * np.cos(a), r * np.sin(a)] + scale * 1e-3 * np.c_[fea["x_um"], fea["y_um"]]
            ax.plot(
                *pts.T, "o", color=colour, mfc="none", label=f"{name} inputs, CalculiX NLGEOM, ×{scale:g} [independent]"
            )
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    caption = (
        f"Circular track (paper Fig. 8): {len(cmd)} points on a 6 mm circle, errors magnified ×{scale:g}. "
        "[independent] circles: CalculiX NLGEOM forward analysis with each model's inputs (where run). "
        "[model-vs-model] dashed: the linear model's inputs through the nonlinear forward model."
    )
    return "circle_track", fig, caption


def figure_circle_errors(results):
    plt = _plt()
    c = results["circle"]
    angle = np.array(c["angle_deg"])
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, axis in zip(axes, "xy"):
        e = np.array(c["error_um"]["linear"][axis])
        ax.plot(
            angle,
            e,
            color="C3",
            ls="--",
            label=f"linear inputs, nonlinear model (max {np.abs(e).max():.3g} µm) [model-vs-model]",
        )
        for name, colour in (("linear", "C3"), ("nonlinear", "C0")):
            fea = (c.get("calculix_nlgeom") or {}).get(name)
            if fea:
                ax.plot(
                    fea["angle_deg"],
                    fea[f"{axis}_um"],
                    "o",
                    color=colour,
                    mfc="none",
                    label=f"{name} inputs, CalculiX NLGEOM (max {fea['max_error_um'][axis]:.3g} µm) [independent]",
                )
        paper_max = c["paper_max_error_um"]["elastokinematic"][axis]
        ax.axhspan(-paper_max, paper_max, color="0.9", zorder=0, label=f"paper's max ±{paper_max} µm [independent]")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylabel(f"{axis} track error [µm]")
        ax.legend(fontsize=7)
    axes[1].set_xlabel("angle on the circle [deg]")
    fig.tight_layout()
    caption = (
        "Track errors in x and y (paper Fig. 9) against the angle on the circle, µm (symmetric log "
        "scale). [independent] circles: CalculiX NLGEOM with the linear and the nonlinear model's "
        "inputs; shaded: the paper's reported maxima for its model. [model-vs-model] dashed: the "
        "linear inputs through the nonlinear forward model. The nonlinear inputs through the "
        "nonlinear model are not drawn (solver tolerance, "
        f"{max(c['ik_fk_residual_um'].values()):.1e} µm [self-consistency])."
    )
    return "circle_errors", fig, caption


def figure_experiment(results):
    plt = _plt()
    exp = results["experiment"]
    rows = exp["moves"]
    names = [n for n in exp["hypotheses"] if n != "nonlinear_equilibrium"]
    fig, ax = plt.subplots(figsize=(9, 4))
    width = 0.8 / (len(names) + 1)
    x = np.arange(len(rows))
    ax.bar(
        x - 0.4 + width / 2,
        [r["paper_error_um"] for r in rows],
        width,
        color="k",
        label="paper, laser interferometer [independent]",
    )
    for j, n in enumerate(names):
        ax.bar(
            x - 0.4 + (j + 1.5) * width,
            [r["error_um"][n] for r in rows],
            width,
            hatch="//",
            label=f"predicted with {COLUMN_LABELS[n]} inputs [model-vs-model]",
        )
    ax.axhline(0, color="k", lw=0.5)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xticks(x, [f"{r['axis']} = {r['commanded']:g} mm" for r in rows])
    ax.set_ylabel("reading − commanded [µm]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    caption = (
        "Experiment (paper Figs. 13–16): commanded moves along x and y. [independent] black: the paper's "
        "laser-interferometer readings minus the command. [model-vs-model] hatched: what the nominal "
        "platform (the nonlinear model) predicts for each hypothesis about the inputs used, µm "
        "(symmetric log scale). Inputs from the nonlinear model itself would read 0 by construction "
        "[self-consistency] and are not drawn."
    )
    return "experiment", fig, caption


def figure_stresses(results):
    plt = _plt()
    st = results["stresses"]
    angle = np.array(st["angle_deg"])
    vm = np.array(st["max_von_mises_MPa"])
    ref = st.get("calculix_nlgeom")
    fig, ax = plt.subplots(figsize=(8, 4))
    for i in range(6):
        ax.plot(angle, vm[:, i, 0], color=LEG_COLOURS[i], label=f"leg {i + 1} lower")
        ax.plot(angle, vm[:, i, 1], color=LEG_COLOURS[i], ls="--", label=f"leg {i + 1} upper")
        if ref:
            fvm = np.array(ref["max_von_mises_MPa"])
            ax.plot(ref["angle_deg"], fvm[:, i, 0], "o", color=LEG_COLOURS[i], mfc="none", ms=4)
            ax.plot(ref["angle_deg"], fvm[:, i, 1], "s", color=LEG_COLOURS[i], mfc="none", ms=4)
    ax.set_xlabel("angle on the circle [deg]")
    ax.set_ylabel("max von Mises stress [MPa]")
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    caption = (
        "Flexure stresses along the 6 mm circle with the nonlinear model's inputs: the largest von Mises "
        "stress on each flexure's surface (axial + bending normal stress with torsion shear), MPa; "
        "lines: the nonlinear model [model result]"
        + (
            f"; markers (○ lower, □ upper): CalculiX NLGEOM at the same inputs [independent], largest "
            f"difference {ref['max_abs_diff_MPa']:.2f} MPa ({100 * ref['max_diff_of_peak']:.2f} % of the peak)."
            if ref
            else "; no CalculiX stresses in this run."
        )
    )
    return "stresses", fig, caption


def figure_platform(results, platform, magnify=10.0):
    plt = _plt()
    from .models.nonlinear import NonlinearModel

    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    pose = np.array([6.0, 0, 0, 0, 0, 0])
    s = np.array(results["table2"][0]["nonlinear_equilibrium"])
    model = NonlinearModel(platform)
    home_lines = model.centerlines(np.zeros(6), np.zeros(6))
    lines = model.centerlines(pose, s)
    # magnify each leg's bending: its distance from the straight chord, times `magnify`
    chord0 = lines[:, :1]
    unit = lines[:, -1:] - chord0
    unit /= np.linalg.norm(unit, axis=2, keepdims=True)
    straight = chord0 + np.sum((lines - chord0) * unit, axis=2, keepdims=True) * unit
    bent = straight + magnify * (lines - straight)
    for i in range(6):
        ax.plot(*home_lines[i].T, "-", color=LEG_COLOURS[i], lw=2)
        ax.plot(*bent[i].T, ":", color=LEG_COLOURS[i], lw=1.5)
        ax.text(*home_lines[i, 0], f" {i + 1}", color=LEG_COLOURS[i])
        rail = platform.directions[i] * platform.strokes[i, 1]
        ax.plot(*np.c_[home_lines[i, 0] - rail, home_lines[i, 0] + rail], color="0.6", lw=4, alpha=0.5)
    for ends, style in ((home_lines[:, -1], "-"), (lines[:, -1], ":")):
        ax.plot(*np.vstack([ends, ends[:1]]).T, style, color="k")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.set_box_aspect((1, 1, 0.5))
    fig.tight_layout()
    caption = (
        "The platform (base frame, mm): legs at home (solid, numbered at their sliders; grey bars the "
        f"rails over their stroke) and at x = 6 mm with the nonlinear model's inputs (dotted): the deformed "
        f"centrelines of the nonlinear model, their bending magnified ×{magnify:g} about each leg's chord."
    )
    return "platform", fig, caption


# -------------------------------------------------------------------------------------------
# writing
# -------------------------------------------------------------------------------------------
def write_report(results: dict, out_dir, platform, *, views: bool = True) -> Path:
    """Write report.html, figures (PNG, SVG), results.json and CSV tables into ``out_dir``.

    ``views``: also write the 3-D views (``view-x6.html``, ``view-circle.html``) and link them.
    """
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=1, default=json_default))
    _write_csvs(results, out)
    figures = []
    for make in (
        figure_table2,
        figure_forward_check,
        figure_circle_track,
        figure_circle_errors,
        figure_experiment,
        figure_stresses,
    ):
        figures.append(make(results))
    figures.append(figure_platform(results, platform))
    if "calibration" in results:
        figures.append(report_beyond.figure_calibration(results))
    view_files = report_beyond.write_views(out, platform) if views else None
    embedded = {}
    for name, fig, caption in figures:
        fig.savefig(out / f"{name}.png", dpi=130)
        fig.savefig(out / f"{name}.svg")
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        embedded[name] = (base64.b64encode(buf.getvalue()).decode(), caption)
    path = out / "report.html"
    path.write_text(_html(results, embedded, view_files), encoding="utf-8")
    return path


def _write_csvs(results, out):
    with open(out / "table2.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        cols = [c for c in COLUMN_LABELS if c in results["table2"][0]]
        w.writerow(["x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg", "column"] + [f"s{i}_mm" for i in range(1, 7)])
        for r in results["table2"]:
            for c in cols:
                w.writerow(r["pose"] + [c] + [f"{v:.9f}" for v in r[c]])
    c = results["circle"]
    with open(out / "circle.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["angle_deg", "x_cmd_mm", "y_cmd_mm"] + [f"{m}_{a}_error_um" for m in c["error_um"] for a in "xy"])
        for k, a in enumerate(c["angle_deg"]):
            w.writerow(
                [a, *c["commanded"][k]] + [f"{c['error_um'][m][ax][k]:.6f}" for m in c["error_um"] for ax in "xy"]
            )


def _h(x) -> str:
    return html.escape(str(x))


def _tag(kind) -> str:
    return f'<span class="ev">[{_h(kind)}]</span>'


def _table2_html(results) -> str:
    rows = results["table2"]
    cols = [c for c in COLUMN_LABELS if c in rows[0]]
    ref_name, evidence = _table2_reference(rows)
    refs = [
        ("paper_fea", "vs the paper's FEA column", "independent"),
        (
            ref_name,
            "vs CalculiX NLGEOM"
            if evidence == "independent"
            else "vs NonlinearModel free-sliders (no CalculiX in this run)",
            evidence,
        ),
    ]
    second = (
        "CalculiX NLGEOM"
        if evidence == "independent"
        else f"{_tag('model-vs-model')} our nonlinear model (free sliders), as CalculiX did not run"
    )
    parts = [
        f"<p>Deviation columns: {_tag('independent')} against the paper's FEA column (ANSYS, small "
        f"deflection), and against {second}.</p>"
    ]
    for k, r in enumerate(rows):
        pose = ", ".join(f"{v:g}" for v in r["pose"])
        parts.append(
            f"<h3>pose ({pose}) mm, deg</h3><table><tr><th>column</th>"
            + "".join(f"<th>s{i} [mm]</th>" for i in range(1, 7))
            + "".join(f"<th>max |Δ| {_h(t)} [µm] {_tag(ev)}</th>" for _, t, ev in refs)
            + "</tr>"
        )
        for c in cols:
            cells = "".join(f"<td>{v:.5f}</td>" for v in r[c])
            for ref, _, _ in refs:
                dev = 1e3 * float(np.abs(np.subtract(r[c], r[ref])).max())
                cls = ' class="hi"' if dev > HIGHLIGHT_UM else ""
                cells += f"<td{cls}>{'—' if ref == c else f'{dev:.3f}'}</td>"
            parts.append(f"<tr><td>{_h(COLUMN_LABELS[c])}</td>{cells}</tr>")
        parts.append("</table>")
    return "\n".join(parts)


def _forward_html(results) -> str:
    parts = [
        f"<p>Each cell is tagged: through CalculiX {_tag('independent')}; other models' inputs through the "
        f"nonlinear model {_tag('model-vs-model')}; the nonlinear model's equilibrium inputs through its own "
        f"forward model {_tag('self-consistency')} (its solver tolerance, not an accuracy). The paper's "
        f"numbers in each heading are {_tag('independent')}.</p>"
    ]
    for e in results["forward_check"]:
        throughs = list(e["reached"])
        parts.append(
            f"<h3>commanded {e['axis']} = 6 mm — paper: FEA inputs reach {e['paper']['fea_inputs']} mm, "
            f"elastokinematic inputs {e['paper']['elastokinematic_inputs']} mm</h3>"
        )
        parts.append(
            "<table><tr><th>inputs from</th>"
            + "".join(f"<th>{_h(t)}: {e['axis']} reached [mm]</th><th>error [µm]</th>" for t in throughs)
            + "</tr>"
        )
        k = "xy".index(e["axis"])
        for n in e["inputs"]:
            cells = ""
            for t in throughs:
                err = e["error_um"][t][n]
                cls = ' class="hi"' if err > HIGHLIGHT_UM else ""
                cells += f"<td>{e['reached'][t][n][k]:.6f}</td><td{cls}>{err:.3g} {_tag(e['evidence'][t][n])}</td>"
            parts.append(f"<tr><td>{_h(COLUMN_LABELS[n])}</td>{cells}</tr>")
        parts.append("</table>")
    return "\n".join(parts)


def _circle_html(results) -> str:
    c = results["circle"]
    paper_mx = c["paper_max_error_um"]["elastokinematic"]
    fea = c.get("calculix_nlgeom") or {}
    parts = []
    if "nonlinear" in fea:
        m = fea["nonlinear"]["max_error_um"]
        parts.append(
            f"Track error with the nonlinear model's inputs, CalculiX NLGEOM at "
            f"{len(fea['nonlinear']['angle_deg'])} points: max x {m['x']:.3g} µm, y {m['y']:.3g} µm "
            f"{_tag('independent')}."
        )
    else:
        parts.append(
            "No CalculiX results in this run: the nonlinear model's track error has no independent "
            "figure here (see docs/fea.md and the test suite)."
        )
    if "linear" in fea:
        m = fea["linear"]["max_error_um"]
        parts.append(
            f"With the linear model's inputs, CalculiX NLGEOM: max x {m['x']:.4g} µm, y {m['y']:.4g} µm "
            f"{_tag('independent')}."
        )
    mx = c["max_error_um"]["linear"]
    parts.append(
        f"The linear inputs through the nonlinear forward model at all {len(c['angle_deg'])} points: max "
        f"x {mx['x']:.4g} µm, y {mx['y']:.4g} µm {_tag('model-vs-model')}."
    )
    parts.append(
        f"The paper reports {paper_mx['x']} µm (x) and {paper_mx['y']} µm (y) for its model {_tag('independent')}."
    )
    own = c["ik_fk_residual_um"]
    parts.append(
        f"The nonlinear model's inputs through its own forward model return the circle to "
        f"{max(own.values()):.1e} µm: its solver tolerance, not a track error {_tag('self-consistency')}."
    )
    return "<p>" + " ".join(parts) + "</p>"


def _experiment_html(results) -> str:
    exp = results["experiment"]
    rows = exp["moves"]
    names = list(exp["hypotheses"])
    head = (
        "<tr><th>move</th><th>paper measured [mm] "
        + _tag("independent")
        + "</th>"
        + "".join(
            f"<th>{_h(COLUMN_LABELS[n])} inputs [mm] "
            f"{_tag('self-consistency' if n == 'nonlinear_equilibrium' else 'model-vs-model')}</th>"
            for n in names
        )
        + "</tr>"
    )
    body = "".join(
        f"<tr><td>{r['axis']} = {r['commanded']:g} mm</td><td>{r['paper_measured']:.6f}</td>"
        + "".join(f"<td>{r['readings_mm'][n]:.6f}</td>" for n in names)
        + "</tr>"
        for r in rows
    )
    return f"<table>{head}{body}</table>" + _experiment_discussion(exp)


#: What each hypothesis about the experiment's inputs would imply about the prototype.
EXPERIMENT_IMPLIES = {
    "linear": "the prototype is far less nonlinear than the nominal platform (whose joint layout is a fit to "
    "Table II, docs/geometry-fit.md, not a measurement of the prototype), or the half-closed-loop "
    "control corrected the slider travel",
    "linear_free_sliders": "as for the linear model (the two differ by < 0.1 µm here)",
    "rigid": "the paper's inputs behaved like rigid-leg kinematics on the prototype — not what Section V says",
    "nonlinear_equilibrium": "the measured errors are the prototype's own deviations from the nominal model "
    "(assembly, flexure dimensions, sensor alignment), which no model here predicts",
}


def _experiment_discussion(exp) -> str:
    """The linear inputs' predicted error against the measured one, and what each hypothesis predicts."""
    moves = {(m["axis"], m["commanded"]): m for m in exp["moves"]}
    x6 = moves[("x", 6.0)]
    lin, meas = x6["error_um"]["linear"], x6["paper_error_um"]
    rms = exp["rms_misfit_um"]
    items = "".join(
        f"<li><b>{_h(COLUMN_LABELS[n])}</b> — {_h(exp['hypotheses'][n])}: predicts "
        + ", ".join(f"{m['axis']} = {m['commanded']:g} mm: {m['error_um'][n]:+.3g} µm" for m in exp["moves"])
        + f"; RMS misfit to the measurements {rms[n]:.3g} µm. If so, {_h(EXPERIMENT_IMPLIES[n])}.</li>"
        for n in sorted(rms, key=rms.get)
    )
    return (
        '<p><b>Which inputs did the experiment use?</b> Section V says the inputs "were given by the '
        'elastokinematic model", i.e. the linear model of eqs. (1)–(24). On the nominal platform with '
        f"large-deflection legs those inputs would miss x = 6 mm by {lin:+.0f} µm {_tag('model-vs-model')}, "
        f"while the paper measured {meas:+.1f} µm {_tag('independent')}: {abs(lin / meas):.0f}× larger"
        f"{', of the opposite sign' if lin * meas < 0 else ', of the same sign'}. What each hypothesis about "
        f"the inputs predicts for the four moves (reading − command), best fit first:</p><ul>{items}</ul>"
        f"<p>The measurements fit <b>{_h(COLUMN_LABELS[exp['closest']])}</b> inputs best "
        f"({rms[exp['closest']]:.3g} µm RMS; the paper's stated linear inputs {rms['linear']:.3g} µm). The paper "
        "does not give enough to decide; the predictions are the nonlinear model's on the nominal geometry "
        f"{_tag('model-vs-model')}, the measurements the only {_tag('independent')} numbers.</p>"
    )


def _stress_html(results) -> str:
    st = results["stresses"]
    ref = st.get("calculix_nlgeom")
    text = f"Peak von Mises stress along the circle, nonlinear model: {st['peak_MPa']:.1f} MPa [model result]."
    if ref:
        text += (
            f" CalculiX NLGEOM at {len(ref['angle_deg'])} points with the same inputs: peak "
            f"{ref['peak_MPa']:.1f} MPa; per-flexure maxima agree to {ref['max_abs_diff_MPa']:.2f} MPa "
            f"({100 * ref['max_diff_of_peak']:.2f} % of the peak), rail forces to {ref['rail_force_max_abs_diff_N']:.3g} N "
            f"{_tag('independent')}."
        )
    else:
        text += (
            " No CalculiX stresses in this run; the model's stresses are verified against CalculiX NLGEOM "
            'and OpenSees in the test suite (docs/fea.md, "Stresses and rail forces").'
        )
    return f"<p>{text}</p>"


def _seconds(value) -> str:
    return "—" if value is None else f"{value:.2f}"


def _fea_html(results) -> str:
    """Where each report column's CalculiX numbers came from (computed now, or cached and when)."""
    fea = results.get("fea") or {}
    if not any(col["source"] != "not run" for col in fea.values()):
        why = "--quick and nothing cached" if results.get("quick") else "no FEA requested"
        return f"<p>FEA: none of the CalculiX columns are in this report ({_h(why)}).</p>"
    rows = "".join(
        f"<tr><td>{_h(name)}</td><td>{_h(col['source'])}</td><td>{_h(', '.join(col['computed_at']) or '—')}</td>"
        f"<td>{_h(', '.join(col['solver_version']) or '—')}</td><td>{_seconds(col['seconds_per_pose'])}</td></tr>"
        for name, col in fea.items()
    )
    return (
        "<p>FEA (CalculiX, default mesh): where each column's numbers come from. A cached entry is used "
        "only for the same inputs, platform, mesh, solver settings, elastokin version and FEA source; "
        "<code>--no-cache</code> recomputes all.</p><table><tr><th>column</th><th>source</th>"
        "<th>computed at (UTC)</th><th>solver</th><th>s per pose (one core)</th></tr>" + rows + "</table>"
    )


def _stiffness_html(results) -> str:
    K = np.array(results["stiffness"]["platform"])
    labels = ["x", "y", "z", "rx", "ry", "rz"]
    head = "<tr><th></th>" + "".join(f"<th>{l}</th>" for l in labels) + "</tr>"
    body = "".join(f"<tr><th>{labels[i]}</th>" + "".join(f"<td>{v:.4e}</td>" for v in K[i]) + "</tr>" for i in range(6))
    legs = ", ".join(f"{a:.1f}" for a in results["stiffness"]["leg_axial_N_per_mm"])
    return (
        f"<table>{head}{body}</table><p>Units: {_h(results['stiffness']['units'])}. Sliders locked, at home, "
        f"linear model [model result; its compliances are checked against CalculiX and OpenSees cantilevers "
        f"and linear FEA in the test suite]. Leg axial stiffness: {legs} N/mm.</p>"
    )


def _img(embedded, name) -> str:
    data, caption = embedded[name]
    return (
        f'<figure><img alt="{_h(name)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{_h(caption)}</figcaption></figure>"
    )


def _evidence_html(results) -> str:
    items = "".join(f"<li>{_tag(kind)} {_h(text)}</li>" for kind, text in results["evidence"].items())
    return f"<p>Every number below is tagged with what it rests on:</p><ul>{items}</ul>"


def _html(results, embedded, view_files=None) -> str:
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em;color:#222}"
        "table{border-collapse:collapse;margin:0.5em 0;font-size:12px}td,th{border:1px solid #bbb;"
        "padding:2px 6px;text-align:right}th{background:#eee}td.hi{background:#fdd;font-weight:bold}"
        "figure{margin:1em 0}img{max-width:100%}figcaption{font-size:13px;color:#444}"
        ".ev{font-size:10px;color:#555;font-weight:normal}"
    )
    sections = [
        f"<h1>elastokin — reproduction of Hou, Luo &amp; Zhang on platform {_h(results['platform'])}</h1>",
        _evidence_html(results),
        _fea_html(results),
        f"<p>Units: mm, degrees, µm for deviations, MPa. Deviations above {HIGHLIGHT_UM:g} µm are "
        "highlighted. The paper's linear model is exact for its small-deflection FEA; the large-deflection "
        "references show where it stops holding.</p>",
        "<h2>1. Table II — inverse kinematics</h2>",
        _table2_html(results),
        _img(embedded, "table2_deviation"),
        "<h2>2. Forward check (Figs. 6–7)</h2>",
        _forward_html(results),
        _img(embedded, "forward_check"),
        "<h2>3. Circular track (Figs. 8–9)</h2>",
        _circle_html(results),
        _img(embedded, "circle_track"),
        _img(embedded, "circle_errors"),
        "<h2>4. Experiment (Figs. 13–16)</h2>",
        _experiment_html(results),
        _img(embedded, "experiment"),
        "<h2>5. Flexure stresses and stiffness</h2>",
        _stress_html(results),
        _img(embedded, "stresses"),
        _stiffness_html(results),
        "<h2>6. The platform</h2>",
        _img(embedded, "platform"),
        report_beyond.views_html(view_files),
        "<h2>7. Calibration: the as-built platform</h2>",
        report_beyond.calibration_html(results, _tag),
        _img(embedded, "calibration") if "calibration" in embedded else "",
    ]
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>elastokin reproduction</title>"
        f"<style>{style}</style></head><body>{''.join(sections)}</body></html>"
    )
