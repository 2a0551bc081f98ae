#!/usr/bin/env python3
"""Checks a utcell .nde export against the NDE schemas and the server's API.

  check_nde.py --file JOB.nde --server http://127.0.0.1:PORT --job ID
               [--schemas DIR] [--samples N]

- Properties and /Public/Setup are valid against Properties-Schema-4.3.0 and
  Setup-Schema-4.3.0 (tests/nde/schemas, the format's MIT-licensed schemas);
- every dataset the Setup names exists, with the shape its dimensions give;
- for N records spread over the scan: the node the file assigned each to is
  the nearest (within half a pitch), the node's A-scan in 0-AScanAmplitude
  equals GET /ascans/{index}'s samples and GET /ascans?u_mm=&v_mm= at the
  record's exact position (RecordPositions), and the status says hasData;
- 2-CScanPeak and 3-CScanTime equal cscan.json and cscan.json?quantity=tof
  cell for cell (the peak converted back to dB re the sound area), NaN where
  the grid has null;
- with --pulse-echo (a weld inspection, which has no cscan.json): the Setup's
  process is pulseEcho with one probe on an angle-beam wedge, the grid is the
  stored settings' raster, and at each sampled node the C-scans are its
  A-scan's largest |count| (% of full scale) and that sample's time.
Debian's python3-h5py and python3-jsonschema (scripts/install-deps.sh --test).
Prints what it checked; exits 1 at the first mismatch.
"""
import argparse
import json
import math
import os
import random
import sys
import urllib.request

import h5py
import jsonschema
import numpy as np


def fail(message):
    print("check_nde: FAIL: " + message, file=sys.stderr)
    sys.exit(1)


def get(server, path):
    with urllib.request.urlopen(server + path, timeout=60) as r:
        return json.load(r)


def text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8")
    return str(value)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser()
    p.add_argument("--file", required=True)
    p.add_argument("--server", required=True)
    p.add_argument("--job", required=True)
    p.add_argument("--schemas", default=os.path.join(here, "schemas"))
    p.add_argument("--samples", type=int, default=40)
    p.add_argument("--pulse-echo", action="store_true")
    a = p.parse_args()

    with open(os.path.join(a.schemas, "Setup-Schema-4.3.0.json")) as f:
        setup_schema = json.load(f)
    with open(os.path.join(a.schemas, "Properties-Schema-4.3.0.json")) as f:
        properties_schema = json.load(f)

    f = h5py.File(a.file, "r")
    properties = json.loads(text(f["Properties"][()]))
    setup = json.loads(text(f["Public/Setup"][()]))
    try:
        jsonschema.Draft4Validator(properties_schema).validate(properties)
        jsonschema.Draft4Validator(setup_schema).validate(setup)
    except jsonschema.ValidationError as e:
        fail("schema: %s at %s" % (e.message, list(e.absolute_path)))
    print("check_nde: Properties and Setup valid against the 4.3.0 schemas")

    datasets = {d["dataClass"]: d for d in setup["groups"][0]["datasets"]}
    for cls in ("AScanAmplitude", "AScanStatus", "CScanPeak", "CScanTime"):
        if cls not in datasets:
            fail("the Setup names no %s dataset" % cls)
        d = datasets[cls]
        shape = tuple(dim["quantity"] for dim in d["dimensions"])
        if d["path"] not in f:
            fail("no dataset at %s" % d["path"])
        if f[d["path"]].shape != shape:
            fail("%s has shape %s, its dimensions say %s" %
                 (d["path"], f[d["path"]].shape, shape))
    amplitude = f[datasets["AScanAmplitude"]["path"]]
    status = f[datasets["AScanStatus"]["path"]][()]
    peak = f[datasets["CScanPeak"]["path"]][()]
    time = f[datasets["CScanTime"]["path"]][()]
    u_dim, v_dim = datasets["AScanAmplitude"]["dimensions"][:2]
    width, height = u_dim["quantity"], v_dim["quantity"]
    positions = f["Private/utcell/RecordPositions"][()]
    record_nodes = f["Private/utcell/RecordNodes"][()]
    node_records = f["Private/utcell/NodeRecords"][()]
    period = float(f["Private/utcell"].attrs["v_period_mm"])
    print("check_nde: datasets %d x %d nodes, %d samples, %d records" %
          (width, height, amplitude.shape[2], positions.shape[0]))

    job = "/api/v1/jobs/" + a.job
    if a.pulse_echo:
        check_pulse_echo(a, f, setup, amplitude, status, peak, time, u_dim,
                         v_dim, positions, record_nodes, node_records, job)
        return

    # The C-scans against cscan.json, cell for cell.
    amp_grid = get(a.server, job + "/cscan.json")
    tof_grid = get(a.server, job + "/cscan.json?quantity=tof")
    reference = get(a.server, job + "/report")["imaging"][
        "reference_db_re_full_scale"]
    if (amp_grid["width"], amp_grid["height"]) != (width, height):
        fail("cscan.json is %d x %d" % (amp_grid["width"], amp_grid["height"]))
    for name, value, axis in (("u0_mm", amp_grid["u0_mm"], u_dim["offset"]),
                              ("v0_mm", amp_grid["v0_mm"], v_dim["offset"]),
                              ("pitch_u_mm", amp_grid["pitch_u_mm"],
                               u_dim["resolution"]),
                              ("pitch_v_mm", amp_grid["pitch_v_mm"],
                               v_dim["resolution"])):
        if not math.isclose(value * 1e-3, axis, rel_tol=1e-12, abs_tol=1e-15):
            fail("%s %r is not the Setup's %r m" % (name, value, axis))
    cells = 0
    for r in range(height):
        for c in range(width):
            want_db = amp_grid["values"][r][c]
            want_us = tof_grid["values"][r][c]
            got_peak, got_time = peak[c, r], time[c, r]
            if want_db is None:
                if not math.isnan(got_peak):
                    fail("CScanPeak[%d, %d] = %r, cscan.json null" %
                         (c, r, got_peak))
            else:
                got_db = 20 * math.log10(got_peak / 100.0) - reference
                if abs(got_db - want_db) > 1e-9 + 1e-12 * abs(want_db):
                    fail("CScanPeak[%d, %d] is %.9f dB, cscan.json %.9f" %
                         (c, r, got_db, want_db))
                cells += 1
            if want_us is None:
                if not math.isnan(got_time):
                    fail("CScanTime[%d, %d] = %r, cscan.json null" %
                         (c, r, got_time))
            elif abs(got_time * 1e6 - want_us) > 1e-9:
                fail("CScanTime[%d, %d] is %r us, cscan.json %r" %
                     (c, r, got_time * 1e6, want_us))
    print("check_nde: CScanPeak and CScanTime equal cscan.json (%d cells "
          "with data)" % cells)

    # Status: hasData exactly where a node holds a record's A-scan.
    has = (status & 1) != 0
    if not np.array_equal(has, node_records >= 0):
        fail("hasData differs from NodeRecords >= 0")

    # A sample of records: the nodes they were assigned, their A-scans.
    held = np.argwhere(node_records >= 0)
    if len(held) == 0:
        fail("no node holds an A-scan")
    rng = random.Random(1)
    picks = [tuple(held[rng.randrange(len(held))]) for _ in range(a.samples)]
    pu, pv = amp_grid["pitch_u_mm"], amp_grid["pitch_v_mm"]
    for c, r in picks:
        index = int(node_records[c, r])
        u, v = positions[index]
        if tuple(record_nodes[index]) != (c, r):
            fail("record %d assigned to %s, node (%d, %d) holds it" %
                 (index, tuple(record_nodes[index]), c, r))
        du = u - (amp_grid["u0_mm"] + c * pu)
        dv = v - (amp_grid["v0_mm"] + r * pv)
        if period > 0:
            dv -= period * round(dv / period)
        if abs(du) > 0.5 * pu + 1e-9 or abs(dv) > 0.5 * pv + 1e-9:
            fail("record %d is (%g, %g) mm from its node" % (index, du, dv))
        by_index = get(a.server, "%s/ascans/%d" % (job, index))
        if by_index["u_mm"] != u or by_index["v_mm"] != v:
            fail("record %d is at (%r, %r), RecordPositions (%r, %r)" %
                 (index, by_index["u_mm"], by_index["v_mm"], u, v))
        samples = amplitude[c, r, :]
        if not np.array_equal(samples, np.array(by_index["samples"],
                                                dtype=np.int16)):
            fail("node (%d, %d): the A-scan differs from record %d's" %
                 (c, r, index))
        nearest = get(a.server, "%s/ascans?u_mm=%r&v_mm=%r" %
                      (job, float(u), float(v)))
        if not np.array_equal(samples, np.array(nearest["samples"],
                                                dtype=np.int16)):
            fail("node (%d, %d): the A-scan differs from the one at (%r, %r)"
                 % (c, r, u, v))
    print("check_nde: %d A-scans equal the API's at the same (u, v)" %
          len(picks))
    print("check_nde: ok")


def check_pulse_echo(a, f, setup, amplitude, status, peak, time, u_dim, v_dim,
                     positions, record_nodes, node_records, job):
    process = setup["groups"][0]["processes"][0]["ultrasonicConventional"]
    if process.get("pulseEcho") != {"probeId": 0}:
        fail("the acquisition is not pulseEcho of probe 0: %r" % process)
    if len(setup["probes"]) != 1 or "angleBeamWedge" not in setup["wedges"][0]:
        fail("not one probe on an angle-beam wedge")
    width, height = u_dim["quantity"], v_dim["quantity"]
    if width * height != positions.shape[0]:
        fail("%d x %d nodes for %d records" % (width, height,
                                              positions.shape[0]))
    has = (status & 1) != 0
    if not np.array_equal(has, node_records >= 0):
        fail("hasData differs from NodeRecords >= 0")
    if not has.all():
        fail("%d nodes of the raster hold no record" % (~has).sum())
    u0, pu = u_dim["offset"] * 1e3, u_dim["resolution"] * 1e3
    v0, pv = v_dim["offset"] * 1e3, v_dim["resolution"] * 1e3
    rng = random.Random(1)
    picks = [(rng.randrange(width), rng.randrange(height))
             for _ in range(a.samples)]
    for c, r in picks:
        index = int(node_records[c, r])
        u, v = positions[index]
        if tuple(record_nodes[index]) != (c, r):
            fail("record %d assigned to %s, node (%d, %d) holds it" %
                 (index, tuple(record_nodes[index]), c, r))
        if (abs(u - (u0 + c * pu)) > 0.5 * pu + 1e-9 or
                abs(v - (v0 + r * pv)) > 0.5 * pv + 1e-9):
            fail("record %d at (%g, %g) is far from its node" % (index, u, v))
        by_index = get(a.server, "%s/ascans/%d" % (job, index))
        if by_index["weld"]["s_mm"] != u or by_index["weld"]["y_mm"] != v:
            fail("record %d is at s, y (%r, %r), RecordPositions (%r, %r)" %
                 (index, by_index["weld"]["s_mm"], by_index["weld"]["y_mm"],
                  u, v))
        want = np.array(by_index["samples"], dtype=np.int16)
        samples = amplitude[c, r, :]
        if not np.array_equal(samples, want):
            fail("node (%d, %d): the A-scan differs from record %d's" %
                 (c, r, index))
        nearest = get(a.server, "%s/ascans?u_mm=%r&v_mm=%r" %
                      (job, float(u), float(v)))
        if nearest["index"] != index:
            fail("(%r, %r): the nearest is record %d, not %d" %
                 (u, v, nearest["index"], index))
        mags = np.abs(want.astype(np.int32))
        at = int(np.argmax(mags))
        want_peak = 100.0 * mags[at] / by_index["full_scale_counts"]
        want_time = (by_index["start_us"] +
                     at / by_index["sample_rate_mhz"]) * 1e-6
        if abs(peak[c, r] - want_peak) > 1e-9:
            fail("CScanPeak[%d, %d] = %r, the A-scan's peak %r %%" %
                 (c, r, peak[c, r], want_peak))
        if abs(time[c, r] - want_time) > 1e-15:
            fail("CScanTime[%d, %d] = %r, the A-scan's peak at %r s" %
                 (c, r, time[c, r], want_time))
    print("check_nde: %d pulse-echo A-scans and their C-scan cells equal the "
          "API's at the same (s, y)" % len(picks))
    print("check_nde: ok")


if __name__ == "__main__":
    main()
