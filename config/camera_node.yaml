# Camera node: raw camera image -> processed SeqSLAM frame on salience/frame (names relative to the namespace).
camera_node:
  ros__parameters:
    input_topic: image_raw       # remap as usual: -r image_raw:=/my_camera/image_raw
    input_type: image            # image (sensor_msgs/Image) or compressed (sensor_msgs/CompressedImage)
    output_topic: salience/frame
    frame_width: 64              # processed frame size in pixels, fixed while running (paper 48x16; OpenSeqSLAM 64x32)
    frame_height: 32
    patch_side: 8                # patch normalisation side in processed pixels (0 = off)
    roi: [0, 0, 0, 0]            # crop [x, y, width, height] in input pixels before resizing; width 0 = no crop
    input_depth: 100             # camera subscription queue depth (best effort; qos_overrides can make it reliable)
    max_pixels: 67108864         # refuse input images above this many pixels (8192 x 8192)
    input_timeout: 5.0           # s (steady): /diagnostics ERROR when no images came for this long (0 = never)
