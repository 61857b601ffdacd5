"""The `startrack` Python module without data files (label unit).

Extraction on a synthetic frame against its truth (Gaussian stars at known places), the same
stars as `startrack extract --json` on the same pixels written to a PGM file, the two
centroid conventions, and the argument checks: every bad value raises startrack.InputError
(a ValueError) carrying the core's message, which names the value and where it came from.
Run by ctest (tests/unit/python/CMakeLists.txt) with PYTHONPATH on the module's folder.
"""
import json
import math
import os
import subprocess
import tempfile
import time
import unittest

import numpy as np

import startrack

WIDTH, HEIGHT = 400, 300
PSF_SIGMA_PX = 1.3
NOISE_ADU = 5.0
BACKGROUND_ADU = 200.0


def synthetic_frame(seed=5):
    """15 Gaussian stars (sampled at pixel centres, startrack's convention: pixel (i, j) is
    centred on x = i, y = j) on a flat noisy sky; returns (uint16 image, truth rows x, y, flux)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH]
    image = BACKGROUND_ADU + rng.normal(0.0, NOISE_ADU, (HEIGHT, WIDTH))
    truth = []
    while len(truth) < 15:
        x, y = rng.uniform(20, WIDTH - 20), rng.uniform(20, HEIGHT - 20)
        if any(math.hypot(x - t[0], y - t[1]) < 25 for t in truth):
            continue
        flux = rng.uniform(2e4, 6e4)
        truth.append((x, y, flux))
        image += flux / (2 * math.pi * PSF_SIGMA_PX**2) * np.exp(
            -((xx - x) ** 2 + (yy - y) ** 2) / (2 * PSF_SIGMA_PX**2))
    return np.clip(np.rint(image), 0, 65535).astype(np.uint16), np.array(truth)


def write_pgm16(path, image):
    with open(path, "wb") as out:
        out.write(b"P5\n%d %d\n65535\n" % (image.shape[1], image.shape[0]))
        out.write(image.astype(">u2").tobytes())


class Extract(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.image, cls.truth = synthetic_frame()
        cls.result = startrack.extract(cls.image)

    def nearest(self, x, y):
        r = self.result
        d = np.hypot(r["x_px"] - x, r["y_px"] - y)
        return int(np.argmin(d)), float(np.min(d))

    def test_every_star_found_at_its_place(self):
        r = self.result
        self.assertEqual(len(r["x_px"]), 15)
        # Peak SNR > 500: the fit's centroid noise is ~0.005 px; 0.03 px leaves room for the
        # 1-ADU rounding of the pixels.
        for x, y, flux in self.truth:
            k, d = self.nearest(x, y)
            self.assertLess(d, 0.03, f"star at ({x:.3f}, {y:.3f})")
            # The sum of the samples of a sigma 1.3 px Gaussian is its integral within 1e-6.
            self.assertAlmostEqual(r["flux"][k] / flux, 1.0, delta=0.02)
        self.assertTrue(np.all(np.diff(r["flux"]) <= 0), "brightest first")
        self.assertEqual((r["width"], r["height"]), (WIDTH, HEIGHT))
        self.assertAlmostEqual(r["noise_adu"], NOISE_ADU, delta=0.5)
        self.assertEqual(r["sigma_px"].shape, (15,))
        self.assertTrue(np.all(r["sigma_px"] > 0) and np.all(r["sigma_px"] < 0.05))

    def test_conventions(self):
        r = self.result
        # tetra3: (y, x) from the image corner = startrack's + 0.5.
        np.testing.assert_array_equal(r["centroids"][:, 0], r["y_px"] + 0.5)
        np.testing.assert_array_equal(r["centroids"][:, 1], r["x_px"] + 0.5)
        s = startrack.extract(self.image, centroid_convention="startrack")
        np.testing.assert_array_equal(s["centroids"][:, 0], r["x_px"])
        np.testing.assert_array_equal(s["centroids"][:, 1], r["y_px"])

    def test_file_and_cli_give_the_same_stars(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "frame.pgm")
            write_pgm16(path, self.image)
            np.testing.assert_array_equal(startrack.read_image(path), self.image)
            from_file = startrack.extract(path)
            for key in ("x_px", "y_px", "flux", "snr", "fwhm_px"):
                np.testing.assert_array_equal(from_file[key], self.result[key])
            cli = subprocess.run([os.environ["STARTRACK_BIN"], "extract", "--json", path],
                                 capture_output=True, text=True, timeout=60, check=True)
            stars = json.loads(cli.stdout)["stars"]
            self.assertEqual(len(stars), len(self.result["x_px"]))
            for k, s in enumerate(stars):  # the CLI rounds x, y to 1e-4 px
                self.assertAlmostEqual(s["x"], self.result["x_px"][k], delta=0.5e-4 + 1e-9)
                self.assertAlmostEqual(s["y"], self.result["y_px"][k], delta=0.5e-4 + 1e-9)

    def test_other_dtypes(self):
        # float64 is converted to float32 (as tetra3 converts every image): same places.
        f = startrack.extract(self.image.astype(np.float64))
        self.assertEqual(len(f["x_px"]), 15)
        for x, y, _ in self.truth:
            d = np.min(np.hypot(f["x_px"] - x, f["y_px"] - y))
            self.assertLess(d, 0.03)
        # A non-contiguous view is copied once, same result.
        wide = np.zeros((HEIGHT, 2 * WIDTH), np.uint16)
        wide[:, ::2] = self.image
        v = startrack.extract(wide[:, ::2])
        np.testing.assert_array_equal(v["x_px"], self.result["x_px"])


class Errors(unittest.TestCase):
    def assert_input_error(self, text, call, *args, **kwargs):
        with self.assertRaises(startrack.InputError) as caught:
            call(*args, **kwargs)
        self.assertIn(text, str(caught.exception))
        self.assertIsInstance(caught.exception, ValueError)

    def test_images(self):
        self.assert_input_error("array of shape (3, 4, 5): a 2-D grey image", startrack.extract,
                                np.zeros((3, 4, 5), np.uint8))
        self.assert_input_error("empty image (0, 4)", startrack.extract, np.zeros((0, 4)))
        self.assert_input_error("/nonexistent/frame.fits", startrack.extract,
                                "/nonexistent/frame.fits")
        self.assert_input_error("bit depth 17 (from bit_depth=) is outside 1..16 for uint16",
                                startrack.extract, np.zeros((8, 8), np.uint16), bit_depth=17)
        self.assert_input_error("is given for float pixels", startrack.extract,
                                np.zeros((8, 8), np.float32), bit_depth=12)
        self.assert_input_error("method 'psf' (from method=) must be", startrack.extract,
                                np.zeros((8, 8), np.uint8), method="psf")

    def test_database(self):
        self.assert_input_error("/nonexistent/db.stpdb", startrack.Database, "/nonexistent/db.stpdb")
        self.assert_input_error("a startrack.Database or the path", startrack.solve_from_image,
                                np.zeros((8, 8), np.uint8), 42)

    def test_solver_settings(self):
        image = np.zeros((8, 8), np.uint8)
        # Settings are checked before the database is opened: their messages come first.
        self.assert_input_error("match radius 0 (from match_radius_px=) is outside (0, 100] px",
                                startrack.solve_from_image, image, "/nonexistent",
                                match_radius_px=0)
        self.assert_input_error("pattern stars 3 (from pattern_checking_stars=) is outside 4..40",
                                startrack.solve_from_image, image, "/nonexistent",
                                pattern_checking_stars=3)
        self.assert_input_error("field of view 130 (from fov_estimate=)",
                                startrack.solve_from_image, image, "/nonexistent",
                                fov_estimate=130)
        self.assert_input_error("needs fov_estimate=", startrack.solve_from_image, image,
                                "/nonexistent", fov_max_error=1)
        self.assert_input_error("time=", startrack.solve_from_image, image, "/nonexistent",
                                time="yesterday")
        self.assert_input_error("give both lon_deg= and lat_deg=", startrack.solve_from_image,
                                image, "/nonexistent", lon_deg=10.0)
        self.assert_input_error("latitude 95", startrack.solve_from_image, image, "/nonexistent",
                                lon_deg=10.0, lat_deg=95.0)
        with self.assertRaises(TypeError) as caught:
            startrack.solve_from_image(image, "/nonexistent", match_radius=0.01)
        self.assertIn("match_radius_px", str(caught.exception))

    def test_centroids(self):
        c = np.zeros((5, 2))
        self.assert_input_error("star_centroids: shape (5, 3), expected (N, 2)",
                                startrack.solve_from_centroids, np.zeros((5, 3)), (100, 100),
                                "/nonexistent")
        self.assert_input_error("centroid convention 'xy'", startrack.solve_from_centroids, c,
                                (100, 100), "/nonexistent", centroid_convention="xy")
        self.assert_input_error("size: (height, width) = (0.000000, 100.000000)",
                                startrack.solve_from_centroids, c, (0, 100), "/nonexistent")
        self.assert_input_error("flux: shape (4,), expected (5,)", startrack.solve_from_centroids,
                                c, (100, 100), "/nonexistent", flux=np.ones(4))
        # tetra3's fov_estimate is across the width: 100 deg wide is 148 deg along a side 3x
        # longer, beyond the solver's 120 deg (a square frame takes it as it is).
        self.assert_input_error("field of view 148.", startrack.solve_from_centroids, c,
                                (300, 100), "/nonexistent", fov_estimate=100)
        self.assert_input_error("/nonexistent", startrack.solve_from_centroids, c, (100, 100),
                                "/nonexistent", fov_estimate=100)


class MonitorWithoutDaemon(unittest.TestCase):
    def test_iteration_ends_after_the_timeout(self):
        t0 = time.monotonic()
        with startrack.Monitor("unit-python-nobody", timeout_s=0.5) as monitor:
            self.assertEqual(list(monitor), [])
            waited = time.monotonic() - t0
            self.assertGreaterEqual(waited, 0.5)
            self.assertLess(waited, 30.0)
        self.assertTrue(monitor.closed)
        self.assertEqual(list(monitor), [])

    def test_bad_timeout(self):
        with self.assertRaises(startrack.InputError) as caught:
            startrack.Monitor(timeout_s=-1)
        self.assertIn("timeout -1 (from timeout_s=)", str(caught.exception))


if __name__ == "__main__":
    unittest.main()
