"""``runner/checks.py``: run arguments refused before anything starts, ``-p`` values typed as rcl types them and
checked against the nodes' own specifications (no DDS), and the domain locks of ``runner/dds.py``."""
from __future__ import annotations

import subprocess
import sys

import pytest

from salience_ros.runner import dds, graph
from salience_ros.runner.checks import (NodeParameters, RunArgumentError, _typed_text, check_number,
                                        check_output_folder, check_overrides, check_parameter_file)
from salience_ros.runner.dds import DomainBusyError, lock_run_domain, release_domain_id, reserve_domain_id
from support.paths import REPO_ROOT


@pytest.fixture(scope="module")
def seqslam() -> NodeParameters:
    return NodeParameters.of(graph.SEQSLAM)


@pytest.mark.parametrize("text, typed", [
    ("10", ("integer", 10)), ("0x10", ("integer", 16)), ("-3", ("integer", -3)), ("1e3", ("double", 1000.0)),
    ("2.5", ("double", 2.5)), ("true", ("bool", True)), ("yes", ("bool", True)), ("Off", ("bool", False)),
    ("abc", ("string", "abc")), ("'10'", ("string", "10")), ("[1.0, 2.0]", ("double_array", [1.0, 2.0])),
    ("[1, 2]", ("integer_array", [1, 2])), ("[1, 2.0]", ("mixed_array", [1, 2.0])), ("['/a']", ("string_array", ["/a"])),
])
def test_values_are_typed_as_rcl_types_them(text, typed):
    assert _typed_text(text) == typed


def test_overrides_are_checked_against_the_nodes_specification(seqslam):
    assert check_overrides(["ds:=10", "match_threshold:=0.5", "offsets_deg:=[0.0, 180.0]"], seqslam) == {
        "ds": 10, "match_threshold": 0.5, "offsets_deg": [0.0, 180.0]}
    for text, reason in [("ds:=0", "1..1000"), ("ds:=abc", "must be an integer"), ("vmin:=1", "must be a double"),
                         ("garbage", "NAME:=VALUE"), ("dss:=3", "no parameter 'dss'"), ("map_path:=m.npz", "OUT/"),
                         ("mask:=[1, 1]", "double array"), ("contrast_std_floor:=nan", "0..100")]:
        with pytest.raises(RunArgumentError, match=reason):
            check_overrides([text], seqslam)


def test_parameter_files_name_nodes_and_parameters_of_the_run(tmp_path, seqslam):
    camera = NodeParameters.of(graph.CAMERA)
    good = tmp_path / "good.yaml"
    good.write_text("/**:\n  ros__parameters:\n    use_sim_time: true\nseqslam_node:\n  ros__parameters:\n"
                    "    ds: 10\n    vmax: 1e0\ncamera_node:\n  ros__parameters:\n    frame_width: 48\n")
    assert check_parameter_file(good, [seqslam, camera]) == {
        "seqslam_node": {"use_sim_time": True, "ds": 10, "vmax": 1.0},
        "camera_node": {"use_sim_time": True, "frame_width": 48}}
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert check_parameter_file(empty, [seqslam]) == {}
    for text, reason in [("seqslam_node:\n  ros__parameters:\n    dss: 3\n", "no parameter 'dss'"),
                         ("seqslam_node:\n  ds: 3\n", "section 'seqslam_node'"),
                         ("learner_node:\n  ros__parameters:\n    seed: 3\n", "names no node of the run"),
                         ("/**:\n  ros__parameters:\n    nope: 3\n", "no node of the run has a parameter 'nope'"),
                         ("camera_node:\n  ros__parameters:\n    frame_width: 2\n", "4..1024"),
                         ("- a\n", "sections")]:
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(RunArgumentError, match=reason):
            check_parameter_file(bad, [seqslam, camera])
    with pytest.raises(RunArgumentError, match="no such file"):
        check_parameter_file(tmp_path / "missing.yaml", [seqslam])


def test_numbers_and_the_output_folder(tmp_path):
    check_number("--rate", 0.5, strict=True)
    for value in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(RunArgumentError, match="--rate must be a finite number > 0"):
            check_number("--rate", value, strict=True)
    check_output_folder(tmp_path / "new" / "deeper")
    (tmp_path / "old" / "templates.npz").parent.mkdir()
    (tmp_path / "old" / "templates.npz").write_bytes(b"")
    with pytest.raises(RunArgumentError, match="previous recording"):
        check_output_folder(tmp_path / "old")
    (tmp_path / "file").write_text("")
    with pytest.raises(RunArgumentError, match="not a folder"):
        check_output_folder(tmp_path / "file" / "out")


def test_a_domain_another_run_holds_is_refused_naming_it_and_skipped_by_reservations(monkeypatch):
    domain = reserve_domain_id(run=True)
    release_domain_id(domain)  # free now: another process takes it for its run
    holder = subprocess.Popen([sys.executable, "-c", f"from salience_ros.runner.dds import lock_run_domain\n"
                               f"lock_run_domain({domain}); print('held', flush=True); input()"],
                              cwd=REPO_ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(DomainBusyError, match=f"ROS domain {domain} is in use by another salience-ros run "
                                                  f"\\(pid {holder.pid}\\)"):
            lock_run_domain(domain)
        with monkeypatch.context() as patch:  # the held id as the only candidate: a run's reservation skips it
            patch.setattr(dds, "RESERVED_DOMAIN_IDS", range(domain, domain + 1))
            with pytest.raises(RuntimeError, match="no free ROS domain id"):
                reserve_domain_id(timeout=0.0, run=True)
            assert reserve_domain_id(timeout=0.0) == domain  # a test's reservation (no graph) may have it
            release_domain_id(domain)
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    assert lock_run_domain(domain) == domain
    release_domain_id(domain)
