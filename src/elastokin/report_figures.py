"""The figures of the reproduction report (Matplotlib; each returns name, figure, caption).

Split from :mod:`elastokin.report`, which writes them and the HTML around them.
"""

from __future__ import annotations

import numpy as np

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
