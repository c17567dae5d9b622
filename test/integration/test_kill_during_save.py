"""Nothing lost: SIGKILL during map saves, and a SeqSLAM node killed mid-run resumes on its map.

* A child process saves a large template map in a loop (``io.maps.save_map``: temporary file,
  flush, fsync, rename); it is killed with SIGKILL at random moments (fixed seed, bounded count).
  After every kill the file on disk loads (no pickle: ``np.load(allow_pickle=False)``) and is
  exactly one complete version: the last one the child reported saved, or the one it was
  writing when killed.
* A SeqSLAM node (real process, ``ros_env``) with ``map_path`` and ``map_save_period`` is killed
  with SIGKILL after its periodic save; restarted on the same ``map_path`` it resumes matching
  against the same templates (frame for frame equal to the core matcher).  Without
  ``map_save_period`` a SIGKILL before any save leaves no map: only what was saved survives.
"""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

if __name__ == "__main__":  # child mode: python test/integration/test_kill_during_save.py MAP
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the support package

from support.paths import REPO_ROOT as REPO  # noqa: E402  (first: it puts this checkout on sys.path)
from salience_ros.io.maps import TemplateMap, load_map, save_map  # noqa: E402

KILLS = 20


def version_map(version: int) -> TemplateMap:
    """Version ``version``: its size differs from its neighbours', every byte says which it is."""
    count = 1500 + (version % 3) * 700  # 3 to 6 MB of templates
    templates = np.full((count, 32, 64), version % 251, np.uint8)
    return TemplateMap(templates, 3, 6, np.full(count, version, np.int64))


def _child(path: str) -> int:
    version = 0
    while True:
        version += 1
        save_map(path, version_map(version))
        print(f"saved {version}", flush=True)


def _check_one_version(path: Path) -> int:
    loaded = load_map(path)
    version = int(loaded.stamps_ns[0])
    expected = version_map(version)
    assert loaded.templates.shape == expected.templates.shape
    assert np.array_equal(loaded.templates, expected.templates) and np.array_equal(loaded.stamps_ns, expected.stamps_ns)
    return version


@pytest.mark.slow
def test_sigkill_during_saves_leaves_the_previous_or_the_new_map(tmp_path):
    rng = random.Random(1234)
    path = tmp_path / "map.npz"
    for kill in range(KILLS):
        child = subprocess.Popen([sys.executable, __file__, str(path)], stdout=subprocess.PIPE, text=True, cwd=REPO)
        try:
            first = child.stdout.readline()  # one complete save before the kill
            assert first.startswith("saved "), first
            time.sleep(rng.uniform(0.0, 0.25))
            os.kill(child.pid, signal.SIGKILL)
            rest = child.communicate(timeout=10)[0]
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        assert child.returncode == -signal.SIGKILL
        reported = [int(line.split()[1]) for line in (first + rest).splitlines() if line.startswith("saved ")]
        version = _check_one_version(path)
        # the child restarts at version 1 each time: the file holds its last reported save or the next one
        assert version in (reported[-1], reported[-1] + 1), (version, reported[-1])
    # a kill in the middle of a write leaves its temporary file (harmless; never loaded): they show
    # that kills did land during saves, not only between them
    leftovers = list(tmp_path.glob(".map.npz.*.tmp"))
    assert len(leftovers) >= KILLS // 4, f"only {len(leftovers)} of {KILLS} kills hit a save in progress"
    assert _check_one_version(path) >= 1


# -- the SeqSLAM node -----------------------------------------------------------------------------

def _seqslam(processes, ros_env, *extra, ready="ready:"):
    return processes.start(
        [sys.executable, "-m", "salience_ros.nodes.seqslam_node", "--ros-args", "--params-file",
         "config/seqslam_node.yaml", "-p", "ds:=5", *extra], env=ros_env, ready=ready, timeout=60, name="seqslam")


def _kill(node) -> None:
    os.killpg(node.proc.pid, signal.SIGKILL)
    node.proc.wait(10)


@pytest.mark.ros
@pytest.mark.slow
def test_seqslam_node_killed_mid_run_resumes_on_its_periodically_saved_map(rclpy_context, ros_env, processes,
                                                                          tmp_path):
    from test_broken_input import PLACES, _core, _frame, _send_route_map

    from support.ros import DEEP, endpoint_gids, wait_for_restarted_node

    map_path = tmp_path / "map.npz"
    first = _seqslam(processes, ros_env, "-p", f"reference_frames:={PLACES}", "-p", f"map_path:={map_path}",
                     "-p", "map_save_period:=0.3")
    probe, candidates, publisher, templates, queries = _send_route_map(rclpy_context, DEEP)
    first.wait_for_line(rf"saved {PLACES} templates to .* \(periodic\)", timeout=10)
    probe.publish_all(publisher, [_frame(q, 500 + k) for k, q in enumerate(queries[:10])])
    assert probe.spin_until(lambda: len(candidates) == 10, 20)
    old = endpoint_gids(probe.node, subscriptions_on="/salience/frame", publishers_on="/place_match/candidates")
    _kill(first)  # mid-run: no shutdown save

    second = _seqslam(processes, ros_env, "-p", "reference_frames:=0", "-p", f"map_path:={map_path}")
    assert f"loaded {PLACES} templates from {map_path}" in second.output
    candidates.clear()
    wait_for_restarted_node(probe.spin_until, probe.node, old, subscriptions_on="/salience/frame",
                            publishers_on="/place_match/candidates")
    probe.publish_all(publisher, [_frame(q, 600 + k) for k, q in enumerate(queries)])
    assert probe.spin_until(lambda: len(candidates) == PLACES, 20), second.output
    expected = _core(templates, queries)
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose([c.point.y for c in candidates], [e.score for e in expected], rtol=1e-4)


@pytest.mark.ros
def test_without_periodic_saves_a_sigkill_before_any_save_leaves_no_map(rclpy_context, ros_env, processes,
                                                                      tmp_path):
    from test_broken_input import PLACES, _frame, _send_route_map

    from support.ros import DEEP

    refused = processes.start([sys.executable, "-m", "salience_ros.nodes.seqslam_node", "--ros-args",
                               "-p", "map_save_period:=1.0"], env=ros_env, name="refused")
    assert refused.wait(60) == 2 and "map_save_period > 0 needs a map_path" in refused.output
    map_path = tmp_path / "map.npz"
    node = _seqslam(processes, ros_env, "-p", f"reference_frames:={PLACES}", "-p", f"map_path:={map_path}")
    probe, candidates, publisher, _, queries = _send_route_map(rclpy_context, DEEP)
    probe.publish_all(publisher, [_frame(queries[0], 500)])
    assert probe.spin_until(lambda: len(candidates) == 1, 20)
    _kill(node)
    assert not map_path.exists()
    again = _seqslam(processes, ros_env, "-p", f"map_path:={map_path}")
    assert f"no map at {map_path} yet" in again.output


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1]))
