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
io.ground_truth.

The CSV files of evaluate (query,reference) and bag-from-images (index,x,y), refused naming the
file and line rather than scored or written as nonsense.
"""

from __future__ import annotations

import numpy as np
import pytest
from salience_ros.io.ground_truth import GroundTruthError, read_ground_truth, read_positions_csv


def _csv(tmp_path, text: str, name: str = 'truth.csv'):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_pairs_with_a_header_comments_and_extra_columns(tmp_path):
    path = _csv(tmp_path, 'query,reference,note\n# a comment\n0,3,x\n\n2, 5\n')
    assert read_ground_truth(path, queries=4, templates=6).tolist() == [3, -1, 5, -1]


@pytest.mark.parametrize(
    'text, message',
    [
        ('query,reference\n0,0\n1,-3\n', r'truth.csv:3: reference index -3 is negative'),
        ('0,0\n1,6\n', r'truth.csv:2: reference index 6 outside 0\.\.5 \(6 reference images\)'),
        ('0,0\n4,1\n', r'truth.csv:2: query index 4 outside 0\.\.3'),
        ('0,0\n-1,1\n', r'truth.csv:2: query index -1 outside'),
        (
            'query,reference\n1,1\n2,2\n1,3\n',
            r'truth.csv:4: query 1 is given twice \(also on line 2\)',
        ),
        ('query,reference\n', r'truth.csv: names no query frame'),
        ('# nothing\n\n', r'truth.csv: names no query frame'),
        ('0,0\n1,x\n', r"truth.csv:2: expected 'query,reference' \(two integers\), got '1,x'"),
        ('0,0\n1\n', r"truth.csv:2: expected 'query,reference'"),
        ('0.5,1\n', r"truth.csv:1: expected 'query,reference'"),
    ],
)
def test_nonsense_pairs_are_refused_naming_file_and_line(tmp_path, text, message):
    with pytest.raises(GroundTruthError, match=message):
        read_ground_truth(_csv(tmp_path, text), queries=4, templates=6)


def test_an_unreadable_truth_file_is_one_line(tmp_path):
    with pytest.raises(GroundTruthError, match='missing.csv: No such file'):
        read_ground_truth(tmp_path / 'missing.csv', queries=4)
    (tmp_path / 'binary.csv').write_bytes(b'\xff\xfe\x00\x81' * 10)
    with pytest.raises(GroundTruthError, match='binary.csv'):
        read_ground_truth(tmp_path / 'binary.csv', queries=4)


def test_positions_every_row_read(tmp_path):
    path = _csv(tmp_path, 'index,x,y,heading\n0,1.5,2.5,0.1\n1,3,4,\n', 'poses.csv')
    assert read_positions_csv(path) == {0: (1.5, 2.5, 0.1), 1: (3.0, 4.0, None)}


@pytest.mark.parametrize(
    'text, message',
    [
        ('', r'poses.csv: empty ground-truth CSV'),
        ('index,x,y\n', r'poses.csv: no positions'),
        ('frame,x,y\n0,1,2\n', r'poses.csv: ground-truth CSV needs columns index,x,y'),
        ('index,x,y\n0,nan,2\n', r'poses.csv:2: x is nan, not a finite number'),
        ('index,x,y\n0,1,inf\n', r'poses.csv:2: y is inf, not a finite number'),
        ('index,x,y,heading\n0,1,2,-inf\n', r'poses.csv:2: heading is -inf'),
        ('index,x,y\n0,1,two\n', r"poses.csv:2: y 'two' is not a number"),
        ('index,x,y\n1.5,1,2\n', r"poses.csv:2: index '1.5' is not an integer"),
        ('index,x,y\n-1,1,2\n', r'poses.csv:2: index -1 is negative'),
        ('index,x,y\n0,1,2\n0,3,4\n', r'poses.csv:3: index 0 is given twice \(also on line 2\)'),
        ('index,x,y\n0,1\n', r'poses.csv:2: 2 fields, the header has 3'),
    ],
)
def test_nonsense_positions_are_refused_naming_file_and_line(tmp_path, text, message):
    with pytest.raises(GroundTruthError, match=message):
        read_positions_csv(_csv(tmp_path, text, 'poses.csv'))


def test_the_truth_array_says_which_queries_the_file_left_out(tmp_path):
    truth = read_ground_truth(
        _csv(tmp_path, ''.join(f'{k},{k}\n' for k in range(0, 10, 2))), queries=10
    )
    assert np.sum(truth < 0) == 5 and truth[4] == 4 and truth[5] == -1
