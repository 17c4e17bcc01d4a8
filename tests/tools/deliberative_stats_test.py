"""tools/deliberative/stats.py's paired comparison: the discordant pairs and the exact
McNemar p, against hand-counted cases."""
import sys
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools" / "deliberative"))
import stats  # noqa: E402


def run(index, nmac, outcome="CR"):
    return {"encounter_index": index, "nmac": nmac, "outcome": outcome}


class McNemar(unittest.TestCase):
    def test_no_discordant_pair_is_no_evidence(self):
        self.assertEqual(stats.mcnemar_p(0, 0), 1.0)
        self.assertEqual(stats.mcnemar_p(1, 1), 1.0)

    def test_hand_computed_tails(self):
        # 0 of 14 one way: 2 / 2^14.
        self.assertAlmostEqual(stats.mcnemar_p(0, 14), 2 / 2 ** 14)
        self.assertAlmostEqual(stats.mcnemar_p(14, 0), 2 / 2 ** 14)
        # 5 against 12: 2 (C(17,0) + ... + C(17,5)) / 2^17 = 2 x 9402 / 131072.
        self.assertAlmostEqual(stats.mcnemar_p(5, 12), 2 * 9402 / 2 ** 17)


class Discordant(unittest.TestCase):
    def test_cooperative_counts_nmacs_of_the_same_encounters(self):
        ours = [run(0, True), run(1, True), run(2, False), run(3, False)]
        theirs = [run(3, True), run(2, False), run(1, True), run(0, False)]  # any order
        self.assertEqual(stats.discordant(ours, theirs, coop=True), (1, 1))

    def test_non_cooperative_counts_only_nmacs_after_an_alert(self):
        ours = [run(0, True, "MD"), run(1, True, "LA"), run(2, True, "IN")]
        theirs = [run(0, False, "CR"), run(1, False, "CR"), run(2, True, "MD")]
        # A missed detection (MD) is the surveillance's, not the logic's: only 1 and 2 count.
        self.assertEqual(stats.discordant(ours, theirs, coop=False), (2, 0))


if __name__ == "__main__":
    unittest.main()
