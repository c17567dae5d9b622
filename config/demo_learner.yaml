# The learner's settings for the bundled bag (salience-ros demo): its 300 query frames are few, so a
# 100-frame validation window leaves 200 to train on, and the first push may come after 50 iterations.
learner_node:
  ros__parameters:
    validation_frames: 100
    min_training_frames: 50
