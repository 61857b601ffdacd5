#!/usr/bin/env python3
"""Whole-process cost of one-image startrack commands, side by side with source-extractor.

usage: bench/cli/startup.py --startrack BUILD/tools/startrack/startrack
           [--before OTHER_BUILD/tools/startrack/startrack] [--runs 21]
           [--db-10deg DB] [--db-2deg DB] [--db-realsky DB] [--jpeg IMAGE] [--work DIR]

Runs each command --runs times (the binaries interleaved, so both see the same machine load)
and prints per command and binary: median wall time and median CPU time (user + sys of the
process and its children, from getrusage) in ms, and the number of shared objects the process
loaded (the link maps ld.so made, LD_DEBUG=files: libraries dlopen'ed later, such as
cfitsio, are counted too; the vDSO is not).

Commands: `--version`; `extract --json` on a simulated 1024^2 16-bit FITS frame (10 deg
sensor, config/sensors/wide-10deg.yaml); `solve --json` on the same frame with a 10 deg
database; on a 2 deg frame (config/sensors/seed-2deg.yaml) with the 274 MB database; and on a
real-sky JPEG with the 21 MB real-sky database; `source-extractor` on the same FITS frame
(its usual point-source settings, as bench/image/compare_sextractor.cpp). Missing databases
are built into --work (`startrack db build`, the 2 deg one takes about a minute) from the
catalog in the startrack build's state folder (`startrack catalog build` when absent).
Library counts of each executable (startrack, its helper executables, startrackd) come from
`ldd` (what it links; dlopen'ed libraries excluded).
"""
import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SEXTRACTOR_PARAMS = "XWIN_IMAGE\nYWIN_IMAGE\nFLUX_AUTO\nFLAGS\n"
SEXTRACTOR_CONFIG = """CATALOG_TYPE ASCII
PARAMETERS_NAME {params}
DETECT_TYPE CCD
DETECT_MINAREA 5
DETECT_THRESH 1.5
ANALYSIS_THRESH 1.5
FILTER Y
FILTER_NAME /usr/share/source-extractor/gauss_2.5_5x5.conv
DEBLEND_NTHRESH 32
DEBLEND_MINCONT 0.005
CLEAN Y
CLEAN_PARAM 1.0
MASK_TYPE CORRECT
PHOT_APERTURES 5
PHOT_AUTOPARAMS 2.5,3.5
SATUR_LEVEL 65535
GAIN 2.0
PIXEL_SCALE 0
SEEING_FWHM 2.35
STARNNW_NAME /usr/share/source-extractor/default.nnw
BACK_SIZE 64
BACK_FILTERSIZE 3
BACKPHOTO_TYPE GLOBAL
CHECKIMAGE_TYPE NONE
MEMORY_OBJSTACK 30000
MEMORY_PIXSTACK 3000000
MEMORY_BUFSIZE 1024
VERBOSE_TYPE QUIET
NTHREADS 1
WRITE_XML N
"""


def run_once(command, env=None, prepare=None):
    """Wall and CPU (user + sys of the children) seconds of one run; fails on a bad exit."""
    if prepare:
        prepare()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"failed ({done.returncode}): {' '.join(map(str, command))}\n"
                 f"{done.stderr.decode(errors='replace')}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def loaded_objects(command):
    """Shared objects the process loaded (ld.so link maps, dlopen included)."""
    env = dict(os.environ, LD_DEBUG="files")
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    names = set()
    for line in done.stderr.decode(errors="replace").splitlines():
        m = re.search(r"file=(\S+) \[\d+\];\s+generating link map", line)
        if m:
            names.add(m.group(1))
    return len(names)


def linked_libraries(executable):
    out = subprocess.run(["ldd", str(executable)], capture_output=True, text=True).stdout
    return sum(1 for line in out.splitlines() if "=>" in line or line.strip().startswith("/"))


def startrack_run(binary, *args):
    subprocess.run([str(binary), *map(str, args)], check=True, stdout=subprocess.DEVNULL)


def ensure_inputs(args, work):
    """The frames and databases the commands need, made with the (after) startrack."""
    st = Path(args.startrack)
    state = st.parent.parent.parent / "state"
    catalog = state / "catalog.stcat"
    if not catalog.exists():
        startrack_run(st, "catalog", "build", "--out", catalog)
    frames = {}
    for sensor in ("wide-10deg", "seed-2deg"):
        out = work / sensor
        fits = out / "frame_0000.fits"
        if not fits.exists():
            out.mkdir(parents=True, exist_ok=True)
            startrack_run(st, "simulate", "--sensor", ROOT / "config" / "sensors" / f"{sensor}.yaml",
                          "--catalog", catalog, "--out", out, "--seed", 7,
                          "--ra", 83.8, "--dec", -5.4, "--roll", 30)
        frames[sensor] = fits
    dbs = {}
    specs = {"10deg": (args.db_10deg, ["--fov-min", 8, "--fov-max", 12, "--mag-limit", 7]),
             "2deg": (args.db_2deg, ["--fov-min", 1.8, "--fov-max", 2.4, "--mag-limit", 10.5,
                                     "--ratio-tolerance", 0.005]),
             "realsky": (args.db_realsky, ["--fov-min", 8, "--fov-max", 32, "--mag-limit", 7])}
    for name, (given, options) in specs.items():
        path = Path(given) if given else work / f"{name}.stpdb"
        if not path.exists():
            print(f"# building {path} ...", file=sys.stderr, flush=True)
            startrack_run(st, "db", "build", "--catalog", catalog, "--out", path, *options)
        dbs[name] = path
    (work / "st.param").write_text(SEXTRACTOR_PARAMS)
    (work / "st.sex").write_text(SEXTRACTOR_CONFIG.format(params=work / "st.param"))
    return frames, dbs


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--startrack", required=True, help="the startrack executable measured")
    p.add_argument("--before", help="another startrack executable, measured side by side")
    p.add_argument("--runs", type=int, default=21)
    p.add_argument("--db-10deg")
    p.add_argument("--db-2deg")
    p.add_argument("--db-realsky")
    p.add_argument("--jpeg", default=str(ROOT.parent.parent / "shared/data/real-sky/cedar_medium_fov"),
                   help="a real-sky JPEG/TIFF, or a folder whose first image is used")
    p.add_argument("--work", default="/tmp/startrack_bench_startup")
    p.add_argument("--json", action="store_true", help="also print the results as JSON")
    args = p.parse_args()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    frames, dbs = ensure_inputs(args, work)
    jpeg = Path(args.jpeg)
    if jpeg.is_dir():
        jpeg = sorted(f for f in jpeg.iterdir() if f.suffix.lower() in (".jpg", ".jpeg", ".tif", ".tiff"))[0]

    binaries = [("after", Path(args.startrack))]
    if args.before:
        binaries.insert(0, ("before", Path(args.before)))
    fits10, fits2 = frames["wide-10deg"], frames["seed-2deg"]
    stamp = Path(str(dbs["2deg"]) + ".verified")

    def forget_stamp():
        stamp.unlink(missing_ok=True)

    # (title, arguments, run before each run): the stamp of the once-per-file database check
    # (core/ident/verification_stamp.hpp) removed, so every run checks the 274 MB in full.
    cases = [
        ("startrack --version", ["--version"], None),
        ("startrack extract --json (1024^2 FITS)", ["extract", "--json", fits10], None),
        ("startrack solve --json (1024^2 FITS, 10 deg, 12 MB db)",
         ["solve", "--json", "--db", dbs["10deg"], "--fov", 10, fits10], None),
        ("startrack solve --json (1024^2 FITS, 2 deg, 274 MB db)",
         ["solve", "--json", "--db", dbs["2deg"], "--fov", 2, fits2], None),
        ("  the same, database checked in full (no stamp)",
         ["solve", "--json", "--db", dbs["2deg"], "--fov", 2, fits2], forget_stamp),
        ("startrack db info (274 MB db, always checked in full)", ["db", "info", "--db", dbs["2deg"]],
         None),
        (f"startrack solve --json ({jpeg.name}, 21 MB real-sky db)",
         ["solve", "--json", "--db", dbs["realsky"], jpeg], None),
    ]
    sextractor = ["source-extractor", str(fits10), "-c", str(work / "st.sex"),
                  "-CATALOG_NAME", str(work / "sx_catalog.txt")]
    rows = []
    for title, tail, prepare in cases:
        samples = {label: ([], []) for label, _ in binaries}
        commands = {label: [str(b), *map(str, tail)] for label, b in binaries}
        for command in commands.values():  # warm the page cache
            run_once(command)
        for _ in range(args.runs):
            for label, _ in binaries:
                wall, cpu = run_once(commands[label], prepare=prepare)
                samples[label][0].append(wall)
                samples[label][1].append(cpu)
        for label, _ in binaries:
            walls, cpus = samples[label]
            rows.append({"command": title, "binary": label,
                         "wall_ms": 1e3 * statistics.median(walls),
                         "cpu_ms": 1e3 * statistics.median(cpus),
                         "objects": loaded_objects(commands[label])})
        if title.startswith("startrack extract"):
            run_once(sextractor)
            walls, cpus = zip(*(run_once(sextractor) for _ in range(args.runs)))
            rows.append({"command": "source-extractor (same FITS)", "binary": "",
                         "wall_ms": 1e3 * statistics.median(walls),
                         "cpu_ms": 1e3 * statistics.median(cpus),
                         "objects": loaded_objects(sextractor)})

    load = os.getloadavg()[0]
    print(f"# {args.runs} runs each, medians; load average {load:.1f}; "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print(f"| command | binary | wall ms | CPU ms | shared objects loaded |")
    print("| --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['command']} | {r['binary']} | {r['wall_ms']:.1f} | {r['cpu_ms']:.1f} | {r['objects']} |")
    ext = {r["binary"]: r for r in rows if r["command"].startswith("startrack extract")}
    sx = next(r for r in rows if r["command"].startswith("source-extractor"))
    for label, r in ext.items():
        print(f"# extract ({label}) vs source-extractor, whole process: "
              f"{sx['wall_ms'] / r['wall_ms']:.1f}x wall, {sx['cpu_ms'] / r['cpu_ms']:.1f}x CPU")

    print("\n| executable | shared libraries linked (ldd) |")
    print("| --- | --- |")
    for label, b in binaries:
        folder = b.parent
        executables = [b] + sorted(folder.glob("startrack-*"))
        daemon = folder.parent.parent / "daemon" / "startrackd"
        if daemon.exists():
            executables.append(daemon)
        for e in executables:
            if os.access(e, os.X_OK) and e.is_file():
                print(f"| {label}: {e.name} | {linked_libraries(e)} |")
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
