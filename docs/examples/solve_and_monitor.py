#!/usr/bin/env python3
"""Solve an image with the startrack Python module, solve it again from its centroids, then
print live attitudes of startrackd for a while (docs/python.md).

  PYTHONPATH=build/python python3 docs/examples/solve_and_monitor.py IMAGE \
      [--db build/state/wide-10deg.stpdb] [--sensor-id star-1] [--monitor-s 10]
"""
import argparse

import startrack


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("image", help="FITS, PNG, TIFF or JPEG file")
    parser.add_argument("--db", default="build/state/wide-10deg.stpdb", help="pattern database")
    parser.add_argument("--sensor-id", default=None, help="startrackd's sensor id (default: any)")
    parser.add_argument("--monitor-s", type=float, default=10.0,
                        help="stop monitoring after this long without an attitude (0: skip)")
    args = parser.parse_args()

    db = startrack.Database(args.db)  # memory-mapped once, for every call below
    result = startrack.solve_from_image(args.image, db, return_matches=True)
    if not result["solved"]:
        print("not solved:", result["reason"])
        return 1
    print(f"RA {result['RA']:.5f}  Dec {result['Dec']:+.5f}  Roll {result['Roll']:.3f}  "
          f"FOV {result['FOV']:.3f} deg  RMSE {result['RMSE']:.1f}\"  {result['Matches']} stars  "
          f"P(false) {result['Prob']:.1e}  {result['T_extract']:.1f} + {result['T_solve']:.1f} ms")
    for (y, x), (ra, dec, mag), hip in list(zip(result["matched_centroids"],
                                               result["matched_stars"],
                                               result["matched_catID"]))[:5]:
        print(f"  HIP {hip:6d}  V {mag:4.1f}  at (y, x) = ({y:7.2f}, {x:7.2f})  "
              f"RA {ra:9.4f}  Dec {dec:+8.4f}")

    # From centroids, tetra3-style: (y, x) from the image corner, with their fluxes.
    stars = startrack.extract(args.image)
    again = startrack.solve_from_centroids(stars["centroids"], (stars["height"], stars["width"]),
                                           db, flux=stars["flux"], fov_estimate=result["FOV"])
    print(f"from {len(stars['flux'])} centroids: {again['status']}  RA {again['RA']:.5f}  "
          f"Dec {again['Dec']:+.5f}")

    if args.monitor_s > 0:
        # One dict per attitude (the fields of `startrack monitor --json`); CYCLONEDDS_URI
        # chooses the network, as for every startrack process; Ctrl-C ends.
        with startrack.Monitor(args.sensor_id, timeout_s=args.monitor_s) as monitor:
            for a in monitor:
                print(a["frame_time"]["utc"], a["status"], f"RA {a['ra_deg']:.5f}",
                      f"Dec {a['dec_deg']:+.5f}", f"roll {a['roll_deg']:.4f}",
                      f"sigma {a['sigma_cross_boresight_arcsec']:.2f}\"")
            print(f"no attitude for {args.monitor_s} s ({monitor.matched_writers} writers)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
