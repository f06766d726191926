"""Where the packaged robot.yaml lives (the lookup itself is resources.share_file)."""
from __future__ import annotations

from pathlib import Path

from .resources import share_file

__all__ = ["PACKAGE", "packaged_robot_yaml", "resolve_robot_path"]

PACKAGE = "rrp3_description"


def packaged_robot_yaml() -> Path:
    """config/robot.yaml of the installed package: the ament share directory,
    then ``<sys.prefix>/share/rrp3_description`` (pip data_files), then the
    source tree. FileNotFoundError listing the places tried otherwise."""
    return share_file(PACKAGE, "config", "robot.yaml")


PACKAGE_URI = "package://"


def resolve_robot_path(path: str | Path) -> Path:
    """A robot file's path: ``package://PKG/REL`` (the ROS resource URI, as
    robot_description meshes use it) is ``<share of PKG>/REL`` found as
    :func:`.resources.share_file` finds data (the ament index first); any other
    string is a file path as given."""
    text = str(path)
    if not text.startswith(PACKAGE_URI):
        return Path(text)
    package, _, rel = text[len(PACKAGE_URI):].partition("/")
    if not package or not rel:
        raise FileNotFoundError(f"{text}: expected package://PACKAGE/PATH")
    return share_file(package, *Path(rel).parts)
