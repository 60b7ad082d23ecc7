"""The Markdown table of a benchmark summary, in the layout of the paper's Table I
(planner x planning time, path length, smoothness, AOL, safety distance) plus success,
collision and time-out rates, with the paper's published values beside ours."""

import math

# The paper's Table I values that this project has: NPField-GPT's safety distance
# (0.115 m). The other cells were not available here; they stay empty rather than guessed.
PAPER_TABLE_I = {
    "npfield_ros1/NPFieldGPT": {"safety_distance": 0.115},
}


def _f(v, fmt="%.3f"):
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt % v


def failure_table(runs_by_planner: dict) -> str:
    """Per planner: how its runs failed (contacts by what and the robot's speed; walker
    contacts with a walker the planner was never told of, and from behind the robot, beyond
    the front laser's 270 degrees; walker contacts that a manoeuvre from the walker's first
    sighting could have escaped knowing its true motion, and those none could
    (:mod:`.avoidability`); time-outs stuck or moving, and how many of those stopped
    within 0.3 m of the goal but outside the goal tolerance) and how narrow scenes fared."""
    lines = ["| planner | wall contact moving / stopped | walker contact moving / stopped "
             "| walker contacts untracked / from behind | walker contacts avoidable / unavoidable "
             "| time-out stuck / moving | time-outs within 0.3 m of the goal "
             "| success on narrow / wide scenes | fallback share of cycles |",
             "|" + "---|" * 9]
    for name, runs in runs_by_planner.items():
        if not runs:
            continue
        def n(pred):
            return sum(1 for r in runs if pred(r))
        moving = lambda r: (r.get("collision_speed") or 0.0) > 0.05  # noqa: E731
        wall = lambda r: r["collision_with"] in ("wall", "map_edge")  # noqa: E731
        walker = lambda r: r["collision_with"] == "walker"  # noqa: E731
        behind = lambda r: r.get("collision_bearing") is not None and abs(r["collision_bearing"]) > 135.0  # noqa: E731
        ok = lambda r: r["outcome"] == "goal" and not r["collided"]  # noqa: E731
        narrow = [r for r in runs if r.get("narrow")]
        wide = [r for r in runs if not r.get("narrow")]
        lines.append("| %s | %d / %d | %d / %d | %d / %d | %d / %d | %d / %d | %d | %d/%d / %d/%d | %.0f %% |" % (
            name.split("/")[-1], n(lambda r: wall(r) and moving(r)), n(lambda r: wall(r) and not moving(r)),
            n(lambda r: walker(r) and moving(r)), n(lambda r: walker(r) and not moving(r)),
            n(lambda r: walker(r) and r.get("collision_tracked") is False), n(lambda r: walker(r) and behind(r)),
            n(lambda r: walker(r) and r.get("collision_avoidable") is True),
            n(lambda r: walker(r) and r.get("collision_avoidable") is False),
            n(lambda r: r["outcome"] == "timeout" and "stuck" in r["message"]),
            n(lambda r: r["outcome"] == "timeout" and "stuck" not in r["message"]),
            n(lambda r: r["outcome"] == "timeout" and (r.get("goal_distance") or 99.0) < 0.3),
            sum(map(ok, narrow)), len(narrow), sum(map(ok, wide)), len(wide),
            100 * sum(r.get("fallback_share", 0.0) * r.get("calls", 0) for r in runs) / max(1, sum(r.get("calls", 0) for r in runs))))
    return "\n".join(lines)


def markdown_table(summary: dict) -> str:
    s = summary.get("settings", {})
    head = ("| planner | runs | success | collisions (wall, walker; moving) | time-outs / aborted | planning time median / p95 [ms] "
            "| time to goal [s] | path length [m] | smoothness [1/m²] | AOL [rad/m] | safety distance mean / min [m] |")
    lines = ["Perception: %s; compute time: %s; %d scenes." % (s.get("perception", "?"), s.get("latency", "?"),
                                                               summary.get("scenes", 0)), "", head,
             "|" + "---|" * 11]
    for name, m in summary["planners"].items():
        lines.append("| %s | %d | %s | %s (%d, %d; %d) | %s / %s | %s / %s | %s | %s | %s | %s | %s / %s |" % (
            name.split("/")[-1], m["runs"], _f(100 * m["success_rate"], "%.0f %%"), _f(100 * m["collision_rate"], "%.0f %%"),
            m["collisions_wall"], m["collisions_walker"], m["collisions_moving"], _f(100 * m["timeout_rate"], "%.0f %%"),
            _f(100 * m.get("aborted_rate", 0.0), "%.0f %%"),
            _f(m["planning_ms_median"], "%.1f"), _f(m["planning_ms_p95"], "%.1f"), _f(m["time_to_goal"], "%.1f"),
            _f(m["path_length"], "%.2f"), _f(m["smoothness"], "%.2f"), _f(m["aol"], "%.3f"),
            _f(m["safety_distance"]), _f(m["safety_distance_min"])))
        paper = PAPER_TABLE_I.get(name)
        if paper:
            lines.append("| %s (paper) | | | | | %s | | %s | %s | %s | %s |" % (
                name.split("/")[-1], _f(paper.get("time_ms"), "%.0f"), _f(paper.get("path_length"), "%.2f"),
                _f(paper.get("smoothness"), "%.2f"), _f(paper.get("aol"), "%.3f"), _f(paper.get("safety_distance"))))
    return "\n".join(lines)
