# regrasp_server overrides for the fault matrix (fault_matrix.test): the same protocol with shorter holds and a
# faster approach, so that nine faulted goals and a fresh one fit in a few minutes. The lift speed, the
# thresholds and every timeout stay as in config/regrasp_server.yaml.
approach_speed: 0.2
descend_speed: 0.05
place_speed: 0.04
first_hold: 1.0
final_hold: 1.0
extra_lift: 0.01
