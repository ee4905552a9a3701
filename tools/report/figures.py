"""The report's figures from one run's data, drawn with matplotlib (Debian's python3-matplotlib).

    /usr/bin/python3 tools/report/figures.py --run DIR [--bin-dir DIR]

writes DIR/figures/:
  fig3_validation.png   measured vs simulated theta_m on the validation data, with the fit
                        (needs the run's identification; omitted with --skip-identify)
  fig4_bode.png         Bode diagram (amplitude, phase) of u -> theta_m and u -> theta_a of the
                        identified model, with the configured model and the simulated rig's
                        true plant
                        (without identification: the configured model, and the title says so)
  fig5_reference.png    the reference r(t)
  fig6_arm_estimate.png measured (arm encoder) vs estimated arm angle over the last third of
                        trial 0 (the loop under feedback only, as in the report)
  fig7_convergence.png  max|e_k| vs iteration on a log scale: arm encoder, estimate and the
                        design tool's predictions
  fig8_final_error.png  e(t) = r(t) - theta_a(t) after the last iteration
  fig_ilc_input.png     the ILC input u_k(t) of every trial that ran, and the motor voltage
                        the actuator applied
  fig_frequency_condition.png
                        |Q(1 - L G)| of the run's learning law against frequency, with G of
                        the model it was designed on, of the simulated rig's true plant and,
                        after an identification, measured from its record; and the unit line
                        (the condition for monotone convergence)
Every trial's data is that of its used attempt (runio.USED): an aborted or replaced attempt of a
repeated trial is not drawn.
"""

import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runio import RunError, run_from_command_line  # noqa: E402

FIGURES = [
    ("fig3_validation.png", "Fig. 3: measured and simulated motor angle on validation data"),
    ("fig4_bode.png", "Fig. 4: Bode diagram of the model"),
    ("fig5_reference.png", "Fig. 5: reference angle"),
    ("fig6_arm_estimate.png", "Fig. 6: measured and estimated arm angle"),
    ("fig7_convergence.png", "Fig. 7: max|e_k| as a function of the iteration"),
    ("fig8_final_error.png", "Fig. 8: the error after the last iteration"),
    ("fig_ilc_input.png", "The ILC input u_k(t) per iteration"),
    ("fig_frequency_condition.png",
     "The learning law's convergence condition |Q(1 - L G)| < 1 over frequency"),
]

# Drawn only for a run of several rigs (tools/lab run --plants N).
FIGURES_MANY_RIGS = [
    ("fig_rigs_convergence.png", "Every rig: max|e_k| (arm encoder) as a function of the iteration"),
]

SIZE = (7.5, 4.6)
DPI = 100


class Unavailable(Exception):
    """The run lacks what a figure needs; the message says what."""


def _new(title, size=SIZE):
    fig, ax = plt.subplots(figsize=size, dpi=DPI)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    return fig, ax


def _times(run, idx):
    return [i * run.T for i in idx]


def _finite(values):
    return [v for v in values if not math.isnan(v)]


# ---- Fig. 3 and 4: identification ----------------------------------------------------------

def _identification(run):
    ident = run.identification()
    if ident is None:
        return None
    return ident


def fig3_validation(run):
    ident = _identification(run)
    if ident is None:
        raise Unavailable("the run made no identification (identification.json absent, "
                          "e.g. --skip-identify)")
    series = run.identification_validation()
    if series is None:
        raise Unavailable("identification.json/identification.csv lack the validation series")
    t, y, yhat = series
    fit = ident.get("fit_percent")
    title = "Measured and simulated model output (validation data)"
    if fit is not None:
        title += f", fit {fit:.1f} %"
    fig, ax = _new(title)
    ax.plot(t, y, "-", lw=0.9, label=r"measured $\theta_m$")
    ax.plot(t, yhat, "--", lw=0.9, label=r"simulated $\hat\theta_m$")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\theta_m$ (mean removed) [rad]")
    ax.legend(loc="best", fontsize=8)
    return fig


def _identified_bode(ident):
    """identification.json's bode {omega, motor {magnitude, phase_deg}, arm {...}} in the
    form of flexarm-design's (magnitude_motor, phase_motor, ...), or None."""
    b = (ident or {}).get("bode") or {}
    if not b.get("omega") or "motor" not in b:
        return None
    out = {"omega": b["omega"]}
    for part in ("motor", "arm"):
        if part in b:
            out[f"magnitude_{part}"] = b[part]["magnitude"]
            out[f"phase_{part}"] = b[part]["phase_deg"]
    return out


def fig4_bode(run):
    """Amplitude and phase of u -> theta_m (what was identified) and u -> theta_a (what the
    ILC is designed on): the identified model, the configured model and the true plant."""
    design = run.design()
    bode = design.get("bode")
    if not bode:
        raise Unavailable("flexarm-design --json has no 'bode' key")
    w = bode["omega"]
    curves = []  # (omega, {magnitude_motor, ...}, label, style, width)
    ident = _identification(run)
    ib = _identified_bode(ident)
    if ib:
        # The design is then of config_identified.yaml: its model is the estimate.
        curves.append((ib["omega"], ib, "identified model", "-", 1.6))
        title = "Bode diagram of the identified model"
    else:
        title = "Bode diagram of the configured model (no identification in this run)"
        curves.append((w, bode["model"], "configured model", "-", 1.2))
    same = design.get("true_plant") == design.get("model")
    curves.append((w, bode["true_plant"],
                   "true plant (simulated rig" + (", = configured model)" if same else ")"),
                   ":", 2.0))
    fig, axes = plt.subplots(2, 2, figsize=(10.0, 6.4), dpi=DPI, sharex=True)
    fig.suptitle(title, fontsize=11)
    for col, (out, name) in enumerate((("motor", r"u $\to \theta_m$"),
                                       ("arm", r"u $\to \theta_a$"))):
        a1, a2 = axes[0][col], axes[1][col]
        for om, data, label, style, lw in curves:
            if f"magnitude_{out}" not in data:
                continue
            a1.loglog(om, data[f"magnitude_{out}"], style, lw=lw, label=label)
            a2.semilogx(om, data[f"phase_{out}"], style, lw=lw, label=label)
        a1.set_title(name, fontsize=10)
        a1.set_ylabel("Amplitude [rad/V]")
        a2.set_ylabel("Phase [deg]")
        a2.set_xlabel("Frequency [rad/s]")
        for a in (a1, a2):
            a.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    return fig


# ---- Fig. 5 - 8 and the ILC input -----------------------------------------------------------

def fig5_reference(run):
    r = run.design()["reference"]
    fig, ax = _new("Reference angle r(t)")
    ax.plot(_times(run, range(len(r))), r, "-", lw=1.4)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("arm angle [rad]")
    return fig


def fig6_arm_estimate(run, trial=0):
    idx, enc = run.series("sensor", "theta_a_encoder", trial)
    eidx, est = run.estimate_series(trial)
    if not idx or not eidx:
        raise Unavailable(f"trial {trial} has no sensor or estimate rows")
    start = int(round(2 * run.N / 3))
    t = [i * run.T for i in idx if i >= start]
    y = [v for i, v in zip(idx, enc) if i >= start]
    te = [i * run.T for i in eidx if i >= start]
    ye = [v for i, v in zip(eidx, est) if i >= start]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 5.6), dpi=DPI, sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1.3]})
    ax.set_title(f"Measured (solid) and estimated (dashed) arm angle, trial {trial}, "
                 "feedback only", fontsize=10)
    ax.plot(t, y, "-", lw=1.2, label=r"arm encoder $\theta_a$")
    ax.plot(te, ye, "--", lw=1.2, label=r"estimate $\hat\theta_a$")
    ax.set_ylabel("arm angle [rad]")
    ax.legend(loc="best", fontsize=8)
    enc_at = dict(zip(idx, enc))
    diff = [(i * run.T, v - enc_at[i]) for i, v in zip(eidx, est) if i >= start and i in enc_at]
    ax2.plot([d[0] for d in diff], [d[1] for d in diff], "-", lw=0.9, color="C2")
    ax2.set_ylabel(r"$\hat\theta_a - \theta_a$ [rad]")
    ax2.set_xlabel("time [s]")
    for a in (ax, ax2):
        a.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def fig7_convergence(run):
    trials = run.trials()
    if not trials:
        raise Unavailable("the trial table is empty")
    k = [t["iteration"] for t in trials]
    fig, ax = _new(r"$\max_t |e_k(t)|$ as a function of iteration $k$")
    ax.semilogy(k, [t["max_error_encoder"] for t in trials], "o-", lw=1.4, ms=4,
                label="measured, arm encoder")
    ax.semilogy(k, [t["max_error_estimate"] for t in trials], "s--", lw=1.0, ms=3,
                label="against the estimate (what the ILC sees)")
    try:
        d = run.design()
        if d.get("linear_operator") is False:
            # The law run has no operator (constrained, model_free): the design's predictions
            # are of another law (analysis_law), not drawn.
            raise RunError(f"no prediction for a law without operator ({d.get('analysis_law')})")
        K = max(k)
        for key, label, style in (
                ("predicted_max_error_estimate_driven", "design prediction, ILC on the estimate",
                 ":"),
                ("predicted_max_error", "design prediction, ILC on the arm angle", "-.")):
            p = d.get(key)
            if p:
                p = p[:K + 1]
                ax.semilogy(range(len(p)), p, style, lw=1.2, label=label)
    except RunError:
        pass
    ax.set_xlabel("iteration k")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylabel("max error [rad]")
    ax.set_xlim(-0.5, max(k) + 0.5)
    ax.legend(loc="best", fontsize=8)
    return fig


def _last_completed_trial(run):
    done = [p["trial"] for p in run.plant_trials() if p["outcome"] == "completed"]
    if not done:
        raise Unavailable("no completed trial in plant_trial")
    return max(done)


def fig8_final_error(run):
    last = _last_completed_trial(run)
    r = run.design()["reference"]
    idx, enc = run.series("sensor", "theta_a_encoder", last)
    eidx, est = run.estimate_series(last)
    if not idx:
        raise Unavailable(f"trial {last} has no sensor rows")
    fig, ax = _new(f"The error signal after {last} iterations")
    ax.plot([i * run.T for i in idx], [r[i] - v for i, v in zip(idx, enc)], "-",
            lw=1.0, label=r"$r - \theta_a$ (arm encoder)")
    if eidx:
        ax.plot([i * run.T for i in eidx], [r[i] - v for i, v in zip(eidx, est)],
                "--", lw=0.8, label=r"$r - \hat\theta_a$ (estimate)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("error [rad]")
    ax.legend(loc="best", fontsize=8)
    return fig


def fig_ilc_input(run):
    """u_k(t) of the trials that ran (the learner's input for the trial after the last is not
    drawn), above the motor voltage the actuator applied, u_fb + u_k."""
    ran = {p["trial"] for p in run.plant_trials() if p["outcome"] == "completed"}
    # Learning trials only (the model_free law's adjoint trials carry a probe, not U_k).
    adjoint = {t["trial"] for t in run.trials("adjoint")}
    its = [k for k in run.ilc_iterations() if k in ran and k not in adjoint]
    if not its:
        raise Unavailable("the ilc_input table has no input of a completed trial")
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.0), dpi=DPI, sharex=True)
    ax.set_title(r"ILC input $u_k(t)$ and applied motor voltage per iteration", fontsize=10)
    cmap = plt.get_cmap("viridis")
    top = max(its) or 1
    for k in its:
        idx, u = run.series("ilc_input", "u", k, key="iteration")
        ax.plot([i * run.T for i in idx], u, "-", lw=0.9, color=cmap(k / top),
                label=f"k = {k}" if k in (its[0], its[-1]) else None)
        aidx, ua = run.series("applied_input", "u", k)
        ax2.plot([i * run.T for i in aidx], ua, "-", lw=0.7, color=cmap(k / top))
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(vmin=min(its), vmax=max(its)))
    fig.colorbar(sm, ax=[ax, ax2], label="iteration k")
    ax.set_ylabel("u_k [V]")
    ax2.set_ylabel("applied u [V]")
    ax2.set_xlabel("time [s]")
    ax.legend(loc="best", fontsize=8)
    for a in (ax, ax2):
        a.grid(True, which="both", alpha=0.3)
    return fig


def fig_rigs_convergence(run):
    """max|e_k| on the arm encoder against k, one line per rig."""
    if len(run.plant_ids) < 2:
        raise Unavailable("a run of one rig")
    fig, ax = _new(r"$\max_t |e_k(t)|$ of every rig (arm encoder)")
    K = 0
    for p in run.plant_ids:
        rows = run.query("SELECT iteration, max_error_encoder FROM trial WHERE plant_id = ? "
                         "AND iteration >= 0 ORDER BY iteration", (p,))
        if not rows:
            continue
        K = max(K, rows[-1][0])
        ax.semilogy([r[0] for r in rows], [r[1] for r in rows], "o-", lw=1.0, ms=3,
                    label=f"plant {p}")
    if K == 0:
        raise Unavailable("no rig has a trial row")
    ax.set_xlabel("iteration k")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylabel("max error [rad]")
    ax.set_xlim(-0.5, K + 0.5)
    if len(run.plant_ids) <= 8:
        ax.legend(loc="best", fontsize=8)
    return fig


def fig_frequency_condition(run):
    """|Q(e^{iw}) (1 - L(e^{iw}) G(e^{iw}))| of flexarm-design --json's frequency_condition:
    the law designed on the model, G of the model and of the true plant; below 1 everywhere
    is the long-trial condition for monotone convergence (docs/ilc-update.md)."""
    design = run.design()
    fc = design.get("frequency_condition")
    if not fc:
        raise Unavailable("flexarm-design --json has no 'frequency_condition' key")
    law = (design.get("ilc") or {}).get("law", "norm_optimal")
    fig, ax = _new(f"Convergence condition of the {law} law (long trial, on the arm angle)")
    f = fc["frequency_hz"]
    same = design.get("true_plant") == design.get("model")
    for key, label, style, lw in (
            ("model", "G of the model the law was designed on", "-", 1.6),
            ("true_plant", "G of the true plant (simulated rig" +
             (", = model)" if same else ")"), ":", 2.0)):
        c = fc[key]
        ax.loglog(f, c["factor"], style, lw=lw,
                  label=f"{label}: max {c['max']:.3f} at {c['at_hz']:.3g} Hz")
    m = fc.get("measured")
    if m:
        keep = [i for i, c in enumerate(m["coherence"]) if c >= m["coherence_min"]]
        ax.loglog([m["frequency_hz"][i] for i in keep], [m["factor"][i] for i in keep], ".",
                  ms=4, color="C2",
                  label=f"G measured (identification record, coherence >= "
                        f"{m['coherence_min']:g}): max {m['max']:.3f} at {m['at_hz']:.3g} Hz")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="1 (the bound)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(r"$|Q\,(1 - L\,G)|$")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


DRAW = {
    "fig3_validation.png": fig3_validation,
    "fig4_bode.png": fig4_bode,
    "fig5_reference.png": fig5_reference,
    "fig6_arm_estimate.png": fig6_arm_estimate,
    "fig7_convergence.png": fig7_convergence,
    "fig8_final_error.png": fig8_final_error,
    "fig_ilc_input.png": fig_ilc_input,
    "fig_frequency_condition.png": fig_frequency_condition,
    "fig_rigs_convergence.png": fig_rigs_convergence,
}


def draw_all(run, outdir=None):
    """Draws every figure into outdir (default RUN/figures). Returns {name: (path, note)}:
    path None and a note saying why when a figure could not be drawn. A stale file of a
    figure that cannot be drawn is removed."""
    outdir = outdir or run.rig_path("figures")
    os.makedirs(outdir, exist_ok=True)
    result = {}
    many = len(run.plant_ids) > 1 and run.plant_id == run.plant_ids[0]  # the overview: once
    for name, _ in FIGURES + (FIGURES_MANY_RIGS if many else []):
        path = os.path.join(outdir, name)
        try:
            fig = DRAW[name](run)
        except (Unavailable, RunError) as e:
            if os.path.exists(path):
                os.remove(path)
            result[name] = (None, str(e))
            continue
        fig.savefig(path, dpi=DPI, metadata={"Software": None})
        plt.close(fig)
        result[name] = (path, "")
    return result


def main(argv=None):
    run = run_from_command_line("figures", __doc__.split("\n\n")[0], argv)
    if run is None:
        return 2
    missing = 0
    for name, (path, note) in draw_all(run).items():
        if path:
            print(f"figures: wrote {path}")
        else:
            print(f"figures: {name} not drawn: {note}", file=sys.stderr)
            missing += 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
