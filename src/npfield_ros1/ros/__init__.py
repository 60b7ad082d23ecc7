"""ROS 1 edge: message conversion and the node classes. The only subpackage that imports rospy.

Messages are converted to numpy / core dataclasses here and nowhere else; node classes
read their parameters into a core config, construct one core object and spin.
"""
