#!/usr/bin/env python3
"""Side-by-side: startrack solve vs Debian's astrometry.net solve-field on the real-sky images.

Runs, in one go and on the same files, for every image:
  startrack solve --json --db DB FILE      (blind: no field-of-view hint; one process per image,
                                            so database open, image load and extraction count)
  solve-field ... FILE                      (astrometry.net 0.93, Tycho-2 indexes, loose scale
                                            hint 3-45 deg width as in peers.jsonl, no plots)
and prints per image: solved, centre separation from astrometry.net (this run's, else the
recorded one in peers.jsonl), whole-process wall time of both and their CPU time (user + sys
of the process and the children it waited for: less sensitive to other load on the machine
than wall time), and medians. It also times one startrack process over all images (amortised
per image).

usage: bench/ident/realsky_compare.py --startrack BUILD/tools/startrack/startrack --db DB
       [--data ../shared/data/real-sky] [--no-solve-field] [--cpulimit 60]
Only the Python standard library; exits 0 with a message when the data are absent.
"""
import argparse
import json
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def separation_arcsec(ra1, dec1, ra2, dec2):
    a1, d1, a2, d2 = map(math.radians, (ra1, dec1, ra2, dec2))
    x = math.cos(d1) * math.cos(d2) * math.sin(a1 - a2)
    y = math.cos(d2) * math.sin(d1) - math.sin(d2) * math.cos(d1) * math.cos(a1 - a2)
    z = math.sin(d1) * math.sin(d2) + math.cos(d1) * math.cos(d2) * math.cos(a1 - a2)
    return math.degrees(math.atan2(math.hypot(x, y), z)) * 3600.0


def wcs_centre(wcs_path):
    """(ra, dec) of the image centre from astrometry.net's wcsinfo, or None."""
    try:
        out = subprocess.run(["wcsinfo", wcs_path], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    values = dict(line.split(None, 1) for line in out.splitlines() if len(line.split(None, 1)) == 2)
    try:
        return float(values["ra_center"]), float(values["dec_center"])
    except (KeyError, ValueError):
        return None


def children_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_solve_field(path, workdir, cpulimit):
    base = os.path.join(workdir, "sf")
    for ext in (".wcs", ".solved"):
        if os.path.exists(base + ext):
            os.remove(base + ext)
    cmd = ["solve-field", "--overwrite", "--no-plots", "--dir", workdir, "--out", "sf",
           "--scale-units", "degwidth", "--scale-low", "3", "--scale-high", "45",
           "--cpulimit", str(cpulimit), "--new-fits", "none", "--index-xyls", "none",
           "--rdls", "none", "--match", "none", "--corr", "none", "--temp-axy", path]
    c0 = children_cpu_s()
    t0 = time.perf_counter()
    subprocess.run(cmd, capture_output=True, text=True, timeout=cpulimit * 4 + 60)
    wall = time.perf_counter() - t0
    cpu = children_cpu_s() - c0
    centre = wcs_centre(base + ".wcs") if os.path.exists(base + ".wcs") else None
    return wall, cpu, centre


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default_data = os.path.normpath(os.path.join(here, "..", "..", "..", "shared", "data", "real-sky"))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--startrack", required=True)
    ap.add_argument("--db", required=True)
    ap.add_argument("--data", default=default_data)
    ap.add_argument("--no-solve-field", action="store_true")
    ap.add_argument("--cpulimit", type=int, default=60)
    args = ap.parse_args()
    peers_path = os.path.join(args.data, "peers.jsonl")
    if not os.path.exists(peers_path):
        print(f"realsky_compare: {peers_path} is absent; nothing to compare (skipped)")
        return 0
    peers = [json.loads(line) for line in open(peers_path)]
    use_sf = not args.no_solve_field and shutil.which("solve-field") is not None
    if not use_sf:
        print("realsky_compare: solve-field not run (absent or --no-solve-field); "
              "astrometry.net centres from peers.jsonl")
    workdir = tempfile.mkdtemp(prefix="realsky_compare_")
    rows = []
    print(f"machine load average at the start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"{'file':58s} {'startrack':>9s} {'sep_as':>7s} {'st_ms':>8s} {'st_cpu':>7s} "
          f"{'sf_s':>7s} {'sf_cpu':>7s} {'x':>6s}")
    for peer in peers:
        path = os.path.join(args.data, peer["file"])
        c0 = children_cpu_s()
        t0 = time.perf_counter()
        res = subprocess.run([args.startrack, "solve", "--json", "--db", args.db, path],
                             capture_output=True, text=True)
        st_wall = time.perf_counter() - t0
        st_cpu = children_cpu_s() - c0
        try:
            st = json.loads(res.stdout.strip().splitlines()[-1])
        except (IndexError, json.JSONDecodeError):
            st = {"solved": False, "reason": res.stderr.strip()}
        sf_wall, sf_cpu, sf_centre = (run_solve_field(path, workdir, args.cpulimit) if use_sf
                                      else (None, None, None))
        ref = sf_centre
        if ref is None and peer["astrometry_net"]["solved"]:
            ref = (peer["astrometry_net"]["ra_deg"], peer["astrometry_net"]["dec_deg"])
        sep = (separation_arcsec(st["ra_deg"], st["dec_deg"], ref[0], ref[1])
               if st.get("solved") and ref else None)
        rows.append({"file": peer["file"], "solved": bool(st.get("solved")), "sep": sep,
                     "st_s": st_wall, "st_cpu": st_cpu, "sf_s": sf_wall, "sf_cpu": sf_cpu,
                     "sf_solved": sf_centre is not None,
                     "reason": st.get("reason", "")})
        speed = f"{sf_wall / st_wall:6.0f}" if sf_wall else "     -"
        print(f"{peer['file']:58s} {'yes' if st.get('solved') else 'NO':>9s} "
              f"{(f'{sep:7.1f}' if sep is not None else '      -')} {st_wall * 1000:8.1f} "
              f"{st_cpu * 1000:7.1f} "
              f"{(f'{sf_wall:7.2f}' if sf_wall else '      -')} "
              f"{(f'{sf_cpu:7.2f}' if sf_cpu is not None else '      -')} {speed}"
              + ("" if st.get("solved") else f"  ({st.get('reason', '')[:60]})"))
        sys.stdout.flush()
    # One startrack process over all images: amortised whole-process time per image.
    files = [os.path.join(args.data, p["file"]) for p in peers]
    c0 = children_cpu_s()
    t0 = time.perf_counter()
    subprocess.run([args.startrack, "solve", "--json", "--db", args.db] + files, capture_output=True)
    batch = (time.perf_counter() - t0) / len(files)
    batch_cpu = (children_cpu_s() - c0) / len(files)
    shutil.rmtree(workdir, ignore_errors=True)
    good = [r for r in rows if r["solved"] and r["sep"] is not None and r["sep"] <= 60.0]
    wrong = [r for r in rows if r["solved"] and r["sep"] is not None and r["sep"] > 60.0]
    print()
    print(f"startrack: {sum(r['solved'] for r in rows)} of {len(rows)} solved blind, "
          f"{len(good)} within 60\" of astrometry.net, {len(wrong)} off by more")
    if good:
        seps = [r["sep"] for r in good]
        print(f"  centre separation: median {statistics.median(seps):.1f}\", max {max(seps):.1f}\"")
    st_med = statistics.median(r["st_s"] for r in rows)
    st_cpu_med = statistics.median(r["st_cpu"] for r in rows)
    print(f"  whole process per image (one process each): median {st_med * 1000:.1f} ms wall, "
          f"{st_cpu_med * 1000:.1f} ms CPU; one process for all {len(rows)}: "
          f"{batch * 1000:.1f} ms wall, {batch_cpu * 1000:.1f} ms CPU per image")
    print(f"  machine load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if use_sf:
        sf_med = statistics.median(r["sf_s"] for r in rows)
        sf_cpu_med = statistics.median(r["sf_cpu"] for r in rows)
        print(f"solve-field: {sum(r['sf_solved'] for r in rows)} of {len(rows)} solved, median "
              f"{sf_med:.2f} s wall, {sf_cpu_med:.2f} s CPU per image (whole process)")
        print(f"speed-up (medians): {sf_med / st_med:.0f}x per process, {sf_med / batch:.0f}x batched "
              f"(wall); {sf_cpu_med / st_cpu_med:.0f}x per process, {sf_cpu_med / batch_cpu:.0f}x "
              f"batched (CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
