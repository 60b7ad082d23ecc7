"""Plugin registry: names as in move_base's ``base_local_planner`` parameter.

Entries are imported lazily, so choosing Theta* never imports torch or CasADi.
"""

import importlib
from typing import Dict, Tuple

from npfield_ros1.planners.errors import PlannerError

_REGISTRY: Dict[str, Tuple[str, str]] = {
    "npfield_ros1/ThetaStar": ("npfield_ros1.planners.theta_star", "ThetaStarPlanner"),
    "npfield_ros1/MPPI": ("npfield_ros1.planners.mppi_planner", "MPPIPlanner"),
    "npfield_ros1/CIAOStar": ("npfield_ros1.planners.ciao_planner", "CIAOStarPlanner"),
    "npfield_ros1/NPFieldGPT": ("npfield_ros1.planners.npfield_planner", "NPFieldGPT"),
    "npfield_ros1/NPFieldDynamicMLP": ("npfield_ros1.planners.npfield_planner", "NPFieldDynamicMLP"),
    "npfield_ros1/NPFieldStaticMLP": ("npfield_ros1.planners.npfield_planner", "NPFieldStaticMLP"),
}


def register(name: str, module: str, cls: str) -> None:
    """Add a plugin (third-party planners can register themselves)."""
    _REGISTRY[name] = (module, cls)


def known_planners():
    return sorted(_REGISTRY)


def _require_known(name: str) -> None:
    if name not in _REGISTRY:
        raise PlannerError("unknown planner %r (known: %s)" % (name, ", ".join(known_planners())))


def planner_config(name: str, path) -> dict:
    """The section for plugin ``name`` in a planners YAML (e.g. config/planners.yaml)."""
    from npfield_ros1.config import read_yaml

    _require_known(name)
    data = read_yaml(path)
    if name not in data:
        raise PlannerError("%s: no section for planner %r" % (path, name))
    return dict(data[name] or {})


def create_planner(name: str, config=None, **kwargs):
    """Instantiate plugin ``name`` with ``config`` (a mapping or the plugin's config dataclass)."""
    _require_known(name)
    module, cls = _REGISTRY[name]
    plugin = getattr(importlib.import_module(module), cls)
    return plugin.from_config(config or {}, **kwargs)
