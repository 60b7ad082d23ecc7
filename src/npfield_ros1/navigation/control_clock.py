"""When each control cycle starts: one per period of ``controller_frequency``, on the
control loop's own schedule, each started just after an odometry message.

A loop on a plain tick reads odometry that is anywhere between zero and one odometry
period old (0-20 ms for a 50 Hz EKF), and that age is part of every command's end-to-end
latency. The clock keeps the ticks (no message starts a cycle, and the rate is exactly
``controller_frequency``) but opens a window of one odometry interval centred on each
tick: the cycle starts at the window's odometry message, waking early for one that comes
before the tick and waiting for one that comes after. About one message falls in each
window, so a start moves from its tick by about half the interval at most, and the moves
do not add up. The wait runs a quarter interval past the window: with the odometry's
phase at the window's edge, a message a little late would otherwise be missed, and the
cycle would start on one almost an interval old. Odometry that is missing, stopped, or
slower than ``sync_window`` leaves the plain tick.
"""

from npfield_ros1.navigation.errors import NavigationError

LATE = 0.25  # of an odometry interval: how long past its window a cycle waits for the message


class ControlClock:
    def __init__(self, frequency: float, sync_window: float, now: float):
        if not frequency > 0 or not sync_window >= 0:
            raise NavigationError("ControlClock: frequency > 0 and sync_window >= 0 required, got %r, %r"
                                  % (frequency, sync_window))
        self.period = 1.0 / frequency
        self.sync_window = sync_window
        self.tick = now  # when the current cycle is due
        self.missed = 0  # cycles that ended after the next one was due
        self.arrival = None  # time of the newest odometry message
        self.interval = 0.0  # s between odometry messages (running mean), 0 until two came

    def on_arrival(self, t: float):
        """An odometry message came at ``t`` (the caller's clock)."""
        if self.arrival is not None and 0.0 < t - self.arrival < 1.0:
            dt = t - self.arrival
            self.interval = dt if self.interval == 0.0 else 0.9 * self.interval + 0.1 * dt
        self.arrival = t

    def _half(self) -> float:
        """Half the window around a tick (0: the plain tick)."""
        if self.sync_window > 0.0 and self.arrival is not None and 0.0 < self.interval <= self.sync_window:
            return 0.5 * self.interval
        return 0.0

    def wait_needed(self, now: float) -> float:
        """Seconds to wait for this window's odometry message (0: start now)."""
        half = self._half()
        if half == 0.0 or self.arrival >= self.tick - half:
            return 0.0  # plain tick, or the message is here
        if now - self.arrival > 4.0 * half:
            return 0.0  # odometry has stopped: the snapshot will say so, no point waiting
        return max(0.0, self.tick + (1.0 + 2.0 * LATE) * half - now)

    def finished(self, now: float) -> float:
        """Seconds to sleep until the next window opens; a cycle that ended after the next
        one was due is counted missed and, over a whole period late, the schedule restarts
        from now (as rospy.Rate does: no burst of cycles to catch up), as it does when the
        clock went back."""
        self.tick += self.period
        if self.tick - now > 2.0 * self.period:
            self.tick = now  # the clock went back (a rosbag loop under /use_sim_time)
        if now > self.tick:
            self.missed += 1
            if now - self.tick > self.period:
                self.tick = now
            return 0.0
        return max(0.0, self.tick - self._half() - now)
