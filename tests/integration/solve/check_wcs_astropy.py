"""Reads a startrack WCS header with astropy and maps the pixels of a table through it.

Usage: check_wcs_astropy.py HEADER TABLE
TABLE: whitespace columns x_px y_px ra_deg dec_deg (pixel convention: 0-based, the image's
column and row; the sky: the sensor model's direction of that pixel).
Prints one JSON object: sip (bool), and for every row the astropy RA/Dec (all_pix2world,
origin 0) and the pixel back from the model's RA/Dec (all_world2pix, origin 0).
"""
import json
import sys
import warnings

import numpy as np
from astropy.io import fits
from astropy.wcs import WCS


def main():
    header = fits.getheader(sys.argv[1])
    table = np.loadtxt(sys.argv[2], ndmin=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wcs = WCS(header)
    x, y, ra, dec = table.T
    ra_out, dec_out = wcs.all_pix2world(x, y, 0)
    x_back, y_back = wcs.all_world2pix(ra, dec, 0, tolerance=1e-8, maxiter=100)
    print(json.dumps({
        "sip": wcs.sip is not None,
        "ctype": list(wcs.wcs.ctype),
        "ra_deg": ra_out.tolist(),
        "dec_deg": dec_out.tolist(),
        "x_px": x_back.tolist(),
        "y_px": y_back.tolist(),
    }))


if __name__ == "__main__":
    main()
