@@ bench/salience_training.py:155
Time caching the window's per-region differences and one guard evaluation.
--
Seconds (wall and CPU) to cache the window's per-region differences, and the median seconds of one guard evaluation (build the ValidationSet, score the mask in force and every blend, decide).
@@ bench/seqslam_latency.py:60
Frame times, tracking, the bandwidth bound and the drift of one route.
--
Median and p95 frame time (ms), the fraction of frames tracked along the route, the bound (ms): one stream over the store after every ``bound_every``-th frame, so both are sampled over the same stretch of a noisy machine; and the drift: the median time of the last third of the frames over the first third's (1 = no growth with frames processed).
@@ salience_ros/commands/demo.py:252
Return the uniform and learned rows of a summary document.
--
``-`` for a figure without a value.
@@ salience_ros/commands/demo.py:270
Return the region grid, the middle query frame of ``bag`` (greyscale) and its index.
--
The grid is the processed frames'.
@@ salience_ros/commands/experiment.py:147
Raise ValueError naming the first argument of the experiment that cannot be used.
@@ salience_ros/commands/experiment.py:165
Return per fold the frame indices of its segments and stretches.
--
Its ``test`` segment, ``learn`` part, ``train`` frames and ``validation`` stretches (a list of index arrays).
@@ salience_ros/commands/graph_client.py:76
Add the ``--spin-time SEC`` option of the graph commands (``ros2``'s discovery wait).
@@ salience_ros/commands/mask.py:66
Return the mask as a YAML list of ``rows`` rows of ``cols`` weights.
--
Exact: Python's shortest repr.
@@ salience_ros/commands/options.py:60
Add the matcher options as one argument group.
--
``--params-file``, ``--size``, ``--ds``, ``--mask`` ...
@@ salience_ros/commands/options.py:193
Load the frames of ``folder`` with a ``reading NAME`` progress line.
--
:func:`salience_ros.io.images.load_frames` of ``folder`` (or its ``files``, already listed).
@@ salience_ros/commands/replay.py:48
Add the options of ``salience-ros replay``.
--
Every default is the node's (None here = not given).
@@ salience_ros/commands/replay.py:88
Return the replay node's ``--ros-args -p name:=value ...`` for the options given.
--
Then ``args.ros_args``.
@@ salience_ros/commands/run.py:230
Return a run's counts and figures as a JSON document.
--
Figures are None without ground truth or answers.
@@ salience_ros/commands/topic.py:166
Return a message in the ``ros2 topic echo`` YAML layout.
--
Block style, fields in message order.
@@ salience_ros/commands/topic.py:271
Return the types of ``topic`` once it has a publisher.
--
After ``timeout`` s, once it is known at all.
@@ salience_ros/core/evaluation.py:57
Return True where the matched template lies within ``tolerance_m`` metres of the query.
@@ salience_ros/core/evaluation.py:172
Return the figures of an already computed ``curve``.
--
The curve is of the same ``scores``, ``correct`` and ``positives``; ``queries`` counts every query, NaN scores included.
@@ salience_ros/core/guard.py:78
Return the largest blend factor that moves at most ``max_step`` per region.
--
The :func:`blend` of ``base`` towards ``weights`` at that factor moves at most ``max_step`` per region (:func:`mask_step`); 1.0 when the learned weights themselves do.
@@ salience_ros/core/guard.py:261
Return the blend of ``base`` towards ``weights`` that wins on validation.
--
``base``: the mask in force, default uniform.
@@ salience_ros/core/guard.py:290
Return the guard's choice from the scores of :func:`candidate_masks`.
--
``baseline``: the base mask's; ``tried``: (alpha, figures) of the blends.
@@ salience_ros/core/guard.py:421
Return the mean |change| per region over the last ``window`` iterations.
--
Between the newest snapshot and the newest one at least ``window`` iterations older; None until there is one.
@@ salience_ros/core/salience.py:172
Return the (matches, correct) flags of each row of ``conditions`` for one frame.
--
``conditions``: bool (n, regions).
@@ salience_ros/core/salience.py:317
Return the population, counters, grid and generator state as numpy arrays (np.savez-safe).
@@ salience_ros/core/seqslam/_binding.py:68
Return the loaded kernels (loaded on first use), or None when they are missing.
--
See :func:`load_error`.
@@ salience_ros/core/seqslam/_binding.py:95
Check the arguments of a region pass (see :func:`region_rows`).
@@ salience_ros/core/seqslam/_binding.py:148
Return the checked ctypes arguments of :func:`path_partial` for the older frames' columns.
--
All but the newest of ``offsets``' frames; ``offsets``: (slopes, frames) int64.
@@ salience_ros/core/seqslam/_binding.py:192
Return a per-thread float64 work buffer of at least ``size``.
--
Reused: no page faults per call.
@@ salience_ros/core/seqslam/backends.py:290
Return this thread's work buffers of ``size``.
--
(mean, spread) float64 and (best, velocity) float32.
@@ salience_ros/core/seqslam/backends.py:404
Return True when the C kernels are built, load, and are not disabled.
--
``SALIENCE_ROS_KERNELS=0`` disables them.
@@ salience_ros/core/seqslam/matcher.py:215
Return the stored templates as (count, height, width) ``uint8`` images (a copy).
@@ salience_ros/core/seqslam/matcher.py:377
Return the frames of the window on a straight path ending at template ``end``: O(ds).
--
Those whose column has an entry on the straight path of slope ``velocity`` (templates per frame, as the search reports it) ending at template ``end``.
@@ salience_ros/core/seqslam/matcher.py:396
Return a new matcher with changed options and an empty window.
--
The same templates (copied), mask and backend.
@@ salience_ros/core/seqslam/store.py:77
Return the stored templates as (count, height, width) ``uint8`` images (a copy).
@@ salience_ros/core/seqslam/store.py:108
Return the frame shifted left by ``shift`` px (wrapping), its bytes in stored order.
--
Then ``QUERY_PADDING`` zeros (the bytes the kernels may read past the pixels).
@@ salience_ros/core/seqslam/store.py:151
Return a store with the same templates (copied), grid and backend, at ``offsets``.
--
``offsets`` defaults to the same.
@@ salience_ros/core/seqslam/store.py:163
Return the per-region ``float32`` factors of ``mask``.
--
They turn grey-level SADs into the masked mean difference (patch-std units) under ``mask`` (validated: ValueError when invalid).
@@ salience_ros/core/ucs.py:430
Fix (2, words) child conditions in place before insertion (a hook; UCS: nothing to fix).
@@ salience_ros/core/ucs.py:497
Return the PCG64 state as a uint64 vector for np.savez.
--
State hi/lo, inc hi/lo, has_uint32, uinteger.
@@ salience_ros/core/ucs.py:652
Return the population, counters and generator state as numpy arrays.
--
np.savez-safe, no pickle.
@@ salience_ros/io/ground_truth.py:160
Return a CSV with a header row and columns ``index, x, y``.
--
Metres; an optional ``heading`` in rad.
@@ salience_ros/io/image_bags.py:107
Return a colour image whose channels are all equal as one channel.
--
mono8 is a third of rgb8.
@@ salience_ros/io/image_bags.py:181
Return a rosbags writer (metadata version 9) for the new bag folder ``out_dir``.
--
See :func:`bag_output`.
@@ salience_ros/io/image_bags.py:210
Return every frame's position from ``ground_truth`` (see :func:`bag_from_images`).
--
Else GroundTruthError: a bag whose frames lack positions would be scored on the frames that have them only.
@@ salience_ros/io/image_messages.py:88
Return a ``sensor_msgs/msg/Image`` as (H, W) grey or (H, W, 3|4) RGB(A) array.
--
A view where possible.
@@ salience_ros/io/image_messages.py:150
Return a processed frame (``sensor_msgs/msg/Image``, mono8) as a (H, W) uint8 array.
--
C-contiguous.
@@ salience_ros/io/parameter_files.py:133
Return a ``-p NAME:=VALUE`` value as rcl reads it.
--
YAML, typed as in a file; text that is not YAML stays text.
@@ salience_ros/io/parameter_files.py:297
Return a node name without namespace as its fully qualified name.
--
``seqslam_node`` -> ``/seqslam_node``.
@@ salience_ros/io/parameter_files.py:304
Return the values ``settings`` give the node ``node`` at start.
--
Files, then ``-p``, in argument order, folded in rcl's order (see the module docstring).
@@ salience_ros/io/parameters.py:136
Return the shipped defaults of ``node``.
--
``config/<node>.yaml``, read as the node's rcl reads it.
@@ salience_ros/io/parameters.py:174
Hold ``values`` (name -> value for ``node``) to the node's parameters.
--
:func:`value_problem`, known names. Raises SettingsError ``SOURCE: reason`` naming the parameter; returns ``values``.
@@ salience_ros/io/parameters.py:194
Hold parameter-file ``settings`` to the nodes ``nodes`` of ``scope`` ("the run").
--
``nodes``: names, no namespace. Every section addresses one of them, every name is a parameter of a node its section addresses, and each value is one those nodes accept. SettingsError ``FILE: section 'KEY': reason`` otherwise. ``elsewhere``: nodes outside ``scope`` -> when they run, said when a section addresses only them.
@@ salience_ros/io/parameters.py:280
Return the SeqSLAMOptions of SeqSLAM node parameters for frames ``width`` pixels wide.
@@ salience_ros/nodes/learner_node.py:265
Run a guard step or a training slice, then a rest as WORK_DUTY asks.
--
The two share the work time equally while a guard runs (training idle: the guard goes on).
@@ salience_ros/nodes/learning.py:68
Record a frame that came ``offset_ns`` after its stamp (node clock), at ``now_s``.
--
``now_s``: monotonic.
@@ salience_ros/nodes/learning.py:83
Return seqslam_node's shipped parameters with ``values`` read from the target over them.
--
None: not set there, the default stays. Returns them and the names left at their defaults.
@@ salience_ros/nodes/learning.py:107
Save the population and its learned mask (``learned_mask``) to ``path``, atomically.
@@ salience_ros/nodes/learning.py:216
The population's training iterations, a resumed one's included.
@@ salience_ros/nodes/learning.py:277
Train on replayed frames what ``rate`` iterations per second owe since the last call.
--
At most ``backlog_seconds``' worth is kept, for at most ``slice_seconds``; returns the iterations done. A template within ``tolerance_m`` of the frame is a correct one.
@@ salience_ros/nodes/stopping.py:59
Enter phase ``name`` with this module's handler for :data:`STOP_SIGNALS`.
--
Main thread only; before ``rclpy.init``, which puts its handler in front. Returns the handlers it replaced, for :func:`restore` (empty when it was installed already).
@@ salience_ros/nodes/stopping.py:74
Install this module's handler again (phase unchanged), after rclpy's shutdown took it away.
@@ salience_ros/nodes/toolkit.py:331
Return what rcl would refuse in ``arguments`` (after ``--ros-args``), or None.
--
Said in one line naming it: a ``--params-file`` that is missing, not a parameter file (rclpy's parser) or holds a value rcl refuses, a ``-p`` / ``-r`` without ``:=``. Records what they set for :func:`declare_parameters`.
@@ salience_ros/nodes/toolkit.py:420
Run the Jazzy main idiom around ``make_node``.
--
``argv`` like ``sys.argv``, with ``--ros-args``.
@@ salience_ros/reporting/figures.py:206
Draw the region weights as a translucent heat map over ``frame_image`` on ``ax``.
--
Weights scaled to a maximum of 1; ``frame_image`` greyscale, any size (the grid is stretched over it); each region labelled with its weight. Returns the heat map's image (for a colorbar).
@@ salience_ros/reporting/outputs.py:52
Write ``document`` as indented, strict JSON.
--
numpy values as plain numbers, NaN and infinities as null; ``allow_nan=False`` checks it.
@@ salience_ros/reporting/outputs.py:114
Write the experiment's figures, masks, learner state and JSON document.
--
``experiment.png``, ``runs.png``, ``salience.png``, ``mask.npy``, ``masks.npz``, ``salience_state.npz`` and ``experiment.json``.
@@ salience_ros/reporting/progress.py:20
Return a terminal tqdm can draw on.
--
A pseudo-terminal of 0 columns is none: tqdm would trim its bar away.
@@ salience_ros/reporting/progress.py:83
Show what the work is at now (e.g. ``fold 1/2, seed 0: learning``).
@@ salience_ros/reporting/tables.py:25
Return a table of recall@100%P, AUC, recall@1, tolerance and ms per frame.
--
Fractions, higher is better.
@@ salience_ros/reporting/tables.py:53
Return per mask the mean, spread and worst run of recall@100%P and AUC, and more.
--
Then the gains, the region ratio, the masks' seed-to-seed difference and the first run's weights.
@@ salience_ros/runner/checks.py:76
Return the ``-p NAME:=VALUE`` texts held to seqslam_node's parameters.
--
``run`` passes them to seqslam_node.
@@ salience_ros/runner/checks.py:105
Read and check every ``--params-file`` of a run and the ``-p`` ``overrides``.
--
Each file is read with rclpy's parser and held to the run's ``nodes`` (names) by :func:`salience_ros.io.parameters.check_settings`, none setting what ``run`` sets itself; RunArgumentError naming the file, section and key. Returns seqslam_node's values in force (its shipped file, the files, the overrides, folded as rcl folds them).
@@ salience_ros/runner/checks.py:191
Check that ``path`` is a file this process can write, and none of the run's own outputs.
--
It may exist and is replaced; none of the run's own outputs in the output folder ``out``. RunArgumentError naming ``what`` otherwise.
@@ salience_ros/runner/dds.py:285
Return the venv whose checkout claimed ``domain_id`` (``<id>.claim`` names it).
--
None when unclaimed or stale: that venv is gone, or its ``ros_domain_id`` names another id.
@@ salience_ros/runner/dds.py:298
Return whether a test, run or bench holds ``domain_id`` now.
--
One of its lock files is locked.
@@ salience_ros/runner/domains.py:51
Return the ROS domain id of the checkout whose venv is ``prefix``.
--
``prefix``: default this interpreter's ``sys.prefix``.
@@ salience_ros/runner/domains.py:105
Return whether this interpreter runs in a venv.
--
``sys.prefix`` is not the base installation's.
@@ salience_ros/runner/domains.py:134
Export :func:`command_domain` as ``ROS_DOMAIN_ID`` with the localhost DDS setup.
--
:func:`apply_localhost_environment`, for this process and the nodes it starts; returns the domain and its source. What ``scripts/venv-run`` sets, for a command started without it.
@@ salience_ros/runner/domains.py:158
Return ``scripts/venv-run `` of the checkout whose venv runs this.
--
Relative in the checkout's folder; '' outside such a venv (an activated venv or an install runs ``salience-ros`` as is).
@@ salience_ros/runner/graph.py:146
Return a parameter value as written after ``-p name:=``.
--
YAML: ``true``, ``5.0``, ``['/a']``.
@@ salience_ros/runner/recorder.py:40
The node's last error line without its log prefix (``cannot start: ...``), else ''.
@@ salience_ros/runner/recorder.py:293
Return the nodes of the ROS graph on this domain other than this recorder.
--
Watched for ``settle`` s (discovery of the participants already there); returns as soon as one shows up.
@@ salience_ros/runner/recorder.py:339
Return the recorded topics published by ``specs`` not yet matched here.
--
Those whose subscription here has no matched publisher yet.
@@ salience_ros/runner/recorder.py:368
Stop spinning, destroy the node, shut the context down, then finalise the bag.
--
A spin thread left behind aborts the interpreter at exit. Returns whether a bag was written.
@@ salience_ros/runner/results.py:134
Return the run's candidates against its frames and the bags' ground truth.
--
See :func:`~.scoring.score_run`.
@@ salience_ros/runner/run.py:72
A mistake found before the work started: one line, exit 2, nothing left behind.
--
An argument, a file, a busy domain, a parameter a node refused.
@@ salience_ros/runner/run.py:91
The bags, the reference and query frames, and the parameters of a run, as checked.
--
The bags in replay order, the frames of the reference pass and the query frames after it; the parameters: params files, ``-p`` overrides, seqslam_node's values in force.
@@ salience_ros/runner/run.py:108
Return the first frame index of the second traverse, from a demo bag's metadata.
--
None if absent.
@@ salience_ros/runner/run.py:133
Check every argument and file of a run, open the bags once.
--
``json_path``: the ``--json`` file. Raises RunRefused naming the mistake.
@@ salience_ros/runner/run.py:191
Return this run's ROS domain, locked for its graph, and where it came from.
--
:func:`~.dds.command_domain`: ``ROS_DOMAIN_ID``, else the checkout's; refused when another ``salience-ros run`` is on it.
@@ salience_ros/runner/scoring.py:93
Return for each candidate (arrival order) the query frame it answers.
--
An index into ``query_stamps``, -1 when no query frame with its stamp is left (``skip``: query indices that cannot be answered).
@@ salience_ros/runner/supervisor.py:309
Record ``signums`` while inside instead of ending the process.
--
While inside, ``signums`` are recorded in the yielded :class:`Interruption` instead of ending the process or raising where they land; poll its :meth:`~Interruption.check`. A signal this process inherited as ignored (``nohup``, ``cmd &`` in a script) stays ignored. ``restore=False`` keeps recording after the block (for a command whose process ends right after it: a signal in its last moments then cannot kill it between its summary and its exit). No-op outside the main thread.
@@ salience_ros/runner/supervisor.py:344
Return ``base`` (default os.environ) with unbuffered, uncoloured output for children.
@@ test/conftest.py:83
Return the shared data lookup: ``shared_data_dir(*parts)``, ``<repo>/../shared/data/<parts>``.
@@ test/conftest.py:128
Yield a :class:`ProcessManager`; all its children are stopped when the test ends.
--
Session-domain environment, the repo as working directory.
@@ test/integration/test_mistakes.py:36
Make the files the mistakes use; the paths by name.
--
Image folders (40 places, PNG and JPEG, some cut short), masks, ground-truth and parameter files, a bag, an unwritable folder.
@@ test/integration/test_readme_tables.py:182
Return name -> {"type", "value", "read_only", "range", "constraints"}.
--
From the node's parameter services.
@@ test/integration/test_readme_tables.py:210
Return (topic, "pub"/"sub") -> {"type", "reliability", "durability"} of ``node``.
--
``node``'s endpoints, as discovery shows them.
@@ test/integration/test_run_mistakes.py:1
`salience-ros run` against the mistakes a new user makes, through the real command.
--
Subprocesses, real bags cut from the demo route, real DDS.
@@ test/integration/test_run_mistakes.py:37
Cut the bags of the tests from the demo route, and the files to refuse.
--
REF (frames 0-59 of the route's first traverse) and QRY (the first 60 of the foggy second one), with ground truth; SKIPPY (REF with 5 frames the camera skips); BARE (QRY without ground truth); NOMETA (BARE's mcap in a folder without metadata.yaml); POSES (QRY's poses only); files to refuse.
@@ test/integration/test_run_mistakes.py:469
Check the counts a run of QRY after REF can have.
@@ test/nodes/test_learner_node.py:101
Return templates of 30 places and ``passes`` revisits where the top row tells the place.
--
Place p shows the top region row of p and the lower two rows of place p + 15: the uniform mask matches the wrong place with confidence (validation R@100P 0), the top row alone the right one, so a learned mask that favours it is a clear winner.
@@ test/nodes/test_learning.py:89
Return 30 places and a revisit where the top row tells the place.
--
Place p shows its own top region row and the lower two rows of place p + 15 (as test_learner_node's): the uniform mask matches the wrong place, the top row the right one.
@@ test/support/dds.py:38
Return a ROS domain id (1..101) no other test, run or bench on this machine holds.
--
See :func:`salience_ros.runner.dds.reserve_domain_id`.
@@ test/support/dds.py:58
Return ``localhost_environment(domain_id)`` plus the supervisor's child settings.
--
Unbuffered, uncoloured, fault handler; and the repo root on ``PYTHONPATH`` (``python -m salience_ros...`` from a checkout).
@@ test/support/images.py:44
Return preprocessed views of ``places`` places and a revisit with unrelated lower rows.
--
The places (``seed``) and a revisit (``seed + 1``) whose lower two region rows (image rows 11..31) show unrelated texture: uint8 (places, 32, 64) each.
@@ test/support/paths.py:24
Return the skip reason when one of ``paths`` (relative to ../shared/data) is absent.
--
Else None.
@@ test/support/ros.py:84
Return the GIDs of the subscriptions / publishers the graph shows on the given topics.
@@ test/support/ros.py:104
Wait until new endpoints appear on both topics, then a moment for the matching.
--
After a SIGKILL the dead node's endpoints linger until their lease ends, so a subscription count says nothing: wait until endpoints *not* in ``old`` appear on both topics, then a moment for the matching.
@@ test/support/seqslam_route.py:33
Return a seqslam_node child process, once it printed ``ready``.
--
``config/seqslam_node.yaml``, ds 5, then ``extra`` ROS arguments.
@@ test/support/seqslam_route.py:85
Return a probe connected to a SeqSLAM node that has sent it the route's templates.
--
Frames in, candidates out; the templates with stamps 100 on; the queries are the caller's to send.
@@ test/unit/core/test_guard.py:169
Check the guard's choice on the 300 frames UCS did not learn on.
--
UCS learns on the first 150 frames (1 x 4 regions), the guard chooses on the 300 others with single-frame matching.
@@ test/unit/core/test_salience.py:24
Return reference views and revisits whose top and bottom region rows differ.
--
Those rows show unrelated texture.
@@ test/unit/core/test_seqslam.py:123
Return the frames whose difference column has an entry on the match's straight path.
--
From the columns alone (NaN = not compared; shorter = the store was smaller).
@@ test/unit/test_layers.py:30
Return the package layers (or 'rclpy', 'rclpy.parameter') a module imports.
--
Absolute or relative.
@@ test/unit/test_package.py:1
package.xml declares every dependency the code and the launch file import.
--
What rosdep installs; pip installs the rest (requirements.txt), and every declared dependency is used; LICENSE is package.xml's.
