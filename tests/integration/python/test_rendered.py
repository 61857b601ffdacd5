"""The Python module on rendered frames (label integration; fixtures catalog_file and
wide_database: the catalog and the 8-12 deg pattern database of tests/integration/daemon).

1. Frames of the 10 deg sensor (config/sensors/wide-10deg.yaml, with its distortion and
   mounting error) rendered by `startrack simulate`: solve_from_image on the file, and on its
   pixels as a numpy array, gives the solution `startrack solve --json` gives.
2. solve_from_centroids on tetra3-style input: the rendered truth's star positions as (y, x)
   from the image corner, with 0.1 px Gaussian noise, on an ideal sensor (no distortion,
   nominal mounting): the attitude equals the truth within 4 sigma of the solution's own
   uncertainty, the matched stars are the truth's, and matched_centroids come back as given.
"""
import math
import os
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

import startrack
from startrack_test_support import (SOURCE_DIR, WIDE_DATABASE, angle_arcsec, assert_same_as_cli,
                                    cli_solve, simulate, wrapped_deg)

# (RA, Dec, roll) deg and the time (DATE-OBS in the FITS file; None: no time keyword).
POINTINGS = [(83.8, -5.4, 30.0, "2026-12-13T20:00:00Z"), (201.3, 54.9, 200.0, "2027-03-01T02:30:00Z"),
             (10.7, 41.3, 95.0, None)]


class RenderedFramesAsTheCli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory(prefix="startrack-python-rendered-")
        sensor = os.path.join(SOURCE_DIR, "config/sensors/wide-10deg.yaml")
        cls.frames = []
        for k, (ra, dec, roll, utc) in enumerate(POINTINGS):
            out = os.path.join(cls.dir.name, f"p{k}")
            cls.frames.append(simulate(out, sensor, ra, dec, roll, 11 + k,
                                       *(["--time", utc] if utc else [])))
        cls.cli, cls.cli_wall_s = cli_solve([f for f, _ in cls.frames], WIDE_DATABASE)
        cls.db = startrack.Database(WIDE_DATABASE)

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_file_input(self):
        for path, truth in self.frames:
            py = startrack.solve_from_image(path, self.db)
            cli = self.cli[path]
            self.assertTrue(cli["solved"], cli)
            assert_same_as_cli(self, py, cli, path)
            # The FITS keywords gave the time (when there), as they gave it to the CLI.
            self.assertEqual(py.get("time_source"), cli.get("time_source"))
            self.assertEqual(py["true_attitude"], "utc" in truth)
            # And it is right: within 2' of the truth (uncalibrated: the 60"/30" mounting
            # tilt of the sensor file is in the solution).
            p = truth["pointing"]
            self.assertLess(angle_arcsec(py["ra_deg"], py["dec_deg"], p["ra_deg"], p["dec_deg"]),
                            120.0)

    def test_array_input(self):
        # The same pixels as an array (no header, so no time): the identification and the
        # catalog-frame attitude are those of the file with its time.
        for path, truth in self.frames:
            pixels = startrack.read_image(path)
            self.assertEqual(pixels.dtype, np.uint16)
            py = startrack.solve_from_image(pixels, self.db, return_matches=True)
            cli = self.cli[path]
            self.assertEqual(py["stars"], cli["stars"])
            self.assertEqual(py["Matches"], cli["matched"])
            self.assertFalse(py["true_attitude"])  # no time: the catalog frame
            self.assertAlmostEqual(py["RA"], cli.get("ra_catalog_deg", cli["ra_deg"]), delta=1e-7)
            self.assertAlmostEqual(py["Dec"], cli.get("dec_catalog_deg", cli["dec_deg"]), delta=1e-7)
            self.assertEqual(py["matched_centroids"].shape, (cli["matched"], 2))
            self.assertEqual(py["matched_stars"].shape, (cli["matched"], 3))

    def test_the_docs_example_runs(self):
        # docs/examples/solve_and_monitor.py (docs/python.md) on a rendered frame.
        path, _ = self.frames[0]
        run = subprocess.run(
            [sys.executable, os.path.join(SOURCE_DIR, "docs/examples/solve_and_monitor.py"), path,
             "--db", WIDE_DATABASE, "--monitor-s", "0"],
            capture_output=True, text=True, timeout=120)
        self.assertEqual(run.returncode, 0, run.stderr)
        lines = run.stdout.splitlines()
        self.assertTrue(lines[0].startswith("RA "), run.stdout)
        self.assertTrue(any(line.startswith("from ") and ": valid" in line for line in lines),
                        run.stdout)

    def test_timing(self):
        # Figures for the report: one solve from Python vs the CLI's own timers.
        path, _ = self.frames[0]
        t0 = time.monotonic()
        py = startrack.solve_from_image(path, self.db)
        wall_ms = (time.monotonic() - t0) * 1e3
        cli = self.cli[path]
        print(f"\n{os.path.basename(os.path.dirname(path))}: Python T_extract {py['T_extract']:.1f} "
              f"+ T_solve {py['T_solve']:.1f} ms (call {wall_ms:.1f} ms incl. file); CLI "
              f"t_extract {cli['t_extract_ms']:.1f} + t_solve {cli['t_solve_ms']:.1f} ms; CLI "
              f"process for {len(self.frames)} frames {self.cli_wall_s * 1e3:.0f} ms")
        self.assertGreater(py["T_solve"], 0.0)


def ideal_sensor_file(directory):
    """config/sensors/wide-10deg.yaml without its true_model: no distortion, nominal mounting."""
    with open(os.path.join(SOURCE_DIR, "config/sensors/wide-10deg.yaml")) as f:
        text = f.read()
    path = os.path.join(directory, "ideal-10deg.yaml")
    with open(path, "w") as out:
        out.write(text.split("true_model:")[0])
    return path


class SolveFromTetra3Centroids(unittest.TestCase):
    NOISE_PX = 0.1

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory(prefix="startrack-python-centroids-")
        cls.path, cls.truth = simulate(os.path.join(cls.dir.name, "f"),
                                       ideal_sensor_file(cls.dir.name), 150.2, 23.5, 310.0, 3,
                                       "--time", "2026-12-13T20:00:00Z")
        cls.db = startrack.Database(WIDE_DATABASE)
        stars = [s for s in cls.truth["stars"] if s["on_detector"] and s["rendered"]]
        stars = stars[:40]  # bright first, as tetra3 orders its centroids
        rng = np.random.default_rng(17)
        # tetra3: (y, x) from the top-left corner of the image, a pixel centre at +0.5.
        exact = np.array([[s["y_px"] + 0.5, s["x_px"] + 0.5] for s in stars])
        cls.centroids = exact + rng.normal(0.0, cls.NOISE_PX, exact.shape)
        cls.ids = [s["id"] for s in stars]
        cls.size = (cls.truth["sensor"]["height_px"], cls.truth["sensor"]["width_px"])

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def solve(self, **kwargs):
        return startrack.solve_from_centroids(self.centroids, self.size, self.db,
                                              fov_estimate=10.0, time=self.truth["utc"],
                                              sigma_px=self.NOISE_PX, **kwargs)

    def errors(self, r):
        p = self.truth["pointing"]
        cross = angle_arcsec(r["ra_deg"], r["dec_deg"], p["ra_deg"], p["dec_deg"])
        roll = abs(wrapped_deg(r["roll_deg"], p["roll_deg"])) * 3600.0
        return cross, roll

    def test_attitude_within_noise(self):
        r = self.solve(return_matches=True)
        self.assertEqual(r["status"], "valid", r.get("reason"))
        self.assertTrue(r["true_attitude"])
        self.assertEqual(r["centroid_sigma_px"], self.NOISE_PX)
        self.assertNotIn("T_extract", r)  # as tetra3's solve_from_centroids
        sigma = r["attitude_sigma_arcsec"]
        cross, roll = self.errors(r)
        # 4 sigma of the solution's own uncertainty (0.1 px noise, ~40 stars: ~0.6" cross,
        # ~10" roll); 0.3" for diurnal aberration (no site here: the truth is geocentric, 0).
        self.assertLess(cross, 4 * sigma["cross_boresight"] + 0.3, sigma)
        self.assertLess(roll, 4 * sigma["roll"] + 0.3, sigma)
        print(f"\nsolve_from_centroids: error {cross:.2f}\" cross-boresight (sigma "
              f"{sigma['cross_boresight']:.2f}\"), {roll:.2f}\" roll (sigma {sigma['roll']:.2f}\"),"
              f" {r['Matches']} of {len(self.centroids)} matched, T_solve {r['T_solve']:.1f} ms")
        # The matches: the truth's catalog ids, at the centroids given (tetra3's convention).
        self.assertGreaterEqual(len(self.centroids), 20)
        self.assertEqual(r["Matches"], len(self.centroids))
        for (y, x), cat_id in zip(r["matched_centroids"], r["matched_catID"]):
            k = int(np.argmin(np.hypot(self.centroids[:, 0] - y, self.centroids[:, 1] - x)))
            self.assertLess(math.hypot(self.centroids[k, 0] - y, self.centroids[k, 1] - x), 1e-9)
            self.assertEqual(cat_id, self.ids[k])
        # tetra3's FOV: across the width, from the fitted focal length (10 deg sensor file).
        self.assertAlmostEqual(r["FOV"], 10.0, delta=0.05)
        # tetra3's Roll = 180 deg - startrack's, in the catalog frame.
        self.assertLess(abs(wrapped_deg(r["Roll"], 180.0 - r["roll_deg"])), 0.01)

    def test_the_half_pixel_matters(self):
        # The same numbers read as startrack's (x, y) centre-of-pixel convention, swapped back:
        # only the 0.5 px shift differs, 0.7 px = 25" on the sky, tens of sigma.
        swapped = self.centroids[:, ::-1]
        r = startrack.solve_from_centroids(swapped, self.size, self.db, fov_estimate=10.0,
                                           time=self.truth["utc"], sigma_px=self.NOISE_PX,
                                           centroid_convention="startrack")
        self.assertEqual(r["status"], "valid", r.get("reason"))
        cross, _ = self.errors(r)
        self.assertGreater(cross, 10 * r["attitude_sigma_arcsec"]["cross_boresight"])
        scale_arcsec = self.truth["sensor"]["plate_scale_arcsec_per_px"]
        self.assertAlmostEqual(cross, 0.5 * math.sqrt(2) * scale_arcsec, delta=3.0)

    def test_unsolvable(self):
        r = startrack.solve_from_centroids(self.centroids[:3], self.size, self.db)
        self.assertFalse(r["solved"])
        self.assertIsNone(r["RA"])
        self.assertIn("reason", r)
        self.assertGreaterEqual(r["T_solve"], 0.0)


if __name__ == "__main__":
    unittest.main()
