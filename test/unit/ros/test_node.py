"""What the nodes share (no master): the start-up grace for transforms."""

import time


def test_transform_wait_tolerates_only_before_the_first_success_and_within_the_grace(monkeypatch):
    import rospy

    from npfield_ros1.ros.node import TransformWait

    logged = []
    monkeypatch.setattr(rospy, "loginfo_throttle", lambda _period, msg: logged.append(msg))  # rospy's needs a clock

    w = TransformWait("node", grace=0.2)
    assert w.tolerated("extrapolation into the past")  # the first scans, before any transform
    w.succeeded()
    assert not w.tolerated("lookup failed")  # after one success every failure counts

    late = TransformWait("node", grace=0.05)
    assert late.tolerated("no transform yet")
    time.sleep(0.1)
    assert not late.tolerated("still none")  # a transform that never comes is a fault
    assert logged and "waiting for the first transform" in logged[0]
