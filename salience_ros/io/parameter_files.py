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
ROS 2 parameter files and ``-p`` overrides as a node's rcl reads them (no node, no DDS).

A file is read by rclpy's own parser (:func:`rclpy.parameter.parameter_dict_from_yaml_file`, one
section at a time: the layout, the ``ros__parameters`` mapping, nested names joined with ``.``).
Its values are typed as rcl types them, which the node gets and rclpy's parser does not quite do
(it reads ``1e3`` as a string and a quoted ``'10'`` as an integer). A section addresses the nodes
whose fully qualified name its key matches as rclpy matches it: a leading ``/`` added, ``/*`` one
name token, ``/**`` any number (``/**``, ``/*``, ``/robot/seqslam_node``, ``seqslam_node``).
:func:`values_for` folds settings in rcl's order: by section key in order of first appearance over
all files (``-p`` goes into the ``/**`` entry), later files updating an entry's values.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
import re

import yaml


class SettingsError(ValueError):
    """
    A parameter file, ``-p`` text, parameter value or mask file that cannot be used.

    One line naming it.
    """


#: The section key the ``-p`` overrides go into (every node of the process).
EVERY_NODE = '/**'


@dataclass(frozen=True)
class Setting:
    """
    One parameter value set at start: by ``source`` in ``section``.

    ``source``: a file's path, or ``-p``.
    """

    source: str
    section: str
    name: str
    value: object

    @property
    def wildcard(self) -> bool:
        """
        Return a file's ``/**`` or ``/*`` section.

        Meant for several nodes, not each of them has every name.
        """
        return self.source != '-p' and '*' in self.section


# -- values, typed as rcl types them
# ---------------------------------------------------------------

_TRUE = {'y', 'Y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON'}
_FALSE = {'n', 'N', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF'}
_INTEGER = re.compile(r'[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_YAML_SPECIAL = {
    '.inf': float('inf'),
    '.Inf': float('inf'),
    '.INF': float('inf'),
    '.nan': float('nan'),
    '.NaN': float('nan'),
    '.NAN': float('nan'),
}


def _c_integer(text: str) -> int:
    sign = -1 if text.startswith('-') else 1
    digits = text.lstrip('+-')
    base = (
        16
        if digits[:2].lower() == '0x'
        else 8
        if digits.startswith('0') and len(digits) > 1
        else 10
    )
    return sign * int(digits, base)


def _scalar(text: str, quoted: bool):
    """
    Return a scalar as rcl reads it: quoted text stays a string.

    Then bool words, C integers, doubles.
    """
    if quoted:
        return text
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    if _INTEGER.fullmatch(text):
        return _c_integer(text)
    unsigned = text.lstrip('+-')
    if unsigned in _YAML_SPECIAL:
        return -_YAML_SPECIAL[unsigned] if text.startswith('-') else _YAML_SPECIAL[unsigned]
    if '_' not in text:
        try:
            return float(text)
        except ValueError:
            pass
    return text


def _array_kind(value) -> type:
    return bool if isinstance(value, bool) else type(value)


def typed_value(node: yaml.Node):
    """
    Return a composed YAML value as rcl types it.

    ValueError (the reason) for what rcl refuses or cannot use.
    """
    if isinstance(node, yaml.ScalarNode):
        if node.style is None and node.value == '':
            raise ValueError('has no value')
        return _scalar(node.value, node.style is not None)
    if isinstance(node, yaml.SequenceNode):
        if not node.value:
            raise ValueError(
                'is an empty list [], which rcl gives no type (the node would get no value)'
            )
        if not all(isinstance(item, yaml.ScalarNode) for item in node.value):
            raise ValueError(
                'is a list of lists or mappings; a parameter array holds bools, integers, doubles '
                'or strings'
            )
        values = [_scalar(item.value, item.style is not None) for item in node.value]
        if len({_array_kind(v) for v in values}) > 1:
            raise ValueError(
                f'mixes types in one array ({", ".join(item.value for item in node.value)}); rcl '
                'refuses it (write 1.0, not 1, in a double array)'
            )
        return values
    raise ValueError('is not a value')


def value_from_text(text: str):
    """
    Return a ``-p NAME:=VALUE`` value as rcl reads it.

    YAML, typed as in a file; text that is not YAML stays text.
    """
    try:
        node = yaml.compose(text) if text.strip() else None
    except yaml.YAMLError:
        return text
    if node is None:
        return text
    if isinstance(node, yaml.MappingNode):
        return text
    return typed_value(node)


# -- files
# ------------------------------------------------------------------------------------------


def _one_line(error: BaseException) -> str:
    return ' '.join(str(error).split())


def _flatten(node, prefix: str = '') -> dict[str, yaml.Node]:
    """
    Return a composed ``ros__parameters`` mapping as {dotted name.

    Value node} (as rcl and rclpy join names).
    """
    flat: dict[str, yaml.Node] = {}
    for key, value in node.value if isinstance(node, yaml.MappingNode) else ():
        if isinstance(value, yaml.MappingNode):
            flat.update(_flatten(value, f'{prefix}{key.value}.'))
        else:
            flat[f'{prefix}{key.value}'] = value
    return flat


def _section_mapping(section) -> yaml.Node | None:
    for key, value in section.value if isinstance(section, yaml.MappingNode) else ():
        if key.value == 'ros__parameters':
            return value
    return None


def _odd_name(mapping) -> object:
    """
    Return a parameter name YAML reads as something other than text, or None.

    Such as ``on:``, ``1:``.
    """
    for key, value in mapping.items() if isinstance(mapping, dict) else ():
        odd = key if not isinstance(key, str) else _odd_name(value)
        if odd is not None:
            return odd
    return None


def _refusal(section: yaml.Node, loaded, error: Exception) -> str:
    """Why rclpy's parser refused a section, said for a person (after ``section 'KEY'``)."""
    if not isinstance(section, yaml.MappingNode) or _section_mapping(section) is None:
        hint = (
            "; a node in a namespace is one key, e.g. '/robot/seqslam_node:'"
            if isinstance(section, yaml.MappingNode)
            else ''
        )
        return f' has no ros__parameters mapping (rclpy: {_one_line(error)}){hint}'
    odd = _odd_name(loaded.get('ros__parameters'))
    if odd is not None:
        return (
            f': YAML reads the parameter name {odd!r} as a {type(odd).__name__}, not text: '
            'quote it'
        )
    return f": rclpy's parser refuses it: {_one_line(error)}"


def read_parameter_file(path) -> list[Setting]:
    """
    Every setting of the ROS 2 parameter file ``path``, in file order.

    SettingsError ``PATH: reason`` (one line, naming the section and key) for a file that is
    missing, not YAML, not laid out as ``node_name: ros__parameters: {...}`` sections (rclpy's
    parser), or holds a value rcl refuses.
    """
    from rclpy.parameter import parameter_dict_from_yaml_file

    path = Path(path)
    try:
        text = path.read_text()
        document = yaml.compose(text)
        loaded = yaml.safe_load(text)
    except OSError as error:
        raise SettingsError(
            f'{path}: cannot read parameter file: {error.strerror or error}'
        ) from None
    except UnicodeDecodeError:
        raise SettingsError(f'{path}: cannot read parameter file: not text (UTF-8)') from None
    except yaml.YAMLError as error:
        raise SettingsError(
            f'{path}: cannot read parameter file: not YAML: {_one_line(error)}'
        ) from None
    if document is None:
        return []  # rcl accepts an empty file
    if not isinstance(document, yaml.MappingNode) or not isinstance(loaded, dict):
        raise SettingsError(
            f"{path}: expected 'node_name: ros__parameters: {{...}}' sections, got "
            f'a {type(loaded).__name__}'
        )
    keys = [key.value for key, _ in document.value]
    for key in keys:
        if keys.count(key) > 1:
            raise SettingsError(f'{path}: section {key!r} is given twice')
    for key in loaded:
        if not isinstance(key, str):
            raise SettingsError(
                f'{path}: section {key!r}: a section is named by a node name (text)'
            )
    settings = []
    for (_, section), key in zip(document.value, loaded):
        where = f'{path}: section {key!r}'
        try:
            node_pattern(key)
            found = parameter_dict_from_yaml_file(str(path), target_nodes=[key])
        except re.error:
            raise SettingsError(f'{where}: not a node name') from None
        # rclpy's parser raises RuntimeError, TypeError, ValueError, ...
        except Exception as error:  # noqa: BLE001
            raise SettingsError(f'{where}{_refusal(section, loaded[key], error)}') from None
        nodes = _flatten(_section_mapping(section))
        for name in found:
            try:
                value = typed_value(nodes[name])
            except ValueError as error:
                raise SettingsError(f'{where}: {name} {error}') from None
            settings.append(Setting(str(path), key, name, value))
    return settings


def read_parameter_files(paths: Iterable) -> list[Setting]:
    """:func:`read_parameter_file` of each of ``paths``, in order."""
    return [setting for path in paths for setting in read_parameter_file(path)]


def setting_from_override(text: str) -> Setting:
    """
    Return a ``-p [NODE:]NAME:=VALUE`` text as rcl reads it.

    SettingsError naming it when it is not one.
    """
    target, separator, value = text.partition(':=')
    section, _, name = target.rpartition(':')
    if not separator or not name.strip():
        raise SettingsError(f'-p {text}: expected NAME:=VALUE')
    try:
        return Setting('-p', section.strip() or EVERY_NODE, name.strip(), value_from_text(value))
    except ValueError as error:
        raise SettingsError(f'-p {text}: {name.strip()} {error}') from None


# -- which nodes a section addresses
# ------------------------------------------------------------------


def node_pattern(section: str) -> re.Pattern:
    """
    Return rclpy's match of a section key against a node's fully qualified name.

    re.error: not a name.
    """
    name = section if section.startswith('/') else f'/{section}'
    return re.compile(name.replace('/*', r'(/\w+)'))


def addresses(section: str, node_fqn: str) -> bool:
    """
    Return whether a section key sets parameters of the node ``node_fqn``.

    ``node_fqn``: ``/seqslam_node``.
    """
    try:
        return node_pattern(section).fullmatch(node_fqn) is not None
    except re.error:
        return False


def fully_qualified(node: str) -> str:
    """
    Return a node name without namespace as its fully qualified name.

    ``seqslam_node`` -> ``/seqslam_node``.
    """
    return node if node.startswith('/') else f'/{node}'


def values_for(settings: Sequence[Setting], node: str) -> dict:
    """
    Return the values ``settings`` give the node ``node`` at start.

    Files, then ``-p``, in argument order, folded in rcl's order (see the module docstring).
    """
    entries: dict[str, int] = {}
    for setting in settings:
        entries.setdefault(setting.section, len(entries))
    fqn = fully_qualified(node)
    chosen = sorted(
        (s for s in settings if addresses(s.section, fqn)), key=lambda s: entries[s.section]
    )
    return {setting.name: setting.value for setting in chosen}
