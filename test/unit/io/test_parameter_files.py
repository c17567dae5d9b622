# Copyright 2026 The salience_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
io.parameter_files and io.parameters.

Parameter files read by rclpy's parser and typed as rcl types them, the sections matched to nodes
as rclpy matches them, the one checker of values and files, mask files.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from salience_ros.io import parameters
from salience_ros.io.parameter_files import (
    addresses,
    read_parameter_file,
    read_parameter_files,
    setting_from_override,
    values_for,
)
from salience_ros.io.parameters import (
    check_parameters,
    check_settings,
    CHOICES,
    mask_from_file,
    parameters_from_files,
    RANGES,
    SettingsError,
)


def test_every_range_and_choice_names_a_shipped_parameter_of_its_node():
    for node, ranges in RANGES.items():
        defaults = parameters.default_parameters(node)
        for name, (low, high) in ranges.items():
            assert name in defaults and low <= defaults[name] <= high, (node, name)
    for node, choices in CHOICES.items():
        defaults = parameters.default_parameters(node)
        assert all(defaults[name] in words for name, words in choices.items()), node


def test_the_nodes_declare_the_same_ranges():
    pytest.importorskip('rclpy')
    from salience_ros.nodes import declarations

    for node in RANGES:
        specification = {
            **getattr(declarations, node)(),
            **getattr(declarations, f'{node}_outputs', dict)(),
        }
        for name, (_, info) in specification.items():
            declared = list(info.integer_range) or list(info.floating_point_range)
            if name in RANGES[node]:
                assert (declared[0].from_value, declared[0].to_value) == RANGES[node][name], (
                    node,
                    name,
                )
            elif info.type != 4:  # strings have no range
                assert not declared, (node, name)


@pytest.mark.parametrize(
    'values, message',
    [
        (
            {'frame_width': 100000},
            r'SRC: camera_node parameter frame_width = 100000 is outside 4\.\.1024',
        ),
        ({'frame_height': 1}, r'frame_height = 1 is outside 2\.\.1024'),
        ({'patch_side': -1}, r'patch_side = -1 is outside 0\.\.256'),
        ({'frame_width': 64.0}, r'frame_width must be an integer, got 64\.0'),
        ({'frame_width': True}, r'frame_width must be an integer, got True'),
        ({'input_type': 'jpeg'}, r"input_type must be one of image, compressed, got 'jpeg'"),
        ({'roi': [0.0, 0.0, 1.0, 1.0]}, r'roi must be an integer array'),
        (
            {'frame_widht': 48},
            r'SRC: frame_widht is not a parameter of camera_node \(did you mean frame_width',
        ),
    ],
)
def test_camera_values_out_of_the_nodes_limits_are_refused_naming_the_source(values, message):
    with pytest.raises(SettingsError, match=message):
        check_parameters('camera_node', values, source='SRC')


@pytest.mark.parametrize(
    'values, message',
    [
        ({'ds': 0}, r'ds = 0 is outside 1\.\.1000'),
        ({'vmin': 1}, r'vmin must be a double \(e\.g\. 2\.0\), got 1'),
        ({'vmax': float('nan')}, r'vmax = nan is outside'),
        ({'mask': [1, 1, 1]}, r'mask must be a double array'),
        ({'mode': 'slam'}, r'mode must be one of localise, map'),
        ({'dss': 5}, r'dss is not a parameter of seqslam_node \(did you mean ds\?\)'),
    ],
)
def test_seqslam_values_out_of_the_nodes_limits_are_refused(values, message):
    with pytest.raises(SettingsError, match=message):
        check_parameters('seqslam_node', values, source='SRC')


def test_good_values_and_rclpys_own_parameter_pass():
    good = {'ds': 10, 'vmin': 0.5, 'mask': [1.0] * 18, 'use_sim_time': True, 'mode': 'map'}
    assert check_parameters('seqslam_node', good, source='x') == good


def _file(tmp_path, text: str, name: str = 'p.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return path


def _values(settings) -> dict:
    return {(s.section, s.name): s.value for s in settings}


def test_files_are_read_by_rclpys_parser_and_typed_as_rcl_types_them(tmp_path):
    # what rcl gave a node for each of these (rclpy's own parser reads 1e3 and .inf as strings,
    # '10' as 10)
    path = _file(
        tmp_path,
        "/**:\n  ros__parameters:\n    exp: 1e3\n    hex: 0x10\n    octal: 010\n    quoted: '10'\n"
        '    word: yes\n    word_off: Off\n    inf: .inf\n    doubles: [1.0, 2.0]\n'
        "    texts: ['/a', b]\nseqslam_node:\n  ros__parameters:\n    qos:\n      depth: 3\n",
    )
    assert _values(read_parameter_file(path)) == {
        ('/**', 'exp'): 1000.0,
        ('/**', 'hex'): 16,
        ('/**', 'octal'): 8,
        ('/**', 'quoted'): '10',
        ('/**', 'word'): True,
        ('/**', 'word_off'): False,
        ('/**', 'inf'): float('inf'),
        ('/**', 'doubles'): [1.0, 2.0],
        ('/**', 'texts'): ['/a', 'b'],
        ('seqslam_node', 'qos.depth'): 3,
    }
    assert read_parameter_file(_file(tmp_path, '', 'empty.yaml')) == []


@pytest.mark.parametrize(
    'section, fqn, addressed',
    [
        ('/**', '/seqslam_node', True),
        ('/**', '/robot/arm/seqslam_node', True),
        ('/*', '/seqslam_node', True),
        ('/*', '/robot/seqslam_node', False),
        ('seqslam_node', '/seqslam_node', True),
        ('/seqslam_node', '/seqslam_node', True),
        ('seqslam_node', '/robot/seqslam_node', False),
        ('/robot/seqslam_node', '/robot/seqslam_node', True),
        ('/robot/seqslam_node', '/seqslam_node', False),
        ('/robot/*', '/robot/camera_node', True),
        ('/**/seqslam_node', '/seqslam_node', True),
        ('/**/seqslam_node', '/a/b/seqslam_node', True),
        ('/*/seqslam_node', '/seqslam_node', False),
        ('seqslam', '/seqslam_node', False),
    ],
)
def test_a_section_addresses_the_nodes_rclpy_matches_it_to(section, fqn, addressed):
    assert addresses(section, fqn) is addressed


def test_values_are_folded_in_rcls_order(tmp_path):
    # measured with a node of rclpy 7.1.6: a section key keeps the place it first had over all the
    # files, later files update it; -p goes into the /** entry
    a = read_parameter_file(
        _file(
            tmp_path,
            '/**:\n  ros__parameters:\n    p: 1\nprobe:\n  ros__parameters:\n    p: 2\n',
            'a.yaml',
        )
    )
    b = read_parameter_file(_file(tmp_path, '/**:\n  ros__parameters:\n    p: 3\n', 'b.yaml'))
    d = read_parameter_file(_file(tmp_path, 'probe:\n  ros__parameters:\n    p: 5\n', 'd.yaml'))
    assert values_for(a + b, 'probe') == {'p': 2}
    assert values_for(a + [setting_from_override('p:=9')], 'probe') == {'p': 2}
    assert values_for(d + a + b, 'probe') == {'p': 3}
    assert values_for(b + [setting_from_override('p:=9')], 'probe') == {'p': 9}
    assert values_for(d + [setting_from_override('other:p:=9')], 'probe') == {'p': 5}
    assert values_for(a, 'camera_node') == {'p': 1}


@pytest.mark.parametrize(
    'text, message',
    [
        ('seqslam_node: [1, 2]\n', "section 'seqslam_node' has no ros__parameters mapping"),
        (
            'robot:\n  seqslam_node:\n    ros__parameters:\n      ds: 3\n',
            "one key, e.g. '/robot/seqslam_node:'",
        ),
        ('- a\n- b\n', "expected 'node_name: ros__parameters: {...}' sections"),
        ('a: [unclosed\n', 'cannot read parameter file: not YAML'),
        (
            'seqslam_node: {ros__parameters: {ds: 3}}\nseqslam_node: {ros__parameters: {ds: 4}}\n',
            'given twice',
        ),
        (
            '/**:\n  ros__parameters:\n    mask: [1, 2.0]\n',
            r"section '/\*\*': mask mixes types in one array",
        ),
        ('/**:\n  ros__parameters:\n    mask: []\n', 'mask is an empty list'),
        ('/**:\n  ros__parameters:\n    ds:\n', 'ds has no value'),
        (
            '/**:\n  ros__parameters:\n    on: 1\n',
            'YAML reads the parameter name True as a bool, not text: quote it',
        ),
    ],
)
def test_unusable_parameter_files_are_one_line_naming_the_file(tmp_path, text, message):
    path = _file(tmp_path, text)
    with pytest.raises(SettingsError, match=message) as error:
        read_parameter_file(path)
    assert str(error.value).startswith(str(path)) and '\n' not in str(error.value)


def test_a_missing_file_or_a_folder_is_named(tmp_path):
    with pytest.raises(
        SettingsError, match=r'missing\.yaml: cannot read parameter file: No such file'
    ):
        read_parameter_file(tmp_path / 'missing.yaml')
    with pytest.raises(SettingsError, match='Is a directory'):
        read_parameter_file(tmp_path)


GRAPH = ['camera_node', 'seqslam_node', 'learner_node', 'replay_node']


def test_wildcard_and_named_sections_set_the_nodes_they_address(tmp_path):
    path = _file(
        tmp_path,
        '/**:\n  ros__parameters:\n    use_sim_time: true\n    rate: 2.0\n    ds: 5\n'
        '/*:\n  ros__parameters:\n    frame_width: 48\n'
        'seqslam_node:\n  ros__parameters:\n    vmax: 1e0\n',
    )
    check_settings(read_parameter_file(path), GRAPH, scope='the graph')
    camera, seqslam = parameters_from_files(
        [path], wanted=('camera_node', 'seqslam_node'), nodes=GRAPH, scope='the graph'
    )
    assert (camera['frame_width'], camera['use_sim_time'], seqslam['ds'], seqslam['vmax']) == (
        48,
        True,
        5,
        1.0,
    )
    assert (
        seqslam['vmin'] == parameters.default_parameters('seqslam_node')['vmin']
    )  # the shipped rest


@pytest.mark.parametrize(
    'text, message',
    [
        (
            'seqslam_nod:\n  ros__parameters:\n    ds: 3\n',
            r"section 'seqslam_nod' names no node of the graph \(camera_node",
        ),
        (
            '/robot/seqslam_node:\n  ros__parameters:\n    ds: 3\n',
            r"section '/robot/seqslam_node' names no node",
        ),
        (
            'seqslam_node:\n  ros__parameters:\n    dss: 3\n',
            r"section 'seqslam_node': dss is not a parameter of seqslam_node "
            r'\(did you mean ds\?\)',
        ),
        (
            '/**:\n  ros__parameters:\n    bogus: 3\n',
            r"section '/\*\*': bogus is not a parameter of any node of the graph$",
        ),
        (
            'seqslam_node:\n  ros__parameters:\n    vmin: 1\n',
            r"section 'seqslam_node': seqslam_node parameter vmin must be a double \(e\.g\. "
            r'2\.0\), got 1 \(an integer\)',
        ),
        (
            "/**:\n  ros__parameters:\n    ds: '5'\n",
            r"seqslam_node parameter ds must be an integer, got '5' \(a string\)",
        ),
        (
            '/*:\n  ros__parameters:\n    frame_width: 2\n',
            r"section '/\*': camera_node parameter frame_width = 2 is "
            r'outside 4\.\.1024',
        ),
        (
            'learner_node:\n  ros__parameters:\n    ground_truth_type: gps\n',
            'ground_truth_type must be one of pose',
        ),
    ],
)
def test_a_file_is_held_to_the_nodes_it_addresses(tmp_path, text, message):
    path = _file(tmp_path, text)
    with pytest.raises(SettingsError, match=message) as error:
        check_settings(read_parameter_file(path), GRAPH, scope='the graph')
    assert str(error.value).startswith(f'{path}: section ')


def test_a_matcher_file_must_address_the_matcher(tmp_path):
    path = _file(tmp_path, 'learner_node:\n  ros__parameters:\n    seed: 3\n')
    with pytest.raises(
        SettingsError, match=r'no section for camera_node or seqslam_node \(has: learner_node\)'
    ):
        parameters_from_files(
            [path], wanted=('camera_node', 'seqslam_node'), nodes=GRAPH, scope='the graph'
        )


@pytest.mark.parametrize(
    'text, setting',
    [
        ('ds:=10', ('/**', 'ds', 10)),
        ('seqslam_node:ds:=10', ('seqslam_node', 'ds', 10)),
        ('vmax:=1e0', ('/**', 'vmax', 1.0)),
        ("topics:=['/a']", ('/**', 'topics', ['/a'])),
        ("name:='10'", ('/**', 'name', '10')),
        ('text:=a: b', ('/**', 'text', 'a: b')),
    ],
)
def test_overrides_are_read_as_rcl_reads_them(text, setting):
    found = setting_from_override(text)
    assert (found.section, found.name, found.value) == setting and not found.wildcard
    for bad, reason in (
        ('garbage', 'expected NAME:=VALUE'),
        (':=3', 'expected NAME:=VALUE'),
        ('mask:=[1, 2.0]', 'mixes types'),
    ):
        with pytest.raises(SettingsError, match=reason):
            setting_from_override(bad)


@pytest.mark.ros
def test_the_reading_agrees_with_what_a_node_gets(tmp_path, ros_env):
    """The same files through a real node's rcl (a probe that declares whatever it is given)."""
    files = [
        _file(
            tmp_path,
            "/**:\n  ros__parameters:\n    p: 1\n    exp: 1e3\n    quoted: '10'\n    inf: .inf\n"
            "    octal: 010\n    texts: ['/a', b]\nprobe:\n  ros__parameters:\n    p: 2\n"
            '    q:\n      r: 0x10\n/*:\n  ros__parameters:\n    s: On\n',
            'a.yaml',
        ),
        _file(
            tmp_path,
            '/**:\n  ros__parameters:\n    p: 3\n/**/probe:\n  ros__parameters:\n    t: -.5\n'
            '/robot/probe:\n  ros__parameters:\n    u: 1\n',
            'b.yaml',
        ),
    ]
    probe = (
        'import json, sys, rclpy\nfrom rclpy.node import Node\nrclpy.init(args=sys.argv)\n'
        "node = Node('probe', automatically_declare_parameters_from_overrides=True)\n"
        'print(json.dumps({n: node.get_parameter(n).value for n in node._parameters}))\n'
        'node.destroy_node()\nrclpy.shutdown()\n'
    )  # leaves the domain at once: the next test may get it
    arguments = [
        '--ros-args',
        '--params-file',
        str(files[0]),
        '--params-file',
        str(files[1]),
        '-p',
        'v:=2.5',
    ]
    result = subprocess.run(
        [sys.executable, '-c', probe, *arguments],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env,
    )
    assert result.returncode == 0, result.stderr
    got = json.loads(result.stdout.replace('Infinity', '"inf"'))
    got.pop('use_sim_time'), got.pop('start_type_description_service')
    ours = values_for(read_parameter_files(files) + [setting_from_override('v:=2.5')], 'probe')
    assert got == {k: 'inf' if v == float('inf') else v for k, v in ours.items()}
    assert (
        set(got) == {'p', 'exp', 'quoted', 'inf', 'octal', 'texts', 'q.r', 's', 't', 'v'}
        and got['p'] == 2
    )


def test_a_mask_table_of_the_grid_shape_or_a_flat_list_is_read_row_major(tmp_path):
    table = np.arange(18, dtype=np.float64).reshape(3, 6) + 1
    np.save(tmp_path / 'm.npy', table)
    assert np.array_equal(mask_from_file(tmp_path / 'm.npy', rows=3, cols=6), table.ravel())
    np.save(tmp_path / 'flat.npy', table.ravel())
    assert np.array_equal(mask_from_file(tmp_path / 'flat.npy', rows=3, cols=6), table.ravel())
    (tmp_path / 'm.yaml').write_text('mask:\n' + ''.join(f'  - {row.tolist()}\n' for row in table))
    assert np.array_equal(mask_from_file(tmp_path / 'm.yaml', rows=3, cols=6), table.ravel())


def test_a_mask_table_of_another_shape_is_refused_not_flattened(tmp_path):
    np.save(tmp_path / 'm63.npy', np.ones((6, 3)))
    with pytest.raises(
        SettingsError, match=r'm63.npy: mask is a 6 x 3 table, the region grid is 3 rows x 6 cols'
    ):
        mask_from_file(tmp_path / 'm63.npy', rows=3, cols=6)
    (tmp_path / 'm63.yaml').write_text(''.join('- [1.0, 1.0, 1.0]\n' for _ in range(6)))
    with pytest.raises(SettingsError, match='6 x 3 table'):
        mask_from_file(tmp_path / 'm63.yaml', rows=3, cols=6)


@pytest.mark.parametrize(
    'name, write, message',
    [
        ('cube.npy', lambda p: np.save(p, np.ones((3, 6, 1))), '3 dimensions'),
        ('m.npz', lambda p: np.savez(p, mask=np.ones(18)), 'not .npz'),
        ('words.npy', lambda p: np.save(p, np.array(['a'] * 18)), 'must be numbers'),
        ('ragged.yaml', lambda p: p.write_text('- [1.0, 2.0]\n- [1.0]\n'), 'flat list or a table'),
        ('text.yaml', lambda p: p.write_text('just text\n'), 'expected a list'),
        ('missing.npy', lambda p: None, 'cannot read mask: No such file'),
    ],
)
def test_unusable_mask_files_are_refused_naming_the_file(tmp_path, name, write, message):
    write(tmp_path / name)
    with pytest.raises(SettingsError, match=message) as error:
        mask_from_file(tmp_path / name, rows=3, cols=6)
    assert name in str(error.value)
