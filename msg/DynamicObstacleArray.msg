# All obstacles of one tracker (or simulator) cycle, as costmap_converter/ObstacleArrayMsg.
std_msgs/Header header
DynamicObstacle[] obstacles
