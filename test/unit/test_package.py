"""package.xml declares every ROS package the code and the launch file import (what rosdep installs)."""
from __future__ import annotations

import ast
import xml.etree.ElementTree as ElementTree

from support.paths import REPO_ROOT

#: Imported top-level modules that are ROS packages (message/service packages end in _msgs/_srvs).
ROS_PACKAGES = {"rclpy", "rcl_interfaces", "launch", "launch_ros", "ament_index_python"}


def _imported_ros_packages() -> set[str]:
    found = set()
    for path in [*(REPO_ROOT / "salience_ros").rglob("*.py"), *(REPO_ROOT / "launch").glob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
            for name in names:
                top = name.split(".")[0]
                if top in ROS_PACKAGES or top.endswith(("_msgs", "_srvs")):
                    found.add(top)
    return found


def test_package_xml_declares_every_imported_ros_package():
    declared = {e.text for e in ElementTree.parse(REPO_ROOT / "package.xml").getroot()
                if e.tag in ("depend", "exec_depend")}
    assert _imported_ros_packages() - declared == set()


def test_the_license_file_is_the_one_package_xml_names():
    license_name = ElementTree.parse(REPO_ROOT / "package.xml").getroot().findtext("license")
    assert license_name == "Apache-2.0" and "Apache License" in (REPO_ROOT / "LICENSE").read_text()[:200]
