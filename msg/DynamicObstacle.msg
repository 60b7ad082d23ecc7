# One tracked (or simulated) moving obstacle. The first six fields are named and typed as
# in costmap_converter/ObstacleMsg, so teb_local_planner users can map one onto the other;
# length and width add the obstacle's box (a walker's footprint) along and across its
# orientation.
std_msgs/Header header                         # frame of polygon, orientation and velocities (normally map)

geometry_msgs/Polygon polygon                  # outline in header.frame_id [m]; one point for a point obstacle
float64 radius                                 # circumscribed radius [m]
int64 id                                       # stable track id (-1: none)
geometry_msgs/Quaternion orientation           # yaw of the length axis
geometry_msgs/TwistWithCovariance velocities   # linear.x/y [m/s] in header.frame_id, covariance row-major 6x6

float64 length                                 # box size along the orientation [m]
float64 width                                  # box size across it [m]
