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

"""The ament_python template's pep257 test: ament_pep257's docstring conventions."""

from ament_pep257.main import main
import pytest
from support.paths import REPO_ROOT


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    monkeypatch.chdir(REPO_ROOT)
    # As the template: the package folder and test/; build/ and out/ hold copies and outputs.
    rc = main(argv=['.', 'test', '--exclude', 'build', 'out'])
    assert rc == 0, 'Found code style errors / warnings'
