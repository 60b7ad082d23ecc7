"""The benchmark's failure table: contacts by kind, avoidability, time-outs."""

from npfield_ros1.bench.report import failure_table


def _run(**kw):
    r = {"outcome": "collision", "collided": True, "collision_with": "walker", "collision_speed": 0.4,
         "collision_bearing": 10.0, "collision_tracked": True, "message": "", "narrow": False,
         "fallback_share": 0.0, "calls": 10}
    r.update(kw)
    return r


def test_walker_contacts_are_counted_by_avoidability():
    runs = [_run(collision_avoidable=True), _run(collision_avoidable=True), _run(collision_avoidable=False),
            _run(collision_avoidable=None, collision_tracked=False, collision_bearing=170.0),
            _run(collision_with="wall"),  # not a walker: no avoidability
            {"outcome": "goal", "collided": False, "collision_with": "", "message": "goal reached", "narrow": True}]
    table = failure_table({"npfield_ros1/X": runs})
    row = table.splitlines()[2].split("|")
    header = [h.strip() for h in table.splitlines()[0].split("|")]
    col = header.index("walker contacts avoidable / unavoidable")
    assert row[col].strip() == "2 / 1"
    assert row[header.index("walker contacts untracked / from behind")].strip() == "1 / 1"
    # Runs written before the avoidability test was added count in neither.
    old = failure_table({"npfield_ros1/X": [_run()]}).splitlines()[2].split("|")
    assert old[col].strip() == "0 / 0"
