"""The control clock: the loop's rate is kept, and its phase locks just after odometry."""

import numpy as np
import pytest

from npfield_ros1.navigation.control_clock import ControlClock


def _run(clock, odom_period, odom_phase, cycle_time, seconds, jitter=0.0, seed=0):
    """Simulate the node's loop against an odometry source; (cycle starts, input ages)."""
    rng = np.random.default_rng(seed)
    arrivals = odom_phase + np.arange(0.0, seconds + 1.0, odom_period)
    arrivals = arrivals + rng.uniform(0.0, jitter, arrivals.size)
    k, now, starts, ages = 0, clock.tick, [], []

    def feed(t):  # every arrival up to t reaches the clock, as the callbacks do
        nonlocal k
        while k < arrivals.size and arrivals[k] <= t:
            clock.on_arrival(arrivals[k])
            k += 1

    while now < seconds:
        feed(now)
        wait = clock.wait_needed(now)
        if wait > 0:
            nxt = arrivals[k]
            now = nxt if nxt - now <= wait else now + wait
            feed(now)
        starts.append(now)
        ages.append(now - clock.arrival if clock.arrival is not None else np.inf)
        now += cycle_time
        now += clock.finished(now)
    return np.array(starts), np.array(ages)


@pytest.mark.parametrize("odom_hz, phase, jitter", [(50.0, 0.013, 0.002), (47.0, 0.013, 0.002), (50.0, 0.013, 0.008),
                                                    (100.0, 0.013, 0.002), (50.0, 0.0095, 0.002)])
def test_cycles_start_on_odometry_and_rate_is_kept(odom_hz, phase, jitter):
    # 47 Hz: ticks that are not a multiple of the odometry interval (a schedule that kept
    # each late start's phase ran at 9.4 Hz); phase 0.0095: messages at the window's edges
    # (a wait that ended with the window missed the late ones)
    interval = 1.0 / odom_hz
    starts, ages = _run(ControlClock(10.0, 0.03, 0.0), interval, phase, 0.03, 60.0, jitter=jitter)
    rate = (len(starts) - 1) / (starts[-1] - starts[0])
    assert abs(rate - 10.0) < 0.01
    assert np.percentile(ages[20:], 95) < 0.001
    gaps = np.diff(starts[20:])
    assert gaps.min() > 0.1 - 1.5 * interval - jitter and gaps.max() < 0.1 + 1.5 * interval + jitter


def test_plain_tick_ages_are_spread_without_sync():
    _, ages = _run(ControlClock(10.0, 0.0, 0.0), 0.02, 0.013, 0.03, 60.0, jitter=0.002)
    assert np.median(ages) > 0.005  # the tick's phase against odometry decides the age


def test_slow_or_stopped_odometry_keeps_the_plain_tick():
    _, ages = _run(ControlClock(10.0, 0.03, 0.0), 1.0 / 30.0, 0.013, 0.03, 20.0)
    assert np.median(ages) > 0.005  # 30 Hz: wider than the 0.03 s window
    clock = ControlClock(10.0, 0.03, 0.0)
    assert clock.wait_needed(0.0) == 0.0  # nothing yet
    clock.on_arrival(-0.04)
    clock.on_arrival(-0.02)  # 50 Hz; the window is [-0.01, 0.01] around the tick at 0
    assert clock.wait_needed(-0.01) == pytest.approx(0.025)  # to a quarter interval past the window
    clock.on_arrival(0.0)
    assert clock.wait_needed(0.001) == 0.0  # this window's message is here
    assert clock.finished(0.03) == pytest.approx(0.06)  # next window opens at 0.09
    assert clock.wait_needed(0.5) == 0.0  # stopped odometry: the snapshot stops the robot, no waiting


def test_missed_cycles_counted_and_schedule_restarts():
    clock = ControlClock(10.0, 0.0, 0.0)
    assert clock.finished(0.05) == pytest.approx(0.05)
    assert clock.missed == 0
    assert clock.finished(0.25) == 0.0  # due at 0.2
    assert clock.missed == 1 and clock.tick == pytest.approx(0.2)
    assert clock.finished(0.45) == 0.0  # due at 0.3, over a period late
    assert clock.missed == 2 and clock.tick == pytest.approx(0.45)


def test_clock_going_back_restarts_the_schedule():
    clock = ControlClock(10.0, 0.0, 100.0)
    assert clock.finished(100.03) == pytest.approx(0.07)
    assert clock.finished(5.0) == 0.0  # a rosbag loop: no 95 s sleep
    assert clock.finished(5.03) == pytest.approx(0.07) and clock.missed == 0


def test_bad_arguments():
    with pytest.raises(ValueError):
        ControlClock(0.0, 0.03, 0.0)
    with pytest.raises(ValueError):
        ControlClock(10.0, -1.0, 0.0)
