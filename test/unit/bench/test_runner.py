"""The benchmark's settings: what --latency accepts."""

import pytest

from npfield_ros1.bench.runner import BenchConfig
from npfield_ros1.config import ConfigError


@pytest.mark.parametrize("latency", ["measured", "ignore", "0.05", "0"])
def test_latency_modes_accepted(latency):
    assert BenchConfig(latency=latency).latency == latency


@pytest.mark.parametrize("latency", ["fast", "-1", "1.5", "inf"])
def test_bad_latency_refused_naming_the_option(latency):
    with pytest.raises(ConfigError, match="--latency"):
        BenchConfig(latency=latency)
