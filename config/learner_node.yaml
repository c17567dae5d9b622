# Learner node: UCS learns region salience from ground truth by experience replay; a guard pushes the
# learned mask to seqslam_node's mask only when it wins on held-out validation frames.
learner_node:
  ros__parameters:
    frame_topic: salience/frame
    input_timeout: 5.0               # s (steady): /diagnostics ERROR when no frames came for this long (0 = never)
    supervision: ground_truth        # ground_truth | loop_closure (the target's own confident matches, no ground truth)
    candidates_topic: place_match/candidates   # loop_closure: the target's candidate per query frame
    confident_neighbours: 5          # loop_closure: accepted neighbours each side on one line make a match confident
    min_loop_frames: 0               # loop_closure, map mode: the guard counts closures of loops this long or more (0 = any)
    loop_closure_tolerance: 2.0      # loop_closure: a template this close (in templates) to the confident match is correct
    ground_truth_topic: ground_truth/pose
    ground_truth_type: pose          # pose | odometry | navsatfix
    pairing_tolerance: 0.05          # s between a frame's stamp and its ground truth's
    ground_truth_wait: 2.0           # s a frame waits for ground truth before it is not learned from
    reference_frames: 0              # the first N frames with a position become the templates
    match_tolerance_m: 5.0           # a template this close (metres) to the frame is correct
    mask_rows: 3
    mask_cols: 6
    validation_frames: 200           # the most recent N frames: the guard's validation window, never trained on
    replay_capacity: 20000           # frames kept for experience replay (2 KB each at 64x32), oldest replaced first
    training_rate: 100.0             # UCS iterations per second of wall-clock time on replayed frames (0 = none)
    update_period: 5.0               # s (node clock) between guard evaluations; a clear winner is pushed (0 = never)
    guard_margin: 0.005              # push a blend only when its validation AUC beats the mask in force by this
    salience_source: ucs             # ucs | adjacency (loop_closure, map mode: from the frames' order alone)
    placement_controls: 0            # a push must also beat this many masks of its weights on other regions (0 = none)
    target_node: seqslam_node        # receives the mask; its ds, vmin, ... are the validation's
    mask_topic: salience/mask        # the target's mask in force (latched)
    min_training_frames: 500         # training iterations of the population before the guard first runs
    settle_change: 0.05              # warm-up: and until the learned weights move at most this per region over as many (1 = off)
    max_mask_step: 0.05              # a push changes the mask in force by at most this per region (1 = no limit)
    seed: 0
    niceness: 5                      # added to the nice value: when the CPU is short, camera and seqslam come first
    population_path: ""              # .npz population + learned mask; loaded at start, saved at shutdown
