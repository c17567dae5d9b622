# SeqSLAM node: processed frames -> matched template indices on place_match (names relative to the namespace).
# These defaults won on Nordland summer<->winter (README, "Choosing the defaults").
seqslam_node:
  ros__parameters:
    frame_topic: salience/frame
    input_timeout: 5.0           # s (steady): /diagnostics ERROR when no frames came for this long (0 = never)
    mode: localise               # localise: match against the loaded map; map: loop closure (match, then add)
    reference_frames: 0          # localise without map_path: the first N frames become the map (0 = none)
    exclude_recent: 50           # map mode: the most recent templates never matched (frames)
    ds: 20                       # sequence length in frames
    vmin: 0.8                    # slowest route speed ratio searched (templates per frame)
    vmax: 1.25                   # fastest route speed ratio searched
    contrast_window: 10          # local contrast enhancement window (templates)
    contrast_std_floor: 0.1      # local std floor, fraction of the column's median local std
    exclusion_radius: 10         # templates either side of the best match skipped for the runner-up
    offsets_deg: [0.0]           # horizontal comparison offsets; [0.0, 180.0] for panoramas
    search_radius: 0             # > 0: when localised, search only this many templates either side of the prediction
    track_threshold: 0.3         # a match scoring at least this keeps the robot localised (local search)
    match_threshold: 0.3         # accept a match when its score (distinctiveness margin) >= this
    template_learning: false     # true: store a frame only if no template is within novelty_threshold
    novelty_threshold: 0.3       # patch std units (mean |difference|) for template learning
    mask_rows: 3
    mask_cols: 6
    mask: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    mask_file: ""                # .npy or .yaml region weights; overrides mask when set
    map_path: ""                 # .npz template map: loaded at start, saved on request and at shutdown
    map_load_failure: refuse     # map_path exists but is unreadable: refuse (exit with the reason) or empty
    map_save_period: 0.0         # s between saves of a changed map to map_path (0 = only on request and at shutdown)
    pose_topic: ""               # template poses (ground_truth/pose, odometry, ...), paired by stamp; "" = none
    pose_type: pose              # pose | odometry | navsatfix
    pose_tolerance: 0.05         # s between a frame's stamp and its pose's
    pose_sigma_floor: 0.5        # m: place_match/pose's smallest position standard deviation
