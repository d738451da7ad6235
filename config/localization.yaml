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
# ours (not the course's, not ROS amcl's; particle_filter.py). The offline figures in these comments count a
# run as converged once it holds for 1 s (tools/eval_localization --hold 1; its default now holds to the end of
# the drive, as the real-node check does, which gives less at the mirror starts: docs/BENCHMARKS.md, session 10).
# While lost after global_localization or a
# kidnap the scan likelihood is tempered, (prod_k pz_k)^power: the power is global_likelihood_power times
# 1 + (metres driven) / global_anneal_distance, an update that covers more than global_tempering_step metres
# (scans skipped by a busy node) counts in proportion, and the roughened poses climb the likelihood
# (global_hill_climb). Offline, 10 starts spread over the lap at 2 m/s (tools/eval_localization
# --scenario global --spread-starts --speed 2.0 --laps 0.3): converged within 5 m in 9 of 10 (8 without
# these; the 10th after 5.15 m instead of 7.6 m); with the real nodes on a loaded machine
# (tools/eval_amcl_recovery --seeds 10): 8 of 10 (anneal 1.0 m without the hill climb: 5 of 10; with it,
# anneal 1.0 m: 1 of the first 4, 0.25 m: 6 of 10). Not the defaults: in Wean Hall's repeating corridor the anneal commits to an alias
# 6.4 m off (test/replay/test_replay_wean.py).
global_anneal_distance: 0.5
global_tempering_step: 0.05
global_hill_climb: true
# After global_localization the filter keeps 20000 particles while lost (2000 are ~1 per KLD bin over the
# course's 115 m^2 of free space: the first resampling of the 50000 uniform poses often left no particle
# within 0.5 m / 0.2 rad of the true pose). Offline at the real-node runs' start places (tools/eval_localization
# --scenario global --seeds 10 --speed 2.0 --spread-starts --laps 0.3 --start 3.57 --start-step 5.8, seeds
# 0-19): 18 of 20 within 5 m (5000: 14 of 20); both misses start at (3.5, 9.0) heading south, where the
# track's 180-degree mirror image (about (3.5, 2.0)) sees the same scans for 5.5 m; they converge at 6.5 m.
global_lost_particles: 20000
# While lost, the compact clusters are scored by the sum of their best particle's fit (sum over the beams
# of log pz, per 0.05 m of travel; localization/hypotheses.py): a cluster 20 nats below the best is dropped
# and the estimate is the best one's cluster. The tempered weights keep rivals alive, but a mode's mass
# follows its particles' average fit, not its peak: at (3.5, 9.0) heading south the left corridor heading
# north (the rotation about (0, 2.0); untempered log-likelihood ratio 48 at 5 m) gained mass from 35 to 72 %
# while the true mode fitted better on every scan. Offline at that start 7 of 10 within 5 m (without: 2 of 10;
# the misses are the in-corridor mirror about (3.5, 2.0), whose peak fit stays within 0.3 nats of the truth's
# for 6.5 m: a tie by geometry); at the real-node runs' 20 start places 20 of 20 (without: 18 of 20).
# Real nodes (tools/eval_amcl_recovery --seeds 10, 2026-12-13): 9, 8, 8, 10 of 10 (before: 7, 8, 8); the
# misses are the two starts in in-corridor mirror stretches (seeds 1 and 7, in 2 of the 4 runs) and once seed 8.
# The ceiling there (tools/alias_evidence, 2026-12-13: untempered 60-beam log-likelihood ratio of the true path
# against the best rigid rival, sim noise): seed 1's start is told from its mirror after 7.05 m, seed 7's after
# 6.10 m; the other 8 real-node starts within 1.5 m (seed 6: 4.3 m). No filter can be sure at seeds 1 and 7
# within 5 m: 9 of 10 needs one of those two coin flips to fall right.
global_hypothesis_margin: 20.0
# From an injection of probability recovery_power_fraction (0.2) on, a lost episode's tempered power has the
# base recovery_likelihood_power instead of global_likelihood_power (times the same anneal factor). About half
# the kidnaps reach 0.2; no false loss of the tracking filter did (0.100-0.147). The first scans after a kidnap
# tell the true place from the track's 180-degree mirror; at 0.02 their evidence counted for little, and the
# two modes shared the weight for 6-7 m (docs/BENCHMARKS.md, AMCL, session 7). With this file's recovery off
# (recovery_alpha_* 0) there is no kidnap injection (1 - w_fast / w_slow stays 0), so this power never engages;
# it acts only where a launch turns recovery on.
recovery_likelihood_power: 0.1
# While lost (after a kidnap's injection or global_localization) each resampled particle is a random
# (sensor-reset) pose with probability at least lost_injection_floor: amcl's 1 - w_fast / w_slow stops once the
# old cloud fits again. In a corridor every along-track place fits until the corridor's end comes into range,
# and by then the poses injected at the kidnap had died out in the resamplings; after global_localization the
# true place's poses died out the same way although the hypothesis scores put it ahead. With this file's
# recovery off it acts only after global_localization. Real nodes (tools/eval_amcl_recovery, docs/BENCHMARKS.md,
# AMCL, sessions 8 and 9): seed 9's kidnap alone back after 2.00-6.02 s (4 of 9 runs over 5 s) without, 2.12-4.77 s
# (8 of 8 within 5 s) with 0.02; seed 2's global localization from (3.5, 3.3) heading south within 5 m in 2 of 6
# runs without it after global_localization, 10 of 11 with it (and hypothesis scores that remember the rivals
# they dropped). Global localization overall hardly changed: 87 % of seeds within 5 m, against 83 %.
lost_injection_floor: 0.02
