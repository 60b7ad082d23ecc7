#!/usr/bin/env python3
"""Markdown tables for README from benchmarks/results/closed_loop.json (no re-running).

Usage: python benchmarks/report.py
"""

import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENES = ("corridor_crossing", "head_on", "wall_detour", "office", "city")


def main():
    res = json.loads((REPO / "benchmarks" / "results" / "closed_loop.json").read_text())
    print("| planner | success | collisions | mean time to goal [s] | " + " | ".join(SCENES) + " |")
    print("|---" * (4 + len(SCENES)) + "|")
    for name, r in res.items():
        eps = r["episodes"]
        cells = []
        for sc in SCENES:
            marks = ["✓" if e["success"] else "✗ " + ("collision" if e["collided"] else e["message"])
                     for e in eps if e["scenario"] == sc]
            cells.append(" ".join(marks))
        print("| %s | %d/%d | %d/%d | %.1f | %s |" % (name.split("/")[-1], sum(e["success"] for e in eps), len(eps),
                                                     sum(e["collided"] for e in eps), len(eps),
                                                     r["mean_time_success"], " | ".join(cells)))
    print()
    print("| variant | re-plans | total median | total p95 | p95 / median | crop | encode | SQP solve | check + fallbacks | QP steps / cycle | fallbacks |")
    print("|---" * 11 + "|")
    for name, r in res.items():
        if "time_total_median_ms" not in r:
            continue
        st = r["status_counts"]
        fb = sum(v for k, v in st.items() if not k.startswith("ok")) / max(1, r["cycles"])
        print("| %s | %d | %.1f ms | %.1f ms | %.2f | %.2f ms | %.1f ms | %.1f ms | %s | %.1f | %.0f %% |" % (
            name.split("/")[-1], r["cycles"], r["time_total_median_ms"], r["time_total_p95_ms"],
            r["time_total_p95_ms"] / r["time_total_median_ms"], r["time_crop_median_ms"], r["time_encode_median_ms"],
            r["time_solve_median_ms"], ("%.1f ms" % r["time_check_median_ms"]) if "time_check_median_ms" in r else "—",
            r["iterations_mean"], 100 * fb))


if __name__ == "__main__":
    main()
