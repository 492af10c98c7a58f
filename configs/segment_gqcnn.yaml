# The GQ-CNN overhead Primesense piles (../shared/data/rgbd/gqcnn_primesense): camera straight
# down on a green board, no camera_to_table (the board plane is fitted). The workspace keeps the
# board and leaves out the robot and the clutter around it (fitted table frame: origin under the
# camera, x along the image x, y against the image y).
#   pilegrasp segment --config configs/segment_gqcnn.yaml --color color_0.png --depth depth_0.npy \
#     --camera configs/cameras/primesense_overhead.yaml --out DIR
extends: segment_paper.yaml
pipeline:
  segmenter:
    plugin: table_watershed
    params:
      table: fit
      workspace: [-0.35, 0.35, 0.0, 0.40]   # m, table frame (the camera is tilted ~13 deg: the origin is 0.16 m off the board centre)
