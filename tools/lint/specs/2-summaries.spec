@@ test/unit/core/test_guard.py:169
Return the learned weights and the guard's choice on the 300 frames UCS did not learn on.
@@ salience_ros/core/salience.py:317
Return the population, counters, grid and generator state as numpy arrays.
--
np.savez-safe.
@@ salience_ros/core/ucs.py:430
Fix (2, words) child conditions in place before insertion (UCS: nothing to fix).
@@ test/conftest.py:83
Return the shared data lookup: ``shared_data_dir(*parts)`` is that path under data/.
--
The path ``<repo>/../shared/data/<parts>``.
@@ bench/salience_training.py:155
Time the caching of the window's per-region differences and one guard evaluation.
@@ bench/seqslam_latency.py:60
Measure the frame times, tracking, bandwidth bound and drift of one route.
