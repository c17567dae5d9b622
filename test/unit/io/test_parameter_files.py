"""io.parameters: the nodes' limits written once, parameter files and mask files held to them."""
from __future__ import annotations

import numpy as np
import pytest

from salience_ros.io import parameters
from salience_ros.io.parameters import (CHOICES, RANGES, SettingsError, check_parameters, mask_from_file,
                                        parameter_sections, read_parameters, wildcard_names)


def test_every_range_and_choice_names_a_shipped_parameter_of_its_node():
    for node, ranges in RANGES.items():
        defaults = parameters.default_parameters(node)
        for name, (low, high) in ranges.items():
            assert name in defaults and low <= defaults[name] <= high, (node, name)
    for node, choices in CHOICES.items():
        defaults = parameters.default_parameters(node)
        assert all(defaults[name] in words for name, words in choices.items()), node


def test_the_nodes_declare_the_same_ranges():
    pytest.importorskip("rclpy")
    from salience_ros.nodes import camera_node, seqslam_node

    for module in (camera_node, seqslam_node):
        for name, (_, info) in module._specification().items():
            declared = list(info.integer_range) or list(info.floating_point_range)
            if name in RANGES[module.NAME]:
                assert (declared[0].from_value, declared[0].to_value) == RANGES[module.NAME][name], name
            else:
                assert not declared, name


@pytest.mark.parametrize("values, message", [
    ({"frame_width": 100000}, r"SRC: camera_node parameter frame_width = 100000 is outside 4\.\.1024"),
    ({"frame_height": 1}, r"frame_height = 1 is outside 2\.\.1024"),
    ({"patch_side": -1}, r"patch_side = -1 is outside 0\.\.256"),
    ({"frame_width": 64.0}, r"frame_width must be an integer, got 64\.0"),
    ({"frame_width": True}, r"frame_width must be an integer, got True"),
    ({"input_type": "jpeg"}, r"input_type must be one of image, compressed, got 'jpeg'"),
    ({"roi": [0.0, 0.0, 1.0, 1.0]}, r"roi must be an integer array"),
    ({"frame_widht": 48}, r"SRC: frame_widht is not a parameter of camera_node \(did you mean frame_width"),
])
def test_camera_values_out_of_the_nodes_limits_are_refused_naming_the_source(values, message):
    with pytest.raises(SettingsError, match=message):
        check_parameters("camera_node", values, source="SRC")


@pytest.mark.parametrize("values, message", [
    ({"ds": 0}, r"ds = 0 is outside 1\.\.1000"),
    ({"vmin": 1}, r"vmin must be a double \(e\.g\. 2\.0\), got 1"),
    ({"vmax": float("nan")}, r"vmax = nan is outside"),
    ({"mask": [1, 1, 1]}, r"mask must be a double array"),
    ({"mode": "slam"}, r"mode must be one of localise, map"),
    ({"dss": 5}, r"dss is not a parameter of seqslam_node \(did you mean ds\?\)"),
])
def test_seqslam_values_out_of_the_nodes_limits_are_refused(values, message):
    with pytest.raises(SettingsError, match=message):
        check_parameters("seqslam_node", values, source="SRC")


def test_good_values_and_rclpys_own_parameter_pass():
    good = {"ds": 10, "vmin": 0.5, "mask": [1.0] * 18, "use_sim_time": True, "mode": "map"}
    assert check_parameters("seqslam_node", good, source="x") == good


def test_sections_flatten_nested_names_and_wildcards_are_told_apart(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("/**:\n  ros__parameters:\n    use_sim_time: true\n    rate: 2.0\n"
                    "seqslam_node:\n  ros__parameters:\n    ds: 5\n    qos:\n      depth: 3\n")
    assert parameter_sections(path) == {"/**": {"use_sim_time": True, "rate": 2.0},
                                        "seqslam_node": {"ds": 5, "qos.depth": 3}}
    assert read_parameters(path, "seqslam_node") == {"use_sim_time": True, "rate": 2.0, "ds": 5, "qos.depth": 3}
    assert read_parameters(path, "seqslam_node", wildcard=False) == {"ds": 5, "qos.depth": 3}
    assert wildcard_names([path, tmp_path / "missing.yaml"]) == {"use_sim_time", "rate"}


@pytest.mark.parametrize("text, message", [
    ("seqslam_node: [1, 2]\n", "section 'seqslam_node' has no ros__parameters mapping"),
    ("- a\n- b\n", "expected 'node_name: ros__parameters: ...'"),
    ("a: [unclosed\n", "cannot read parameter file"),
])
def test_unusable_parameter_files_are_one_line_naming_the_file(tmp_path, text, message):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(SettingsError, match=message) as error:
        parameter_sections(path)
    assert str(error.value).startswith(str(path)) and "\n" not in str(error.value)
    with pytest.raises(SettingsError, match="No such file"):
        parameter_sections(tmp_path / "missing.yaml")


def test_a_mask_table_of_the_grid_shape_or_a_flat_list_is_read_row_major(tmp_path):
    table = np.arange(18, dtype=np.float64).reshape(3, 6) + 1
    np.save(tmp_path / "m.npy", table)
    assert np.array_equal(mask_from_file(tmp_path / "m.npy", rows=3, cols=6), table.ravel())
    np.save(tmp_path / "flat.npy", table.ravel())
    assert np.array_equal(mask_from_file(tmp_path / "flat.npy", rows=3, cols=6), table.ravel())
    (tmp_path / "m.yaml").write_text("mask:\n" + "".join(f"  - {row.tolist()}\n" for row in table))
    assert np.array_equal(mask_from_file(tmp_path / "m.yaml", rows=3, cols=6), table.ravel())


def test_a_mask_table_of_another_shape_is_refused_not_flattened(tmp_path):
    np.save(tmp_path / "m63.npy", np.ones((6, 3)))
    with pytest.raises(SettingsError, match=r"m63.npy: mask is a 6 x 3 table, the region grid is 3 rows x 6 cols"):
        mask_from_file(tmp_path / "m63.npy", rows=3, cols=6)
    (tmp_path / "m63.yaml").write_text("".join("- [1.0, 1.0, 1.0]\n" for _ in range(6)))
    with pytest.raises(SettingsError, match="6 x 3 table"):
        mask_from_file(tmp_path / "m63.yaml", rows=3, cols=6)


@pytest.mark.parametrize("name, write, message", [
    ("cube.npy", lambda p: np.save(p, np.ones((3, 6, 1))), "3 dimensions"),
    ("m.npz", lambda p: np.savez(p, mask=np.ones(18)), "not .npz"),
    ("words.npy", lambda p: np.save(p, np.array(["a"] * 18)), "must be numbers"),
    ("ragged.yaml", lambda p: p.write_text("- [1.0, 2.0]\n- [1.0]\n"), "flat list or a table"),
    ("text.yaml", lambda p: p.write_text("just text\n"), "expected a list"),
    ("missing.npy", lambda p: None, "cannot read mask: No such file"),
])
def test_unusable_mask_files_are_refused_naming_the_file(tmp_path, name, write, message):
    write(tmp_path / name)
    with pytest.raises(SettingsError, match=message) as error:
        mask_from_file(tmp_path / name, rows=3, cols=6)
    assert name in str(error.value)
