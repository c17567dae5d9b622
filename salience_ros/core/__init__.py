"""Pure numpy/OpenCV algorithms: preprocessing, regions and masks, SeqSLAM, evaluation. No ROS."""
