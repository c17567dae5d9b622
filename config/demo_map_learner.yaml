# The learner's settings for a short loop in map mode (salience-ros run -p mode:=map --learn 1
# --supervision loop-closure on a route driven twice, 300 frames a pass): the guard blends towards
# the salience of the frames' order (salience_source: adjacency: a frame against the two before it
# and the frames the matcher meets; no loop closure needed to learn it), a 50-frame validation
# window, pushes from 50 frames, steps of up to 0.25, and a loop closure needs 3 accepted
# neighbours each side on its line (not 5), so that closures, and the first push, come sooner
# (docs/salience.md, map mode over many demo worlds).
learner_node:
  ros__parameters:
    salience_source: adjacency
    validation_frames: 50
    min_training_frames: 50
    max_mask_step: 0.25
    confident_neighbours: 3
