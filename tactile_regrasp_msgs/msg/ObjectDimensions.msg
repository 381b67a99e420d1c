# Size and pose of the target object on the table, measured from an RGB-D point cloud.
std_msgs/Header header           # target frame and stamp of the cloud it came from
float64 length                   # m, along the principal axis
float64 width                    # m, across it, in the table plane
float64 height                   # m, top of the object above the table
geometry_msgs/Pose pose          # geometric centre at half height; x along the principal axis, z along the table normal (up)
float64[4] table_plane           # a, b, c, d of a x + b y + c z + d = 0 in header.frame_id, normal pointing up
uint32 num_points                # points in the object cluster
