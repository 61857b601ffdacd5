#!/usr/bin/env python3
"""WCS RMS against the matched catalog stars on the real-sky images: TAN vs TAN-SIP.

Runs one `startrack solve --json --db DB --wcs-dir TMP FILES...` over the images of
peers.jsonl (uncalibrated: the identification's pinhole, whose WCS is TAN) and prints per
image the `wcs_sip` block solve writes (core/solve/sip_wcs.hpp fit_sip_to_stars): matched
stars, the TAN WCS's RMS on them (before), the order chosen (or "tan") with the WCS's RMS
on them (after) and its cross-validated (held-out) RMS, every order's held-out RMS, and why.
Each written header is then read back with astropy (when installed) and its CTYPE checked
against the order chosen.

usage: bench/ident/realsky_sip.py --startrack BUILD/tools/startrack/startrack --db DB
       [--data ../shared/data/real-sky]
Only the Python standard library (astropy optional); exits 0 with a message when the data
are absent. Not a timed benchmark.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile


def astropy_ctype(path):
    try:
        from astropy.io import fits
    except ImportError:
        return None
    return fits.getheader(path).get("CTYPE1")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default_data = os.path.normpath(os.path.join(here, "..", "..", "..", "shared", "data", "real-sky"))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--startrack", required=True)
    ap.add_argument("--db", required=True)
    ap.add_argument("--data", default=default_data)
    args = ap.parse_args()
    peers_path = os.path.join(args.data, "peers.jsonl")
    if not os.path.exists(peers_path):
        print(f"realsky_sip: {peers_path} is absent; nothing to measure (skipped)")
        return 0
    files = [json.loads(line)["file"] for line in open(peers_path)]
    workdir = tempfile.mkdtemp(prefix="realsky_sip_")
    # One process per folder, each with its own --wcs-dir: the two folders hold the same
    # frames under the same stems (TIFF and JPEG), whose headers would overwrite each other.
    results = []
    folders = sorted({os.path.dirname(f) for f in files}, key=[os.path.dirname(f) for f in files].index)
    by_file = {}
    for folder in folders:
        these = [f for f in files if os.path.dirname(f) == folder]
        out = os.path.join(workdir, folder or "top")
        res = subprocess.run([args.startrack, "solve", "--json", "--db", args.db, "--wcs-dir", out]
                             + [os.path.join(args.data, f) for f in these],
                             capture_output=True, text=True)
        lines = [json.loads(line) for line in res.stdout.splitlines() if line.strip()]
        by_file.update(zip(these, lines))
    results = [by_file.get(f, {"solved": False, "reason": "no output"}) for f in files]
    print(f"{'file':58s} {'stars':>5s} {'TAN_rms':>8s} {'order':>5s} {'SIP_rms':>8s} "
          f"{'held_out':>8s}  held-out RMS per form (\"; 3r = radial only)")
    rows = []
    for f, j in zip(files, results):
        if not j.get("solved"):
            print(f"{f:58s} not solved: {j.get('reason', j.get('error', ''))}")
            continue
        s = j.get("wcs_sip")
        if s is None:
            print(f"{f:58s} no wcs_sip ({j.get('wcs_error', 'no WCS')})")
            continue
        ctype = astropy_ctype(j["wcs"])
        expect = "RA---TAN" if s["order"] == "tan" else "RA---TAN-SIP"
        if ctype is not None and ctype != expect:
            print(f"{f}: astropy reads CTYPE1 {ctype}, expected {expect}", file=sys.stderr)
            return 1
        per_order = " ".join(f"{o['order']}{'r' if o.get('terms') == 'radial' else ''}:"
                             f"{o['held_out_rms_arcsec']:.2f}" for o in s["orders"])
        held = f"{s['held_out_rms_arcsec']:8.2f}" if s["order"] != "tan" else "       -"
        order = str(s["order"]) + ("r" if s.get("terms") == "radial" else "")
        print(f"{f:58s} {s['stars']:5d} {s['tan_rms_arcsec']:8.2f} {order:>5s} "
              f"{s['rms_arcsec']:8.2f} {held}  {per_order}")
        rows.append((f, s))
    shutil.rmtree(workdir, ignore_errors=True)
    print()
    for f, s in rows:
        print(f"{f}: {s['reason']}")
    sip = [s for _, s in rows if s["order"] != "tan"]
    print()
    print(f"{len(rows)} of {len(files)} images solved with a WCS; SIP chosen on {len(sip)}, "
          f"TAN kept on {len(rows) - len(sip)}")
    if rows:
        print(f"  WCS RMS on the matched stars, median over all: TAN "
              f"{statistics.median(s['tan_rms_arcsec'] for _, s in rows):.2f}\", chosen WCS "
              f"{statistics.median(s['rms_arcsec'] for _, s in rows):.2f}\"")
    if sip:
        print(f"  where SIP was chosen: TAN {statistics.median(s['tan_rms_arcsec'] for s in sip):.2f}\" "
              f"-> SIP {statistics.median(s['rms_arcsec'] for s in sip):.2f}\" in-sample, "
              f"{statistics.median(s['held_out_rms_arcsec'] for s in sip):.2f}\" held out (medians)")
    if ctype is None:
        print("  (astropy not installed: CTYPE of the written headers not checked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
