#!/usr/bin/env python3
"""The compact tables of docs/results.md "Distributions over 20 seeds" from a dozer-sweep run.

Usage: services/tools/sweep/results_tables.py OUT   (OUT: dozer-sweep --out, e.g. out/sweep)

Reads OUT/table.csv, OUT/ratios.csv and OUT/runs.csv (the first parameter set of each scenario)
and prints, as Markdown: the figures per scenario and feedforward mode (median / p90 / worst),
the feedforward on/off ratios of medians, issue 15's goals by class and the gentle push goals.
The frozen-layer rule is judged on frozen_rising, the RTK float rule on gnss_float and
gnss_float_grade (every scenario whose name starts with gnss_float).
"""
import csv
import sys


def fmt(x):
    return f"{float(x):.3g}"


def main(out):
    table = {}
    order = []
    for r in csv.DictReader(open(out + "/table.csv")):
        key = (r["scenario"], r["ff"])
        if r["scenario"] not in order:
            order.append(r["scenario"])
        table.setdefault(key, {}).setdefault(r["figure"], r)
    ratios = {(r["scenario"], r["figure"]): r for r in csv.DictReader(open(out + "/ratios.csv"))}
    runs = [r for r in csv.DictReader(open(out + "/runs.csv")) if r["status"] == "ok"]

    def count(sc, ff, fig, pred):
        sel = [r for r in runs if r["scenario"] == sc and r["ff"] == ff]
        return sum(1 for r in sel if pred(r[fig])), len(sel)

    def mpw(sc, ff, fig, worst="worst"):
        r = table[(sc, ff)][fig]
        return f"{fmt(r['median'])} / {fmt(r['p90'])} / {fmt(r[worst])}"

    print("| scenario | ff | runs | load_rms_error | slip_max | slip_recovery_max_m | edge_rmse_m | "
          "zd_roughness | edge_estimate_error_max_m | faults | reached |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for sc in order:
        for ff in ("on", "off"):
            if (sc, ff) not in table:
                continue
            t = table[(sc, ff)]["load_rms_error"]
            faults, n = count(sc, ff, "faults", lambda v: float(v) > 0)
            reached, _ = count(sc, ff, "reached", lambda v: v in ("1", "true", "True"))
            print(f"| {sc} | {ff} | {t['n']} of {t['runs']} | {mpw(sc, ff, 'load_rms_error')} | "
                  f"{mpw(sc, ff, 'slip_max')} | {mpw(sc, ff, 'slip_recovery_max_m', 'max')} | "
                  f"{mpw(sc, ff, 'edge_rmse_m')} | {mpw(sc, ff, 'zd_roughness')} | "
                  f"{mpw(sc, ff, 'edge_estimate_error_max_m', 'max')} | {faults}/{n} | {reached}/{n} |")
    print()
    print("| scenario | load_rms_error on/off (ratio of medians) | zd_roughness on/off |")
    print("|---|---|---|")
    for sc in order:
        a, b = ratios.get((sc, "load_rms_error")), ratios.get((sc, "zd_roughness"))
        if a and b:
            print(f"| {sc} | {float(a['ratio_of_medians']):.3f} | {float(b['ratio_of_medians']):.3f} |")
    print()
    print("| class (scenario) | no FAULT (ff on) | slip_max < 0.2 (median; worst) | frozen: slip below s0 "
          "within 3 m (worst) | load_rms_error ≤ 0.05 (median; worst) | edge_rmse_m < 0.03 (median; worst) | "
          "ff not worse: load (ratio of medians) | ff not worse: zd_roughness | RTK float: edge estimate "
          "within 5 cm (worst) |")
    print("|---|---|---|---|---|---|---|---|---|")

    def yes(b):
        return "**yes**" if b else "no"

    for sc in order:
        if (sc, "on") not in table:
            continue
        t = table[(sc, "on")]
        faults, n = count(sc, "on", "faults", lambda v: float(v) > 0)
        sm, sw = float(t["slip_max"]["median"]), float(t["slip_max"]["worst"])
        rec = float(t["slip_recovery_max_m"]["max"])
        lm, lw = float(t["load_rms_error"]["median"]), float(t["load_rms_error"]["worst"])
        em, ew = float(t["edge_rmse_m"]["median"]), float(t["edge_rmse_m"]["worst"])
        rl = float(ratios[(sc, "load_rms_error")]["ratio_of_medians"]) if (sc, "load_rms_error") in ratios else float("nan")
        rz = float(ratios[(sc, "zd_roughness")]["ratio_of_medians"]) if (sc, "zd_roughness") in ratios else float("nan")
        est = float(t["edge_estimate_error_max_m"]["max"])
        frozen = yes(rec <= 3.0) if sc == "frozen_rising" else "–"
        gnss = yes(est <= 0.05) if sc.startswith("gnss_float") else "–"
        print(f"| {sc} | {yes(faults == 0)} ({faults} of {n} runs) | {yes(sm < 0.2)} ({sm:.3f}; {sw:.3f}) | "
              f"{frozen} ({rec:.2f} m) | {yes(lm <= 0.05)} ({lm:.3f}; {lw:.3f}) | {yes(em < 0.03)} ({em:.4f}; {ew:.3f}) | "
              f"{yes(rl <= 1.0)} ({rl:.2f}) | {yes(rz <= 1.0)} ({rz:.2f}) | {gnss} ({est:.3f} m) |")
    if ("gentle", "on") in table:
        t = table[("gentle", "on")]
        print()
        print(f"gentle push goals: load_rms_error ≤ 0.03: median {float(t['load_rms_error']['median']):.4f} "
              f"(worst {float(t['load_rms_error']['worst']):.4f}); slip_max < 0.10: median "
              f"{float(t['slip_max']['median']):.3f} (worst {float(t['slip_max']['worst']):.3f})")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
