"""ROS 2 adapters: nodes and rclpy message plumbing. Importing this needs rclpy."""
