# Primesense Carmine of the GQ-CNN example piles (../shared/data/rgbd/gqcnn_primesense,
# calib/primesense/primesense.intr). No camera_to_table: the segmenter fits the board plane.
width: 640
height: 480
fx: 525.0
fy: 525.0
cx: 319.5
cy: 239.5
depth_scale: 0.001
