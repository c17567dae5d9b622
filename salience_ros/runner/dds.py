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
Keep DDS traffic on this machine.

Every process of this project that talks ROS should run with the environment
returned by :func:`localhost_environment` (child processes) or after
:func:`apply_localhost_environment` (the current process, *before*
``rclpy.init``).  Both select:

* ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``
* ``FASTRTPS_DEFAULT_PROFILES_FILE=<abs path of config/fastdds_localhost.xml>``:
  no builtin transports, shared memory with a 32 MiB segment, UDPv4 on
  127.0.0.1 only, unicast discovery to 127.0.0.1 (see the XML for details).
* ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` so that rmw honours the XML
  profile instead of replacing its transports (``LOCALHOST`` would do that,
  and its default 512 KiB shared-memory segment drops ~60 % of 640x480 rgb8
  frames at best effort).
* ``ROS_DOMAIN_ID`` as given (0..101).

Domain ids: tests, benches and private runs reserve ids of their own (:func:`reserve_domain_id`,
lock files in :data:`LOCK_DIR`), never one a checkout claimed for its shells (``<id>.claim``
beside them, :func:`claim_holder`; see :mod:`.domains`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
import fcntl
import itertools
import os
from pathlib import Path
import tempfile
import threading
import time

from ..io.share import config_dir

PROFILE_FILENAME = 'fastdds_localhost.xml'
RMW_IMPLEMENTATION = 'rmw_fastrtps_cpp'
DOMAIN_ID_MIN = 0
DOMAIN_ID_MAX = 101

#: Variables that, if inherited, could undo the localhost setup; removed.
_CONFLICTING = (
    'ROS_LOCALHOST_ONLY',  # deprecated in Jazzy, overrides the range
    'ROS_STATIC_PEERS',  # would add non-local peers
    'FASTDDS_DEFAULT_PROFILES_FILE',  # Fast DDS 3 name; avoid two profiles
    'RMW_FASTRTPS_USE_QOS_FROM_XML',
    'FASTDDS_BUILTIN_TRANSPORTS',
)


def profile_path() -> Path:
    """
    Return the absolute path of ``fastdds_localhost.xml`` in the package's config folder.

    :raises FileNotFoundError: if it is missing there.
    """
    candidate = config_dir() / PROFILE_FILENAME
    if not candidate.is_file():
        raise FileNotFoundError(
            f'Fast DDS profile {PROFILE_FILENAME} not found in {candidate.parent}'
        )
    return candidate.resolve()


def validate_domain_id(domain_id: int) -> int:
    """
    Return ``domain_id`` as int if it is an integer in 0..101.

    :raises ValueError: with the reason otherwise.
    """
    if isinstance(domain_id, bool) or not isinstance(domain_id, int):
        try:
            as_int = int(str(domain_id).strip())
        except ValueError:
            raise ValueError(
                f'ROS domain id must be an integer in {DOMAIN_ID_MIN}..{DOMAIN_ID_MAX}, '
                f'got {domain_id!r}'
            ) from None
        domain_id = as_int
    if not DOMAIN_ID_MIN <= domain_id <= DOMAIN_ID_MAX:
        raise ValueError(
            f'ROS domain id must be in {DOMAIN_ID_MIN}..{DOMAIN_ID_MAX} '
            f'(the range Fast DDS maps to valid UDP ports on Linux), got {domain_id}'
        )
    return domain_id


def localhost_environment(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """
    Return a copy of an environment set up for machine-local DDS.

    :param domain_id: ROS domain id, 0..101.
    :param base: environment to copy (default ``os.environ``); not modified.
    :returns: a new ``dict`` suitable for ``subprocess.Popen(env=...)`` with
        ``ROS_DOMAIN_ID``, ``FASTRTPS_DEFAULT_PROFILES_FILE`` (absolute path),
        ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` and
        ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` set, and variables
        that would widen discovery (``ROS_LOCALHOST_ONLY``,
        ``ROS_STATIC_PEERS``, ...) removed.
    :raises ValueError: if ``domain_id`` is not in 0..101.
    """
    domain_id = validate_domain_id(domain_id)
    env = {str(k): str(v) for k, v in (os.environ if base is None else base).items()}
    for name in _CONFLICTING:
        env.pop(name, None)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile_path())
    env['RMW_IMPLEMENTATION'] = RMW_IMPLEMENTATION
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    return env


#: The variables :func:`localhost_environment` sets.
LOCALHOST_VARIABLES = (
    'ROS_DOMAIN_ID',
    'FASTRTPS_DEFAULT_PROFILES_FILE',
    'RMW_IMPLEMENTATION',
    'ROS_AUTOMATIC_DISCOVERY_RANGE',
)


def apply_localhost_environment(domain_id: int) -> dict[str, str | None]:
    """
    Set up ``os.environ`` of this process for machine-local DDS.

    Must be called before ``rclpy.init`` (the rmw reads the variables when the
    context / participant is created).

    :param domain_id: ROS domain id, 0..101.
    :returns: the previous values of the changed variables (``None``-valued
        entries were unset), usable with :func:`restore_environment`.
    :raises ValueError: if ``domain_id`` is not in 0..101.
    """
    new = localhost_environment(domain_id)
    previous: dict[str, str | None] = {}
    for name in (*_CONFLICTING, *LOCALHOST_VARIABLES):
        previous[name] = os.environ.get(name)
        if name in new:
            os.environ[name] = new[name]
        else:
            os.environ.pop(name, None)
    return previous


def restore_environment(previous: Mapping[str, str | None]) -> None:
    """Undo :func:`apply_localhost_environment` given its return value."""
    for name, value in previous.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


#: Domain ids handed out by :func:`reserve_domain_id` and claimed by checkouts (0 is ROS's
#: default).
RESERVED_DOMAIN_IDS = range(1, DOMAIN_ID_MAX + 1)
#: The lock files of the ids in use and the claims of the checkouts.
LOCK_DIR = Path(tempfile.gettempdir()) / 'salience_ros_domains'
_counter = itertools.count()
_held_locks: dict[tuple[int, str], int] = {}  # (domain id, kind) -> fd of its lock file
_lock_guard = threading.Lock()
#: Lock kinds: ``id`` (``<id>.lock``: the id is handed out, to a test, a bench or a private run)
#: and ``run`` (``<id>.run.lock``: a ``salience-ros run`` graph is on that domain).
_LOCK_SUFFIX = {'id': '.lock', 'run': '.run.lock'}
#: Seconds an id rests after :func:`release_domain_id` before it is handed out again: a
#: participant of its last holder can outlive the lock for a moment (its goodbye, a lease).
COOL_DOWN_S = 10.0


class DomainBusyError(RuntimeError):
    """A domain id that another holder has locked; ``str()`` names the id and the holder's pid."""


def _lock_path(domain_id: int, kind: str) -> Path:
    return LOCK_DIR / f'{domain_id}{_LOCK_SUFFIX[kind]}'


def _try_lock(domain_id: int, kind: str = 'id') -> bool:
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    fd = os.open(_lock_path(domain_id, kind), os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    os.ftruncate(fd, 0)
    os.write(fd, f'{os.getpid()}\n'.encode())
    _held_locks[(domain_id, kind)] = fd
    return True


def _unlock(domain_id: int, kind: str, *, released: bool = False) -> None:
    fd = _held_locks.pop((domain_id, kind), None)
    if fd is not None:
        if released:
            os.utime(fd)  # the lock file's mtime tells reserve_domain_id when the id was let go
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def _resting(domain_id: int) -> bool:
    try:
        released = _lock_path(domain_id, 'id').stat().st_mtime
    except OSError:
        return False
    return 0.0 <= time.time() - released < COOL_DOWN_S


def lock_holder(domain_id: int, kind: str = 'run') -> int | None:
    """
    Return the pid written in the lock file of ``domain_id``.

    None when absent or unreadable.
    """
    try:
        return int(_lock_path(domain_id, kind).read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def reserve_domain_id(timeout: float = 30.0, *, run: bool = False) -> int:
    """
    Reserve a ROS domain id (1..101) that no other holder on this machine has.

    Holders are the test processes, runs and benches of this package: each id is reserved with a
    non-blocking ``flock`` on ``$TMPDIR/salience_ros_domains/<id>.lock`` (released by
    :func:`release_domain_id` or when the process exits). ``run``: the id must also be free of a
    ``salience-ros run`` graph (``<id>.run.lock``, see :func:`lock_run_domain`), which is then
    taken too. An id a checkout claimed (:func:`.domains.checkout_domain_id`) is never handed out:
    a user's graph may be on it, nor one released less than :data:`COOL_DOWN_S` ago while
    another is free. Candidates start at ``(counter + pid * 37) % 101`` so parallel
    processes start far apart.

    :raises RuntimeError: if every id stays locked for ``timeout`` seconds.
    """
    deadline = time.monotonic() + timeout
    size = len(RESERVED_DOMAIN_IDS)
    with _lock_guard:
        rest = True
        while True:
            start = next(_counter) + os.getpid() * 37
            for step in range(size):
                candidate = RESERVED_DOMAIN_IDS[(start + step) % size]
                if (candidate, 'id') in _held_locks or (rest and _resting(candidate)):
                    continue
                if not _try_lock(candidate, 'id'):
                    continue
                if (
                    claim_holder(candidate) is not None
                ):  # checked after the lock (see domains.checkout_domain_id)
                    _unlock(candidate, 'id')
                    continue
                if not run or _try_lock(candidate, 'run'):
                    return candidate
                _unlock(candidate, 'id')
            if rest:
                rest = False  # every free id was resting: take one of those
                continue
            if time.monotonic() > deadline:
                raise RuntimeError(f'no free ROS domain id in 1..{DOMAIN_ID_MAX} (all locked)')
            time.sleep(0.1)


def lock_run_domain(domain_id: int) -> int:
    """
    Mark ``domain_id`` (an exported ``ROS_DOMAIN_ID``) as used by this process's run graph.

    Takes ``<id>.run.lock`` (whoever handed the id out may hold ``<id>.lock``: that is how an id
    is given). Released by :func:`release_domain_id` or when the process exits.

    :raises DomainBusyError: another ``salience-ros run`` holds it (the message names its pid).
    """
    domain_id = validate_domain_id(domain_id)
    with _lock_guard:
        if (domain_id, 'run') in _held_locks or _try_lock(domain_id, 'run'):
            return domain_id
    holder = lock_holder(domain_id, 'run')
    raise DomainBusyError(
        f'ROS domain {domain_id} is in use by another salience-ros run'
        f'{f" (pid {holder})" if holder else ""}'
    )


def unlock_run_domain(domain_id: int) -> None:
    """
    Release the ``<id>.run.lock`` of :func:`lock_run_domain`.

    An ``<id>.lock`` held stays held.
    """
    with _lock_guard:
        _unlock(domain_id, 'run')


def release_domain_id(domain_id: int) -> None:
    """
    Release a domain id reserved or locked here.

    Reserved by :func:`reserve_domain_id` or locked by :func:`lock_run_domain`.
    """
    with _lock_guard:
        for kind in _LOCK_SUFFIX:
            _unlock(domain_id, kind, released=kind == 'id')


#: The file in a venv holding its checkout's ROS domain id (read by ``scripts/venv-run`` and the
#: CLI).
DOMAIN_FILE = 'ros_domain_id'


def claim_path(domain_id: int) -> Path:
    """``<id>.claim``: names the venv whose checkout claimed the id (:mod:`.domains`)."""
    return LOCK_DIR / f'{domain_id}.claim'


def read_domain_file(path: Path) -> int | None:
    """Return the valid domain id in the file ``path``, else None."""
    try:
        return validate_domain_id(path.read_text().strip())
    except (OSError, ValueError):
        return None


def claim_holder(domain_id: int) -> Path | None:
    """
    Return the venv whose checkout claimed ``domain_id`` (``<id>.claim`` names it).

    None when unclaimed or stale: that venv is gone, or its ``ros_domain_id`` names another id.
    """
    try:
        prefix = Path(claim_path(domain_id).read_text().strip())
    except OSError:
        return None
    if not prefix.is_absolute() or not prefix.is_dir():
        return None
    return prefix if read_domain_file(prefix / DOMAIN_FILE) in (None, domain_id) else None


def held_now(domain_id: int) -> bool:
    """
    Return whether a test, run or bench holds ``domain_id`` now.

    One of its lock files is locked.
    """
    for kind in _LOCK_SUFFIX:
        if (domain_id, kind) in _held_locks:
            return True
        fd = os.open(_lock_path(domain_id, kind), os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return True
        finally:
            os.close(fd)  # releases the probe's lock
    return False


@contextmanager
def claims_locked() -> Iterator[None]:
    """One claimer at a time on this machine (``claims.lock``)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    fd = os.open(LOCK_DIR / 'claims.lock', os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)
