#!/usr/bin/env python3
"""Checks a pickplace report's numbers against the files it was made from.

    report_check.py REPORT.html [--calibration report.json] [--registration register.json]
                    [--trajectory traj.csv] [--sort sort_summary.json] [--track track_summary.json]
                    [--sections calibration,registration,...]

Reads the page's embedded data (<script type="application/json" id="pickplace-report-data">) and
recomputes every figure's numbers from the sources independently: per-image errors, the
residuals (whose per-image means must equal the solver's own), the histogram and radius bins,
poses, maps, the correction steps, the trajectory's peaks and tracking error, the sorting totals
and the tracking statistics. The tables in the page must show the headline numbers too.
"""

import argparse
import csv
import html as htmllib
import json
import math
import re
import sys

TOL = 1e-9
# Residuals are stored rounded to 1e-6 px (calibrate's report): per-image means agree to this.
RESIDUAL_MEAN_TOL_PX = 2e-5
failures = []


def fail(message):
    failures.append(message)
    print("FAIL: " + message)


def close(a, b, tol=TOL, what=""):
    if a is None or b is None:
        if a is not b:
            fail("%s: %r != %r" % (what, a, b))
        return
    if abs(a - b) > tol * max(1.0, abs(a), abs(b)):
        fail("%s: %r != %r" % (what, a, b))


def embedded(page):
    m = re.search(r'<script type="application/json" id="pickplace-report-data">(.*?)</script>',
                  page, re.S)
    if not m:
        fail("no embedded data")
        sys.exit(1)
    return json.loads(m.group(1))


def percentile(sorted_values, fraction):
    rank = math.ceil(fraction * len(sorted_values))
    return sorted_values[min(max(rank, 1), len(sorted_values)) - 1]


def stats(values):
    v = sorted(x for x in values if x is not None and math.isfinite(x))
    if not v:
        return None
    n = len(v)
    return {"count": n, "mean": sum(v) / n, "rms": math.sqrt(sum(x * x for x in v) / n),
            "median": v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2]),
            "p95": percentile(v, 0.95), "max": v[-1], "min": v[0]}


def check_stats(got, values, what):
    want = stats(values)
    if want is None:
        if got["count"] != 0:
            fail("%s: count %s, expected 0" % (what, got["count"]))
        return
    for k, v in want.items():
        close(got[k], v, 1e-9, "%s.%s" % (what, k))


def in_page(page, text, what):
    if text not in page:
        fail("%s: '%s' is not in the page's tables" % (what, text))


def section(data, kind):
    found = [s for s in data["sections"] if s["kind"] == kind]
    if len(found) != 1:
        fail("%d %s sections, expected 1" % (len(found), kind))
        sys.exit(1)
    return found[0]


def check_calibration(page, data, path):
    src = json.load(open(path))
    s = section(data, "calibration")
    d = s["data"]
    for k in ("rms_px", "mean_error_px"):
        close(d["summary"][k], src[k], TOL, "calibration summary " + k)
    for k in ("images_used", "images_rejected", "corners_used", "corners_rejected"):
        if d["summary"][k] != src[k]:
            fail("calibration summary %s: %s != %s" % (k, d["summary"][k], src[k]))
    in_page(page, "%.4f" % src["rms_px"], "calibration RMS")
    in_page(page, "%.4f" % src["mean_error_px"], "calibration mean error")
    threshold = src["options"]["max_image_mean_error_px"] if src["options"]["reject_outliers"] else None
    close(d["summary"]["threshold_px"], threshold, TOL, "rejection threshold")
    if [im["file"] for im in d["images"]] != [im["file"] for im in src["images"]]:
        fail("calibration: the images differ")
    for got, im in zip(d["images"], src["images"]):
        if got["used"] != im["used"]:
            fail("%s: used %s != %s" % (im["file"], got["used"], im["used"]))
        close(got["mean_error_px"], im.get("mean_error_px"), TOL, im["file"] + " mean error")
    # Residuals: every used image's corners; their per-image mean is the solver's mean error.
    r = d["residuals"]
    total_used = 0
    for i, im in enumerate(src["images"]):
        if not im["used"]:
            if "residuals" in im:
                fail("%s: a rejected image has residuals" % im["file"])
            continue
        rows = [row for row in im["residuals"] if row[3] is not None]
        used = [math.hypot(row[3], row[4]) for row in rows if row[5]]
        total_used += len(used)
        if len(used) != im["corners_used"]:
            fail("%s: %d used residuals, corners_used %d" % (im["file"], len(used), im["corners_used"]))
        if used:
            close(sum(used) / len(used), im["mean_error_px"], RESIDUAL_MEAN_TOL_PX,
                  im["file"] + ": mean |residual| vs the solver's mean error")
            close(max(used), im["max_error_px"], RESIDUAL_MEAN_TOL_PX, im["file"] + ": max |residual|")
        mine = [k for k in range(len(r["image"])) if r["image"][k] == i]
        if len(mine) != len(rows):
            fail("%s: %d residuals on the page, %d in the report" % (im["file"], len(mine), len(rows)))
        for k, row in zip(mine, rows):
            if (r["corner"][k], r["x"][k], r["y"][k], r["dx"][k], r["dy"][k], r["used"][k]) != tuple(row):
                fail("%s: residual %s differs: %s" % (im["file"], row, (r["corner"][k], r["dx"][k])))
                break
    if total_used != src["corners_used"]:
        fail("used residuals %d != corners_used %d" % (total_used, src["corners_used"]))
    norms = [math.hypot(r["dx"][k], r["dy"][k]) for k in range(len(r["dx"])) if r["used"][k]]
    check_stats(d["residual_stats"], norms, "residual stats")
    h = d["histogram"]
    if sum(h["counts"]) != len(norms):
        fail("histogram holds %d corners, %d used" % (sum(h["counts"]), len(norms)))
    step = h["step"]
    want = [0] * len(h["counts"])
    for x in norms:
        want[min(len(want) - 1, int(math.floor(x / step)))] += 1
    if want != h["counts"]:
        fail("histogram counts %s, recomputed %s" % (h["counts"], want))
    w, ht = src["image_size"]
    cx, cy = 0.5 * (w - 1), 0.5 * (ht - 1)
    max_r = math.hypot(0.5 * w, 0.5 * ht)
    bins = d["radius"]["bins"]
    groups = [[] for _ in bins]
    for k in range(len(r["dx"])):
        if not r["used"][k]:
            continue
        radius = math.hypot(r["x"][k] - cx, r["y"][k] - cy)
        groups[min(len(bins) - 1, max(0, int(math.floor(radius / max_r * len(bins)))))].append(
            math.hypot(r["dx"][k], r["dy"][k]))
    for b, g in zip(bins, groups):
        if b["count"] != len(g):
            fail("radius bin %.0f-%.0f: %d corners, recomputed %d" % (b["from"], b["to"], b["count"], len(g)))
        elif g:
            close(b["median"], stats(g)["median"], 1e-9, "radius bin median")
    # Poses: one per used image, the report's matrices.
    used_images = [im for im in src["images"] if im["used"]]
    if len(d["poses"]) != len(used_images):
        fail("%d poses for %d used images" % (len(d["poses"]), len(used_images)))
    for p, im in zip(d["poses"], used_images):
        if p["camera_T_board"] != im["camera_T_board"]:
            fail("%s: pose differs" % im["file"])
    # Maps.
    if "uncertainty" in src:
        if d["uncertainty"]["values"] != src["uncertainty"]["sigma_px"]:
            fail("uncertainty map differs")
        if d["uncertainty"]["in_board_region"] != src["uncertainty"]["in_board_region"]:
            fail("uncertainty region differs")
    xv = src.get("cross_validation", {}).get("difference")
    if xv:
        if d["cross_validation"]["values"] != xv["difference_px"]:
            fail("cross-validation map differs")
        close(d["cross_validation"]["rms_board_region_px"], xv["rms_board_region_px"], TOL, "xval rms")
    elif "cross_validation" in d:
        fail("a cross-validation map the report does not have")
    if len(d["rejected_corners"]) != len(src["dropped_corners"]):
        fail("%d rejected corners, the report has %d" % (len(d["rejected_corners"]), len(src["dropped_corners"])))
    if len(d["rejected_images"]) != sum(1 for im in src["images"] if not im["used"]):
        fail("rejected images differ")
    for k, v in (("camera", src["camera_file"]), ("dataset", src["dataset"])):
        if v not in s["provenance"].get(k, ""):
            fail("provenance %s: '%s' does not name %s" % (k, s["provenance"].get(k), v))
    print("calibration: %d images, %d residuals (%d used), %d poses, %d histogram bins checked" % (
        len(d["images"]), len(r["dx"]), len(norms), len(d["poses"]), len(h["counts"])))


def check_registration(page, data, path):
    src = json.load(open(path))
    d = section(data, "registration")["data"]
    loc = src["localization"]
    if len(d["steps"]) != len(loc["steps"]):
        fail("%d steps, the report has %d" % (len(d["steps"]), len(loc["steps"])))
    for got, step in zip(d["steps"], loc["steps"]):
        check_stats(got["stats"], step["errors_mm"], "step '%s'" % step["name"])
        # The command's own figures agree with the page's.
        for k_page, k_src in (("mean", "mean_mm"), ("rms", "rms_mm"), ("p95", "p95_mm"), ("max", "max_mm")):
            close(got["stats"][k_page], step[k_src], 1e-9, "step '%s' %s" % (step["name"], k_page))
        in_page(page, htmllib.escape(step["name"], quote=True), "step name")
        in_page(page, "%.3f" % step["mean_mm"], "step mean")
    if len(d["balls"]) != len(loc["balls"]):
        fail("%d balls, the report has %d" % (len(d["balls"]), len(loc["balls"])))
    for b, sb in zip(d["balls"], loc["balls"]):
        if sb["located_mm"] is not None:
            e = math.dist(sb["located_mm"], sb["true_mm"])
            close(b["error_mm"], e, 1e-9, sb["label"] + " error")
            close(e, loc["steps"][-1]["errors_mm"][loc["balls"].index(sb)], 1e-9,
                  sb["label"] + " error vs the last step")
    if len(d["board_grid"]["corners_px"]) != loc["board_inner_cols"] * loc["board_inner_rows"]:
        fail("board grid size")
    close(d["registration"]["rms_px"], src["registration"]["rms_px"], TOL, "registration rms")
    close(d["refinement"]["ball_rms_px"], src["joint_refinement"]["ball_rms_px"], TOL, "ball rms")
    print("registration: %d steps, %d balls checked" % (len(d["steps"]), len(d["balls"])))


def check_trajectory(page, data, path):
    rows = list(csv.reader(open(path)))
    header, rows = rows[0], [[float(x) if x != "" else None for x in r] for r in rows[1:]]
    d = section(data, "motion")["data"]
    if d["t_s"] != [r[0] for r in rows]:
        fail("trajectory times differ")
    for j in range(3):
        if d["q_deg"][j] != [r[1 + j] for r in rows]:
            fail("q%d differs" % (j + 1))
        peak_v = max(abs(r[4 + j]) for r in rows)
        peak_a = max(abs(r[7 + j]) for r in rows)
        close(d["stats"][j]["peak_velocity_deg_s"], peak_v, TOL, "peak velocity J%d" % (j + 1))
        close(d["stats"][j]["peak_acceleration_deg_s2"], peak_a, TOL, "peak acceleration J%d" % (j + 1))
        lim = d["limits"][j]
        within = (min(r[1 + j] for r in rows) >= lim["min_deg"] - 1e-6 * (lim["max_deg"] - lim["min_deg"])
                  and max(r[1 + j] for r in rows) <= lim["max_deg"] + 1e-6 * (lim["max_deg"] - lim["min_deg"])
                  and peak_v <= lim["max_velocity_deg_s"] * (1 + 1e-6)
                  and peak_a <= lim["max_acceleration_deg_s2"] * (1 + 1e-6))
        if d["stats"][j]["within_limits"] != within:
            fail("J%d within limits: %s, recomputed %s" % (j + 1, d["stats"][j]["within_limits"], within))
        in_page(page, "%.1f" % peak_v, "peak velocity")
    if "qm1" in header:
        for j in range(3):
            errors = [r[10 + j] - r[1 + j] for r in rows if r[10 + j] is not None]
            st = d["error_stats"][j]
            close(st["rms_deg"], math.sqrt(sum(e * e for e in errors) / len(errors)), 1e-9, "rms error J%d" % (j + 1))
            close(st["max_abs_deg"], max(abs(e) for e in errors), 1e-9, "max error J%d" % (j + 1))
            if st["count"] != len(errors):
                fail("J%d error samples %d, expected %d" % (j + 1, st["count"], len(errors)))
    elif "error_deg" in d:
        fail("a tracking error for a trajectory without measured angles")
    print("motion %s: %d samples checked%s" % (path, len(rows), ", with the tracking error" if "qm1" in header else ""))


def check_sort(page, data, path):
    src = json.load(open(path))
    d = section(data, "sorting")["data"]
    counted = {"balls": len(src["balls"]), "retries": sum(b.get("retries", 0) for b in src["balls"])}
    for o in ("sorted", "skipped", "failed"):
        counted[o] = sum(1 for b in src["balls"] if b["outcome"] == o)
    for k, v in counted.items():
        if d["counted"][k] != v:
            fail("sorting %s: %s, recomputed %s" % (k, d["counted"][k], v))
    errors = []
    for got, b in zip(d["balls"], src["balls"]):
        e = math.dist(b["detected_mm"], b["true_mm"]) if b.get("detected_mm") and b.get("true_mm") else None
        close(got["error_mm"], e, 1e-12, "ball %d error" % b["id"])
        errors.append(e)
        for k in ("pick_start_s", "pick_end_s", "place_end_s", "outcome", "reason"):
            if got[k] != b.get(k):
                fail("ball %d %s: %r != %r" % (b["id"], k, got[k], b.get(k)))
        if b["reason"]:
            in_page(page, htmllib.escape(b["reason"], quote=True), "ball reason")
    check_stats(d["error_stats"], [e for e in errors if e is not None], "sorting errors")
    print("sorting: %d balls, %d photos checked" % (len(d["balls"]), len(d["photos"])))


def check_track(page, data, path):
    src = json.load(open(path))
    d = section(data, "tracking")["data"]
    for k in ("rms_error_mm", "max_error_mm", "time_to_reach_s"):
        close(d["summary"][k], src[k], TOL, "tracking " + k)
        in_page(page, ("%.3f" if k == "time_to_reach_s" else "%.2f") % src[k], "tracking " + k)
    log_path = path.rsplit("/", 1)[0] + "/" + src["log"] if "/" in path else src["log"]
    rows = list(csv.DictReader(open(log_path)))
    errors = [float(r["error_mm"]) for r in rows if r["error_mm"] != ""]
    check_stats(d["log_stats"]["error"], errors, "tracking log error")
    close(d["log_stats"]["error"]["rms"], src["rms_error_mm"], 1e-3, "log rms vs summary")
    detected = sum(1 for r in rows if r["detected"] == "1")
    if d["log_stats"]["detected_frames"] != detected:
        fail("detected frames %s != %s" % (d["log_stats"]["detected_frames"], detected))
    print("tracking: %d frames checked" % len(rows))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("report")
    p.add_argument("--calibration")
    p.add_argument("--registration")
    p.add_argument("--trajectory", action="append", default=[])
    p.add_argument("--sort")
    p.add_argument("--track")
    p.add_argument("--sections", help="the section kinds expected, in page order")
    a = p.parse_args()
    page = open(a.report, encoding="utf-8").read()
    data = embedded(page)
    if data["format"] != "pickplace-report-data" or data["version"] != 1:
        fail("embedded data format %s/%s" % (data["format"], data["version"]))
    kinds = [s["kind"] for s in data["sections"]]
    if a.sections and kinds != a.sections.split(","):
        fail("sections %s, expected %s" % (kinds, a.sections))
    for s in data["sections"]:
        if 'id="%s"' % s["id"] not in page:
            fail("section %s has no element" % s["id"])
    if a.calibration:
        check_calibration(page, data, a.calibration)
    if a.registration:
        check_registration(page, data, a.registration)
    if a.trajectory:
        motions = [s for s in data["sections"] if s["kind"] == "motion"]
        for path, s in zip(a.trajectory, motions):
            check_trajectory(page, {"sections": [s]}, path)
    if a.sort:
        check_sort(page, data, a.sort)
    if a.track:
        check_track(page, data, a.track)
    print("%s: %d sections (%s), %d KB, %d failures" % (a.report, len(kinds), ",".join(kinds),
                                                       len(page) // 1024, len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
