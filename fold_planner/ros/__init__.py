"""ROS 2 layer of fold_planner: the only package that imports rclpy and message types."""
