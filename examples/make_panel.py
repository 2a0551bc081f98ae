#!/usr/bin/env python3
"""Writes examples/panel.stl: a curved composite panel for the README's walkthrough.

The panel is one sheet of a cylinder of radius 600 mm: 300 mm of arc (along W x) by
200 mm (along W y), convex side up (+z), its crown on z = 0. The server models the
wall behind the sheet from the upload's thickness_mm. ASCII STL, facets wound
counter-clockwise seen from outside. Run from the repository root:

    python3 examples/make_panel.py > examples/panel.stl
"""
import math
import sys

RADIUS_MM = 600.0
ARC_MM = 300.0
WIDTH_MM = 200.0
ARC_CELLS = 40  # 7.5 mm of arc each: the chord is within 0.012 mm of the cylinder
WIDTH_CELLS = 4


def point(i, j):
    theta = (i / ARC_CELLS - 0.5) * ARC_MM / RADIUS_MM
    return (RADIUS_MM * math.sin(theta), WIDTH_MM * j / WIDTH_CELLS,
            RADIUS_MM * (math.cos(theta) - 1.0))


def normal(a, b, c):
    u = [b[k] - a[k] for k in range(3)]
    v = [c[k] - a[k] for k in range(3)]
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    length = math.sqrt(sum(x * x for x in n))
    return tuple(x / length for x in n)


def fmt(p):
    return " ".join("%.6f" % (round(x, 6) + 0.0) for x in p)  # no "-0.000000"


def main():
    out = ["solid panel"]
    for i in range(ARC_CELLS):
        for j in range(WIDTH_CELLS):
            p00, p10 = point(i, j), point(i + 1, j)
            p01, p11 = point(i, j + 1), point(i + 1, j + 1)
            for tri in ((p00, p10, p11), (p00, p11, p01)):
                out.append("facet normal " + fmt(normal(*tri)))
                out.append("outer loop")
                out.extend("vertex " + fmt(p) for p in tri)
                out.append("endloop")
                out.append("endfacet")
    out.append("endsolid panel")
    sys.stdout.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
