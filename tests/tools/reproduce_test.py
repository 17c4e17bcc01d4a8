"""tools/reproduce.py's own parts (issue 32, item 5): its Wilson interval against
cafarm's (tests/unit/evaluation/metrics_test.cpp's hand-computed values), NULL
for a metric without a denominator, and the rows it prints from a stand-in
`cafarm` whose JSON is known. (reproduction_tables_test.py runs it on the real
binary against docs/reproduction.md.)"""
import contextlib
import io
import json
import os
import stat
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
import reproduce  # noqa: E402


class Wilson(unittest.TestCase):
    def test_known_values(self):
        lo, hi = reproduce.wilson(34, 3800)  # Table 4.5's cooperative NMAC count
        self.assertAlmostEqual(lo, 0.0064100, places=6)
        self.assertAlmostEqual(hi, 0.0124766, places=6)
        self.assertEqual(reproduce.wilson(0, 10)[0], 0.0)
        self.assertAlmostEqual(reproduce.wilson(0, 10)[1], 0.27753, places=4)
        self.assertEqual(reproduce.wilson(0, 0), (0.0, 0.0))

    def test_all_of_n(self):
        z = 1.959963984540054
        lo, hi = reproduce.wilson(10, 10)
        self.assertAlmostEqual(lo, 10 / (10 + z * z), places=12)
        # 1 up to the last bit (0.9999999999999999 here), as in cafarm::wilson.
        self.assertLessEqual(hi, 1.0)
        self.assertAlmostEqual(hi, 1.0, places=15)


class Formatting(unittest.TestCase):
    def test_null_where_there_is_no_denominator(self):
        self.assertEqual(reproduce.num(None, ".4f"), "NULL")
        self.assertEqual(reproduce.num(0.0, ".4f"), "0.0000")
        self.assertEqual(reproduce.fmt_ci(None, None), "[NULL]")
        self.assertEqual(reproduce.fmt_ci(0.1, 0.25, 3), "[0.100, 0.250]")


def row(condition, **counts):
    n = 3800
    r = {"condition": condition, "logic": "CAS-30-500", "n": n}
    r.update(counts)
    r["nmac"] = r["md"] + r["in"] + r["la"]
    r["necessary_alerts"] = r["cd"] + r["md"] + r["la"]
    r["alerts"] = r["cd"] + r["fa"] + r["in"] + r["la"]
    for key, k, d in (("rr", r["nmac"], r["necessary_alerts"]), ("pr_nmac", r["nmac"], n),
                      ("pr_ua", r["fa"] + r["in"], r["alerts"])):
        r[key] = k / d
        r[key + "_ci95"] = list(reproduce.wilson(k, d))
    r.update({"e_ava": 1.0, "e_err": None, "pr_sc": 0.005, "pr_coc": 0.944})
    return r


class Table45(unittest.TestCase):
    def test_rows_from_a_stand_in_cafarm(self):
        # The thesis's own counts (Table 4.5) as the stand-in's output: the printed rates are the thesis's.
        output = {"results": [row("cooperative-1", cr=1508, cd=1585, fa=673, md=0, **{"in": 4}, la=30),
                              row("non-cooperative-1", cr=1551, cd=1513, fa=630, md=52, **{"in": 4}, la=50)]}
        with tempfile.TemporaryDirectory() as tmp:
            fake = Path(tmp) / "cafarm"
            data = Path(tmp) / "out.json"
            data.write_text(json.dumps(output))
            fake.write_text(f"#!/bin/sh\n# called as: cafarm simulate ARGS --json\ncat '{data}'\n")
            fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                reproduce.table_4_5(str(fake), 2)
        lines = out.getvalue().splitlines()
        self.assertIn("| NMAC | 34 [24, 47] | 34 | 106 [88, 128] | 106 |", lines)
        self.assertIn("| risk ratio | 0.0211 [0.0151, 0.0293] | 0.0211 | 0.0656 [0.0546, 0.0788] | 0.0656 |", lines)
        self.assertIn("| missed detection | 0 [0, 4] | 0 | 52 [40, 68] | 52 |", lines)
        self.assertIn("| E(lambda_err) | NULL | - | NULL | - |", lines)


if __name__ == "__main__":
    unittest.main()
