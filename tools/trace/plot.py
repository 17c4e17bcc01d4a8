#!/usr/bin/python3
"""A picture of one encounter from `cafarm trace --format json` (docs/trace.md),
like the thesis's Figure 6.19: plan view and altitude against time, the host
unequipped and equipped, the intruder true and as tracked, the span of the
alert, the closest point of approach, and, for a planning logic, the planned
trajectories with the protected volume (eq. 5.2.9-5.2.11) where each plan
comes closest to the predicted intruder.

  cafarm trace --sweep S --encounter I --condition C --logic L --format json --output t.json
  tools/trace/plot.py t.json --output encounter        # writes encounter.png and encounter.svg
"""
import argparse
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

FT = 0.3048


def load(path):
    try:
        with open(path) as f:
            trace = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"tools/trace/plot.py: cannot read {path}: {e}")
    for key in ("spec", "result", "equipped", "unequipped", "plans"):
        if key not in trace:
            sys.exit(f"tools/trace/plot.py: {path} has no '{key}': write it with "
                     "`cafarm trace --format json --run both`")
    return trace


def spans(times, flags):
    """(start, end) of each run of true flags."""
    out, start = [], None
    for t, f in zip(times, flags):
        if f and start is None:
            start = t
        if not f and start is not None:
            out.append((start, t))
            start = None
    if start is not None:
        out.append((start, times[-1]))
    return out


def closest_step(run):
    h = run["horizontal_separation_m"]
    return min(range(len(h)), key=h.__getitem__)


def plot(trace, stem):
    eq, un, spec, res = trace["equipped"], trace["unequipped"], trace["spec"], trace["result"]
    alt = lambda d: [-x / FT for x in d]  # noqa: E731  (altitude [ft] from NED down [m])
    fig, (plan, prof) = plt.subplots(1, 2, figsize=(13, 5.8), gridspec_kw={"width_ratios": [1, 1.25]})
    title = (f"encounter {spec['encounter_index']} (seed {spec['campaign_seed']}), {spec['condition']['name']}, "
             f"{spec['logic']}: {res['outcome']}, miss {res['min_horizontal_m'] / FT:.0f} ft / "
             f"{res['min_vertical_m'] / FT:.0f} ft")
    fig.suptitle(title, fontsize=11)

    # Plan view (x east, y north) [m].
    plan.plot(un["host_e_m"], un["host_n_m"], color="0.55", ls="--", lw=1.2, label="host, unequipped")
    plan.plot(eq["host_e_m"], eq["host_n_m"], color="tab:blue", lw=1.8, label="host, equipped")
    plan.plot(eq["intruder_e_m"], eq["intruder_n_m"], color="tab:red", lw=1.8, label="intruder, true")
    est_e = [e for e in eq["track_e_m"] if e is not None]
    est_n = [n for n in eq["track_n_m"] if n is not None]
    if est_e:
        plan.plot(est_e, est_n, ".", color="tab:red", ms=1.5, alpha=0.35, label="intruder, tracked")
    alert = [bool(a) for a in eq["alert"]]
    if any(alert):
        ae = [e if a else math.nan for e, a in zip(eq["host_e_m"], alert)]
        an = [n if a else math.nan for n, a in zip(eq["host_n_m"], alert)]
        plan.plot(ae, an, color="tab:orange", lw=4, alpha=0.45, label="alert")
    # Plans and their protected volume where each comes closest to the predicted intruder.
    end_s = eq["time_s"][-1]
    for i, p in enumerate(trace["plans"]):
        s = [x for x in p["samples"] if x["time_s"] <= end_s]  # the encounter window only
        if not s:
            continue
        plan.plot([x["host_m"][1] for x in s], [x["host_m"][0] for x in s], color="tab:green", lw=0.6,
                  alpha=0.35, label="plans" if i == 0 else None)
        k = min(range(len(s)), key=lambda j: math.dist(s[j]["host_m"][:2], s[j]["intruder_m"][:2]))
        c = s[k]["intruder_m"]
        plan.add_patch(Circle((c[1], c[0]), s[k]["volume_horizontal_m"], fill=False, color="tab:purple", lw=0.6,
                              alpha=0.5, label="protected volume (a)" if i == 0 else None))
    k = closest_step(eq)
    plan.plot([eq["host_e_m"][k], eq["intruder_e_m"][k]], [eq["host_n_m"][k], eq["intruder_n_m"][k]], "k-", lw=1)
    plan.plot([eq["host_e_m"][k]], [eq["host_n_m"][k]], "ko", ms=5, label=f"CPA, t = {eq['time_s'][k]:.1f} s")
    plan.plot([eq["intruder_e_m"][k]], [eq["intruder_n_m"][k]], "ko", ms=5)
    plan.set_xlabel("east [m]")
    plan.set_ylabel("north [m]")
    plan.set_aspect("equal", adjustable="datalim")
    plan.grid(alpha=0.3)
    plan.legend(fontsize=7, loc="best")
    plan.set_title("plan view", fontsize=10)

    # Altitude against time [ft].
    t = eq["time_s"]
    prof.plot(un["time_s"], alt(un["host_d_m"]), color="0.55", ls="--", lw=1.2, label="host, unequipped")
    prof.plot(t, alt(eq["host_d_m"]), color="tab:blue", lw=1.8, label="host, equipped")
    prof.plot(t, alt(eq["intruder_d_m"]), color="tab:red", lw=1.8, label="intruder, true")
    tt = [x for x, d in zip(t, eq["track_d_m"]) if d is not None]
    if tt:
        prof.plot(tt, alt([d for d in eq["track_d_m"] if d is not None]), ".", color="tab:red", ms=1.5, alpha=0.35,
                  label="intruder, tracked")
    for i, (a, b) in enumerate(spans(t, alert)):
        prof.axvspan(a, b, color="tab:orange", alpha=0.15, label="alert" if i == 0 else None)
    for i, p in enumerate(trace["plans"]):
        s = [x for x in p["samples"] if x["time_s"] <= end_s]
        if not s:
            continue
        prof.plot([x["time_s"] for x in s], alt([x["host_m"][2] for x in s]), color="tab:green", lw=0.6, alpha=0.35,
                  label="plans" if i == 0 else None)
        k2 = min(range(len(s)), key=lambda j: math.dist(s[j]["host_m"][:2], s[j]["intruder_m"][:2]))
        z = -s[k2]["intruder_m"][2] / FT
        b = s[k2]["volume_vertical_m"] / FT
        prof.plot([s[k2]["time_s"]] * 2, [z - b, z + b], color="tab:purple", lw=0.8, alpha=0.5,
                  label="protected volume (b)" if i == 0 else None)
    prof.axvline(t[k], color="k", lw=0.8, ls=":", label="CPA")
    prof.set_xlim(0.0, t[-1])
    prof.set_xlabel("time [s]")
    prof.set_ylabel("altitude [ft]")
    prof.grid(alpha=0.3)
    prof.legend(fontsize=7, loc="best")
    prof.set_title("altitude", fontsize=10)

    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{stem}.{ext}", dpi=200)  # print quality for the PNG (the SVG is vector)
    print(f"tools/trace/plot.py: wrote {stem}.png and {stem}.svg")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trace", help="cafarm trace --format json output")
    ap.add_argument("--output", default="encounter", help="file stem: writes STEM.png and STEM.svg")
    args = ap.parse_args()
    plot(load(args.trace), args.output)


if __name__ == "__main__":
    main()
