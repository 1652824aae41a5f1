"""The Autopilot on a ROS 1 robot stack (docs/ros.md): the ``curvitrack-ros`` node
(:mod:`curvitrack.ros.node`), our simulator as a node (:mod:`curvitrack.ros.sim_node`) and their
launch files (``curvitrack/ros/launch``). rospy is imported only when a node starts."""
