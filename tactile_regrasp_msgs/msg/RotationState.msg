# The rotation detector's verdict on one tactile frame; one message per processed frame.
std_msgs/Header header           # stamp and frame_id of the tactile image it came from
uint8 NO_CONTACT=0
uint8 CONTACT=1                  # touching, not yet stable
uint8 STABLE=2                   # stable contact, no rotation onset
uint8 ROTATING=3                 # rotation onset detected; angle is being measured
uint8 TRANSLATING=4              # translational slip
uint8 LOSING_CONTACT=5           # the contact area collapses (release, lift-off, sliding out): angle held, unstable not raised
uint8 state
bool unstable                    # ROTATING and |angle| >= rotation_threshold in ~unstable_frames (2) frames in a row, one way; latched until reset
float64 angle                    # rad, signed (positive = about +z of the sensor optical frame), since stable contact
float64 direction_confidence     # 0..1, majority fraction of the vote (1 = unanimous)
geometry_msgs/Point center_of_rotation   # pixels (x, y), z = 0
geometry_msgs/Vector3 translation        # pixels (x, y), mean contact-marker shift since stable contact, z = 0
uint8 METHOD_NONE=0
uint8 METHOD_MARKERS=1
uint8 METHOD_CONTOUR=2
uint8 method                     # what produced angle
uint32 markers_tracked           # markers with a match in this frame
uint32 contact_markers           # of those, inside the contact
float64 contact_area             # pixels^2
time contact_stamp               # when contact began (zero if none)
time stable_stamp                # when stable contact was reached (zero if not yet)
time onset_stamp                 # when rotation onset was detected (zero if none)
bool reference_in_contact        # the reference (the free gel every frame is compared with) looks pressed: taken while
                                 # something touched (a start or a reset in contact); retaken when the gel comes free
