"""The run report: DIR/figures/*.png and a self-contained DIR/report.html.

    /usr/bin/python3 tools/report/report.py --run DIR [--bin-dir DIR]

report.html embeds every figure (base64 PNG) and holds the configuration, the identified
parameters against the truth, the LQG gains and closed-loop poles, the ILC weights and its
convergence certificate, the run against the report's headline, the per-trial table, the loop
timing, the attempts that were not used (an aborted or repeated trial) and the run's
provenance. A run of several rigs (tools/lab run --plants N) gets this report of its first rig,
with the overview of every rig, and one of the same for each other rig P in
DIR/plants/P/report.html (its figures in DIR/plants/P/figures/). Exit status: 0 when the report
and every figure the run's data
allows were written, 1 when something could not be drawn (the report says what), 2 for a
folder that is not a run.
"""

import base64
import datetime
import hashlib
import html
import math
import os
import platform
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figures  # noqa: E402
from runio import (  # noqa: E402
    ROOT, USED, RunError, iterations_to_converge, run_from_command_line)

# The report's headline (Gunnarsson et al. 2003, §6 and Fig. 7).
REPORT_ITERATIONS_TO_CONVERGE = 5
REPORT_RATIO = 0.04

PARAMS = ["Ja", "k", "b", "f", "ktau", "Jm", "r"]

CSS = """
body { font-family: sans-serif; max-width: 60em; margin: 1em auto; padding: 0 1em;
       color: #222; line-height: 1.35; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc;
       margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.92em; }
td, th { border: 1px solid #bbb; padding: 0.15em 0.5em; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
.ok { color: #060; font-weight: bold; } .bad { color: #a00; font-weight: bold; }
.note { color: #555; font-style: italic; }
"""


def esc(v):
    return html.escape(str(v))


def num(v, fmt="{:.4g}"):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "&ndash;"
    return esc(fmt.format(v))


def pct(v):
    return num(None if v is None else 100.0 * v, "{:.2f} %")


def table(header, rows, left_cols=1):
    out = ["<table><tr>"]
    out += [f'<th class="{"l" if i < left_cols else ""}">{h}</th>' for i, h in enumerate(header)]
    out.append("</tr>")
    for r in rows:
        out.append("<tr>" + "".join(
            f'<td class="{"l" if i < left_cols else ""}">{c}</td>' for i, c in enumerate(r))
            + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def run_cmd(args):
    try:
        p = subprocess.run(args, capture_output=True, text=True, timeout=20)
        return p.stdout.strip() if p.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def dpkg_version(pkg):
    return run_cmd(["dpkg-query", "-W", "-f=${Version}", pkg]) or "not installed"


def project_version():
    try:
        with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
            for line in f:
                if line.strip().startswith("project(") and "VERSION" in line:
                    return line.split("VERSION")[1].split()[0].strip(")")
    except OSError:
        pass
    return "unknown"


def git_state():
    commit = run_cmd(["git", "-C", ROOT, "rev-parse", "HEAD"]) or "unknown (not a git tree)"
    dirty = run_cmd(["git", "--no-optional-locks", "-C", ROOT, "status", "--porcelain",
                     "--untracked-files=no"])
    return commit, bool(dirty)


def sha256_file(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def poles_rows(poles):
    rows = []
    for re_, im in poles:
        mag = math.hypot(re_, im)
        rows.append([num(re_, "{:.6f}"), num(im, "{:+.6f}"), num(mag, "{:.6f}")])
    return rows


# ---- sections --------------------------------------------------------------------------------

def section_headline(run, design, trials):
    enc = [t["max_error_encoder"] for t in trials]
    K = trials[-1]["iteration"] if trials else 0
    # A law without operator (constrained, model_free) has no prediction of its own: the
    # design's are of its analysis_law, not shown.
    own = (design or {}).get("linear_operator") is not False
    pred_e = (design or {}).get("predicted_max_error_estimate_driven", [])[:K + 1] if own else []
    pred_a = (design or {}).get("predicted_max_error", [])[:K + 1] if own else []

    def ratio_at(seq, k):
        return seq[k] / seq[0] if len(seq) > k and seq[0] else None

    k5 = min(5, K)
    rows = [
        ["iterations to converge (every later max|e_k| within 10 % of the last)",
         str(REPORT_ITERATIONS_TO_CONVERGE),
         num(iterations_to_converge(pred_a), "{}") if pred_a else "&ndash;",
         num(iterations_to_converge(pred_e), "{}") if pred_e else "&ndash;",
         num(iterations_to_converge(enc), "{}") if enc else "&ndash;"],
        [f"max|e_{k5}| / max|e_0|", "&asymp; 4 %" if k5 == 5 else "&ndash;",
         pct(ratio_at(pred_a, k5)), pct(ratio_at(pred_e, k5)), pct(ratio_at(enc, k5))],
        [f"final ratio max|e_{K}| / max|e_0|", "&asymp; 4 % (k = 20)", pct(ratio_at(pred_a, K)),
         pct(ratio_at(pred_e, K)), pct(ratio_at(enc, K))],
        ["max|e_0| [rad]", "&ndash;", num(pred_a[0] if pred_a else None),
         num(pred_e[0] if pred_e else None), num(enc[0] if enc else None)],
        [f"max|e_{K}| [rad]", "&ndash;", num(pred_a[K] if len(pred_a) > K else None),
         num(pred_e[K] if len(pred_e) > K else None), num(enc[K] if len(enc) > K else None)],
    ]
    verdict = ""
    if enc and K >= 5:
        ok = (iterations_to_converge(enc) <= REPORT_ITERATIONS_TO_CONVERGE + 1
              and enc[K] / enc[0] <= 1.5 * REPORT_RATIO)
        verdict = (f'<p>Against the headline (converged within about five iterations, max '
                   f'error about 4 % of the first trial\'s): <span class="{"ok" if ok else "bad"}">'
                   f'{"reproduced" if ok else "not reproduced"}</span> (criterion: at most '
                   f'{REPORT_ITERATIONS_TO_CONVERGE + 1} iterations and a final ratio of at most '
                   f'{100 * 1.5 * REPORT_RATIO:.0f} %).</p>')
    return ("<h2>The run against the report's headline</h2>\n"
            + table(["", "report", "design, ILC on &theta;<sub>a</sub>",
                     "design, ILC on the eq. (10) estimate", "this run (arm encoder)"], rows)
            + verdict
            + '<p class="note">Design columns: flexarm-design with the model as the plant '
              '(no noise, no quantisation). The run\'s errors are measured on the arm encoder, '
              'whose resolution limits what it can show.</p>')


def section_figures(results):
    out = ["<h2>Figures</h2>"]
    for name, caption in figures.FIGURES + figures.FIGURES_MANY_RIGS:
        if name not in results:
            continue  # a figure of several rigs, in a run of one
        path, note = results[name]
        if path is None:
            out.append(f'<p class="note">{esc(caption)}: not drawn &mdash; {esc(note)}.</p>')
            continue
        with open(path, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        out.append(f'<figure><img alt="{esc(name)}" src="data:image/png;base64,{data}">'
                   f'<figcaption>{esc(caption)} (<code>figures/{esc(name)}</code>)</figcaption>'
                   "</figure>")
    return "\n".join(out)


def section_parameters(run, design):
    ident = run.identification()
    truth = (design or {}).get("true_plant", {})
    head = "<h2>Identified parameters against the truth</h2>\n"
    if not ident:
        model = (design or {}).get("model", {})
        rows = [[p, num(model.get(p), "{:.5g}"), num(truth.get(p), "{:.5g}")] for p in PARAMS]
        return (head + '<p class="note">This run made no identification (identification.json '
                'is absent: a run with --skip-identify). The LQG and the ILC are designed on '
                'the configured model; Fig. 3 is omitted and Fig. 4 shows the configured '
                'model.</p>'
                + table(["parameter", "configured model", "true plant (simulator.model)"], rows))
    std = ident.get("std") or {}
    initial = ident.get("initial") or {}
    rows = []
    for p in PARAMS:
        i, t = ident.get(p), truth.get(p)
        err = (i - t) / t if isinstance(i, (int, float)) and t else None
        sd = std.get(p)
        rows.append([p, num(i, "{:.5g}"), num(sd, "{:.2g}") if p in std else "fixed",
                     num(initial.get(p), "{:.5g}"), num(t, "{:.5g}"), pct(err)])
    fit = ident.get("fit_percent")
    w = ident.get("whiteness") or {}
    c = ident.get("cross_correlation") or {}

    def passed(test):
        if "passed" not in test:
            return "&ndash;"
        return (f'<span class="{"ok" if test["passed"] else "bad"}">'
                f'{"passed" if test["passed"] else "failed"}</span> '
                f'({esc(test.get("outside", "?"))} lags outside &plusmn;'
                f'{num(test.get("bound"), "{:.3g}")})')

    samples = ident.get("samples") or {}
    return (head
            + table(["parameter", "identified", "std", "initial guess",
                     "true plant (simulator.model)", "identified vs truth"], rows)
            + f"<p>{esc(samples.get('estimation', '?'))} estimation + "
              f"{esc(samples.get('validation', '?'))} validation samples at T = "
              f"{num(ident.get('sample_time'), '{:g}')} s, focus {esc(ident.get('focus', '?'))}; "
              f"validation fit {num(fit, '{:.2f}')} %; residual whiteness {passed(w)}; "
              f"input-residual correlation {passed(c)}. The LQG and the ILC of this run are "
              "designed on the identified model.</p>")


def section_lqg(design):
    if not design:
        return "<h2>LQG</h2><p class='bad'>flexarm-design failed; no design data.</p>"
    k = design["lqr_gain"]
    lk = design["kalman_gain"]
    rows = [["LQR gain K", ", ".join(f"{v:.6g}" for v in k)],
            ["reference gain nbar", f"{design['nbar']:.6g}"],
            ["Kalman predictor gain L", ", ".join(f"{v:.6g}" for v in lk)]]
    if "kalman_filter_gain" in design:
        rows.append(["Kalman filter gain M", ", ".join(f"{v:.6g}" for v in
                                                         design["kalman_filter_gain"])])
    out = ["<h2>LQG feedback</h2>", table(["", "value"], [[esc(a), esc(b)] for a, b in rows], 2)]
    out.append("<p>Closed-loop poles (separation: the regulator's eig(Ad &minus; Bd K) and the "
               "observer's eig(Ad &minus; L C)), in the z-plane:</p>")
    rows = ([["regulator"] + r for r in poles_rows(design["controller_poles"])]
            + [["observer"] + r for r in poles_rows(design["observer_poles"])])
    out.append(table(["", "Re z", "Im z", "|z|"], rows))
    return "\n".join(out)


def section_ilc(design):
    if not design:
        return ""
    ilc = design.get("ilc", {})
    rho_g = design.get("spectral_radius")
    norm2 = design.get("iteration_norm2")
    rho_e = design.get("spectral_radius_estimate_driven")
    rows = [["&lambda; (step weight)", num(ilc.get("lambda"), "{:.6g}")],
            ["&rho; (W<sub>u</sub> = &rho; I)", num(ilc.get("rho"), "{:.6g}")],
            ["W<sub>e</sub>", "I" if not ilc.get("we_windows") else
             f"{ilc['we_windows']} time windows (config)"],
            ["solver", esc(ilc.get("solver", "?"))],
            ["iterations (config)", esc(ilc.get("iterations", "?"))],
            ["spectral radius &rho;(Q(I &minus; L T<sub>u</sub>))", num(rho_g, "{:.6f}")],
            ["&Vert;Q(I &minus; L T<sub>u</sub>)&Vert;<sub>2</sub>", num(norm2, "{:.6f}")],
            ["spectral radius, ILC on the eq. (10) estimate", num(rho_e, "{:.6f}")]]
    ok = norm2 is not None and norm2 < 1.0
    cert = (f'<p>Convergence certificate (model = plant): &Vert;Q(I &minus; L T<sub>u</sub>)'
            f'&Vert;<sub>2</sub> = {num(norm2, "{:.6f}")} '
            f'<span class="{"ok" if ok else "bad"}">{"&lt; 1" if ok else "&ge; 1"}</span>: '
            + ("U<sub>k</sub> converges monotonically in the 2-norm." if ok else
               "no monotone convergence is certified.") + "</p>")
    return "<h2>ILC</h2>\n" + table(["", "value"], rows) + cert


def section_trials(run, trials):
    pts = {p["trial"]: p for p in run.plant_trials()}
    rows = []
    adjoint = any(t["purpose"] == "adjoint" for t in trials)
    for t in trials:
        p = pts.get(t["trial"], {})
        k = (f'{t["trial"]}: adjoint of {t["iteration"]}' if t["purpose"] == "adjoint" else
             f'{t["trial"]}: iteration {t["iteration"]}' if adjoint else str(t["iteration"]))
        rows.append([esc(k), esc(t["attempt"]), num(t["max_error_encoder"]),
                     num(t["max_error_estimate"]), num(t["rms_error_encoder"]),
                     num(t["rms_error_estimate"]), pct(t["ratio"]), esc(p.get("outcome", "?")),
                     esc(p.get("missed_commands", "?"))])
    return ("<h2>Trials</h2>\n"
            + table(["k", "attempt", "max|e| encoder [rad]", "max|e| estimate [rad]",
                     "rms encoder [rad]", "rms estimate [rad]", "ratio", "outcome",
                     "missed commands"], rows)
            + '<p class="note">Each trial\'s numbers come from its used attempt: the newest '
              'completed attempt with both its plant and estimate records, the one the learner '
              'used (see Attempts).'
            + (' The model_free law runs an adjoint trial after each learning trial (its '
               'input U<sub>i</sub> + &alpha; J E<sub>i</sub> measures Tu<sup>T</sup> '
               'E<sub>i</sub>); the learning iterations alone make the convergence figure and '
               'the headline.' if adjoint else '') + '</p>')


def section_attempts(run):
    """The attempts that were not used: aborted, replaced by a later attempt, incomplete."""
    others = run.attempts(used=False)
    head = "<h2>Attempts</h2>\n"
    if not others:
        return (head + "<p>No trial was repeated: every trial ran once, and its data is that "
                "attempt's.</p>")
    rows = [[str(a["trial"]), str(a["attempt"]), esc(a["status"]),
             esc(a["reason"]) if a["reason"] else "&ndash;"] for a in others]
    return (head + f"<p>{len(others)} attempt{'s' if len(others) != 1 else ''} not used (their "
            "rows stay in run.db, marked in its attempt table; the figures and the trial table "
            "use each trial's used attempt):</p>\n"
            + table(["trial", "attempt", "status", "reason"], rows, 4))


def stats_ms(values):
    if not values:
        return ["&ndash;"] * 4
    v = [x * 1e-6 for x in values]
    return [num(statistics.fmean(v), "{:.3f}"),
            num(statistics.pstdev(v) if len(v) > 1 else 0.0, "{:.3f}"),
            num(min(v), "{:.3f}"), num(max(v), "{:.3f}")]


def section_timing(run, summary):
    periods = []
    backfilled = 0
    for (tr,) in run.query("SELECT DISTINCT trial FROM sensor WHERE plant_id = ? AND trial >= 0 "
                           f"AND {USED}", (run.plant_id,)):
        rows = run.query("SELECT idx, stamp_ns FROM sensor WHERE plant_id = ? AND trial = ? "
                         f"AND {USED} ORDER BY idx", (run.plant_id, tr))
        # A row back-filled from PlantTrial (never received live) has no stamp (0).
        backfilled += sum(1 for _, st in rows if st == 0)
        periods += [b[1] - a[1] for a, b in zip(rows, rows[1:])
                    if a[1] and b[1] and b[0] == a[0] + 1]
    pts = [p for p in run.plant_trials() if p["outcome"] == "completed"]
    durations = [p["end_ns"] - p["start_ns"] for p in pts]
    gaps = [b["start_ns"] - a["end_ns"] for a, b in zip(pts, pts[1:])]
    missed = sum(p["missed_commands"] for p in run.plant_trials())  # ILC trials
    lost = run.query("SELECT COALESCE(SUM(missing), 0) FROM estimate_trial WHERE plant_id = ? "
                     f"AND trial >= 0 AND {USED}", (run.plant_id,))[0][0]
    rows = [["sample period (sensor stamps)"] + stats_ms(periods),
            ["trial, first to last sample"] + stats_ms(durations),
            ["between trials (reset, learning, start)"] + stats_ms(gaps)]
    clock = (summary or {}).get("clock", "?")
    out = ["<h2>Loop timing</h2>",
           f"<p>Clock: <b>{esc(clock)}</b> (T = {run.T * 1e3:.3g} ms; in lockstep the plant "
           "advances as soon as each command arrives, so the period is the loop's round trip, "
           "not T). Elapsed: "
           f"{num((summary or {}).get('elapsed_s'), '{:.2f}')} s; missed commands: "
           f"{missed}; samples the estimator missed live: {lost}; sensor samples the recorder "
           f"missed live (back-filled from the trial record): {backfilled}; restarts: "
           f"{esc((summary or {}).get('restarts', '?'))}.</p>",
           table(["", "mean [ms]", "std [ms]", "min [ms]", "max [ms]"], rows)]
    last = {}
    for role, rin, rej, rout, err in run.query(
            "SELECT role, messages_in, messages_rejected, messages_out, last_error FROM status "
            "WHERE plant_id = ? ORDER BY rowid", (run.plant_id,)):
        last[role] = [esc(role), str(rin), str(rej), str(rout), esc(err)]
    if last:
        out.append("<p>Service counters (last status of each):</p>")
        out.append(table(["service", "in", "rejected", "out", "last rejection"],
                         [last[k] for k in sorted(last)], 1))
    return "\n".join(out)


def section_provenance(run, summary):
    cfg = run.config_text().encode("utf-8")
    commit, dirty = git_state()
    rows = [["run folder", esc(run.folder)],
            ["started at", esc(run.meta.get("started_at", "?"))],
            ["report written", esc(datetime.datetime.now(datetime.timezone.utc)
                                   .strftime("%Y-%m-%dT%H:%M:%SZ"))],
            ["config", esc(run.meta.get("config_path", (summary or {}).get("config", "?")))],
            ["config sha256", f"<code>{hashlib.sha256(cfg).hexdigest()}</code>"],
            ["config the services ran with", esc(os.path.basename(run.design_config()))
             + (f" (sha256 <code>{sha256_file(run.design_config())}</code>)"
                if run.design_config() != run.path("config.yaml") else "")],
            ["simulator seed", esc(run.meta.get("seed", "?"))],
            ["DDS domain", esc(run.meta.get("domain", (summary or {}).get("domain_id", "?")))],
            ["flexarm-ilc", esc(project_version())],
            ["source commit", f"<code>{esc(commit)}</code>"
             + (" (with uncommitted changes)" if dirty else "")],
            ["Fast DDS (libfastrtps-dev)", esc(dpkg_version("libfastrtps-dev"))],
            ["Eigen (libeigen3-dev)", esc(dpkg_version("libeigen3-dev"))],
            ["compiler (g++)", esc(dpkg_version("g++"))],
            ["SQLite (schema " + esc(run.meta.get("schema_version", "?")) + ")",
             esc(dpkg_version("libsqlite3-dev"))],
            ["Python / matplotlib", esc(f"{platform.python_version()} / "
                                        f"{figures.matplotlib.__version__}")],
            ["host", esc(platform.platform())]]
    return "<h2>Provenance</h2>\n" + table(["", ""], rows, 2)


def section_rigs(run, summary):
    """The first rig's report of a lab: a line per rig, with the link to its own report."""
    rigs = (summary or {}).get("plants") or []
    if len(run.plant_ids) < 2 or run.plant_id != run.plant_ids[0] or not rigs:
        return ""
    rows = []
    for rig in rigs:
        p = rig.get("plant_id")
        link = ("this report" if p == run.plant_id else
                f'<a href="plants/{esc(p)}/report.html">plants/{esc(p)}/report.html</a>')
        rows.append([esc(p), str(len(rig.get("trials") or [])), pct(rig.get("final_ratio")),
                     esc(rig.get("restarts", "?")),
                     "yes" if rig.get("completed") else "<span class='bad'>no</span>", link])
    return ("<h2>Rigs</h2>\n<p>Every rig of the run, its own report (figures, tables, design) "
            "linked; the overview figure <code>fig_rigs_convergence.png</code> is above.</p>\n"
            + table(["plant", "trials", "final ratio", "restarts", "completed", "report"], rows))


def write_report(run):
    """Draws the figures and writes report.html of the run's rig (RUN/report.html for the
    first rig, RUN/plants/P/report.html for rig P). Returns (path, problems)."""
    results = figures.draw_all(run)
    problems = [f"{n}: {note}" for n, (p, note) in results.items()
                if p is None and not (n == "fig3_validation.png" and run.identification() is None)]
    design = None
    try:
        design = run.design()
    except RunError as e:
        problems.append(f"design: {e}")
    summary = run.summary()
    trials = run.trials()
    adjoint_trials = run.trials("adjoint")
    completed = (summary or {}).get("completed")
    title = f"flexarm-ilc run {os.path.basename(run.folder)}"
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{esc(title)}"
             f"</title><style>{CSS}</style></head><body>",
             f"<h1>{esc(title)}</h1>",
             f"<p>{len(trials)} trials recorded (k = 0 without ILC)"
             + (f" and {len(adjoint_trials)} adjoint trials (model_free: "
                f"{len(trials) + len(adjoint_trials)} trials used)" if adjoint_trials else "")
             + ", "
             + ("<span class='ok'>completed</span>" if completed else
                "<span class='bad'>not completed</span>" if summary else "no summary.json")
             + f"; N = {run.N} samples after t = 0 at T = {run.T:g} s; plant {run.plant_id}.</p>"]
    if problems:
        parts.append("<p class='bad'>Not everything could be drawn:</p><ul>"
                     + "".join(f"<li>{esc(p)}</li>" for p in problems) + "</ul>")
    parts.append(section_headline(run, design, trials))
    parts.append(section_figures(results))
    parts.append(section_rigs(run, summary))
    parts.append(section_trials(run, run.trials(None)))
    parts.append(section_attempts(run))
    parts.append(section_parameters(run, design))
    parts.append(section_lqg(design))
    parts.append(section_ilc(design))
    parts.append(section_timing(run, summary))
    parts.append("<h2>Configuration</h2>\n<pre>" + esc(run.config_text()) + "</pre>")
    if run.design_config() != run.path("config.yaml"):
        parts.append("<p>After the identification the services ran on "
                     "<code>config_identified.yaml</code>: this config with <code>model:</code> "
                     "the estimate and <code>simulator.model:</code> the true plant.</p>")
    parts.append(section_provenance(run, summary))
    parts.append("</body></html>\n")
    path = run.rig_path("report.html")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(parts))
    return path, problems


def main(argv=None):
    run = run_from_command_line("report", "Figures and report.html of one run.", argv)
    if run is None:
        return 2
    path, problems = write_report(run)
    print(f"report: {path} and {run.rig_path('figures')}/")
    for plant in run.plant_ids[1:]:  # a lab of several rigs: each rig's own report
        rig = run.for_rig(plant)
        rig_path, rig_problems = write_report(rig)
        problems += [f"plant {plant}: {p}" for p in rig_problems]
        print(f"report: {rig_path} and {rig.rig_path('figures')}/")
    for p in problems:
        print(f"report: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
