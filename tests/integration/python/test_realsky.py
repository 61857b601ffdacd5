"""The Python module on the 29 real-sky photographs (STARTRACK_REALSKY_DIR, README there;
skips without them), label integration, with the 8-12 deg pattern database of the
wide_database fixture: 28 solve (hale_bopp.jpg, 15.5 deg, DEGRADED: its 21" residuals of an
uncalibrated lens), virgo.jpg (20.5 deg) is beyond the database, unsolved by both alike.

- solve_from_image on each file gives `startrack solve --json`'s solution: the same status,
  mode, stars, matches, RA/Dec/roll to the CLI's digits, the quaternion within its rounding.
- tetra3's keys mean what they mean in tetra3: RA/Dec within 60" of astrometry.net's centre
  (the README's right-from-wrong tolerance), Roll within 0.2 deg of cedar-solve's (tetra3's
  convention; the peers' rolls differ by up to ~0.1 deg on these uncalibrated lenses), FOV
  within 0.5% of cedar-solve's (its FOV is across the width, as ours here).
"""
import json
import os
import time
import unittest

import startrack
from startrack_test_support import (REALSKY_DIR, WIDE_DATABASE, angle_arcsec, assert_same_as_cli,
                                    cli_solve, wrapped_deg)

PEERS = os.path.join(REALSKY_DIR, "peers.jsonl")


@unittest.skipUnless(os.path.exists(PEERS), f"no real-sky data at {REALSKY_DIR}")
class RealSkyAsTheCli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(PEERS) as f:
            cls.peers = {json.loads(line)["file"]: json.loads(line) for line in f if line.strip()}
        cls.files = [os.path.join(REALSKY_DIR, name) for name in cls.peers]
        cls.cli, cls.cli_wall_s = cli_solve(cls.files, WIDE_DATABASE)
        db = startrack.Database(WIDE_DATABASE)
        cls.py, cls.py_wall_s = {}, {}
        for path in cls.files:
            t0 = time.monotonic()
            cls.py[path] = startrack.solve_from_image(path, db)
            cls.py_wall_s[path] = time.monotonic() - t0

    def test_same_solutions_as_the_cli(self):
        self.assertEqual(len(self.files), 29)
        solved = 0
        for path in self.files:
            assert_same_as_cli(self, self.py[path], self.cli[path], path)
            solved += self.py[path]["solved"]
        # All but virgo.jpg (accuracy_ident_realsky solves all 29 with an 8-32 deg database).
        self.assertEqual(solved, 28)
        self.assertFalse(self.py[os.path.join(REALSKY_DIR, "cedar_medium_fov/virgo.jpg")]["solved"])

    def test_tetra3_keys_against_the_peers(self):
        rows = []
        for name, peer in self.peers.items():
            py = self.py[os.path.join(REALSKY_DIR, name)]
            if not py["solved"]:
                continue
            a = peer["astrometry_net"]
            centre = angle_arcsec(py["RA"], py["Dec"], a["ra_deg"], a["dec_deg"])
            self.assertLess(centre, 60.0, name)
            c = peer["cedar_solve"]
            if not c["solved"]:
                continue
            roll = wrapped_deg(py["Roll"], c["roll_deg"])
            self.assertLess(abs(roll), 0.2, name)
            self.assertAlmostEqual(py["FOV"] / c["fov_deg"], 1.0, delta=0.005, msg=name)
            rows.append((name, centre, roll * 3600.0))
        print("\nimage  centre vs astrometry.net (\")  Roll - cedar-solve's (\")")
        for name, centre, roll in rows:
            print(f"{name:60s} {centre:7.1f} {roll:8.1f}")
        self.assertGreaterEqual(len(rows), 25)

    def test_timing(self):
        # Figures for the report (no assertion on speed): the CLI's own timers, the Python
        # call (file reading included), and the whole CLI process.
        cli_ms = sum(c["t_load_ms"] + c["t_extract_ms"] + c["t_solve_ms"] for c in self.cli.values())
        py_ms = sum(self.py_wall_s.values()) * 1e3
        py_inner_ms = sum(p["T_extract"] + p["T_solve"] for p in self.py.values())
        cli_inner_ms = sum(c["t_extract_ms"] + c["t_solve_ms"] for c in self.cli.values())
        print(f"\n29 images: Python T_extract + T_solve {py_inner_ms:.0f} ms, CLI t_extract + "
              f"t_solve {cli_inner_ms:.0f} ms; Python calls (file reading included) "
              f"{py_ms:.0f} ms, CLI load + extract + solve {cli_ms:.0f} ms, CLI process "
              f"{self.cli_wall_s * 1e3:.0f} ms")
        self.assertGreater(py_inner_ms, 0.0)


if __name__ == "__main__":
    unittest.main()
