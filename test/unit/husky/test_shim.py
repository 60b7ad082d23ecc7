import math

import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.husky import HuskyShim, HuskyShimConfig


def run(shim, t0, t1, dt=0.02):
    out, t = [], t0
    while t < t1 - 1e-9:
        t += dt
        out.append((t, *shim.update(t)))
    return out


def test_limits_and_rate_limit():
    s = HuskyShim(HuskyShimConfig())
    s.on_command(5.0, -5.0, 0.0)
    out = []
    for i in range(1, 100):
        s.on_command(5.0, -5.0, i * 0.02)
        out.append(s.update(i * 0.02))
    assert max(abs(v) for v, _ in out) == pytest.approx(1.0) and max(abs(w) for _, w in out) == pytest.approx(2.0)
    steps = [abs(b[0] - a[0]) for a, b in zip(out, out[1:])]
    assert max(steps) <= 3.0 * 0.02 + 1e-12


def test_watchdog_ramps_to_zero():
    s = HuskyShim(HuskyShimConfig(max_a=2.0))
    for i in range(50):
        s.on_command(0.6, 0.0, i * 0.02)
        s.update(i * 0.02)
    out = run(s, 0.98, 2.0)
    first_zero = next(t for t, v, _ in out if v == 0.0)
    assert first_zero == pytest.approx(0.98 + 0.25 + 0.6 / 2.0, abs=0.05)
    assert s.status()["timed_out"]


def test_estop_latch_and_nan():
    s = HuskyShim(HuskyShimConfig())
    s.on_command(0.5, 0.0, 0.0)
    s.update(0.5)
    s.on_estop(True)
    s.on_command(0.5, 0.0, 0.6)
    assert s.update(0.62) == (0.0, 0.0)
    s.on_estop(False)
    s.on_command(0.5, 0.0, 0.64)
    assert s.update(0.66)[0] > 0
    assert not s.on_command(math.nan, 0.0, 0.7) and s.status()["rejected"] == 1
    assert not s.on_command(0.1, math.inf, 0.7) and s.target == (0.0, 0.0)


def test_config_never_above_hardware():
    with pytest.raises(ConfigError, match="max_v"):
        HuskyShimConfig(max_v=1.5)
    with pytest.raises(ConfigError, match="max_alpha"):
        HuskyShimConfig(max_alpha=0.0)
    assert HuskyShimConfig(max_v=0.5).max_v == 0.5
