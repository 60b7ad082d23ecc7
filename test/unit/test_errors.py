"""One error class per subpackage, all under NPFieldError; configuration validation raises
the config error. Checked on the source (what each subpackage raises): a subpackage that
raises more than configuration errors has its own class in its errors.py."""

import ast
import importlib

import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.errors import NPFieldError

from helpers import REPO

SRC = REPO / "src" / "npfield_ros1"
SUBPACKAGES = sorted(p.parent.name for p in SRC.glob("*/__init__.py"))
# Raised by every subpackage without an error class of its own: configuration only.
SHARED = {"ConfigError", "ResourceError"}
# Not about inputs: an abstract method, a node's exit status.
NOT_INPUT_ERRORS = {"NotImplementedError", "SystemExit"}
# Owned by work on those subpackages; the common base comes with it (strict: remove when it passes).


def _raised(package: str):
    """Names of the exception classes raised by name in a subpackage's modules."""
    names = set()
    for path in (SRC / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(exc, ast.Name) and exc.id[:1].isupper():
                    names.add(exc.id)
    return names


def _error_classes(package: str):
    mod = importlib.import_module("npfield_ros1.%s.errors" % package)
    return [v for v in vars(mod).values() if isinstance(v, type) and issubclass(v, Exception)
            and v.__module__ == mod.__name__]


def test_the_walk_finds_the_subpackages():
    assert {"geometry", "mpc", "planners", "ros", "sim", "tracking"} <= set(SUBPACKAGES)
    assert "PlannerError" in _raised("planners") and "ConfigError" in _raised("husky")


@pytest.mark.parametrize("package", SUBPACKAGES)
def test_each_subpackage_raises_its_own_error_or_the_config_error(package):
    raised = _raised(package) - NOT_INPUT_ERRORS
    if not (SRC / package / "errors.py").is_file():
        assert raised <= SHARED, "%s raises %s but has no errors.py" % (package, sorted(raised - SHARED))
        return
    own = {c.__name__ for c in _error_classes(package)}
    assert own, "%s/errors.py defines no error class" % package
    assert own & raised, "%s raises none of its own errors %s" % (package, sorted(own))


@pytest.mark.parametrize("package", [p for p in SUBPACKAGES if (SRC / p / "errors.py").is_file()])
def test_error_classes_share_the_base(package):
    for cls in _error_classes(package):
        assert issubclass(cls, NPFieldError), "%s.%s does not derive from NPFieldError" % (package, cls.__name__)


def test_config_validation_raises_the_config_error():
    from npfield_ros1.bench.runner import BenchConfig
    from npfield_ros1.geometry.kinematics import DiffDriveLimits
    from npfield_ros1.mpc import MPCConfig
    from npfield_ros1.navigation import NavigatorConfig
    from npfield_ros1.planners.theta_star import ThetaStarConfig
    from npfield_ros1.potential import PotentialConfig
    from npfield_ros1.tracking import TrackerConfig

    assert issubclass(ConfigError, NPFieldError) and issubclass(ConfigError, ValueError)
    for make in (lambda: BenchConfig(jobs=-1), lambda: DiffDriveLimits(v_max=9.0), lambda: MPCConfig(mode="fast"),
                 lambda: NavigatorConfig(controller_frequency=0.0), lambda: ThetaStarConfig(robot_width=-1.0),
                 lambda: PotentialConfig(w2=-1.0), lambda: TrackerConfig(min_points=0)):
        with pytest.raises(ConfigError):
            make()
