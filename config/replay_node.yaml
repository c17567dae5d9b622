# Defaults of salience_ros replay_node, the only place they are written (the node declares them, and
# 'salience-ros replay' passes only the options given). Use with:
#   python -m salience_ros.nodes.replay_node --ros-args --params-file config/replay_node.yaml \
#       -p bag_path:=/path/to/bag
replay_node:
  ros__parameters:
    bag_path: ""                  # bag directory (with metadata.yaml) or a .mcap/.db3 file
    rate: 1.0                     # playback speed factor (> 0); 1.0 = recorded timing
    topics: [""]                  # topics to play; [""] or empty = all topics
    remap: [""]                   # "from:=to" entries; [""] = none
    start_offset: 0.0             # seconds skipped from the start of the bag (>= 0)
    loop: false                   # play again and again
    publish_clock: true           # rosgraph_msgs/Clock on /clock with the bag time
    wait_for_subscribers: 0.0     # seconds to wait for a subscriber on every topic; 0 = no wait
    qos_depth: 100                # reliable, keep-last depth, volatile
