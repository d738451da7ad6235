image: random_track_6_narrow.pgm
resolution: 0.05
origin: [-9.25, -10.35, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
start_pose: [6.920684, -0.88535, -1.363241]
direction: clockwise
