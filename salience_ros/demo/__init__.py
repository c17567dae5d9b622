"""Synthetic demo data: a seeded route world and bundled demo bags.

``salience_ros.demo.world`` is pure numpy + OpenCV; ``salience_ros.demo.bag``
needs ``rosbags`` (imported lazily by the names re-exported here).
"""

from .world import Conditions, Frame, RouteTraverse, RouteWorld, default_conditions, render_route

__all__ = [
    "Conditions",
    "Frame",
    "RouteTraverse",
    "RouteWorld",
    "default_conditions",
    "render_route",
    "make_demo_bag",
    "bag_from_images",
]


def __getattr__(name: str):
    if name in ("make_demo_bag", "bag_from_images"):
        from . import bag

        return getattr(bag, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
