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
The README's per-node tables are the nodes' own declarations, and its first screen fits.

* Each node runs in a real process (its own ``main``, here wrapped to print its endpoints' QoS
  depth, which discovery does not carry); this test process reads, over DDS on a reserved
  localhost domain, the node's parameters (list, describe, get: type, default, range, read-only)
  and its topics (graph API: name, type, direction, reliability, durability), and compares them
  with the README rows. The replay node gets a domain of its own, so its bag reaches nobody.
* Without ROS: the README's first screen (before the per-node tables) is under 120 lines, keeps
  the test command CI runs, and every link of README.md and docs/ leads to a file and heading.
"""

from __future__ import annotations

import importlib
import json
import math
from pathlib import Path
import re
import sys

import pytest
import yaml

if __name__ == '__main__':  # child mode: python test/integration/test_readme_tables.py NODE ...
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the support package

from support.paths import REPO_ROOT  # noqa: E402, I100  (first: it puts this checkout on sys.path)

README = REPO_ROOT / 'README.md'
DOCS = REPO_ROOT / 'docs'
NODES = ('replay_node', 'camera_node', 'seqslam_node', 'learner_node')
TABLES_HEADING = '## The nodes: topics and parameters'
FIRST_SCREEN_LINES = 120
TEST_COMMAND = 'scripts/venv-run python -m pytest -q test'
#: What rclpy gives every node (named in the README's text, not in the tables): name -> read-only.
RCLPY_PARAMETERS = {'use_sim_time': False, 'start_type_description_service': True}
RCLPY_TOPICS = ('/rosout', '/parameter_events')
#: rclpy declares these for a subscription with qos_overrides (named in the README's text).
QOS_OVERRIDES = 'qos_overrides.'
#: Start-up values the test must give; their defaults are compared with config/<node>.yaml.
OVERRIDES = {
    'replay_node': {'bag_path': str(REPO_ROOT / 'bags' / 'demo_route')},
    'seqslam_node': {'pose_topic': '/ground_truth/pose'},
}  # its subscription exists when set
ENDPOINTS = 'ENDPOINTS '


# -- the README's tables -------------------------------------------------------
def _cells(line: str) -> list[str]:
    cells = re.split(r'(?<!\\)\|', line.strip())[1:-1]
    return [cell.strip().replace('\\|', '|') for cell in cells]


def markdown_tables(text: str) -> list[list[dict[str, str]]]:
    """Every table of ``text`` as rows of {header: cell}."""
    tables, lines = [], text.splitlines()
    k = 0
    while k < len(lines):
        if (
            lines[k].startswith('|')
            and k + 1 < len(lines)
            and re.match(r'^\|[\s:|-]+\|$', lines[k + 1])
        ):
            header, rows, k = _cells(lines[k]), [], k + 2
            while k < len(lines) and lines[k].startswith('|'):
                rows.append(dict(zip(header, _cells(lines[k]))))
                k += 1
            tables.append(rows)
        else:
            k += 1
    return tables


def node_sections(text: str) -> dict[str, str]:
    """Return the ``### `node` `` sections of the README's tables part: node -> its text."""
    part = text.split(TABLES_HEADING, 1)[1]
    part = re.split(r'^## ', part, flags=re.M)[0]
    found = {}
    for chunk in re.split(r'^### ', part, flags=re.M)[1:]:
        name = re.match(r'`([^`]+)`', chunk)
        if name:
            found[name.group(1)] = chunk
    return found


def code(cell: str) -> str:
    """Return the first `code` span of a cell (the name, type or default it states)."""
    match = re.search(r'`([^`]*)`', cell)
    assert match, f'no `code` in {cell!r}'
    return match.group(1)


def default_value(cell: str):
    """``18 × `1.0` `` is a list of 18 ones; else the YAML of the code span."""
    repeated = re.fullmatch(r'(\d+) × `([^`]+)`', cell)
    if repeated:
        return [yaml.safe_load(repeated.group(2))] * int(repeated.group(1))
    return yaml.safe_load(code(cell))


def _number(text: str) -> float:
    return 2**31 - 1 if text == '2³¹-1' else float(text)


def range_of(cell: str):
    """None, ("choices", [words]) or (low, high)."""
    if not cell:
        return None
    if '`' in cell:
        return 'choices', re.findall(r'`([^`]+)`', cell)
    low, high = cell.split('..')
    return _number(low), _number(high)


def readme_nodes() -> dict[str, dict]:
    """Node -> {"topics": rows, "parameters": rows} from README.md."""
    nodes = {}
    for name, section in node_sections(README.read_text()).items():
        tables = {next(iter(rows[0])): rows for rows in markdown_tables(section) if rows}
        nodes[name] = {
            'topics': tables.get('topic', []),
            'parameters': tables.get('parameter', []),
        }
    return nodes


# -- child mode: the real node, its endpoints printed once it is built ----------
def _type_name(message_class) -> str:
    return f'{message_class.__module__.split(".")[0]}/msg/{message_class.__name__}'


def _endpoint(direction: str, endpoint) -> dict:
    qos = endpoint.qos_profile
    return {
        'topic': endpoint.topic_name,
        'direction': direction,
        'type': _type_name(endpoint.msg_type),
        'depth': qos.depth,
        'reliability': qos.reliability.name,
        'durability': qos.durability.name,
    }


def _child(node: str, argv: list[str]) -> int:
    from rclpy.node import Node

    module = importlib.import_module(f'salience_ros.nodes.{node}')
    (node_class,) = [
        value
        for value in vars(module).values()
        if isinstance(value, type)
        and issubclass(value, Node)
        and value.__module__ == module.__name__
    ]

    class Reporting(node_class):
        """The node, reporting its endpoints."""

        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            endpoints = [_endpoint('pub', p) for p in self.publishers] + [
                _endpoint('sub', s) for s in self.subscriptions
            ]
            print(ENDPOINTS + json.dumps(endpoints), flush=True)

    setattr(module, node_class.__name__, Reporting)  # main() builds the node by this name
    return module.main(argv)


# -- the test's side of DDS -------------------------------------------------------
#: ParameterType -> the words of ``salience-ros param list --param-type`` (as ros2cli's).
TYPE_WORDS = {
    1: 'boolean',
    2: 'integer',
    3: 'double',
    4: 'string',
    5: 'byte array',
    6: 'boolean array',
    7: 'integer array',
    8: 'double array',
    9: 'string array',
}


def declared_parameters(probe, node: str) -> dict[str, dict]:
    """
    Return name -> {"type", "value", "read_only", "range", "constraints"}.

    From the node's parameter services.
    """
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters
    from rclpy.parameter import parameter_value_to_python

    listed = probe.call(ListParameters, f'/{node}/list_parameters', ListParameters.Request())
    names = list(listed.result.names)
    described = probe.call(
        DescribeParameters, f'/{node}/describe_parameters', DescribeParameters.Request(names=names)
    ).descriptors
    values = probe.call(
        GetParameters, f'/{node}/get_parameters', GetParameters.Request(names=names)
    ).values
    found = {}
    for descriptor, value in zip(described, values):
        ranges = list(descriptor.integer_range) + list(descriptor.floating_point_range)
        found[descriptor.name] = {
            'type': TYPE_WORDS.get(descriptor.type, str(descriptor.type)),
            'value': parameter_value_to_python(value),
            'read_only': descriptor.read_only,
            'constraints': descriptor.additional_constraints,
            'range': (ranges[0].from_value, ranges[0].to_value) if ranges else None,
        }
    return found


def graph_topics(probe, node: str) -> dict[tuple[str, str], dict]:
    """
    Return (topic, "pub"/"sub") -> {"type", "reliability", "durability"} of ``node``.

    ``node``'s endpoints, as discovery shows them.
    """
    graph = probe.node
    found = {}
    if node not in graph.get_node_names():
        return found  # not discovered yet (asking by node would raise)
    for direction, by_node, by_topic in (
        ('pub', graph.get_publisher_names_and_types_by_node, graph.get_publishers_info_by_topic),
        (
            'sub',
            graph.get_subscriber_names_and_types_by_node,
            graph.get_subscriptions_info_by_topic,
        ),
    ):
        for topic, types in by_node(node, '/'):
            for info in by_topic(topic):
                if info.node_name == node:
                    found[(topic, direction)] = {
                        'type': ', '.join(types),
                        'reliability': info.qos_profile.reliability.name,
                        'durability': info.qos_profile.durability.name,
                    }
    return found


def _same(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        numbers = isinstance(a, (int, float)) and isinstance(b, (int, float))
        return numbers and math.isclose(a, b, rel_tol=1e-9)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def compare_parameters(node: str, rows: list[dict], declared: dict[str, dict]) -> list[str]:
    problems = []
    tables_text = README.read_text().split(TABLES_HEADING, 1)[1]
    for name, read_only in RCLPY_PARAMETERS.items():
        if name not in declared:
            problems.append(f"{node}: rclpy's {name} is not declared (the README says it is)")
        elif declared[name]['read_only'] != read_only or declared[name]['type'] != 'boolean':
            problems.append(
                f"{node}: rclpy's {name} is not the README's boolean "
                f'{"read-only" if read_only else "live"}: {declared[name]}'
            )
        if name not in tables_text:
            problems.append(f"{node}: the README's tables part does not mention rclpy's {name}")
    overridable = sorted(n for n in declared if n.startswith(QOS_OVERRIDES))
    if overridable and QOS_OVERRIDES not in tables_text:
        problems.append(f"{node}: the README's tables part does not mention {overridable}")
    table = {code(row['parameter']): row for row in rows}
    ours = {
        n: d
        for n, d in declared.items()
        if n not in RCLPY_PARAMETERS and not n.startswith(QOS_OVERRIDES)
    }
    for name in sorted(set(ours) - set(table)):
        problems.append(f'{node}: parameter {name} is declared but has no README row')
    for name in sorted(set(table) - set(ours)):
        problems.append(f'{node}: README row {name} is not a parameter of the node')
    config_file = REPO_ROOT / 'config' / f'{node}.yaml'
    config = yaml.safe_load(config_file.read_text())[node]['ros__parameters']
    for name in sorted(set(table) & set(ours)):
        row, real = table[name], ours[name]
        where = f'{node} {name}'
        if row['type'] != real['type']:
            problems.append(f'{where}: README type {row["type"]!r}, declared {real["type"]!r}')
        default = default_value(row['default'])
        actual = config[name] if name in OVERRIDES.get(node, {}) else real['value']
        if not _same(default, actual):
            problems.append(f'{where}: README default {default!r}, declared {actual!r}')
        expected_set = 'read-only' if real['read_only'] else 'live'
        if row['set'] != expected_set:
            problems.append(f'{where}: README says {row["set"]!r}, declared {expected_set!r}')
        stated = range_of(row['range'])
        if stated is not None and stated[0] == 'choices':
            allowed = set(re.split(r',\s*|\s+or\s+', real['constraints']))
            if real['range'] is not None or set(stated[1]) != allowed:
                problems.append(
                    f'{where}: README allows {stated[1]}, declared constraints '
                    f'{real["constraints"]!r}, range {real["range"]}'
                )
        elif not _same(stated, real['range']):
            problems.append(f'{where}: README range {stated}, declared {real["range"]}')
    return problems


def compare_topics(node: str, rows: list[dict], graph: dict, endpoints: list[dict]) -> list[str]:
    problems = []
    table = {(code(row['topic']), row['direction']): row for row in rows}
    seen = {key: value for key, value in graph.items() if key[0] not in RCLPY_TOPICS}
    built = {(e['topic'], e['direction']): e for e in endpoints if e['topic'] not in RCLPY_TOPICS}
    if set(seen) != set(built):
        problems.append(f'{node}: discovery shows {sorted(seen)}, the node built {sorted(built)}')
    for key in sorted(set(seen) - set(table)):
        problems.append(f'{node}: {key[1]} {key[0]} has no README row')
    for key in sorted(set(table) - set(seen)):
        problems.append(f'{node}: README row {key[1]} {key[0]} is not an endpoint of the node')
    for key in sorted(set(table) & set(seen)):
        row, real, where = table[key], seen[key], f'{node} {key[1]} {key[0]}'
        if code(row['type']) != real['type']:
            problems.append(f'{where}: README type {code(row["type"])}, discovered {real["type"]}')
        for policy in ('reliability', 'durability'):
            if row[policy].replace(' ', '_').upper() != real[policy]:
                problems.append(
                    f'{where}: README {policy} {row[policy]!r}, discovered {real[policy]}'
                )
        depth = int(re.match(r'\d+', row['depth']).group(0))
        if key in built and depth != built[key]['depth']:
            problems.append(f"{where}: README depth {depth}, the node's {built[key]['depth']}")
    return problems


@pytest.mark.ros
def test_readme_tables_are_the_nodes_declarations(rclpy_context, ros_domain_id):
    import rclpy
    from salience_ros.runner.supervisor import ProcessManager
    from support.dds import acquire_domain_id, child_environment, release_domain_id
    from support.ros import Probe

    readme = readme_nodes()
    assert sorted(readme) == sorted(NODES), f'README node sections: {sorted(readme)}'
    replay_domain = acquire_domain_id()
    replay_context = rclpy.Context()
    rclpy.init(
        context=replay_context,
        domain_id=replay_domain,
        signal_handler_options=rclpy.signals.SignalHandlerOptions.NO,
    )
    problems: list[str] = []
    try:
        with ProcessManager(cwd=REPO_ROOT) as processes:
            children = {}
            for node in NODES:  # all started before any is waited for: they start in parallel
                overrides = [
                    a
                    for name, value in OVERRIDES.get(node, {}).items()
                    for a in ('-p', f'{name}:={value}')
                ]
                arguments = ['--ros-args', *overrides] if overrides else []
                domain = replay_domain if node == 'replay_node' else ros_domain_id
                children[node] = processes.start(
                    [sys.executable, __file__, node, *arguments],
                    env=child_environment(domain),
                    name=node,
                )
            probes = {
                'main': Probe(rclpy_context, 'readme_tables_probe'),
                'replay': Probe(replay_context, 'readme_tables_replay_probe'),
            }
            for node, child in children.items():
                line = child.wait_for_line(r'^' + ENDPOINTS, timeout=60)
                endpoints = json.loads(line[len(ENDPOINTS):])
                probe = probes['replay' if node == 'replay_node' else 'main']
                wanted = {(e['topic'], e['direction']) for e in endpoints}
                discovered = probe.spin_until(
                    lambda: wanted <= set(graph_topics(probe, node)), 20.0
                )
                assert discovered, (
                    f"{node}'s endpoints not discovered: "
                    f'{sorted(wanted - set(graph_topics(probe, node)))}'
                )
                problems += compare_topics(
                    node, readme[node]['topics'], graph_topics(probe, node), endpoints
                )
                problems += compare_parameters(
                    node, readme[node]['parameters'], declared_parameters(probe, node)
                )
            for node, child in children.items():
                assert child.running(), f'{node} exited early:\n{child.tail()}'
    finally:
        rclpy.try_shutdown(context=replay_context)
        release_domain_id(replay_domain)
    assert not problems, 'README tables differ from the nodes:\n' + '\n'.join(problems)


# -- without ROS: the first screen and the links ----------------------------------
def _slug(heading: str) -> str:
    """Return a heading's anchor as GitHub makes it."""
    text = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return text.replace(' ', '-')


def _without_code_blocks(text: str) -> str:
    return re.sub(r'^```.*?^```', '', text, flags=re.M | re.S)


def _anchors(path: Path) -> set[str]:
    text = _without_code_blocks(path.read_text())
    return {_slug(m.group(1)) for m in re.finditer(r'^#+ (.+)$', text, flags=re.M)}


def test_readme_first_screen_fits_and_keeps_the_test_command():
    text = README.read_text()
    assert TABLES_HEADING in text
    first_screen = text.split(TABLES_HEADING, 1)[0].splitlines()
    assert len(first_screen) < FIRST_SCREEN_LINES, f'first screen is {len(first_screen)} lines'
    assert any(line.split('#')[0].strip() == TEST_COMMAND for line in first_screen)
    assert TEST_COMMAND in (REPO_ROOT / '.ci' / 'run').read_text().splitlines()


def test_every_link_of_the_readme_and_docs_leads_somewhere():
    documents = [README, *sorted(DOCS.glob('*.md'))]
    needed = {'performance.md', 'reliability.md', 'salience.md', 'matching.md'}
    assert needed <= {p.name for p in documents}
    broken = []
    for document in documents:
        for target in re.findall(r'\]\(([^)\s]+)\)', _without_code_blocks(document.read_text())):
            if re.match(r'[a-z]+:', target):
                continue  # a web address
            path_part, _, anchor = target.partition('#')
            path = (document.parent / path_part).resolve() if path_part else document
            if not path.exists():
                broken.append(f'{document.name}: {target} (no such file)')
            elif anchor and path.suffix == '.md' and anchor not in _anchors(path):
                broken.append(f'{document.name}: {target} (no such heading)')
    assert not broken, '\n'.join(broken)
    linked = set(re.findall(r'\(docs/([\w.-]+\.md)', README.read_text()))
    assert linked == {p.name for p in documents[1:]}, f'README links {sorted(linked)}'


if __name__ == '__main__':
    sys.exit(_child(sys.argv[1], [sys.argv[0], *sys.argv[2:]]))
