@@ salience_ros/commands/experiment.py:290
Return the mean over pairs of the mean absolute difference per region.
--
None for fewer than two masks.
@@ salience_ros/commands/graph_client.py:34
The graph does not have what was asked for: one line, exit 1.
--
A node, a topic, an answer.
@@ salience_ros/commands/nordland.py:1
``salience-ros nordland``: ``salience-ros evaluate`` on Nordland summer <-> winter.
--
Both ways.
@@ salience_ros/commands/options.py:175
Return :func:`matcher_parameters` as core options.
--
Raises ValueError for a bad mask or parameter.
@@ salience_ros/commands/run.py:281
Write :func:`run_document` of ``result`` to ``path``.
--
Strict JSON: NaN and infinities as null.
@@ salience_ros/commands/topic.py:163
Return a message as a dict of its fields in message order.
--
What ``ros2 topic echo`` dumps.
@@ salience_ros/core/seqslam/_binding.py:126
Run ``salience_region_sad`` on template rows first..last-1.
--
Arguments checked by :func:`check_region_arguments`.
@@ salience_ros/core/seqslam/backends.py:155
The numpy reference (:mod:`.scoring`), OpenCV absolute differences for the region pass.
@@ salience_ros/core/seqslam/scoring.py:108
Return :func:`velocity_offsets` as one C-contiguous (slopes, frames) int64 array.
--
Cached: do not write.
@@ salience_ros/core/seqslam/scoring.py:184
Return :func:`path_scores` of a (templates, frames) matrix.
--
The last column is the current frame, NaN = missing.
@@ salience_ros/core/seqslam/store.py:95
Return templates start..stop-1 as (rows, pixels) ``uint8`` in stored byte order.
--
A read-only view.
@@ salience_ros/core/seqslam/store.py:102
Return ``frame`` as an array.
--
ValueError unless it is a processed uint8 image of the grid's size.
@@ salience_ros/core/ucs.py:601
Run one explore iteration on input ``x`` with its class ``label``.
--
``x``: n_inputs bools or 0/1.
@@ salience_ros/io/ground_truth.py:111
Read a CSV of ``query,reference`` index pairs.
--
0-based, header optional, further columns ignored.
@@ salience_ros/io/images.py:35
Return the image files of ``folder`` in natural name order.
--
Raises ImageFolderError if there are none.
@@ salience_ros/io/parameter_files.py:36
One parameter value set at start: by ``source`` in ``section``.
--
``source``: a file's path, or ``-p``.
@@ salience_ros/io/parameter_files.py:182
Return a parameter name YAML reads as something other than text, or None.
--
Such as ``on:``, ``1:``.
@@ salience_ros/io/parameter_files.py:302
Return whether a section key sets parameters of the node ``node_fqn``.
--
``node_fqn``: ``/seqslam_node``.
@@ salience_ros/io/parameters.py:148
Return ``node``'s parameters and a value of each one's type.
--
The shipped defaults and rclpy's own.
@@ salience_ros/nodes/learner_node.py:98
Pairs frames with ground truth, trains the salience learner, pushes guarded masks.
--
The learner trains by replay.
@@ salience_ros/nodes/learner_node.py:217
Take the waiting frames whose ground truth has come, in arrival order.
--
The window is a sequence.
@@ salience_ros/nodes/learning.py:468
Return (alpha, figures) of the blend that scored best on the guard's objective.
--
Qualifying or not.
@@ salience_ros/nodes/toolkit.py:73
Return the sensor data QoS: best effort, volatile, keep-last ``depth``.
--
What camera drivers publish with.
@@ salience_ros/nodes/toolkit.py:318
Serve the node's callbacks in a thread while the main thread works.
--
Services, parameters.
@@ salience_ros/reporting/figures.py:1
Figures a person looks at: PR curves, difference matrices, region masks.
--
matplotlib, headless.
@@ salience_ros/reporting/figures.py:20
Plot precision against recall of each named curve on ``ax``.
--
Starting at recall 0, precision 1.
@@ salience_ros/reporting/tables.py:138
Return multi-line text of a :func:`salience_ros.io.bags.bag_summary` dict.
--
Like ``ros2 bag info``.
@@ salience_ros/runner/dds.py:194
Return the pid written in the lock file of ``domain_id``.
--
None when absent or unreadable.
@@ salience_ros/runner/recorder.py:42
The node's last error line without its log prefix, else ''.
--
The prefix: ``cannot start: ...``.
@@ salience_ros/runner/scoring.py:220
Return one line per thing the user must know about the counts.
--
Lost reference frames, foreign answers.
@@ salience_ros/runner/supervisor.py:299
Return ``128 + signal``, None without one.
--
The shell's convention: 130 for SIGINT, 143 for SIGTERM.
@@ test/integration/test_real_bags.py:45
Return every bag directory, and the storage files of metadata-less directories.
--
Those are refused.
@@ test/support/paths.py:49
Return a skip marker for tests that read ``paths`` under ../shared/data.
--
All of it when none given.
@@ test/support/ros.py:147
Wait until ``publisher`` has a subscriber and ``output`` a publisher.
--
Then let both sides settle.
@@ test/unit/demo/test_demo_world.py:45
Match single frames by nearest neighbour on ``rows``; the fraction within ``tol_m``.
