"""startrack.Monitor receives startrackd's attitudes (label integration; fixtures catalog_file
and wide_database). A daemon on its sim source (the 10 deg sensor, a ship's motion, the
configuration of tests/integration/daemon) publishes on loopback DDS; the Monitor for its
sensor id yields them as dicts (the fields of `startrack monitor --json`), each VALID attitude
within 4 sigma of its own covariance of the simulator's truth at the same frame time; a
Monitor for another sensor id yields nothing; the GIL is free while a Monitor waits (a Python
thread keeps running)."""
import json
import math
import os
import signal
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

import startrack
from startrack_test_support import CATALOG, SOURCE_DIR, STARTRACKD_BIN, WIDE_DATABASE

SENSOR_ID = "it-python-monitor"


def write_config(directory):
    sensor = os.path.join(SOURCE_DIR, "config/sensors/wide-10deg.yaml")
    path = os.path.join(directory, "startrackd.yaml")
    with open(path, "w") as out:
        out.write(f"""sensor_id: {SENSOR_ID}
log_level: info
state_dir: {directory}
catalog: {CATALOG}
database: {WIDE_DATABASE}
sensor_model:
  type: physical
  width_px: 1024
  height_px: 1024
  fov_deg: 10.0
  params: {{k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, rz_arcsec: -90.0}}
site: {{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}}
pipeline: {{workers: 2, queue_capacity: 4}}
health: {{period_s: 0.5}}
source:
  type: sim
  sim:
    sensor_file: {sensor}
    catalog: {CATALOG}
    frame_rate_hz: 4.0
    start_time: 2026-12-13T20:00:00Z
    truth_file: {directory}/truth.jsonl
    site: {{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}}
    motion: {{profile: ship, heading_deg: 30.0, roll_amplitude_deg: 3.0, roll_period_s: 12.0, pitch_amplitude_deg: 1.5, pitch_period_s: 9.0}}
""")
    return path


def matrix_of(q):
    """base_from_icrs of a scalar-first unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def error_rad(measured, truth):
    """The small rotation (base frame) from the truth to the measured attitude, rad."""
    d = measured @ truth.T
    return 0.5 * np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])


class MonitorReceivesTheDaemon(unittest.TestCase):
    def test_attitudes_from_the_sim_source(self):
        with tempfile.TemporaryDirectory(prefix="startrack-python-monitor-") as d:
            env = dict(os.environ)
            with startrack.Monitor(SENSOR_ID, timeout_s=60.0) as monitor, \
                    open(os.path.join(d, "startrackd.log"), "w") as log:
                daemon = subprocess.Popen([STARTRACKD_BIN, "--config", write_config(d)], env=env,
                                          stdout=log, stderr=subprocess.STDOUT)
                try:
                    # A Python thread counts while the Monitor waits: the GIL is released.
                    ticks = [0]
                    stop = threading.Event()

                    def count():
                        while not stop.is_set():
                            ticks[0] += 1
                            time.sleep(0.01)

                    ticker = threading.Thread(target=count)
                    ticker.start()
                    received = []
                    t0 = time.monotonic()
                    for a in monitor:
                        received.append(a)
                        if len(received) >= 8:
                            break
                    waited_s = time.monotonic() - t0
                    stop.set()
                    ticker.join()
                    writers = monitor.matched_writers
                    with startrack.Monitor("it-python-someone-else", timeout_s=1.0) as other:
                        self.assertEqual(list(other), [])
                finally:
                    daemon.send_signal(signal.SIGTERM)
                    code = daemon.wait(timeout=30)
            log_text = open(os.path.join(d, "startrackd.log")).read()
            self.assertEqual(code, 0, log_text[-3000:])
            self.assertEqual(len(received), 8, log_text[-3000:])
            self.assertGreaterEqual(writers, 1)
            # ~10 ms ticks for the whole wait (at least a fifth of them under load).
            self.assertGreater(ticks[0], waited_s * 100 / 5)
            truth = {}
            with open(os.path.join(d, "truth.jsonl")) as f:
                for line in f:
                    if line.strip():
                        t = json.loads(line)
                        truth[t["utc_posix_ns"]] = matrix_of(t["q_base_from_icrs"])
            for a in received:
                self.assertEqual(a["sensor_id"], SENSOR_ID)
                self.assertEqual(a["status"], "valid", a["reason"])
                t = truth[a["frame_time"]["utc_posix_ns"]]
                e = error_rad(matrix_of(a["q_base_from_icrs"]), t)
                p = np.array(a["covariance_rad2"], float).reshape(3, 3)
                # 4 sigma per base axis, plus 0.3" of diurnal aberration (the simulator images
                # observed places at the site, the solution is geocentric).
                allowance = math.radians(0.3 / 3600.0)
                for k in range(3):
                    self.assertLess(abs(e[k]), 4 * math.sqrt(p[k, k]) + allowance,
                                    f"frame {a['sequence']} axis {k}")
                self.assertTrue(a["local_level_valid"])
                self.assertIn("yaw_deg", a)
            print(f"\nMonitor: {len(received)} attitudes in {waited_s:.1f} s, sequences "
                  f"{[a['sequence'] for a in received]}, {ticks[0]} ticks of a Python thread")


if __name__ == "__main__":
    unittest.main()
