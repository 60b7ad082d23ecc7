"""The README's parameter tables list every field of the planners' and the tracker's config
dataclasses (a field added without its row fails here)."""

import dataclasses
import re

import pytest

from helpers import REPO


def _configs():
    from npfield_ros1.geometry.kinematics import DiffDriveLimits
    from npfield_ros1.mpc import MPCConfig
    from npfield_ros1.mpc.ciao import CIAOConfig
    from npfield_ros1.mppi import MPPIConfig
    from npfield_ros1.planners.ciao_planner import CIAOPlannerConfig
    from npfield_ros1.planners.goal import GoalConfig
    from npfield_ros1.planners.mppi_planner import MPPIPlannerConfig
    from npfield_ros1.planners.footprint_path import FootprintPathConfig
    from npfield_ros1.planners.npfield_planner import NPFieldPlannerConfig
    from npfield_ros1.planners.theta_star import ThetaStarConfig
    from npfield_ros1.tracking import TrackerConfig

    return [MPCConfig, CIAOConfig, MPPIConfig, CIAOPlannerConfig, MPPIPlannerConfig, NPFieldPlannerConfig, GoalConfig,
            TrackerConfig, DiffDriveLimits, ThetaStarConfig, FootprintPathConfig]


def _table_names():
    rows = [line for line in (REPO / "README.md").read_text().splitlines() if line.startswith("|")]
    # `name`, `section.name`, `~ns/name`: in the first column or in a default's list
    return {part for row in rows for m in re.finditer(r"`~?([\w./]+)`", row) for part in re.split(r"[./]", m.group(1))}


@pytest.mark.parametrize("cls", _configs(), ids=lambda c: c.__name__)
def test_every_config_field_has_a_readme_row(cls):
    names = _table_names()
    missing = [f.name for f in dataclasses.fields(cls) if f.init and f.name not in names]
    assert not missing, "README.md has no table row for %s.%s" % (cls.__name__, ", ".join(missing))
