#!/usr/bin/env python3
"""Per-(seed, condition, logic) safety statistics of `cafarm simulate --results FILE`
job lines, for docs/deliberative.md (issue 9 measurements):

    cafarm simulate --sweep examples/deliberative/compare.toml --threads 2 --results r.jsonl
    tools/deliberative/stats.py r.jsonl [more.jsonl ...] > table.md

Columns: NMACs; RR = NM / NA with its Wilson 95% interval (as `cafarm report`);
alerts; Pr(UA) = (FA + IN) / alerts; NM_res = UN + IN (eq. 6.3.4: NMACs of alerted
runs: late alerts LA and induced IN); the NMACs split by the linear time to CPA at the
first alert (t_lin < 9 s, 9-15 s, >= 15 s); and, over the alerted runs with
t_lin >= 15 s ("timely" alerts), the 5th percentile and median of the horizontal and
vertical separation at the closest approach [ft]; the route deviation of the alerted runs
(how far the equipped host flew from its unequipped trajectory after the first alert,
the job lines' "route_deviation"): mean and 95th percentile of its per-run mean [m].
Then the targets: TPX against the 10 Hz reactive logic with the 2 Hz detection, and
TPX+detect10 against it at equal (10 Hz) detection, each with the paired comparison
on the same encounters (how many fail with one logic only, each way, and the two-sided
exact McNemar p of that split).
"""
import json
import sys
from collections import defaultdict
from math import comb
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from reproduce import wilson  # noqa: E402  (one Wilson interval for every table)

FT = 0.3048


def quantile(xs, q):
    if not xs:
        return None
    xs = sorted(xs)
    pos = q * (len(xs) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (pos - lo) * (xs[hi] - xs[lo])


def fmt(x, digits=0):
    return "NULL" if x is None else f"{x:.{digits}f}"


def main(paths):
    groups = defaultdict(list)
    order = []
    failed = 0
    for path in paths:
        with open(path) as f:
            for line in f:
                d = json.loads(line)
                if "error" in d:
                    failed += 1
                    continue
                s = d["spec"]
                key = (s["campaign_seed"], s["condition"]["name"], s["logic"])
                if key not in groups:
                    order.append(key)
                r = dict(d["result"])
                r["route_deviation"] = d.get("route_deviation")
                r["encounter_index"] = s["encounter_index"]
                groups[key].append(r)
    print("| seed | condition | logic | NM | RR [95% CI] | alerts | Pr(UA) | NM_res | NM t_lin<9 s | 9-15 s | >=15 s "
          "| timely: h-miss p5 / p50 [ft] | v-miss p5 / p50 [ft] | route dev. mean / p95 [m] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for key in order:
        rs = groups[key]
        na = sum(r["nmac_unequipped"] for r in rs)
        nm = sum(r["nmac"] for r in rs)
        alerts = sum(r["alert"] for r in rs)
        ua = sum(r["outcome"] in ("FA", "IN") for r in rs)
        nm_res = sum(r["outcome"] in ("LA", "IN") for r in rs)
        alerted_nm = [r for r in rs if r["alert"] and r["nmac"]]
        early = sum(r["first_alert_tcpa_s"] < 9 for r in alerted_nm)
        mid = sum(9 <= r["first_alert_tcpa_s"] < 15 for r in alerted_nm)
        late = sum(r["first_alert_tcpa_s"] >= 15 for r in alerted_nm)
        timely = [r for r in rs if r["alert"] and r["first_alert_tcpa_s"] >= 15]
        h = [r["min_horizontal_m"] / FT for r in timely]
        v = [r["min_vertical_m"] / FT for r in timely]
        dev = [r["route_deviation"]["mean_m"] for r in rs if r["alert"] and r.get("route_deviation")]
        dev_mean = sum(dev) / len(dev) if dev else None
        ci = wilson(nm, na)
        rr = f"{nm / na:.4f} [{ci[0]:.4f}, {ci[1]:.4f}]" if na else "NULL"
        pr_ua = f"{ua / alerts:.3f}" if alerts else "NULL"
        print(f"| {key[0]} | {key[1]} | {key[2]} | {nm} | {rr} | {alerts} | {pr_ua} | {nm_res} | {early} | {mid} | {late} "
              f"| {fmt(quantile(h, 0.05))} / {fmt(quantile(h, 0.5))} | {fmt(quantile(v, 0.05))} / {fmt(quantile(v, 0.5))} "
              f"| {fmt(dev_mean)} / {fmt(quantile(dev, 0.95))} |")
    targets(groups)
    targets(groups, improved="CAS-30-500-TPX+detect10", reactive_2="CAS-30-500")
    if failed:
        print(f"\n{failed} failed jobs left out", file=sys.stderr)
        return 3
    return 0


def targets(groups, improved="CAS-30-500-TPX", reactive_10="CAS-30-500", reactive_2="CAS-30-500@2Hz"):
    """Issue 9's targets, where the job lines hold the improved logic and both reactive ones:
    cooperative (and ideal) conditions: NM(improved) <= NM(reactive 10 Hz); non-cooperative:
    NM_res(improved) <= NM_res(reactive 10 Hz); always: alerts and Pr(UA) equal to those of
    `reactive_2` (the logic of the same detection: the 2 Hz reactive one for TPX, the 10 Hz
    one for TPX+detect10)."""
    rows = []
    for (seed, cond, logic), rs in groups.items():
        if logic != improved:
            continue
        r10 = groups.get((seed, cond, reactive_10))
        r2 = groups.get((seed, cond, reactive_2))
        if r10 is None or r2 is None:
            continue
        coop = not cond.startswith("non-cooperative")
        if coop:
            ours, theirs, what = sum(r["nmac"] for r in rs), sum(r["nmac"] for r in r10), "NM"
        else:
            res = lambda xs: sum(r["outcome"] in ("LA", "IN") for r in xs)
            ours, theirs, what = res(rs), res(r10), "NM_res"
        same_alerts = sum(r["alert"] for r in rs) == sum(r["alert"] for r in r2) and \
            sum(r["outcome"] in ("FA", "IN") for r in rs) == sum(r["outcome"] in ("FA", "IN") for r in r2)
        only_ours, only_theirs = discordant(rs, r10, coop)
        rows.append((seed, cond, what, ours, theirs, ours <= theirs, same_alerts, only_ours, only_theirs))
    if not rows:
        return
    print(f"\n| seed | condition | measure | {improved} | {reactive_10} | target met | alerts and UA as {reactive_2} "
          f"| fails only with {improved} / only with {reactive_10} | exact McNemar p |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed, cond, what, ours, theirs, met, same, only_ours, only_theirs in rows:
        print(f"| {seed} | {cond} | {what} | {ours} | {theirs} | {'yes' if met else 'NO'} | {'yes' if same else 'NO'} "
              f"| {only_ours} / {only_theirs} | {mcnemar_p(only_ours, only_theirs):.2f} |")


def failure(r, coop):
    """The target's failure of one run: an NMAC (cooperative), an NMAC after an alert (non-cooperative)."""
    return r["nmac"] if coop else r["outcome"] in ("LA", "IN")


def discordant(ours, theirs, coop):
    """The paired comparison on the same encounters (the same campaign seed): how many fail
    with one logic only, each way."""
    by_index = {r["encounter_index"]: failure(r, coop) for r in theirs}
    only_ours = sum(1 for r in ours if failure(r, coop) and not by_index[r["encounter_index"]])
    only_theirs = sum(1 for r in ours if not failure(r, coop) and by_index[r["encounter_index"]])
    return only_ours, only_theirs


def mcnemar_p(b, c):
    """Two-sided exact McNemar (sign) test of b against c discordant pairs: the probability,
    were both logics equally safe, of a split at least this uneven."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2 * tail)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1:]))
