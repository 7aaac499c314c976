"""rclpy message classes by ROS type name ('geometry_msgs/msg/Vector3'), imported on demand."""
import importlib


class RclpyTypes(dict):
    """A {type name: class} mapping that imports each generated message module once."""

    def __missing__(self, name):
        package, kind, cls = name.split('/')
        value = getattr(importlib.import_module(f'{package}.{kind}'), cls)
        self[name] = value
        return value
