"""
Synthetic demo data: a seeded route world (pure numpy + OpenCV) and the bundled demo bag.

May import ``core`` and ``io``; nothing outside ``demo`` imports it but the
``make-demo-bag`` command and tests.
"""

from .world import Conditions, default_conditions, Frame, render_route, RouteTraverse, RouteWorld

__all__ = [
    'Conditions',
    'Frame',
    'RouteTraverse',
    'RouteWorld',
    'default_conditions',
    'render_route',
]
