"""Where the packaged robot.yaml lives (the lookup itself is resources.share_file)."""
from __future__ import annotations

from pathlib import Path

from .resources import share_file

__all__ = ["PACKAGE", "packaged_robot_yaml"]

PACKAGE = "rrp3_description"


def packaged_robot_yaml() -> Path:
    """config/robot.yaml of the installed package: the ament share directory,
    then ``<sys.prefix>/share/rrp3_description`` (pip data_files), then the
    source tree. FileNotFoundError listing the places tried otherwise."""
    return share_file(PACKAGE, "config", "robot.yaml")
