# Learner node: UCS learns region salience from ground truth and pushes it to seqslam_node's mask.
learner_node:
  ros__parameters:
    frame_topic: /salience/frame
    ground_truth_topic: /ground_truth/pose
    ground_truth_type: pose          # pose | odometry | navsatfix
    pairing_tolerance: 0.05          # s between a frame's stamp and its ground truth's
    ground_truth_wait: 2.0           # s a frame waits for ground truth before it is not learned from
    reference_frames: 0              # the first N frames with a position become the templates
    match_tolerance_m: 5.0           # a template this close (metres) to the frame is correct
    mask_rows: 3
    mask_cols: 6
    update_period: 5.0               # s between mask pushes (0 = never)
    target_node: /seqslam_node
    min_training_frames: 100         # training frames before the first push
    seed: 0
    population_path: ""              # .npz population + learned mask; loaded at start, saved at shutdown
