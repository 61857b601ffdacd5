"""Helpers of the Python integration tests: the executables and folders ctest passes in the
environment (python/CMakeLists.txt, startrack_add_python_test), `startrack solve --json` and
`startrack simulate` as processes, and the comparison of a Python solution with the CLI's."""
import json
import math
import os
import subprocess
import time

import numpy as np

STARTRACK_BIN = os.environ["STARTRACK_BIN"]
STARTRACKD_BIN = os.environ["STARTRACKD_BIN"]
SOURCE_DIR = os.environ["STARTRACK_SOURCE_DIR"]
STATE_DIR = os.environ["STARTRACK_STATE_DIR"]
REALSKY_DIR = os.environ.get("STARTRACK_REALSKY_DIR", "")
CATALOG = os.path.join(STATE_DIR, "catalog.stcat")
WIDE_DATABASE = os.path.join(STATE_DIR, "wide-10deg.stpdb")  # fixture wide_database: 8-12 deg


def cli_solve(files, database, *extra, timeout=300):
    """`startrack solve --json --db DATABASE FILES...`: (JSON objects by file, wall time s)."""
    t0 = time.monotonic()
    run = subprocess.run([STARTRACK_BIN, "solve", "--json", "--db", database, *extra, *files],
                         capture_output=True, text=True, timeout=timeout)
    wall_s = time.monotonic() - t0
    if run.returncode != 0:
        raise AssertionError(f"startrack solve exited {run.returncode}: {run.stderr}")
    lines = [json.loads(line) for line in run.stdout.splitlines() if line.strip()]
    return {line["file"]: line for line in lines}, wall_s


def simulate(out_dir, sensor_file, ra_deg, dec_deg, roll_deg, seed, *extra):
    """One frame of `startrack simulate`: (FITS path, truth document)."""
    subprocess.run([STARTRACK_BIN, "simulate", "--sensor", sensor_file, "--out", out_dir,
                    "--ra", str(ra_deg), "--dec", str(dec_deg), "--roll", str(roll_deg),
                    "--seed", str(seed), "--catalog", CATALOG, "--no-png", *extra],
                   capture_output=True, text=True, timeout=120, check=True)
    with open(os.path.join(out_dir, "frame_0000.truth.json")) as f:
        truth = json.load(f)
    return os.path.join(out_dir, "frame_0000.fits"), truth


def cli_round(value, scale):
    """The CLI's rounding (std::round(value * scale) / scale, half away from zero)."""
    return math.copysign(math.floor(abs(value) * scale + 0.5), value) / scale


def unit(ra_deg, dec_deg):
    ra, dec = math.radians(ra_deg), math.radians(dec_deg)
    return np.array([math.cos(dec) * math.cos(ra), math.cos(dec) * math.sin(ra), math.sin(dec)])


def angle_arcsec(ra1, dec1, ra2, dec2):
    a, b = unit(ra1, dec1), unit(ra2, dec2)
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), a.dot(b))) * 3600.0


def wrapped_deg(a, b):
    """a - b wrapped to [-180, 180)."""
    return (a - b + 180.0) % 360.0 - 180.0


def assert_same_as_cli(test, py, cli, what):
    """A Python solution equals the CLI's: the same status, mode, stars and matches; RA, Dec
    and roll equal to the CLI's printed digits (1e-7, 1e-7, 1e-6 deg) once rounded the CLI's
    way; the base quaternion within the CLI's rounding (1e-12 per component, i.e. the attitude
    within ~1e-10 deg)."""
    test.assertEqual(py["solved"], cli["solved"], what)
    test.assertEqual(py["status"], cli["status"], what)
    test.assertEqual(py["mode"], cli["mode"], what)
    test.assertEqual(py["stars"], cli["stars"], what)
    test.assertEqual(py.get("reason"), cli.get("reason"), what)
    if not cli["solved"]:
        test.assertIsNone(py["RA"], what)
        return
    test.assertEqual(py["matched"], cli["matched"], what)
    test.assertEqual(py["Matches"], cli["matched"], what)
    for key, scale in (("ra_deg", 1e7), ("dec_deg", 1e7), ("roll_deg", 1e6),
                       ("ra_catalog_deg", 1e7), ("dec_catalog_deg", 1e7)):
        if key in cli:
            test.assertEqual(cli_round(py[key], scale), cli[key], f"{what}: {key}")
    for k in range(4):
        test.assertLessEqual(abs(py["quaternion_base_from_icrs"][k] -
                                 cli["quaternion_base_from_icrs"][k]), 0.5e-12 + 1e-15,
                             f"{what}: quaternion component {k}")
    test.assertEqual(cli_round(py["residual_rms_arcsec"], 1e3), cli["residual_rms_arcsec"], what)
    test.assertEqual(py["false_match_probability"], cli["false_match_probability"], what)
    # tetra3's keys: the catalog frame (the CLI's ra_catalog_deg when it had the time).
    test.assertEqual(cli_round(py["RA"], 1e7), cli.get("ra_catalog_deg", cli["ra_deg"]), what)
    test.assertEqual(cli_round(py["Dec"], 1e7), cli.get("dec_catalog_deg", cli["dec_deg"]), what)
