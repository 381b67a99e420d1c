# Gripper state as the WSG50 driver reports it; widths in mm, speed in mm/s, forces in N.
string status
float32 width
float32 speed
float32 acc
float32 force
float32 force_finger0
float32 force_finger1
