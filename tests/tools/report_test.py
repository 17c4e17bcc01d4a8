"""tools/report/report.py's own parts (issue 32, item 5), without a campaign:
the subsets' sample SD, the error bars under a ratio above 1, the reactive
logic names the SOC figure reads, the HTML cells (NULL, escaping, intervals),
the metric table's columns, and the refusals (no store, a store older than
version 3) with exit status 1. The e2e test FarmE2E.HtmlReportIsSelfContained...
draws every figure of real campaigns and opens the report in Chromium.
Also tools/trace/plot.py's helpers beyond trace_cli_test's smoke run."""
import contextlib
import io
import math
import sqlite3
import sys
import tempfile
import unittest
from pathlib import Path

TOOLS = Path(__file__).resolve().parents[2] / "tools"
sys.path.insert(0, str(TOOLS / "report"))
sys.path.insert(0, str(TOOLS / "trace"))
import plot  # noqa: E402
import report  # noqa: E402


class SubsetSd(unittest.TestCase):
    def campaign(self, values):
        c = report.Campaign.__new__(report.Campaign)  # no store: only what subset_sd reads
        c.subsets = {("c", "l"): {"rr": values}}
        return c

    def test_sample_standard_deviation(self):
        # 1, 2, 3, 4: mean 2.5, sum of squares 5, over n - 1 = 3.
        self.assertAlmostEqual(self.campaign([1.0, 2.0, 3.0, 4.0]).subset_sd("c", "l", "rr"), math.sqrt(5 / 3))
        self.assertEqual(self.campaign([0.5, 0.5]).subset_sd("c", "l", "rr"), 0.0)

    def test_none_with_fewer_than_two(self):
        self.assertIsNone(self.campaign([0.5]).subset_sd("c", "l", "rr"))
        self.assertIsNone(self.campaign([]).subset_sd("c", "other", "rr"))


class Figures(unittest.TestCase):
    def test_error_bars_never_negative_above_one(self):
        # RR 1.5 with its bounds clamped to [0, 1] (cafarm::wilson, k > n): no bar above.
        ms = [{"rr": 0.2, "rr_ci95_lo": 0.1, "rr_ci95_hi": 0.35}, {"rr": 1.5, "rr_ci95_lo": 0.0, "rr_ci95_hi": 1.0}]
        below, above = report.interval_errors(ms, "rr")
        self.assertEqual([round(x, 12) for x in below], [0.1, 1.5])
        self.assertEqual([round(x, 12) for x in above], [0.15, 0.0])

    def test_reactive_logic_names(self):
        self.assertEqual(report.parse_cas("CAS-30-500"), (30.0, 500.0))
        self.assertEqual(report.parse_cas("CAS-15-6560"), (15.0, 6560.0))
        for other in ("CAS-30-500@2Hz", "CAS-30-500-TP", "none", "CAS-x-500", "my-plugin"):
            self.assertIsNone(report.parse_cas(other), other)


class Html(unittest.TestCase):
    def test_cells(self):
        self.assertEqual(report.cell(None), '<td class="null">NULL</td>')
        self.assertEqual(report.cell(0.12345), "<td>0.1235</td>")
        self.assertEqual(report.cell(7), "<td>7</td>")
        self.assertEqual(report.cell("<b>&", "text"), '<td class="text">&lt;b&gt;&amp;</td>')
        m = {"rr": 0.25, "rr_ci95_lo": 0.125, "rr_ci95_hi": 0.5, "pr_sc": None, "pr_sc_ci95_lo": None}
        self.assertEqual(report.interval_cell(m, "rr"), "<td>0.2500<br><small>[0.1250, 0.5000]</small></td>")
        self.assertEqual(report.interval_cell(m, "pr_sc"), '<td class="null">NULL</td>')

    def test_metric_table_has_every_column_in_order(self):
        row = {"condition": "cooperative-1", "logic": "CAS-30-500"}
        for key, _ in report.METRIC_COLUMNS:
            row[key] = 1
        row.update({"rr": 0.5, "rr_ci95_lo": 0.25, "rr_ci95_hi": 0.75, "pr_coc": None})
        c = report.Campaign.__new__(report.Campaign)
        c.metrics = [row]
        table = report.metric_table(c)
        heads = [t for _, t in report.METRIC_COLUMNS]
        positions = [table.index(f"<th>{t}</th>") for t in heads]
        self.assertEqual(positions, sorted(positions))
        self.assertEqual(table.count("<tr>"), 2)
        self.assertIn("<td>0.5000<br><small>[0.2500, 0.7500]</small></td>", table)
        self.assertIn('<td class="null">NULL</td>', table)  # pr_coc


class Refusals(unittest.TestCase):
    def run_main(self, argv):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            status = report.main(argv)
        return status, err.getvalue()

    def test_no_store(self):
        status, err = self.run_main(["html", "--db", "/nonexistent/c.db", "--out", "/nonexistent/r.html"])
        self.assertEqual(status, 1)
        self.assertIn("/nonexistent/c.db: no such store", err)

    def test_a_store_older_than_version_3_names_the_upgrade(self):
        with tempfile.TemporaryDirectory() as tmp:
            db = str(Path(tmp) / "old.db")
            with sqlite3.connect(db) as h:
                h.execute("PRAGMA user_version = 2")
            status, err = self.run_main(["figures", "--db", db, "--out", tmp])
        self.assertEqual(status, 1)
        self.assertIn("schema version 2; upgrade it first with: cafarm migrate --db " + db, err)


class TracePlot(unittest.TestCase):
    def test_spans_of_true_flags(self):
        t = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
        self.assertEqual(plot.spans(t, [False, True, True, False, True, False]), [(0.1, 0.3), (0.4, 0.5)])
        self.assertEqual(plot.spans(t, [True] * 6), [(0.0, 0.5)])  # open at the end: closed there
        self.assertEqual(plot.spans(t, [False] * 6), [])

    def test_closest_step(self):
        self.assertEqual(plot.closest_step({"horizontal_separation_m": [900.0, 120.0, 30.0, 31.0, 400.0]}), 2)

    def test_a_trace_without_both_runs_is_refused_naming_the_key(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "t.json"
            path.write_text('{"spec": {}, "result": {}, "equipped": {}, "plans": []}')
            with self.assertRaises(SystemExit) as stop:
                plot.load(str(path))
        self.assertIn("has no 'unequipped'", str(stop.exception.code))
        self.assertIn("--run both", str(stop.exception.code))


if __name__ == "__main__":
    unittest.main()
