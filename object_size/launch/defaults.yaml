# object_size nodelet parameters (README.md lists every one with its range). Lengths in m, in the cloud frame.
up: [0.0, 0.0, -1.0]        # up in the cloud frame when up_frame is empty: -z of a camera looking straight down
max_tilt_deg: 45.0          # the table normal may be this far from up
voxel_leaf: 0.005
plane_distance: 0.01
min_height: 0.01
max_height: 0.5
cluster_tolerance: 0.02
min_cluster_size: 30
max_cluster_size: 200000
extent_low: 0.01
extent_high: 0.99
tf_timeout: 0.3
expected_rate: 5.0
# workspace_min: [-0.5, -0.5, 0.2]   # optional crop box, cloud frame
# workspace_max: [0.5, 0.5, 1.5]
# target_point: [0.5, 0.0, 0.0]      # optional: the cluster nearest this point (target_frame), else the largest
