# A set-point for the WSG50 driver's script/streaming modes; pos in mm, speed in mm/s.
string mode
float32 pos
float32 speed
