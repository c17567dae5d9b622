@@ bench/graph_throughput.py:1
Throughput and latency of the node graph over DDS.
--
Separate processes, the localhost Fast DDS profile.
@@ bench/salience_training.py:1
Training time of the salience learner on Nordland, and the guard's cost.
--
Issue 5: all 2400 frames, < 60 s.
@@ bench/seqslam_latency.py:1
Per-frame latency of the online SeqSLAM matcher.
--
Against the memory-bandwidth bound and naive numpy.
@@ launch/salience_graph.launch.py:1
ROS 2 launch file for users with a full ROS 2 Jazzy install.
--
ros2 launch salience_ros salience_graph.launch.py
@@ salience_ros/commands/__init__.py:1
The ``salience-ros`` subcommands, one module each.
--
They are registered in :data:`salience_ros.cli.COMMANDS`.
@@ salience_ros/commands/graph_client.py:98
A hidden node on this shell's domain, torn down on exit.
--
``with ClientNode(args) as client:``.
@@ salience_ros/commands/nordland.py:10
Return ``../shared/data/nordland`` beside the working directory, else beside the source.
--
The working directory is the project root.
@@ salience_ros/core/evaluation.py:336
Return the query positions with some reference position within ``tolerance_m`` metres.
--
NaN never counts.
@@ salience_ros/core/guard.py:135
Return recall at 100% precision, AUC and recall@1 of ``mask`` on ``validation``.
--
0..1, higher is better.
@@ salience_ros/core/place_poses.py:1
Poses of the stored templates and the pose of a place match, with its covariance.
--
numpy, no ROS.
@@ salience_ros/core/place_poses.py:48
The pose of each stored template and its frame id, in template order.
--
NaN rows where unknown.
@@ salience_ros/core/seqslam/backends.py:428
Return a backend instance from an instance, a :func:`select_backend` name, or None.
--
None means "auto".
@@ salience_ros/core/seqslam/backends.py:364
Return the entries whose window lies inside this part's rows.
--
Or is clipped by the column's ends.
@@ salience_ros/core/seqslam/matcher.py:257
Replace the store with ``frames`` and reset the window.
--
``frames``: (count, height, width) ``uint8``.
@@ salience_ros/demo/world.py:593
Return the position ``lateral_m`` to the right of the road centre, and the road heading.
--
Position ``(..., 2)`` (m), heading (rad).
@@ salience_ros/io/bags.py:637
Return the ROS 2 Jazzy message type store of rosbags.
--
CDR (de)serialisation, no ROS needed.
@@ salience_ros/io/files.py:12
Call ``write(binary_file)`` on a temporary file, fsync it, rename it over ``path``.
--
The temporary file is beside ``path``.
@@ salience_ros/io/ground_truth.py:26
Header stamps (ns) of a bag's camera frames in order, and their positions.
--
Positions in metres; NaN = unknown.
@@ salience_ros/io/ground_truth.py:39
Return the stamps of every image on ``image_topic`` and the pose nearest in stamp.
--
Within the tolerance.
@@ salience_ros/io/maps.py:33
Templates, their grid and their stamps (ns).
--
Templates: (count, height, width) uint8 processed frames.
@@ salience_ros/io/parameter_files.py:24
A parameter file, ``-p`` text, parameter value or mask file that cannot be used.
--
One line naming it.
@@ salience_ros/io/parameter_files.py:290
Return rclpy's match of a section key against a node's fully qualified name.
--
re.error: not a name.
@@ salience_ros/io/parameters.py:107
Return how a value of this type is written.
--
The type of a parameter is that of its shipped default.
@@ salience_ros/io/parameters.py:284
Turn horizontal offsets in degrees of a 360-degree panorama into pixel shifts.
--
Shifts of a ``width`` frame.
@@ salience_ros/io/positions.py:14
Latitude/longitude (degrees) -> local east/north metres around the first fix.
--
Equirectangular.
@@ salience_ros/io/positions.py:50
Return the pose (x, y, z, qx, qy, qz, qw) and frame id of a pose or fix message.
--
PoseStamped, Odometry or NavSatFix.
@@ salience_ros/nodes/toolkit.py:112
Warnings counted per kind and logged at most once per ``interval_s`` per kind.
--
The first always.
@@ salience_ros/nodes/toolkit.py:228
Return a ParameterDescriptor with a description, numeric range and constraint text.
--
The range and constraint text are optional.
@@ salience_ros/runner/checks.py:60
Check that ``value`` is finite and >= ``minimum`` (> with ``strict``).
--
Else RunArgumentError naming ``option``.
@@ salience_ros/runner/checks.py:184
Check that ``out`` is a writable folder that holds no previous recording.
--
A folder this process can write (or can be created).
@@ salience_ros/runner/dds.py:256
Release the ``<id>.run.lock`` of :func:`lock_run_domain`.
--
An ``<id>.lock`` held stays held.
@@ salience_ros/runner/dds.py:262
Release a domain id reserved or locked here.
--
Reserved by :func:`reserve_domain_id` or locked by :func:`lock_run_domain`.
@@ salience_ros/runner/folders.py:33
Remove ``folder`` and its parents up to ``created`` while empty.
--
``created``: from :func:`make_output_folder`.
@@ test/integration/test_attach.py:63
Check that children start with SIGINT at its default.
--
Also when pytest inherited it ignored (a background job).
@@ test/integration/test_image_folders.py:1
A folder of unpadded names pairs the same frames whichever path it takes.
--
Names such as img1, img10, img2, img3.bmp, ...
@@ test/integration/test_mistakes.py:1
Mistakes a new user makes, through the real commands and nodes.
--
Subprocesses, real files and bags.
@@ test/integration/test_ros_commands.py:1
``salience-ros topic|param|mask`` against a running graph.
--
From separate processes, over real DDS.
@@ test/nodes/test_match_outputs.py:1
seqslam_node's template poses and place_match outputs over DDS.
--
place_match/pose, place_match/image and place_match/markers.
@@ test/support/run_bags.py:1
Small real bags for `salience-ros run` tests, cut from the bundled demo route.
--
No shared data needed.
