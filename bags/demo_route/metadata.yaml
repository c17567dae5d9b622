rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    salience_ros.generator: salience_ros.demo.world seed=3 
      frames_per_traverse=300 width=256 height=128 rate_hz=10 pause_s=2
    salience_ros.traverse_first_index: 0,300
    salience_ros.traverse_start_ns: 1700000000000000000,1700000032000000000
  duration:
    nanoseconds: 61900000000
  files:
  - duration:
      nanoseconds: 61900000000
    message_count: 1200
    path: demo_route.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 1200
  relative_file_paths:
  - demo_route.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 600
    topic_metadata:
      name: /camera/image_raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Image
      type_description_hash: 
        RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
  - message_count: 600
    topic_metadata:
      name: /ground_truth/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  version: 9
