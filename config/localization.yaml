# AMCL with the course's Project 4 localization parameters (the course's localization.launch).
# Loaded into the amcl node's private namespace by launch/localization.launch; every parameter not set
# here keeps ROS amcl's default (project4.localization.config.AmclConfig).
use_map_topic: false
odom_model_type: diff-corrected
odom_alpha1: 0.01
odom_alpha2: 0.02
odom_alpha3: 0.01
odom_alpha4: 0.02
odom_alpha5: 0.005
laser_max_beams: 60
laser_max_range: 12.0
min_particles: 500
max_particles: 2000
kld_err: 0.05
kld_z: 0.99
laser_model_type: likelihood_field
laser_z_hit: 0.5
laser_z_short: 0.05
laser_z_max: 0.05
laser_z_rand: 0.5
laser_sigma_hit: 0.2
laser_lambda_short: 0.1
laser_likelihood_max_dist: 1.0
update_min_d: -0.05        # negative: update on every scan
update_min_a: -0.04
resample_interval: 1
transform_tolerance: 1.0
recovery_alpha_slow: 0.0   # recovery off, as in the course
recovery_alpha_fast: 0.0
initial_pose_x: -3.5
initial_pose_y: 12.0
initial_pose_a: 0.0
gui_publish_rate: 4.0
odom_frame_id: odom
base_frame_id: base_link
# ours (not the course's, not ROS amcl's): the lost regime after global_localization or a kidnap (config.py)
global_anneal_distance: 0.5         # [m] the tempered likelihood's power grows by 1 + travel / this while lost
global_tempering_step: 0.05         # [m] the lost-regime power holds per this much travel (skipped scans count)
global_hill_climb: true             # while lost, keep a roughened pose only where it fits the scan no worse
global_lost_particles: 20000        # particles kept while lost after global_localization (~10 per KLD bin here)
global_hypothesis_margin: 20.0      # [nats] while lost, drop a compact cluster this far below the best one's score
recovery_likelihood_power: 0.1      # tempered power's base after a strong injection (a kidnap; recovery is off here)
lost_injection_floor: 0.02          # while lost, the least share of sensor-reset poses in each resampling
