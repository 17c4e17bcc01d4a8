"""docs/reproduction.md's Tables 4.2, 4.5 and 6.3 as a test (issue 32, item 2).

Runs tools/reproduce.py itself (the code path that wrote the doc: `cafarm
simulate --sweep/--json` underneath) with the built binary, and requires what
it prints to be what the doc prints: every row of Tables 4.2 and 4.5 verbatim
(NMAC 1658, the manoeuvre rates, every outcome class cooperative and
non-cooperative), and Table 6.3's four NM counts, Pr(NM) and RR. So the doc and
the code cannot disagree: a change that moves a number fails here until the doc
is regenerated with `tools/reproduce.py --only 4.2 --only 4.5 --only 6.3` and the
new numbers are discussed in it.

    reproduction_tables_test.py CAFARM_BINARY

Time on 2 cores, alone: about 40 s (Table 4.2 2 s, 4.5 6 s, 6.3 30 s).
"""
import os
import re
import subprocess
import sys
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "reproduction.md").read_text()
CAFARM = os.environ.get("CAFARM_BINARY", str(ROOT / "build" / "bin" / "cafarm"))


def reproduce(*tables):
    args = [sys.executable, str(ROOT / "tools" / "reproduce.py"), "--cafarm", CAFARM, "--threads", "2"]
    for t in tables:
        args += ["--only", t]
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def table_rows(text, heading):
    """The '|' rows of the first table after the line starting with `heading`."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(heading))
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            rows.append(line)
        elif rows:
            break
    return rows


def cells(row):
    return [c.strip() for c in row.strip().strip("|").split("|")]


class Chapter4(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = reproduce("4.2", "4.5")

    def check_verbatim(self, heading, expected_rows):
        produced = table_rows(self.out, heading)
        documented = table_rows(DOC, heading)
        self.assertEqual(len(produced), expected_rows, self.out)
        self.assertEqual(produced, documented,
                         f"{heading}: tools/reproduce.py prints other numbers than docs/reproduction.md")

    def test_table_4_2_is_the_doc_s(self):
        self.check_verbatim("### Table 4.2", 2 + 10)
        rows = {cells(r)[0]: cells(r)[1] for r in table_rows(self.out, "### Table 4.2")[2:]}
        self.assertEqual(rows["NMAC (unequipped)"], "1658 (Pr 0.436)")

    def test_table_4_5_is_the_doc_s(self):
        self.check_verbatim("### Table 4.5", 2 + 16)
        rows = {cells(r)[0]: cells(r) for r in table_rows(self.out, "### Table 4.5")[2:]}
        # Every outcome class, cooperative (column 1) and non-cooperative (column 3).
        for label, coop, noncoop in (("correct rejection", 1661, 1689), ("correct detection", 1653, 1547),
                                     ("false alarm", 479, 451), ("missed detection", 0, 73),
                                     ("induced NMAC", 2, 2), ("late alert", 5, 38)):
            self.assertEqual(int(rows[label][1].split()[0]), coop, label)
            self.assertEqual(int(rows[label][3].split()[0]), noncoop, label)


class Chapter6(unittest.TestCase):
    def test_table_6_3_is_the_doc_s(self):
        produced = {cells(r)[0]: cells(r) for r in table_rows(reproduce("6.3"), "### Table 6.3")[2:]}
        documented = {cells(r)[0]: cells(r)[1:] for r in table_rows(DOC, "### Table 6.3")[2:]}
        # The doc's columns: Deliberative (2 Hz), Reactive (2 Hz), Reactive (10 Hz), Without.
        logics = ["CAS-30-500-TP", "CAS-30-500@2Hz", "CAS-30-500", "none"]
        self.assertEqual(sorted(produced), sorted(logics))
        self.assertEqual([produced[l][1] for l in logics], documented["NM, ours"])
        self.assertEqual([produced[l][1] for l in logics], ["54", "21", "18", "1658"])
        # Pr(NM) and RR: the doc rounds the reactive and unequipped intervals to fewer digits.
        for l, doc in zip(logics, documented["Pr(NM), ours"]):
            value = produced[l][3].split()[0]
            self.assertEqual(float(value), float(doc.split()[0]), l)
        for l, doc in zip(logics[:3], documented["RR, ours"][:3]):
            self.assertEqual(produced[l][4], doc, l)


if __name__ == "__main__":
    unittest.main()
