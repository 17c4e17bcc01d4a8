#!/usr/bin/python3
"""The thesis's figures and a self-contained HTML report of one campaign of a
cafarm store (docs/report.md). Reads the store directly (read-only) through
its views (docs/schema.md), draws with matplotlib.

  report.py figures --db F [--campaign N] --out DIR [--format png,svg] [--planner-cases CSV]
  report.py html    --db F [--campaign N] --out FILE [--provenance JSON] [--planner-cases CSV]

`cafarm report --html FILE` and `cafarm report --figures DIR` run this script
with the provenance (the cafarm build, the results digest) that cafarm computes.
Conditions and logics keep their sweep order; the latest campaign is the
default. Exit status 1 with a message on stderr when the store or the
campaign cannot be read.
"""
import argparse
import base64
import html
import io
import json
import math
import os
import sqlite3
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.transforms  # noqa: E402

# The thesis's error bars on the curves against the noise level (§4.4.2):
# the standard deviation of the metric over 4 random subsets of the
# encounter set (950 encounters each for the standard 3800). The partition is
# the campaign's (evaluation/subsets.hpp, from its seed): `cafarm report`
# passes it with --subsets; without it the figures have no SD bars.
SUBSETS = 4
OUTCOMES = ("CR", "CD", "FA", "MD", "IN", "LA")


class ReportError(Exception):
    pass


# ---------------------------------------------------------------- the store

def open_store(path):
    if not os.path.isfile(path):
        raise ReportError(f"{path}: no such store")
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    db.row_factory = sqlite3.Row
    version = db.execute("PRAGMA user_version").fetchone()[0]
    if version < 3:
        raise ReportError(f"{path}: schema version {version}; upgrade it first with: cafarm migrate --db {path}")
    return db


class Campaign:
    """Everything the figures and the report read of one campaign."""

    def __init__(self, db, campaign_id, subset_of=None):
        if campaign_id is None:
            row = db.execute("SELECT max(campaign_id) FROM campaigns").fetchone()
            if row[0] is None:
                raise ReportError("no campaign in this store")
            campaign_id = row[0]
        c = db.execute("SELECT * FROM campaigns WHERE campaign_id = ?", (campaign_id,)).fetchone()
        if c is None:
            raise ReportError(f"no campaign {campaign_id} in this store")
        self.id = campaign_id
        self.row = dict(c)
        self.conditions = [dict(r) for r in db.execute(
            "SELECT * FROM conditions WHERE campaign_id = ? ORDER BY condition_id", (campaign_id,))]
        self.logics = [r["name"] for r in db.execute(
            "SELECT name FROM logics WHERE campaign_id = ? ORDER BY logic_id", (campaign_id,))]
        # The metrics view is in sweep order (condition, then logic).
        self.metrics = [dict(r) for r in db.execute("SELECT * FROM metrics WHERE campaign_id = ?", (campaign_id,))]
        self.emergencies = [dict(r) for r in db.execute(
            "SELECT * FROM emergencies WHERE campaign_id = ?", (campaign_id,))]
        self.progress = dict(db.execute(
            "SELECT count(*) AS total, coalesce(sum(state = 'done'), 0) AS done, "
            "coalesce(sum(state = 'failed'), 0) AS failed FROM jobs WHERE campaign_id = ?", (campaign_id,)).fetchone())
        self.failed = [dict(r) for r in db.execute(
            "SELECT j.job, j.encounter_index, c.name AS condition, l.name AS logic, r.worker_id, r.error "
            "FROM jobs AS j JOIN conditions AS c USING (campaign_id, condition_id) "
            "JOIN logics AS l USING (campaign_id, logic_id) "
            "LEFT JOIN results AS r ON r.campaign_id = j.campaign_id AND r.job = j.job "
            "WHERE j.campaign_id = ? AND j.state = 'failed' ORDER BY j.job LIMIT 200", (campaign_id,))]
        self.has_subsets = subset_of is not None
        if subset_of is not None and len(subset_of) != self.row["encounter_count"]:
            raise ReportError(f"--subsets: {len(subset_of)} entries for {self.row['encounter_count']} encounters")
        self.subsets = self._subset_metrics(db, subset_of) if subset_of is not None else {}

    def _subset_metrics(self, db, subset_of):
        """{(condition, logic): {metric: [value per subset]}} over the subsets of the encounters."""
        db.execute("CREATE TEMP TABLE subset_of (encounter_index INTEGER PRIMARY KEY, subset INTEGER)")
        db.executemany("INSERT INTO subset_of VALUES (?, ?)", enumerate(subset_of))
        rows = db.execute(
            "SELECT c.name AS condition, l.name AS logic, s.subset AS subset, count(r.job) AS n, "
            "sum(r.outcome IN ('MD', 'IN', 'LA')) AS nmac, sum(r.outcome IN ('CD', 'FA', 'IN', 'LA')) AS alerts, "
            "sum(r.outcome IN ('CD', 'MD', 'LA')) AS necessary, sum(r.outcome IN ('FA', 'IN')) AS unnecessary, "
            "sum(r.alert AND r.conflicts > 1) AS sc, sum(r.alert AND r.clear_of_conflict) AS coc, "
            "sum(CASE WHEN r.alert THEN r.feedback_availability END) AS ava, "
            "sum(CASE WHEN r.alert THEN r.feedback_error END) AS err "
            "FROM jobs AS j JOIN subset_of AS s USING (encounter_index) "
            "JOIN conditions AS c USING (campaign_id, condition_id) JOIN logics AS l USING (campaign_id, logic_id) "
            "JOIN results AS r ON r.campaign_id = j.campaign_id AND r.job = j.job AND r.error IS NULL "
            "WHERE j.campaign_id = ? GROUP BY j.condition_id, j.logic_id, s.subset", (self.id,))
        out = {}
        for r in rows:
            d = out.setdefault((r["condition"], r["logic"]), {})

            def ratio(k, n):
                return k / n if n else None
            values = {
                "pr_nmac": ratio(r["nmac"], r["n"]), "rr": ratio(r["nmac"], r["necessary"]),
                "pr_ua": ratio(r["unnecessary"], r["alerts"]), "pr_sc": ratio(r["sc"], r["alerts"]),
                "pr_coc": ratio(r["coc"], r["alerts"]), "e_ava": ratio(r["ava"] or 0.0, r["alerts"]),
                "e_err": ratio(r["err"] or 0.0, r["alerts"]),
            }
            for k, v in values.items():
                if v is not None:
                    d.setdefault(k, []).append(v)
        return out

    def subset_sd(self, condition, logic, metric):
        """Sample standard deviation over the subsets (None with fewer than two)."""
        v = self.subsets.get((condition, logic), {}).get(metric, [])
        if len(v) < 2:
            return None
        mean = sum(v) / len(v)
        return math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1))

    def metric(self, condition, logic):
        for m in self.metrics:
            if m["condition"] == condition and m["logic"] == logic:
                return m
        return None


# ---------------------------------------------------------------- figures

def wrap(label, width=26):
    return "\n".join(textwrap.wrap(label, width)) or label


def bar_rows(campaign, include):
    """(condition, logic, metrics row) for the horizontal bar figures, in sweep order."""
    return [(m["condition"], m["logic"], m) for m in campaign.metrics if include(m)]


def horizontal_figure(rows, panels):
    height = max(2.5, 0.32 * len(rows) + 1.4)
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels + 2.5, height), sharey=True, squeeze=False)
    return fig, axes[0]


def label_rows(ax, rows):
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([wrap(f"{c} · {l}", 40) for c, l, _ in rows], fontsize=8)
    ax.set_ylim(len(rows) - 0.5, -0.5)  # the first row on top, no empty margins
    # A line between conditions.
    for i in range(1, len(rows)):
        if rows[i][0] != rows[i - 1][0]:
            ax.axhline(i - 0.5, color="0.7", linewidth=0.8)


def figure_composition(campaign):
    """NMACs split into missed detection, induced and unresolved (Figure 4.8
    style), the unequipped runs and the equipped logics each on a scale of
    their own (a few equipped NMACs beside a thousand unequipped ones would
    not show on one), every total with the Wilson 95 % interval of its count."""
    rows = bar_rows(campaign, lambda m: m["n"] > 0)
    if not rows:
        return None
    groups = [g for g in ([r for r in rows if r[1] == "none"], [r for r in rows if r[1] != "none"]) if g]
    height = sum(0.32 * len(g) + 1.1 for g in groups) + 0.6
    fig, axes = plt.subplots(len(groups), 1, figsize=(8.2, max(2.8, height)), squeeze=False,
                             gridspec_kw={"height_ratios": [len(g) + 2 for g in groups]})
    for ax, group in zip(axes[:, 0], groups):
        left = [0.0] * len(group)
        for key, name, colour in (("md", "missed detection (MD)", "#4c72b0"), ("in", "induced (IN)", "#dd8452"),
                                  ("la", "unresolved, late alert (LA)", "#c44e52")):
            values = [m[key] for _, _, m in group]
            ax.barh(range(len(group)), values, left=left, label=name, color=colour)
            left = [a + b for a, b in zip(left, values)]
        # The count's interval: N times the Wilson interval of Pr(NMAC).
        lo = [max(0.0, t - m["pr_nmac_ci95_lo"] * m["n"]) for t, (_, _, m) in zip(left, group)]
        hi = [max(0.0, m["pr_nmac_ci95_hi"] * m["n"] - t) for t, (_, _, m) in zip(left, group)]
        ax.errorbar(left, range(len(group)), xerr=[lo, hi], fmt="none", ecolor="0.15", capsize=3, linewidth=1)
        top = max([t + h for t, h in zip(left, hi)] + [1.0])
        for i, total in enumerate(left):
            ax.text(total + hi[i], i, f"  {total:g}", va="center", fontsize=8)
        ax.set_xlim(0, top * 1.18)
        label_rows(ax, group)
        unequipped = group[0][1] == "none"
        ax.set_xlabel("NMAC count (bars: Wilson 95 % interval of the count)")
        ax.set_title("unequipped runs (no logic)" if unequipped else "equipped runs: each logic's NMACs, own scale",
                     fontsize=10)
    fig.suptitle("NMAC composition by condition and logic")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    fig.tight_layout()
    return fig


def interval_errors(ms, key):
    """Error-bar lengths [below, above] of the Wilson intervals of the rows ms
    (never negative: a bound clamped to [0, 1] under a ratio above 1, as RR
    can be, gives no bar on that side)."""
    return [[max(0.0, m[key] - m[key + "_ci95_lo"]) for m in ms], [max(0.0, m[key + "_ci95_hi"] - m[key]) for m in ms]]


def figure_rates(campaign):
    """Pr(CoC) and Pr(SC) with Wilson 95 % intervals, for the rows that alerted."""
    rows = bar_rows(campaign, lambda m: m["alerts"] and m["pr_coc"] is not None)
    if not rows:
        return None
    fig, axes = horizontal_figure(rows, 2)
    for ax, key, title in ((axes[0], "pr_coc", "Pr(CoC): alerted runs cleared of conflict"),
                           (axes[1], "pr_sc", "Pr(SC): alerted runs with a secondary conflict")):
        ax.barh(range(len(rows)), [m[key] for _, _, m in rows], xerr=interval_errors([m for _, _, m in rows], key), color="#55a868",
                ecolor="0.2", capsize=2)
        # Scaled to the data (a Pr(SC) of 0.005 is a sliver on [0, 1]); never beyond 1.
        top = max([m[key + "_ci95_hi"] or 0.0 for _, _, m in rows] + [1e-3])
        ax.set_xlim(0, min(1.0, top * 1.15))
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("probability (Wilson 95 % interval)")
    label_rows(axes[0], rows)
    return fig


def figure_feedback(campaign):
    """E(ava) and E(err) of the alerted runs, with the SD over the subsets."""
    rows = bar_rows(campaign, lambda m: m["alerts"] and m["e_ava"] is not None)
    if not rows:
        return None
    fig, axes = horizontal_figure(rows, 2)
    for ax, key, title, unit in (
            (axes[0], "e_ava", "E(ava): feedback availability (eq. 4.3.1)",
             "share of the resolution's steps with the intruder in the FOR [-]"),
            (axes[1], "e_err", "E(err): feedback error (eq. 4.3.2-4.3.4)",
             "NRMSE [-]: RMS estimate error / range of the true state")):
        sds = [campaign.subset_sd(c, l, key) or 0.0 for c, l, _ in rows]
        ax.barh(range(len(rows)), [m[key] for _, _, m in rows], xerr=sds, color="#8172b2", ecolor="0.2", capsize=2)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(f"{unit}\nmean over alerted runs (bars: SD over {SUBSETS} subsets)" if campaign.has_subsets
                      else f"{unit}\nmean over alerted runs")
    axes[0].set_xlim(0, 1.05)
    label_rows(axes[0], rows)
    return fig


def parse_cas(logic):
    """(t s, d ft) of a reactive CAS-<t>-<d> name, else None."""
    parts = logic.split("-")
    if len(parts) != 3 or parts[0] != "CAS" or "@" in logic:
        return None
    try:
        return float(parts[1]), float(parts[2])
    except ValueError:
        return None


def grid(n, width=3):
    cols = min(width, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols + 2.8, 3.9 * rows), squeeze=False)
    flat = [a for row in axes for a in row]
    for a in flat[n:]:
        a.set_visible(False)
    return fig, flat[:n]


# Distinct markers and line styles per series, so that series with equal
# values stay apart in print and for colour-blind readers.
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "*")
LINESTYLES = ("-", "--", "-.", ":")


def series_label(members):
    """The legend text of a SOC series: its logics' full names, in the order
    the line joins them (a CAS-<t>-<d> family by d); members: {d: logic}."""
    return ", ".join(members[d] for d in sorted(members))


def figure_soc(campaign):
    """RR against Pr(UA) per condition (Figure 4.4), Wilson intervals on both axes;
    the CAS-<t>-<d> logics of one time threshold joined in order of d. Each
    series has its own marker and line style and is shifted by a few points on
    the page (not in the data), so that equal values do not hide each other."""
    logics = [l for l in campaign.logics if l != "none"]
    if len(logics) < 2:
        return None
    conditions = [c["name"] for c in campaign.conditions]
    fig, axes = grid(len(conditions))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles, members = {}, {}
    keys = list(dict.fromkeys(f"CAS-{parse_cas(l)[0]:g}-*" if parse_cas(l) else l for l in logics))
    for ax, condition in zip(axes, conditions):
        series = {}
        for logic in logics:
            m = campaign.metric(condition, logic)
            if m is None or m["rr"] is None or m["pr_ua"] is None:
                continue
            cas = parse_cas(logic)
            key = f"CAS-{cas[0]:g}-*" if cas else logic
            series.setdefault(key, []).append((cas[1] if cas else 0.0, m, logic))
        for key, points in series.items():
            i = keys.index(key)
            points.sort(key=lambda p: p[0])
            ms = [m for _, m, _ in points]
            shift = matplotlib.transforms.offset_copy(ax.transData, fig=fig, x=2.5 * (i - (len(keys) - 1) / 2),
                                                      units="points")
            h = ax.errorbar([m["pr_ua"] for m in ms], [m["rr"] for m in ms],
                            xerr=interval_errors(ms, "pr_ua"), yerr=interval_errors(ms, "rr"), transform=shift,
                            marker=MARKERS[i % len(MARKERS)], markersize=5, markerfacecolor="none", capsize=2,
                            linewidth=1, linestyle=LINESTYLES[i % len(LINESTYLES)], color=colours[i % len(colours)])
            handles.setdefault(key, h)
            members.setdefault(key, {}).update({d: logic for d, _, logic in points})
        ax.set_title(condition, fontsize=10)
        ax.set_xlabel("Pr(UA)")
        ax.set_ylabel("risk ratio RR")
        ax.grid(alpha=0.3)
    if not handles:
        plt.close(fig)
        return None
    fig.suptitle("System operating characteristic (RR against Pr(UA), Wilson 95 % intervals)")
    fig.legend(list(handles.values()), [wrap(series_label(members[k]), 34) for k in handles],
               loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False, fontsize=8)
    fig.tight_layout()
    return fig


NOISE_METRICS = (("pr_nmac", "Pr(NMAC)"), ("rr", "risk ratio RR"), ("pr_ua", "Pr(UA)"),
                 ("e_ava", "E(ava) [-], share of steps in the FOR"), ("e_err", "E(err) [-], NRMSE (eq. 4.3.2)"),
                 ("pr_sc", "Pr(SC)"), ("pr_coc", "Pr(CoC)"))


def figure_noise(campaign):
    """Every metric against the noise level (Figures 4.5-4.8, 6.10-6.12), one
    curve per logic and FOR setting, bars: SD over the subsets."""
    by_for = {}
    for c in campaign.conditions:
        by_for.setdefault(c["field_of_regard"], set()).add(c["noise_level"])
    if not any(len(levels) >= 2 for levels in by_for.values()):
        return None
    fig, axes = grid(len(NOISE_METRICS), 4)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles = {}
    for ax, (key, title) in zip(axes, NOISE_METRICS):
        for i, logic in enumerate(campaign.logics):
            if logic == "none" and key != "pr_nmac":  # the unequipped runs have only Pr(NMAC)
                continue
            for for_on, style in ((0, "-"), (1, "--")):
                conds = sorted((c for c in campaign.conditions if c["field_of_regard"] == for_on),
                               key=lambda c: c["noise_level"])
                if len(conds) < 2:
                    continue
                xs, ys, es = [], [], []
                for c in conds:
                    m = campaign.metric(c["name"], logic)
                    if m is None or m[key] is None:
                        continue
                    xs.append(c["noise_level"])
                    ys.append(m[key])
                    es.append(campaign.subset_sd(c["name"], logic, key) or 0.0)
                if len(xs) < 2:
                    continue
                label = f"{logic}, {'limited FOR' if for_on else 'no FOR limit'}"
                # A marker per logic (hollow), a line style per FOR setting: equal curves stay apart.
                h = ax.errorbar(xs, ys, yerr=es, linestyle=style, marker=MARKERS[i % len(MARKERS)], markersize=4,
                                markerfacecolor="none", capsize=2, linewidth=1, color=colours[i % len(colours)])
                handles.setdefault(label, h)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("tracker noise level")
        ax.grid(alpha=0.3)
    if not handles:
        plt.close(fig)
        return None
    fig.suptitle(f"Metrics against the noise level (bars: SD over {SUBSETS} random subsets of the encounters)"
                 if campaign.has_subsets else "Metrics against the noise level (no subsets given: no error bars)")
    fig.legend(list(handles.values()), [wrap(k, 34) for k in handles], loc="center left", bbox_to_anchor=(1.0, 0.5),
               frameon=False, fontsize=8)
    fig.tight_layout()
    return fig


def figure_planner(path):
    """The planner's histograms from `cafarm bench planner --per-case FILE` (Chapter 5)."""
    import csv
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ReportError(f"{path}: no planner cases")
    solvers = list(dict.fromkeys(r["solver"] for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for s in solvers:
        mine = [r for r in rows if r["solver"] == s]
        times = [max(float(r["wall_ms"]), 1e-3) for r in mine]
        lo, hi = math.log10(min(times)), math.log10(max(times)) + 1e-9
        bins = [10 ** (lo + (hi - lo) * k / 30) for k in range(31)]
        axes[0].hist(times, bins=bins, histtype="step", label=s)
        axes[1].hist([int(r["evaluations"]) for r in mine], bins=30, histtype="step", label=s)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("plan time [ms]")
    axes[1].set_xlabel("problem evaluations")
    classes = list(dict.fromkeys(r["class"] for r in rows))
    width = 0.8 / len(solvers)
    for i, s in enumerate(solvers):
        counts = [sum(1 for r in rows if r["solver"] == s and r["class"] == c) for c in classes]
        axes[2].bar([k + i * width for k in range(len(classes))], counts, width=width, label=s)
    axes[2].set_xticks([k + 0.4 - width / 2 for k in range(len(classes))])
    axes[2].set_xticklabels([wrap(c.replace("_", " "), 12) for c in classes], fontsize=8)
    axes[2].set_xlabel("result class")
    for ax in axes:
        ax.set_ylabel("cases")
    fig.suptitle("Trajectory planner over the case set (cafarm bench planner --per-case)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    fig.tight_layout()
    return fig


FIGURES = (
    ("nmac-composition", "NMAC composition: missed detections, induced NMACs and late alerts (Figure 4.8 style)",
     figure_composition),
    ("soc", "System operating characteristic per condition (Figure 4.4)", figure_soc),
    ("noise", "Metrics against the tracker noise level (Figures 4.5-4.8, 6.10-6.12)", figure_noise),
    ("feedback", "Feedback availability and error of the alerted runs (§4.3.2)", figure_feedback),
    ("coc-sc", "Clear of conflict and secondary conflicts (§4.3.2)", figure_rates),
)


def draw_all(campaign, planner_cases):
    """[(name, caption, figure)] of every figure the campaign supports."""
    out = []
    for name, caption, draw in FIGURES:
        fig = draw(campaign)
        if fig is not None:
            out.append((name, caption, fig))
    if planner_cases:
        out.append(("planner", "Trajectory planner: plan time, evaluations and result class (Chapter 5)",
                    figure_planner(planner_cases)))
    return out


# A journal's minimum for line art in raster form.
PNG_DPI = 200


def figure_bytes(fig, fmt):
    buf = io.BytesIO()
    # Metadata without dates, so the same store draws the same bytes.
    meta = {"Date": None} if fmt == "svg" else {}
    fig.savefig(buf, format=fmt, bbox_inches="tight", dpi=PNG_DPI, metadata=meta)
    return buf.getvalue()


# ---------------------------------------------------------------- HTML

STYLE = """
body { font-family: sans-serif; margin: 2em; color: #222; max-width: 1400px; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: right; white-space: nowrap; }
td.wrap { white-space: normal; } .scroll { overflow-x: auto; }
th { background: #f0f0f0; } td.text, th.text { text-align: left; }
td.null { color: #999; font-style: italic; } small { color: #555; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; } figcaption { font-size: 0.9em; color: #444; }
pre { background: #f7f7f7; padding: 1em; overflow-x: auto; font-size: 0.8em; }
.failed { color: #a00; font-weight: bold; }
#metric-table { font-size: 0.8em; } #metric-table th, #metric-table td { padding: 0.2em 0.35em; }
#metric-table small { font-size: 0.85em; }
#metric-table td.text { white-space: normal; overflow-wrap: anywhere; max-width: 11em; }
details summary { cursor: pointer; margin: 0.5em 0; }
"""

METRIC_COLUMNS = (("n", "N"), ("cr", "CR"), ("cd", "CD"), ("fa", "FA"), ("md", "MD"), ("in", "IN"), ("la", "LA"),
                  ("nmac", "NM"), ("nm_res", "NM_res"), ("rr", "RR"), ("pr_nmac", "Pr(NMAC)"), ("pr_ua", "Pr(UA)"),
                  ("pr_sc", "Pr(SC)"), ("pr_coc", "Pr(CoC)"), ("e_ava", "E(ava)"), ("e_err", "E(err)"))


def cell(value, klass=""):
    if value is None:
        return '<td class="null">NULL</td>'
    if isinstance(value, float):
        value = f"{value:.4f}"
    return f'<td class="{klass}">{html.escape(str(value))}</td>' if klass else f"<td>{html.escape(str(value))}</td>"


def interval_cell(m, key):
    v = m[key]
    lo, hi = m.get(key + "_ci95_lo"), m.get(key + "_ci95_hi")
    if v is None:
        return cell(None)
    return f'<td>{v:.4f}<br><small>[{lo:.4f}, {hi:.4f}]</small></td>' if lo is not None else cell(v)


def metric_table(campaign):
    head = "".join(f"<th>{html.escape(t)}</th>" for _, t in METRIC_COLUMNS)
    lines = [f'<div class="scroll"><table id="metric-table"><tr><th class="text">condition</th><th class="text">logic</th>{head}</tr>']
    for m in campaign.metrics:
        cells = [cell(m["condition"], "text"), cell(m["logic"], "text")]
        for key, _ in METRIC_COLUMNS:
            cells.append(interval_cell(m, key) if key + "_ci95_lo" in m else cell(m[key]))
        lines.append("<tr>" + "".join(cells) + "</tr>")
    lines.append("</table></div>")
    return "\n".join(lines)


def emergency_table(campaign):
    rows = [e for e in campaign.emergencies if e["n"]]
    if not rows:
        return "<p>No alerted run met an emergency condition.</p>"
    lines = ['<table id="emergency-table"><tr><th class="text">condition</th><th class="text">logic</th>'
             '<th class="text">emergency</th><th>N(E)</th><th>NM</th><th>Pr(NM | E) [95% CI]</th></tr>']
    for e in rows:
        lines.append("<tr>" + cell(e["condition"], "text") + cell(e["logic"], "text") + cell(e["emergency"], "text") +
                     cell(e["n"]) + cell(e["nmac"]) + interval_cell(e, "pr_nm_given_e") + "</tr>")
    lines.append("</table>")
    return "\n".join(lines)


def provenance_table(campaign, provenance):
    c = campaign.row
    p = campaign.progress
    state = "finished" if c["finished_at"] else "unfinished"
    items = [
        ("campaign", f"{campaign.id} ({c['name']})"), ("state", state),
        ("jobs", f"{p['total']} ({p['done']} done, {p['failed']} failed, {p['total'] - p['done'] - p['failed']} left)"),
        ("encounters", f"{c['encounter_count']} (seed {c['seed']}, step {c['step_s']:g} s)"),
        ("conditions", ", ".join(x["name"] for x in campaign.conditions)), ("logics", ", ".join(campaign.logics)),
        ("campaign token", c["token"]),
        ("results digest", provenance.get("digest") or
         ("NULL (campaign unfinished)" if not c["finished_at"] else "not computed here (cafarm report --html does)")),
        ("started", c["created_at"]), ("finished", c["finished_at"]),
        ("created by", f"cafarm {c['cafarm_version']}" if c.get("cafarm_version") else "NULL (a campaign made before schema 3)"),
        ("report written by", f"cafarm {provenance.get('build', 'unknown')}"),
        ("results rejected / duplicates", f"{c['rejected']} / {c['duplicates']}"),
    ]
    rows = "".join(f'<tr><th class="text">{html.escape(k)}</th>{cell(v, "text wrap")}</tr>' for k, v in items)
    return f'<table id="provenance">{rows}</table>'


def failed_section(campaign):
    p = campaign.progress
    if not p["failed"]:
        return "<p>No job failed.</p>"
    lines = [f'<p class="failed">{p["failed"]} jobs failed' +
             (" (the first 200 listed)" if p["failed"] > len(campaign.failed) else "") + ".</p>",
             '<table id="failed-jobs"><tr><th>job</th><th class="text">condition</th><th class="text">logic</th>'
             '<th>encounter</th><th class="text">worker</th><th class="text">error</th></tr>']
    for f in campaign.failed:
        error = (f["error"] or "")[:300]
        lines.append("<tr>" + cell(f["job"]) + cell(f["condition"], "text") + cell(f["logic"], "text") +
                     cell(f["encounter_index"]) + cell(f["worker_id"], "text") + cell(error, "text wrap") + "</tr>")
    lines.append("</table>")
    return "\n".join(lines)


def write_html(campaign, figures, provenance, out):
    c = campaign.row
    title = f"cafarm report: {c['name']} (campaign {campaign.id})"
    parts = [f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>',
             f"<style>{STYLE}</style></head><body>", f"<h1>{html.escape(title)}</h1>",
             "<h2>Provenance</h2>", provenance_table(campaign, provenance),
             "<h2>Metrics</h2>",
             "<p>Outcome counts (Table 4.1) and the thesis's metrics (§4.2.2, §4.3.2) with Wilson 95 % intervals; "
             "NULL where a metric has no denominator. The same numbers as <code>cafarm report</code> and the "
             "<code>metrics</code> view.</p>", metric_table(campaign), "<h2>Figures</h2>"]
    if not figures:
        parts.append("<p>This campaign's sweep supports no figure.</p>")
    for name, caption, fig in figures:
        data = base64.b64encode(figure_bytes(fig, "svg")).decode("ascii")
        parts.append(f'<figure id="figure-{name}"><img alt="{html.escape(caption)}" '
                     f'src="data:image/svg+xml;base64,{data}"><figcaption>{html.escape(caption)}</figcaption></figure>')
    # After the figures and folded: several rows per configuration would push them far down.
    parts += ["<h2>Emergencies (Tables 6.4-6.5)</h2>",
              f"<details><summary>Pr(NM | E) per emergency condition E ({len([e for e in campaign.emergencies if e['n']])} "
              "rows)</summary>", emergency_table(campaign), "</details>",
              "<h2>Failed jobs</h2>", failed_section(campaign),
              "<h2>Sweep</h2>", f"<pre>{html.escape(json.dumps(json.loads(c['sweep_json']), indent=2))}</pre>",
              "</body></html>\n"]
    tmp = out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(parts))
    os.replace(tmp, out)


# ---------------------------------------------------------------- main

def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    for name in ("figures", "html"):
        p = sub.add_parser(name)
        p.add_argument("--db", required=True)
        p.add_argument("--campaign", type=int)
        p.add_argument("--out", required=True)
        p.add_argument("--planner-cases", help="CSV of cafarm bench planner --per-case")
        p.add_argument("--subsets", help="JSON list: the subset of each encounter (cafarm report passes the campaign's)")
        if name == "figures":
            p.add_argument("--format", default="png,svg", help="comma-separated: png, svg")
        else:
            p.add_argument("--provenance", default="{}", help="JSON: build, digest")
    args = ap.parse_args(argv)
    try:
        subset_of = None
        if args.subsets:
            with open(args.subsets) as f:
                subset_of = json.load(f)
        campaign = Campaign(open_store(args.db), args.campaign, subset_of)
        figures = draw_all(campaign, args.planner_cases)
        if args.command == "figures":
            formats = [f.strip() for f in args.format.split(",") if f.strip()]
            bad = [f for f in formats if f not in ("png", "svg")]
            if bad or not formats:
                raise ReportError(f"--format {args.format}: allowed png, svg or both (png,svg)")
            os.makedirs(args.out, exist_ok=True)
            for name, _, fig in figures:
                for fmt in formats:
                    path = os.path.join(args.out, f"{name}.{fmt}")
                    with open(path, "wb") as f:
                        f.write(figure_bytes(fig, fmt))
                    print(f"wrote {path}")
            if not figures:
                print(f"campaign {campaign.id}: its sweep supports no figure")
        else:
            write_html(campaign, figures, json.loads(args.provenance), args.out)
            print(f"wrote {args.out}")
    except (ReportError, sqlite3.Error, OSError, ValueError) as e:
        print(f"report.py: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
