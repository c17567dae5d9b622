"""
Helpers shared by the tests; conftest.py holds the fixtures.

``paths``
    ``REPO_ROOT``, ``shared_data(*parts)`` (the real data under ``<repo>/../shared/data``) and
    ``needs_shared_data(...)``, a skip marker naming what is missing.
``dds``
    ROS domain ids reserved per test on this machine, the environment of ROS child processes.
``images``
    Seeded synthetic greyscale views (pure numpy): places, revisits, preprocessed stacks.
``ros``
    This test process's rclpy side: ``Probe`` (publish, record, call), ``RawCollector``,
    ``spin_until``, QoS profiles, payload and log helpers.
``seqslam_route``
    A SeqSLAM node process mapped with a 30-place synthetic route (node robustness tests).

Importing the package puts the repository root first on ``sys.path``, so ``salience_ros`` is
this checkout (also in child processes started as ``python test/.../test_x.py``).
"""

from __future__ import annotations

from pathlib import Path
import sys

_REPO_ROOT = str(Path(__file__).resolve().parents[2])
if _REPO_ROOT not in sys.path:
    sys.path.insert(0, _REPO_ROOT)
