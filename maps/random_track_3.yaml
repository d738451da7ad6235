image: random_track_3.pgm
resolution: 0.05
origin: [-8.35, -8.15, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
start_pose: [1.58812, 7.825319, 2.590542]
direction: counterclockwise
