#!/usr/bin/env python3
"""Runs the thesis's experiments in process and prints the side-by-side tables of
docs/reproduction.md (markdown) with 95% Wilson intervals.

    tools/reproduce.py [--cafarm build/bin/cafarm] [--threads 2] > /tmp/tables.md

Each experiment is one shipped sweep file (examples/thesis/); the thesis's
values are the published ones (thesis Tables 4.2, 4.5 and §4.4.2-4.4.3).
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

TABLE_4_2 = {  # thesis Table 4.2 (3800 encounters)
    "intruder": {"turning": 324, "horizontally_accelerating": 915, "vertically_accelerating": 3119, "manoeuvring": 3304},
    "host": {"turning": 260, "horizontally_accelerating": 1664, "vertically_accelerating": 2065, "manoeuvring": 2546},
}
TABLE_4_5 = {  # thesis Table 4.5, CAS-30-500 at noise level 1
    "cooperative-1": {"rr": 0.0211, "pr_nmac": 0.0089, "pr_ua": 0.2954, "nmac": 34, "necessary_alerts": 1615,
                      "alerts": 2292, "cr": 1508, "cd": 1585, "fa": 673, "md": 0, "in": 4, "la": 30},
    "non-cooperative-1": {"rr": 0.0656, "pr_nmac": 0.0279, "pr_ua": 0.2886, "nmac": 106, "necessary_alerts": 1615,
                          "alerts": 2197, "cr": 1551, "cd": 1513, "fa": 630, "md": 52, "in": 4, "la": 50},
}


TABLE_6_3 = {"CAS-30-500-TP": (27, 0.017), "CAS-30-500@2Hz": (54, 0.034), "CAS-30-500": (73, 0.045),
             "none": (1605, 1.0)}  # thesis Table 6.3: NM, RR
TABLE_7_2 = {  # thesis Table 7.2: RR (baseline 2 Hz, deliberative 2 Hz)
    "cooperative-1": (0.026, 0.015), "non-cooperative-1": (0.064, 0.062), "non-cooperative-1 without MD": (0.035, 0.033),
}


def wilson(k, n, z=1.959963984540054):
    if n == 0:
        return (0.0, 0.0)
    p = k / n
    z2n = z * z / n
    centre = (p + z2n / 2) / (1 + z2n)
    half = z * ((p * (1 - p) / n + z2n / (4 * n)) ** 0.5) / (1 + z2n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def run(cafarm, args):
    out = subprocess.run([cafarm, "simulate", *args, "--json"], check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(out.stdout)


def num(x, spec):
    """A metric as text: NULL where it has no denominator (cafarm writes null, never 0)."""
    return "NULL" if x is None else format(x, spec)


def ci(interval):
    """The [lo, hi] of a metric, (None, None) when it is null."""
    return (None, None) if interval is None else interval


def fmt_ci(lo, hi, digits=4):
    if lo is None or hi is None:
        return "[NULL]"
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]"


def table_4_2(cafarm, threads):
    d = run(cafarm, ["--encounters", "3800", "--seed", "1", "--logic", "none", "--threads", str(threads)])
    n = d["n"]
    print("### Table 4.2: the standard encounter set (3800 encounters, seed 1, no logic)\n")
    print("| statistic | ours | 95% CI of our rate | thesis |")
    print("|---|---|---|---|")
    for who in ("intruder", "host"):
        for key, label in (("turning", "turning"), ("horizontally_accelerating", "horizontally accelerating"),
                           ("vertically_accelerating", "vertically accelerating"), ("manoeuvring", "manoeuvring")):
            k = d[who][key]
            lo, hi = wilson(k, n)
            t = TABLE_4_2[who][key]
            print(f"| {who} {label} | {k} ({k / n:.1%}) | {fmt_ci(lo, hi, 3)} | {t} ({t / 3800:.1%}) |")
    k = d["both_not_manoeuvring"]
    lo, hi = wilson(k, n)
    print(f"| both not manoeuvring | {k} ({k / n:.1%}) | {fmt_ci(lo, hi, 3)} | 227 (6.0%) |")
    lo, hi = d["pr_nmac_ci95"]
    print(f"| NMAC (unequipped) | {d['nmac']} (Pr {num(d['pr_nmac'], '.3f')}) | {fmt_ci(lo, hi, 3)} | 1615 (0.425); Table 6.3: 1605 (0.422) |")
    print()


def table_4_5(cafarm, threads):
    d = run(cafarm, ["--sweep", "examples/thesis/table-4-5.toml", "--threads", str(threads)])
    rows = {r["condition"]: r for r in d["results"]}
    print("### Table 4.5: baseline CAS-30-500 at noise level 1 (3800 encounters, seed 1)\n")
    print("| metric | ours, cooperative | thesis | ours, non-cooperative | thesis |")
    print("|---|---|---|---|---|")
    for key, label in (("rr", "risk ratio"), ("pr_nmac", "NMAC rate"), ("pr_ua", "unnecessary alert rate")):
        cells = []
        for c in ("cooperative-1", "non-cooperative-1"):
            r = rows[c]
            lo, hi = ci(r[key + "_ci95"])
            cells += [f"{num(r[key], '.4f')} {fmt_ci(lo, hi)}", f"{TABLE_4_5[c][key]:.4f}"]
        print(f"| {label} | " + " | ".join(cells) + " |")
    for key, label in (("nmac", "NMAC"), ("necessary_alerts", "necessary alerts"), ("alerts", "issued alerts"),
                       ("cr", "correct rejection"), ("cd", "correct detection"), ("fa", "false alarm"),
                       ("md", "missed detection"), ("in", "induced NMAC"), ("la", "late alert")):
        cells = []
        for c in ("cooperative-1", "non-cooperative-1"):
            r = rows[c]
            lo, hi = wilson(r[key], r["n"])
            cells += [f"{r[key]} [{lo * r['n']:.0f}, {hi * r['n']:.0f}]", str(TABLE_4_5[c][key])]
        print(f"| {label} | " + " | ".join(cells) + " |")
    for key, label, thesis in (("e_ava", "E(lambda_ava)", ("1.0", "about 0.83")), ("e_err", "E(lambda_err)", ("-", "-")),
                               ("pr_sc", "Pr(SC)", ("-", "-")), ("pr_coc", "Pr(CoC)", ("-", "-"))):
        cells = []
        for c, t in zip(("cooperative-1", "non-cooperative-1"), thesis):
            cells += [num(rows[c][key], ".3f"), t]
        print(f"| {label} | " + " | ".join(cells) + " |")
    print("\n(Counts: the bracket is the Wilson 95% interval of the proportion, times N.)\n")


def soc(cafarm, threads):
    d = run(cafarm, ["--sweep", "examples/thesis/soc.toml", "--threads", str(threads)])
    print("### Figure 4.4: SOC operating points (RR against Pr(UA), 3800 encounters each)\n")
    conditions = []
    for r in d["results"]:
        if r["condition"] not in conditions:
            conditions.append(r["condition"])
    print("| logic | " + " | ".join(f"{c}: RR / Pr(UA)" for c in conditions) + " |")
    print("|---|" + "---|" * len(conditions))
    by = {(r["condition"], r["logic"]): r for r in d["results"]}
    logics = []
    for r in d["results"]:
        if r["logic"] not in logics:
            logics.append(r["logic"])
    for logic in logics:
        cells = []
        for c in conditions:
            r = by[(c, logic)]
            cells.append(f"{num(r['rr'], '.4f')} [{num(ci(r['rr_ci95'])[0], '.3f')}, {num(ci(r['rr_ci95'])[1], '.3f')}] / {num(r['pr_ua'], '.3f')}")
        print(f"| {logic} | " + " | ".join(cells) + " |")
    print()


def noise(cafarm, threads):
    d = run(cafarm, ["--sweep", "examples/thesis/noise-baseline.toml", "--threads", str(threads)])
    print("### Figures 4.5-4.8: CAS-30-500 against the noise level (mean, and the SD over 4 random subsets of 950)\n")
    print("| condition | Pr(NM) | Pr(UA) | MD | IN | LA | E(lambda_ava) | E(lambda_err) | Pr(CoC) | Pr(SC) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in d["results"]:
        s = r["subset_sd"]
        print(f"| {r['condition']} | {num(r['pr_nmac'], '.4f')} ± {num(s['pr_nmac'], '.4f')} | {num(r['pr_ua'], '.3f')} ± {num(s['pr_ua'], '.3f')} | "
              f"{r['md']} | {r['in']} | {r['la']} | {num(r['e_ava'], '.3f')} ± {num(s['e_ava'], '.3f')} | "
              f"{num(r['e_err'], '.3f')} ± {num(s['e_err'], '.3f')} | {num(r['pr_coc'], '.3f')} ± {num(s['pr_coc'], '.3f')} | {num(r['pr_sc'], '.4f')} ± {num(s['pr_sc'], '.4f')} |")
    print()


def table_6_3(cafarm, threads):
    d = run(cafarm, ["--sweep", "examples/thesis/table-6-3.toml", "--threads", str(threads)])
    print("### Table 6.3: ideal condition (3800 encounters, seed 1, noise 0, no FOR)\n")
    print("| logic | NM ours | NM thesis | Pr(NM) ours | RR ours | RR thesis | Pr(CoC) | Pr(SC) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in d["results"]:
        nm, rr = TABLE_6_3.get(r["logic"], ("-", "-"))
        print(f"| {r['logic']} | {r['nmac']} | {nm} | {num(r['pr_nmac'], '.2e')} {fmt_ci(*ci(r['pr_nmac_ci95']))} | "
              f"{num(r['rr'], '.3f')} {fmt_ci(*ci(r['rr_ci95']), 3)} | {rr} | {num(r['pr_coc'], '.3f')} | {num(r['pr_sc'], '.4f')} |")
    print()


def table_7_2(cafarm, threads):
    d = run(cafarm, ["--sweep", "examples/thesis/table-7-2.toml", "--threads", str(threads)])
    by = {(r["condition"], r["logic"]): r for r in d["results"]}
    print("### Table 7.2: risk ratio at noise level 1 (3800 encounters, seed 1)\n")
    print("| condition | baseline 2 Hz ours | thesis | deliberative 2 Hz ours | thesis |")
    print("|---|---|---|---|---|")
    for c in ("cooperative-1", "non-cooperative-1"):
        b, t = by[(c, "CAS-30-500@2Hz")], by[(c, "CAS-30-500-TP")]
        tb, tt = TABLE_7_2[c]
        print(f"| {c} | {num(b['rr'], '.4f')} {fmt_ci(*ci(b['rr_ci95']))} | {tb} | {num(t['rr'], '.4f')} {fmt_ci(*ci(t['rr_ci95']))} | {tt} |")
    c = "non-cooperative-1"
    b, t = by[(c, "CAS-30-500@2Hz")], by[(c, "CAS-30-500-TP")]
    tb, tt = TABLE_7_2[c + " without MD"]
    cells = []
    for r in (b, t):
        k, n = r["nm_res"], r["necessary_alerts"]
        cells.append(f"{k / n:.4f} {fmt_ci(*wilson(k, n))}")
    print(f"| {c} without MD (NM_res / NA) | {cells[0]} | {tb} | {cells[1]} | {tt} |")
    print()


def sensitivity(cafarm, threads):
    d = run(cafarm, ["--sweep", "examples/thesis/deliberative-sensitivity.toml", "--threads", str(threads)])
    print("### Figures 6.10-6.12: RR, Pr(UA) and NM_res against the noise level, with and without the FOR "
          "(mean ± SD over 4 random subsets of 950)\n")
    print("| condition | logic | RR | Pr(UA) | NM | NM_res | MD | E(lambda_ava) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in d["results"]:
        s = r["subset_sd"]
        print(f"| {r['condition']} | {r['logic']} | {num(r['rr'], '.4f')} ± {num(s['rr'], '.4f')} | {num(r['pr_ua'], '.3f')} ± {num(s['pr_ua'], '.3f')} | "
              f"{r['nmac']} | {r['nm_res']} | {r['md']} | {num(r['e_ava'], '.3f')} |")
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cafarm", default=str(ROOT / "build/bin/cafarm"))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--only", choices=["4.2", "4.5", "soc", "noise", "6.3", "7.2", "sensitivity"], action="append")
    a = parser.parse_args()
    parts = {"4.2": table_4_2, "4.5": table_4_5, "soc": soc, "noise": noise, "6.3": table_6_3, "7.2": table_7_2,
             "sensitivity": sensitivity}
    for name in a.only or ["4.2", "4.5", "soc", "noise", "6.3", "7.2", "sensitivity"]:
        parts[name](a.cafarm, a.threads)
        sys.stdout.flush()


if __name__ == "__main__":
    main()
