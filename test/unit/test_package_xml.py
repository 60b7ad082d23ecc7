"""package.xml declares every Debian package `make setup` installs, by its rosdep key, so
that `rosdep install` on another machine gets what the Makefile gets here."""

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from helpers import REPO

# Installed for the checkout's tooling, not for the catkin package; no rosdep key needed.
NOT_ROS_DEPENDENCIES = {
    "python3-venv": "the Makefile's virtual environment (make setup), not the package",
    "g++": "the compiler catkin_make drives; part of any build machine (build-essential)",
    "make": "the Makefile itself and catkin_make's generator; part of any build machine",
}
# Debian packages whose rosdep key the naming rule below does not give.
SPECIAL_KEYS = {"libdynamic-reconfigure-config-init-mutex-dev": "dynamic_reconfigure"}
DEBIAN_ROSDEP = Path("/usr/share/python3-rosdep2/debian.yaml")  # Debian's own key -> package table
DEPEND_TAGS = ("depend", "build_depend", "buildtool_depend", "exec_depend", "test_depend", "build_export_depend")


def apt_packages(makefile: Path):
    text = makefile.read_text().replace("\\\n", " ")
    m = re.search(r"^APT_PACKAGES\s*:=(.*)$", text, re.M)
    assert m, "%s: no APT_PACKAGES" % makefile
    return m.group(1).split()


def declared(package_xml: Path):
    root = ET.parse(package_xml).getroot()
    return {e.text.strip() for tag in DEPEND_TAGS for e in root.iter(tag)}


def rosdep_keys(deb: str):
    """The keys a Debian package can be declared by: a system package's rosdep key is its
    Debian name (python3-numpy, cmake, pybind11-dev); one built from a ROS package
    (python3-rospy, ros-std-msgs, libstd-msgs-dev) is declared by the ROS package's name."""
    keys = {deb}
    if deb in SPECIAL_KEYS:
        keys.add(SPECIAL_KEYS[deb])
    m = re.fullmatch(r"(?:python3-|ros-|lib)?(.+?)(?:-dev)?", deb)
    keys.add(m.group(1).replace("-", "_"))
    return keys


def test_naming_rule():
    assert rosdep_keys("python3-rospy") >= {"rospy"}
    assert rosdep_keys("libstd-msgs-dev") >= {"std_msgs"}
    assert rosdep_keys("ros-message-generation") >= {"message_generation"}
    assert rosdep_keys("librostest-dev") >= {"rostest"}
    assert rosdep_keys("pybind11-dev") >= {"pybind11-dev"}
    assert "rospy" not in rosdep_keys("python3-numpy")


def test_every_apt_package_is_declared_in_package_xml():
    have = declared(REPO / "package.xml")
    missing = [deb for deb in apt_packages(REPO / "Makefile")
               if deb not in NOT_ROS_DEPENDENCIES and not (rosdep_keys(deb) & have)]
    assert not missing, "package.xml does not declare (by rosdep key) these Makefile APT_PACKAGES: %s" % missing


@pytest.mark.skipif(not DEBIAN_ROSDEP.is_file(), reason="Debian's rosdep table (python3-rosdep2) is not installed")
def test_keys_agree_with_debians_rosdep_table():
    """Where Debian's table knows a package, the ROS-package key declared for it is one of
    the keys Debian maps to it (so the naming rule did not invent a key)."""
    table = yaml.safe_load(DEBIAN_ROSDEP.read_text())
    by_deb = {}
    for key, rule in table.items():
        debs = rule.get("debian", []) if isinstance(rule, dict) else []
        if isinstance(debs, dict):  # per-release lists
            debs = [d for v in debs.values() if isinstance(v, list) for d in v]
        for d in debs or []:
            by_deb.setdefault(d, set()).add(key)
    have = declared(REPO / "package.xml")
    wrong = {}
    for deb in apt_packages(REPO / "Makefile"):
        used = (rosdep_keys(deb) & have) - {deb}  # a system package's own name is its key
        if deb in by_deb and used and not used & by_deb[deb]:
            wrong[deb] = sorted(used)
    assert not wrong, "declared keys Debian's rosdep table does not map to these packages: %s" % wrong
