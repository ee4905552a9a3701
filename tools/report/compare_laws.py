"""The comparison of the learning laws: runs flexarm-compare-laws and plots it.

    /usr/bin/python3 tools/report/compare_laws.py [--config FILE] [--laws LIST]
                                                  [--iterations K] [--scales LIST] [--json]
                                                  [--model-free-step BETA]
                                                  [--model-free-probe V]
                                                  [--out DIR] [--bin-dir DIR]

writes DIR (default results/compare-laws-<timestamp>/): compare_laws.json (the tool's output:
{"laws": [{"law", "converged", "iterations_to_converge", "final_ratio", "final_rms",
"max_abs_u", "trials_used", "clamped_learning", "mismatch": [{"scale", "final_ratio",
"converged"}], ...}]}),
fig_laws_convergence.png (max|e_k| against k per law) and fig_laws_mismatch.png (the final
ratio against the design model's Ja, k scale per law); prints the table, or with --json the
JSON alone. Exit status: the tool's (0, 2 for a bad config or option, 1 on a failure).
"""

import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runio import run_json_tool  # noqa: E402


def plot_convergence(result, path):
    fig, ax = plt.subplots(figsize=(7.5, 4.6), dpi=100)
    for law in result["laws"]:
        e = law["max_error"]
        ax.semilogy(range(len(e)), e, "o-", lw=1.2, ms=3,
                    label=f"{law['law']}: {100 * law['final_ratio']:.2f} % after {len(e) - 1}")
    ax.set_title("Learning laws on the simulated rig (same noise; true arm angle)", fontsize=11)
    ax.set_xlabel("iteration k")
    ax.set_ylabel(r"max$|e_k|$ [rad]")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def plot_mismatch(result, path):
    fig, ax = plt.subplots(figsize=(7.5, 4.6), dpi=100)
    for law in result["laws"]:
        pts = law["mismatch"]
        if not pts:
            continue
        line, = ax.semilogy([p["scale"] for p in pts], [p["final_ratio"] for p in pts], "o-",
                            lw=1.2, ms=4, label=law["law"])
        bad = [p for p in pts if not p["converged"]]
        if bad:
            ax.semilogy([p["scale"] for p in bad], [p["final_ratio"] for p in bad], "x",
                        color=line.get_color(), ms=9, mew=2)
    ax.axvline(1.0, color="gray", lw=0.8, ls="--")
    ax.set_title(f"Final ratio after {result['iterations']} trials against model error "
                 "(x: did not converge)", fontsize=11)
    ax.set_xlabel("design model's Ja and k, times (the rig keeps its own)")
    ax.set_ylabel(r"max$|e_K|$ / max$|e_0|$")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def table(result):
    scales = result["scales"]
    lines = [f"compare-laws: {result['iterations']} learning trials, same noise for every case "
             "(one process: the rig simulator and the law)",
             f"{'law':<13} {'converged':>9} {'iterations':>10} {'final ratio':>12} "
             f"{'final rms':>10} {'max|u| [V]':>10} {'trials':>6} {'clamped':>7}  " +
             "  ".join(f"x{s:<7g}" for s in scales)]
    for law in result["laws"]:
        it = law["iterations_to_converge"]
        lines.append(
            f"{law['law']:<13} {'yes' if law['converged'] else 'NO':>9} "
            f"{'-' if it is None else it:>10} {100 * law['final_ratio']:>11.3f}% "
            f"{law['final_rms']:>10.3e} {law['max_abs_u']:>10.3f} {law['trials_used']:>6} "
            f"{law.get('clamped_learning', 0):>7}  " +
            "  ".join(f"{100 * m['final_ratio']:>7.2f}%{' ' if m['converged'] else '!'}"[:9]
                      for m in law["mismatch"]))
    lines.append("x s: final ratio with the design model's Ja and k times s (!: did not "
                 "converge); the rig is simulator.model; clamped: samples of the learning "
                 "trials (and the adjoint trials) the controller's limits changed; trials: "
                 "model_free's adjoint trials included (2 K + 1)")
    if "model_free_step" in result:
        lines.append(f"model_free: step {result['model_free_step']:g} "
                     f"({result['model_free_step_source']}), probe "
                     f"{result['model_free_probe']:g} V")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description="The learning laws compared, run and plotted.")
    ap.add_argument("--config", help="experiment YAML (default deploy/config/paper.yaml)")
    ap.add_argument("--laws", help="comma-separated: norm_optimal, heuristic, gradient, "
                    "constrained, model_free (default: all)")
    ap.add_argument("--model-free-step", help="the model-free law's step (default: "
                    "ilc.model_free.step, else 1 / lambda_max of the design model)")
    ap.add_argument("--model-free-probe", help="the model-free law's probe [V] (default 0.5)")
    ap.add_argument("--iterations", type=int, help="learning trials per case")
    ap.add_argument("--scales", help="comma-separated design-model scales of Ja and k")
    ap.add_argument("--json", action="store_true", help="print the JSON alone")
    ap.add_argument("--out", help="output folder (default results/compare-laws-<time>)")
    ap.add_argument("--bin-dir", help="where flexarm-compare-laws is (default build/bin)")
    args = ap.parse_args(argv)
    extra = []
    for flag, value in (("--config", args.config), ("--laws", args.laws),
                        ("--scales", args.scales), ("--model-free-step", args.model_free_step),
                        ("--model-free-probe", args.model_free_probe)):
        if value:
            extra += [flag, value]
    if args.iterations is not None:
        extra += ["--iterations", str(args.iterations)]
    status, result, out = run_json_tool(args.bin_dir, "flexarm-compare-laws", "compare-laws",
                                        args.out, "compare-laws", "compare_laws.json", extra)
    if status != 0:
        return status
    js = os.path.join(out, "compare_laws.json")
    conv = os.path.join(out, "fig_laws_convergence.png")
    mism = os.path.join(out, "fig_laws_mismatch.png")
    plot_convergence(result, conv)
    plot_mismatch(result, mism)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(table(result))
    print(f"compare-laws: {js}, {conv}, {mism}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
