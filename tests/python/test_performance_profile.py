#!/usr/bin/env python3
"""Unit tests of scripts/plot_results.py's performance profile.

The expected fractions were computed by hand; see the tables in each test.
Needs only the Python standard library (plot_results imports matplotlib
and numpy lazily, in the plotting functions).
"""

import math
import os
import sys
import unittest

SCRIPTS = os.environ.get(
    "CERES_ASKER_SCRIPTS_DIR",
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
sys.path.insert(0, SCRIPTS)

import plot_results  # noqa: E402


class PerformanceProfileTest(unittest.TestCase):

    # Three instances x three methods. Ratios to the best value per instance:
    #
    #              a      b      c
    #   A (best 10)  1.0    1.0    1.2     a and b tie for the best
    #   B (best 20)  1.0    1.5    2.0
    #   C (best 5)   1.0    1.2    1.1
    #
    # a is best (or tied) everywhere.
    TABLE = {
        "A": {"a": 10.0, "b": 10.0, "c": 12.0},
        "B": {"a": 20.0, "b": 30.0, "c": 40.0},
        "C": {"a": 5.0, "b": 6.0, "c": 5.5},
    }
    TAUS = [1.0, 1.05, 1.1, 1.2, 1.4, 1.5, 1.9, 2.0, 3.0]
    EXPECTED = {
        #     1.0   1.05  1.1   1.2   1.4   1.5   1.9   2.0   3.0
        "a": [3,    3,    3,    3,    3,    3,    3,    3,    3],
        "b": [1,    1,    1,    2,    2,    3,    3,    3,    3],
        "c": [0,    0,    1,    2,    2,    2,    2,    3,    3],
    }

    def assertProfile(self, profile, expected_counts, n):
        self.assertEqual(list(profile), list(expected_counts))
        for method, counts in expected_counts.items():
            self.assertEqual(len(profile[method]), len(counts), method)
            for got, count in zip(profile[method], counts):
                self.assertAlmostEqual(got, count / n, places=12, msg=method)

    def test_hand_computed_table(self):
        profile = plot_results.performance_profile(self.TABLE, self.TAUS)
        self.assertProfile(profile, self.EXPECTED, 3)

    def test_ratios(self):
        ratios = plot_results.performance_ratios(self.TABLE)
        self.assertEqual(ratios["A"], {"a": 1.0, "b": 1.0, "c": 1.2})
        self.assertEqual(ratios["B"], {"a": 1.0, "b": 1.5, "c": 2.0})
        self.assertAlmostEqual(ratios["C"]["b"], 1.2)
        self.assertAlmostEqual(ratios["C"]["c"], 1.1)

    def test_method_best_everywhere_is_one_at_tau_one(self):
        profile = plot_results.performance_profile(self.TABLE, [1.0])
        self.assertEqual(profile["a"], [1.0])
        # At τ = 1 the fractions count the instances where a method is best
        # or tied for best; with ties they can add up to more than 1.
        self.assertAlmostEqual(sum(p[0] for p in profile.values()), 4 / 3)

    def test_all_tied(self):
        table = {"A": {"a": 7.0, "b": 7.0}, "B": {"a": 3.0, "b": 3.0}}
        profile = plot_results.performance_profile(table, [1.0, 2.0])
        self.assertEqual(profile, {"a": [1.0, 1.0], "b": [1.0, 1.0]})

    def test_profiles_are_non_decreasing_and_end_at_one(self):
        taus = [1.0 + 0.01 * k for k in range(200)]
        profile = plot_results.performance_profile(self.TABLE, taus)
        for method, fractions in profile.items():
            self.assertEqual(fractions, sorted(fractions), method)
            self.assertEqual(fractions[-1], 1.0, method)

    def test_missing_and_non_finite_values_never_count(self):
        # b has no value on B and NaN on C; c is inf on A.
        table = {
            "A": {"a": 2.0, "b": 1.0, "c": math.inf},
            "B": {"a": 4.0, "c": 4.0},
            "C": {"a": 1.0, "b": math.nan, "c": 3.0},
        }
        profile = plot_results.performance_profile(table, [1.0, 2.0, 3.0, 100.0])
        #            1.0  2.0  3.0  100
        # a: ratios  2,   1,   1    -> 2/3 at 1, 1 from 2 on
        # b: ratios  1,   inf, inf  -> 1/3 throughout
        # c: ratios  inf, 1,   3    -> 1/3 at 1 and 2, 2/3 from 3 on
        self.assertProfile(profile, {"a": [2, 3, 3, 3], "b": [1, 1, 1, 1],
                                     "c": [1, 1, 2, 2]}, 3)

    def test_zero_best_value(self):
        table = {"A": {"a": 0.0, "b": 1e-9}, "B": {"a": 2.0, "b": 1.0}}
        profile = plot_results.performance_profile(table, [1.0, 2.0, 1e12])
        self.assertProfile(profile, {"a": [1, 2, 2], "b": [1, 1, 1]}, 2)

    def test_instance_without_any_finite_value_is_left_out(self):
        table = {"A": {"a": 1.0, "b": 2.0}, "B": {"a": math.nan, "b": math.inf}}
        profile = plot_results.performance_profile(table, [1.0, 2.0])
        self.assertEqual(profile, {"a": [1.0, 1.0], "b": [0.0, 1.0]})

    def test_empty_table(self):
        self.assertEqual(plot_results.performance_profile({}, [1.0, 2.0]), {})

    def test_negative_value_is_an_error(self):
        with self.assertRaises(ValueError):
            plot_results.performance_profile({"A": {"a": -1.0, "b": 1.0}}, [1.0])

    def test_table_of_summary_rows(self):
        rows = [
            {"instance": "A", "method": "a", "best_cost": 1.0},
            {"instance": "A", "method": "b", "best_cost": 2.0},
            {"instance": "B", "method": "a", "best_cost": 3.0},
        ]
        self.assertEqual(plot_results.table_of(rows, "best_cost"),
                         {"A": {"a": 1.0, "b": 2.0}, "B": {"a": 3.0}})


if __name__ == "__main__":
    unittest.main(verbosity=2)
