"""The estimator study (report §4, ref. [5]): runs flexarm-study-estimator and plots it.

    /usr/bin/python3 tools/report/study.py [--config FILE] [--iterations K] [--out DIR]
                                           [--bin-dir DIR]

writes DIR (default results/study-estimator-<timestamp>/): study.json (the tool's output),
fig_estimator_study.png (the estimate's rms error in trial 0 and the final ILC max error,
against the error in Ja_hat/k_hat for the eq. (10), Kalman and model-only estimators, and
against R2 of the Kalman estimator) and verdict.txt; prints the verdict. Exit status: the
tool's (0, 2 for a bad config or option, 1 on a failure).
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runio import run_json_tool  # noqa: E402

LABELS = {"accelerometer": "eq. (10)", "kalman": "Kalman (configured R2)",
          "model": "model only (R2 -> inf)"}


def plot(study, path):
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), dpi=100)
    (a_est, a_fin), (r_est, r_fin) = axes
    for est, cases in study["ja_k_sweep"].items():
        e = [100 * c["ja_over_k_error"] for c in cases]
        a_est.semilogy(e, [c["estimate_rms_error"][0] for c in cases], "o-", ms=3,
                       label=LABELS.get(est, est))
        a_fin.semilogy(e, [c["final_max_error"] for c in cases], "o-", ms=3,
                       label=LABELS.get(est, est))
        if est == "accelerometer" and "predicted_max_error" in cases[0]:
            a_fin.semilogy(e, [c["predicted_max_error"][-1] for c in cases], ":", color="C0",
                           label="eq. (10), linear noise-free prediction")
    for s in study["r2_sweep"]:
        label = f"Ja/k error {100 * s['ja_over_k_error']:+.0f} %"
        r2 = [c["R2"] for c in s["cases"]]
        r_est.loglog(r2, [c["estimate_rms_error"][0] for c in s["cases"]], "o-", ms=3,
                     label=label)
        r_fin.loglog(r2, [c["final_max_error"] for c in s["cases"]], "o-", ms=3, label=label)
    K = study["iterations"]
    a_est.set_title("estimate rms error, trial 0 (feedback only)", fontsize=10)
    a_fin.set_title(f"ILC max error after {K} iterations", fontsize=10)
    r_est.set_title("Kalman estimator: estimate rms error, trial 0", fontsize=10)
    r_fin.set_title(f"Kalman estimator: ILC max error after {K} iterations", fontsize=10)
    for a in (a_est, a_fin):
        a.set_xlabel(r"error in $\hat J_a / \hat k$ [%]")
    for a in (r_est, r_fin):
        a.set_xlabel("R2 [(rad/s$^2$)$^2$]")
        a.axvline(study["configured_R2"], color="gray", lw=0.8, ls="--")
    for a in (a_est, r_est):
        a.set_ylabel("rms(theta_a_hat - theta_a) [rad]")
    for a in (a_fin, r_fin):
        a.set_ylabel("max|r - theta_a| [rad]")
    for a in axes.flat:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7, loc="best")
    fig.suptitle("Estimator study on the simulated rig (true arm angle)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description="The estimator study, run and plotted.")
    ap.add_argument("--config", help="experiment YAML (default deploy/config/paper.yaml)")
    ap.add_argument("--iterations", type=int, help="learning trials per case")
    ap.add_argument("--out", help="output folder (default results/study-estimator-<time>)")
    ap.add_argument("--bin-dir", help="where flexarm-study-estimator is (default build/bin)")
    args = ap.parse_args(argv)
    extra = []
    if args.config:
        extra += ["--config", args.config]
    if args.iterations is not None:
        extra += ["--iterations", str(args.iterations)]
    status, study, out = run_json_tool(args.bin_dir, "flexarm-study-estimator", "study", args.out,
                                       "study-estimator", "study.json", extra)
    if status != 0:
        return status
    js = os.path.join(out, "study.json")
    png = os.path.join(out, "fig_estimator_study.png")
    plot(study, png)
    text = "\n".join([study["verdict"], study["verdict_kalman"], study["verdict_model"]])
    with open(os.path.join(out, "verdict.txt"), "w") as f:
        f.write(text + "\n")
    print(text)
    print(f"study: {js}, {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
