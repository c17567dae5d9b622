"""
The algorithms, pure numpy/OpenCV (and the matcher's optional C kernels).

Preprocessing (``preprocess``), regions and masks (``regions``), SeqSLAM (``seqslam``), UCS
(``ucs``), the salience learner (``salience``) and evaluation (``evaluation``).

Functions validate their input and raise ValueError with the reason; options are keyword-only;
docstrings give units and the direction of every score. May import numpy, OpenCV and the
standard library only: never rclpy, message types or another layer of this package.
"""
