# Camera node: raw camera image -> processed SeqSLAM frame on /salience/frame.
camera_node:
  ros__parameters:
    input_topic: /camera/image_raw
    input_type: image            # image (sensor_msgs/Image) or compressed (sensor_msgs/CompressedImage)
    output_topic: /salience/frame
    frame_width: 64              # processed frame size in pixels (paper 48x16; OpenSeqSLAM 64x32)
    frame_height: 32
    patch_side: 8                # patch normalisation side in processed pixels (0 = off)
    roi: [0, 0, 0, 0]            # crop [x, y, width, height] in input pixels before resizing; width 0 = no crop
    input_depth: 100             # sensor-data (best effort) subscription queue depth
    max_pixels: 67108864         # refuse input images above this many pixels (8192 x 8192)
