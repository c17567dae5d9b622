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
The checkout's ROS domain: one id per checkout, so every shell of it meets the same graph.

A checkout's venv claims an id once (:func:`checkout_domain_id`): kept in
``<venv>/ros_domain_id`` (``scripts/venv-run`` and the CLI, through ``sys.prefix``, read it) and
registered as ``<id>.claim`` among the lock files of :mod:`.dds`, so two checkouts get two ids
and :func:`.dds.reserve_domain_id` (tests, benches) never hands it out. ``ROS_DOMAIN_ID`` set by
the user always wins (:func:`command_domain`). :func:`attach_lines` tells a user how another
shell reaches a run's graph. ``python -m salience_ros.runner.domains environment VENV`` prints
what ``scripts/venv-run`` exports (:func:`shell_environment`).
"""

from __future__ import annotations

from collections.abc import Mapping
import os
from pathlib import Path
import sys
import zlib

from . import graph
from .dds import (
    apply_localhost_environment,
    claim_holder,
    claim_path,
    claims_locked,
    DOMAIN_FILE,
    DOMAIN_ID_MAX,
    held_now,
    localhost_environment,
    LOCALHOST_VARIABLES,
    read_domain_file,
    RESERVED_DOMAIN_IDS,
    validate_domain_id,
)

#: Where a command's domain came from (:func:`command_domain`) -> how the run's lines name it.
DOMAIN_SOURCES = {
    'checkout': "this checkout's",
    'ROS_DOMAIN_ID': 'ROS_DOMAIN_ID',
    'default': "ROS's default",
}


def _write_atomically(path: Path, text: str) -> None:
    partial = path.with_name(f'.{path.name}.{os.getpid()}')
    partial.write_text(text)
    os.replace(partial, path)


def checkout_domain_id(prefix: str | os.PathLike[str] | None = None) -> int:
    """
    Return the ROS domain id of the checkout whose venv is ``prefix``.

    ``prefix``: default this interpreter's ``sys.prefix``.

    The id in ``<prefix>/ros_domain_id`` when no other venv claims it; else the one the claim
    registry (``$TMPDIR/salience_ros_domains/<id>.claim``, beside the lock files) has for
    ``prefix``; else a new claim: an id in 1..101 that no other venv claims and no test, run or
    bench holds now, the search starting at a point derived from the path (so a venv made again
    in the same place tends to get its old id). The id is written to both places (the venv's
    file only when it is writable).

    :raises RuntimeError: when every id is claimed or held.
    :raises OSError: when the registry folder cannot be written.
    """
    prefix = Path(sys.prefix if prefix is None else prefix).resolve()
    domain_file = prefix / DOMAIN_FILE
    with claims_locked():
        kept = read_domain_file(domain_file)
        if (
            kept is not None
            and kept in RESERVED_DOMAIN_IDS
            and claim_holder(kept) in (None, prefix)
        ):
            if claim_holder(kept) is None:  # the registry was cleared (a reboot): claim it again
                _write_atomically(claim_path(kept), f'{prefix}\n')
            return kept
        registered = next((i for i in RESERVED_DOMAIN_IDS if claim_holder(i) == prefix), None)
        chosen = registered if registered is not None else _claim_new(prefix)
    try:
        _write_atomically(domain_file, f'{chosen}\n')
    except OSError:
        pass  # a read-only prefix: the registry keeps the claim
    return chosen


def _claim_new(prefix: Path) -> int:
    size = len(RESERVED_DOMAIN_IDS)
    start = zlib.crc32(str(prefix).encode())
    for step in range(size):
        candidate = RESERVED_DOMAIN_IDS[(start + step) % size]
        if claim_holder(candidate) is not None:
            continue
        # Claimed first, then checked for holders: a reservation locks first, then checks the
        # claim, so of two at once at least one sees the other.
        _write_atomically(claim_path(candidate), f'{prefix}\n')
        if not held_now(candidate):
            return candidate
        claim_path(candidate).unlink(missing_ok=True)
    raise RuntimeError(
        f'no ROS domain id in 1..{DOMAIN_ID_MAX} left for {prefix}: all are claimed by other '
        'checkouts or held by tests and runs; set ROS_DOMAIN_ID'
    )


def in_venv() -> bool:
    """
    Return whether this interpreter runs in a venv.

    ``sys.prefix`` is not the base installation's.
    """
    return sys.prefix != sys.base_prefix


def command_domain(environ: Mapping[str, str] | None = None) -> tuple[int, str]:
    """
    Return the ROS domain of a ``salience-ros`` command and where it comes from.

    ``ROS_DOMAIN_ID`` when set (``'checkout'`` when it is this venv's checkout id, else
    ``'ROS_DOMAIN_ID'``), else, inside a venv, the checkout's (:func:`checkout_domain_id`,
    ``'checkout'``), else ROS's default 0 (``'default'``).

    :raises ValueError: naming ``ROS_DOMAIN_ID`` when it is not an id in 0..101.
    """
    text = (os.environ if environ is None else environ).get('ROS_DOMAIN_ID', '').strip()
    if text:
        try:
            domain_id = validate_domain_id(text)
        except ValueError as error:
            raise ValueError(f'ROS_DOMAIN_ID={text}: {error}') from None
        ours = in_venv() and read_domain_file(Path(sys.prefix) / DOMAIN_FILE) == domain_id
        return domain_id, 'checkout' if ours else 'ROS_DOMAIN_ID'
    if in_venv():
        return checkout_domain_id(), 'checkout'
    return 0, 'default'


def apply_command_environment() -> tuple[int, str]:
    """
    Export :func:`command_domain` as ``ROS_DOMAIN_ID`` with the localhost DDS setup.

    :func:`apply_localhost_environment`, for this process and the nodes it starts; returns the
    domain and its source. What ``scripts/venv-run`` sets, for a command started without it.
    """
    domain_id, source = command_domain()
    apply_localhost_environment(domain_id)
    return domain_id, source


def attach_lines(domain: int, source: str, *, regions: int, keep_alive: bool = False) -> list[str]:
    """
    How another shell reaches a run's graph.

    Its domain, a topic and a mask command (``regions`` weights) as typed there.
    """
    prefix = ('' if source == 'checkout' else f'ROS_DOMAIN_ID={domain} ') + _command_prefix()
    until = 'until Ctrl-C (--keep-alive)' if keep_alive else 'while the bag plays'
    return [
        f'attach from another shell {until}, ROS domain {domain} ({DOMAIN_SOURCES[source]}):',
        f'  {prefix}salience-ros topic echo {graph.MATCH_TOPIC}   |   {prefix}salience-ros param '
        'set '
        f'/{graph.SEQSLAM.name} mask "[w1, ..., w{regions}]"',
    ]


def _command_prefix() -> str:
    """
    Return ``scripts/venv-run `` of the checkout whose venv runs this.

    Relative in the checkout's folder; '' outside such a venv (an activated venv or an install runs
    ``salience-ros`` as is).
    """
    script = Path(sys.prefix).parent / 'scripts' / 'venv-run'
    if not in_venv() or not script.is_file():
        return ''
    try:
        return f'{script.relative_to(Path.cwd())} '
    except ValueError:
        return f'{script} '


def shell_environment(
    venv: str | os.PathLike[str], environ: Mapping[str, str] | None = None
) -> dict[str, str]:
    """
    Return the DDS variables ``scripts/venv-run`` exports for ``venv``'s checkout.

    The localhost setup with the installed Fast DDS profile (:func:`.dds.profile_path`, the lookup
    every command uses) and ``ROS_DOMAIN_ID``, the checkout's unless ``environ`` has one (that one
    stays, checked by the commands).
    """
    given = (os.environ if environ is None else environ).get('ROS_DOMAIN_ID', '').strip()
    domain = checkout_domain_id(venv) if not given else 0
    variables = {name: localhost_environment(domain, {})[name] for name in LOCALHOST_VARIABLES}
    if given:
        del variables['ROS_DOMAIN_ID']
    return variables


def _main(argv: list[str]) -> int:
    """
    ``python -m salience_ros.runner.domains environment VENV``.

    :func:`shell_environment` as ``NAME=value`` lines (scripts/venv-run exports them).
    """
    if len(argv) != 2 or argv[0] != 'environment':
        print('usage: python -m salience_ros.runner.domains environment VENV', file=sys.stderr)
        return 2
    try:
        variables = shell_environment(argv[1])
    except (RuntimeError, OSError) as error:
        print(f'cannot set up DDS for {argv[1]}: {error}', file=sys.stderr)
        return 2
    print(''.join(f'{name}={value}\n' for name, value in variables.items()), end='')
    return 0


if __name__ == '__main__':
    sys.exit(_main(sys.argv[1:]))
