image: floor_texture.png
resolution: 0.05
origin: [-4.5, -13.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
kind: floor_texture
