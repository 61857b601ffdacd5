"""Parses the SVG figures of `startrack calibrate --report DIR` as XML and lists what a reader
needs in each: title, axis labels (with their units), tick labels per axis, scale-arrow labels.

Usage: check_report_svg.py DIR FIGURE.svg...
Prints one JSON object: per figure {title, panels, axis_labels [...], x_ticks, y_ticks (counts,
minimum over the panels), scale_arrows [...]}, or {"error": ...} for a file that is not XML.
"""
import json
import os
import sys
import xml.etree.ElementTree as ET

NS = "{http://www.w3.org/2000/svg}"


def texts(node, cls):
    return ["".join(t.itertext()) for t in node.iter(NS + "text") if t.get("class") == cls]


def figure(path):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        return {"error": str(e)}
    title = root.find(NS + "title")
    panels = [g for g in root.findall(NS + "g")]
    out = {"title": title.text if title is not None else "", "panels": len(panels),
           "panel_titles": [], "axis_labels": [], "x_ticks": None, "y_ticks": None,
           "scale_arrows": []}
    for p in panels:
        out["panel_titles"] += texts(p, "title")
        for axis in ("x", "y"):
            for g in p.iter(NS + "g"):
                if g.get("class") == axis + "-axis":
                    n = len(texts(g, "tick"))
                    key = axis + "_ticks"
                    out[key] = n if out[key] is None else min(out[key], n)
                    out["axis_labels"] += texts(g, "axis-label")
        for g in p.iter(NS + "g"):
            if g.get("class") == "scale-arrow":
                out["scale_arrows"].append("".join(g.itertext()))
    return out


def main():
    d = sys.argv[1]
    print(json.dumps({f: figure(os.path.join(d, f)) for f in sys.argv[2:]}))


if __name__ == "__main__":
    main()
