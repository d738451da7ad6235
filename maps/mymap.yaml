image: slam_map.pgm
resolution: 0.05
origin: [-4.5, -13.5, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
start_pose: [-3.5, 12.0, 0.0]
direction: clockwise
floor_texture: floor_texture.yaml
