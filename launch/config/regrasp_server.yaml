# regrasp_server parameters for the lab and the simulated lab (regrasp_actions/README.md lists every one with its
# range). The paper's protocol: lift 5 cm, hold 3 s, lift 3 cm more, hold 5 s.
lift_height: 0.05
extra_lift: 0.03
first_hold: 3.0
final_hold: 5.0
lift_speed: 0.02          # m/s: 0.8 mm per GelSight frame at 25 fps
approach_height: 0.05
approach_speed: 0.10
descend_speed: 0.03
force: 30.0               # N
rotation_threshold: 0.0873  # rad (5 deg)
finger_margin: 0.015
grasp_height: 0.0
settle_timeout: 5.0
blackout_timeout: 0.5
direction_sign: 0         # from tf: tool0 -> gelsight_optical_frame
