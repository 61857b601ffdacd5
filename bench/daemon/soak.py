#!/usr/bin/env python3
"""Soak of startrackd: the real daemon on its sim source for --seconds (default 300) on
loopback DDS, sampling its resident memory, threads and open file descriptors
(/proc/PID/status, /proc/PID/fd) every --sample-s (default 30), then a verdict: FLAT when
none grows beyond the stated bounds (RSS_GROWTH_BOUND_MB ... below) from the first half of
the run to the second (peak over peak), else GROWTH (exit 1).

With --calibrate-every S a remote calibration (`startrack calibrate --remote`, --cal-frames
frames) is requested every S seconds while it runs; each request's exit code is counted
(0 applied, 4 rejected, 5 failed, 6 timeout: startrack calibrate --help).

    python3 bench/daemon/soak.py [--build build] [--seconds 300] [--sample-s 30]
        [--calibrate-every 20] [--catalog build/state/catalog.stcat]
        [--database build/state/wide-10deg.stpdb]

Needs the catalog and the 10 deg database (scripts/run.sh makes them in build/state).
A separate command, never a ctest (it takes --seconds). Prints a table and the verdict.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# Bounds of "flat" (peak of the second half of the run over the peak of the first half).
RSS_GROWTH_BOUND_MB = 4.0  # VmRSS; the anonymous part (RssAnon) is held to the same bound
THREADS_GROWTH_BOUND = 0  # +1 with calibrations: a request's thread may be running at a sample
FDS_GROWTH_BOUND = 0


def status_fields(pid):
    fields = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            key, _, value = line.partition(":")
            fields[key] = value.strip()
    return fields


def kib(text):
    return float(text.split()[0])


def sample(pid):
    s = status_fields(pid)
    return {
        "rss_mb": kib(s["VmRSS"]) / 1024.0,
        "anon_mb": kib(s.get("RssAnon", "0 kB")) / 1024.0,
        "threads": int(s["Threads"]),
        "fds": len(os.listdir(f"/proc/{pid}/fd")),
    }


def write_config(path, state, catalog, database, sensor_id):
    sensor = os.path.join(ROOT, "config/sensors/wide-10deg.yaml")
    with open(path, "w") as f:
        f.write(f"""# Written by bench/daemon/soak.py: startrackd on the sim source.
sensor_id: {sensor_id}
state_dir: {state}
catalog: {catalog}
database: {database}
sensor_model:
  type: physical
  width_px: 1024
  height_px: 1024
  fov_deg: 10.0
  params: {{k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, rz_arcsec: -90.0}}
site: {{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}}
solver: {{gain_e_per_adu: 0.5}}
systemd: {{watchdog: false}}
source:
  type: sim
  sim:
    sensor_file: {sensor}
    catalog: {catalog}
    frame_rate_hz: 2.0
    site: {{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}}
    motion: {{profile: ship, heading_deg: 30.0, roll_amplitude_deg: 3.0, roll_period_s: 12.0,
             pitch_amplitude_deg: 1.5, pitch_period_s: 9.0}}
""")


class Monitor:
    """Counts the daemon's attitude samples (by status) through `startrack monitor --json`."""

    def __init__(self, startrack, sensor_id, env):
        self.counts = {}
        self.last_sequence = None
        self.proc = subprocess.Popen(
            [startrack, "monitor", "--json", "--sensor-id", sensor_id],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            try:
                j = json.loads(line)
            except ValueError:
                continue
            if j.get("topic") == "attitude":
                status = j.get("status", "?")
                self.counts[status] = self.counts.get(status, 0) + 1

    def stop(self):
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.thread.join(timeout=2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--sample-s", type=float, default=30.0)
    ap.add_argument("--calibrate-every", type=float, default=0.0,
                    help="request a remote calibration every S seconds (0: none)")
    ap.add_argument("--cal-frames", type=int, default=8)
    ap.add_argument("--cal-mode", default="optical",
                    help="optical (default: the sim source's ship moves, so a leading fit fails) "
                    "or leading")
    ap.add_argument("--catalog", default=None)
    ap.add_argument("--database", default=None)
    ap.add_argument("--keep", action="store_true", help="keep the temporary state directory")
    a = ap.parse_args()

    state_src = os.path.join(a.build, "state")
    catalog = os.path.abspath(a.catalog or os.path.join(state_src, "catalog.stcat"))
    database = os.path.abspath(a.database or os.path.join(state_src, "wide-10deg.stpdb"))
    startrackd = os.path.join(a.build, "daemon/startrackd")
    startrack = os.path.join(a.build, "tools/startrack/startrack")
    for p in (catalog, database, startrackd, startrack):
        if not os.path.exists(p):
            sys.exit(f"soak: {p} does not exist (build, then scripts/run.sh makes the state)")

    env = dict(os.environ)
    env.setdefault("CYCLONEDDS_URI", "file://" + os.path.join(ROOT, "config/cyclonedds-loopback.xml"))
    work = tempfile.mkdtemp(prefix="startrack-soak-")
    sensor_id = f"soak{os.getpid()}"
    config = os.path.join(work, "soak.yaml")
    write_config(config, os.path.join(work, "state"), catalog, database, sensor_id)
    os.makedirs(os.path.join(work, "state"), exist_ok=True)
    log_path = os.path.join(work, "startrackd.log")

    print(f"startrackd soak: {a.seconds:.0f} s, sample every {a.sample_s:.0f} s, "
          + (f"remote {a.cal_mode} calibration ({a.cal_frames} frames) every {a.calibrate_every:.0f} s"
             if a.calibrate_every > 0 else "no calibration requests")
          + f"; state {work}")
    with open(log_path, "w") as log:
        daemon = subprocess.Popen([startrackd, "--config", config], stdout=log,
                                  stderr=subprocess.STDOUT, env=env)
    monitor = Monitor(startrack, sensor_id, env)
    cal_codes = {}
    cal_proc = None
    cal_skipped = 0
    rows = []
    t0 = time.monotonic()
    next_sample = t0 + a.sample_s
    next_cal = t0 + a.calibrate_every if a.calibrate_every > 0 else float("inf")
    end = t0 + a.seconds
    try:
        while True:
            now = time.monotonic()
            if daemon.poll() is not None:
                print(f"startrackd exited with {daemon.returncode} (log: {log_path})")
                return 2
            if cal_proc is not None and cal_proc.poll() is not None:
                cal_codes[cal_proc.returncode] = cal_codes.get(cal_proc.returncode, 0) + 1
                cal_proc = None
            if now >= next_cal and now < end:
                if cal_proc is None:
                    cal_proc = subprocess.Popen(
                        [startrack, "calibrate", "--remote", "--mode", a.cal_mode, "--sensor-id", sensor_id,
                         "--frames", str(a.cal_frames), "--requester", "soak",
                         "--timeout", str(max(5.0, a.calibrate_every - 1.0))],
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
                else:
                    cal_skipped += 1  # the previous request is still running
                next_cal += a.calibrate_every
            if now >= next_sample:
                s = sample(daemon.pid)
                s["t_s"] = now - t0
                s["frames"] = sum(monitor.counts.values())
                rows.append(s)
                print(f"  t {s['t_s']:5.0f} s  RSS {s['rss_mb']:7.1f} MB  anon {s['anon_mb']:7.1f} MB"
                      f"  threads {s['threads']:3d}  fds {s['fds']:3d}  attitudes {s['frames']:5d}",
                      flush=True)
                next_sample += a.sample_s
            if now >= end and rows and rows[-1]["t_s"] >= a.seconds - 1.0:
                break
            time.sleep(0.2)
        if cal_proc is not None:
            cal_proc.wait(timeout=60)
            cal_codes[cal_proc.returncode] = cal_codes.get(cal_proc.returncode, 0) + 1
    finally:
        if cal_proc is not None and cal_proc.poll() is None:
            cal_proc.kill()
        daemon.send_signal(signal.SIGTERM)
        try:
            stop_code = daemon.wait(timeout=15)
        except subprocess.TimeoutExpired:
            daemon.kill()
            stop_code = "killed after 15 s"
        monitor.stop()

    # Growth: the peak of the second half of the run over the peak of the first half. Peaks,
    # because RSS moves by a frame's buffers from sample to sample (frames in flight, the
    # allocator returning memory); a leak raises every later peak.
    half = len(rows) // 2
    early, late = rows[:half], rows[half:]

    def growth(key):
        return max(r[key] for r in late) - max(r[key] for r in early)

    d_rss, d_anon, d_threads, d_fds = (growth(k) for k in ("rss_mb", "anon_mb", "threads", "fds"))
    threads_bound = THREADS_GROWTH_BOUND + (1 if a.calibrate_every > 0 else 0)
    print(f"\n| t, s | RSS, MB | RssAnon, MB | threads | fds | attitudes |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['t_s']:.0f} | {r['rss_mb']:.1f} | {r['anon_mb']:.1f} | {r['threads']} "
              f"| {r['fds']} | {r['frames']} |")
    print(f"\nattitudes by status: {dict(sorted(monitor.counts.items()))}")
    if a.calibrate_every > 0:
        print(f"calibration requests by exit code (0 applied, 4 rejected, 5 failed, 6 timeout): "
              f"{dict(sorted(cal_codes.items()))}, skipped (previous still running): {cal_skipped}")
    print(f"startrackd stop (SIGTERM): exit {stop_code}")
    print(f"growth, peak of {late[0]['t_s']:.0f}-{late[-1]['t_s']:.0f} s over peak of "
          f"{early[0]['t_s']:.0f}-{early[-1]['t_s']:.0f} s: RSS {d_rss:+.1f} MB, "
          f"RssAnon {d_anon:+.1f} MB, threads {d_threads:+d}, fds {d_fds:+d} "
          f"(bounds: RSS and RssAnon +{RSS_GROWTH_BOUND_MB:.0f} MB, threads "
          f"+{threads_bound}, fds +{FDS_GROWTH_BOUND})")
    flat = (d_rss <= RSS_GROWTH_BOUND_MB and d_anon <= RSS_GROWTH_BOUND_MB
            and d_threads <= threads_bound and d_fds <= FDS_GROWTH_BOUND)
    print("verdict: " + ("FLAT" if flat else "GROWTH"))
    if not a.keep:
        subprocess.run(["rm", "-rf", work])
    return 0 if flat else 1


if __name__ == "__main__":
    sys.exit(main())
