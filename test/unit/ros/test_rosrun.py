"""``rosrun npfield_ros1 <node>`` finds exactly one executable per node (rosrun's own
search: the catkin libexec dirs and the package folder, links followed)."""

import subprocess

import pytest

from helpers import REPO

NODES = sorted(p.name for p in (REPO / "nodes").iterdir())


def _run(*cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize("node", NODES)
def test_rosrun_finds_one_executable(node):
    pkgdir = _run("rospack", "find", "npfield_ros1").stdout.strip()
    assert pkgdir, "rospack does not find npfield_ros1"
    libexec = _run("catkin_find", "--without-underlays", "--libexec", "--share", "npfield_ros1").stdout.split()
    found = _run("find", "-L", *libexec, pkgdir, "-name", node, "-type", "f", "-perm", "/u+x,g+x,o+x")
    hits = sorted(set(found.stdout.split()))
    assert "loop" not in found.stderr, found.stderr
    assert len(hits) == 1, hits
