"""The timed motion in the forms ROS 2 users run and record, with no ROS installation: a
``control_msgs/action/FollowJointTrajectory`` goal (YAML, :func:`write_ros2_goal`) and a rosbag2
(:func:`write_bag`, written with the ``rosbags`` library: MCAP or SQLite 3), both from the samples of
:func:`joint_trajectory`."""

from repik.export.bag import BAG_STORAGES, DEFAULT_TOPIC, write_bag
from repik.export.ros2 import JointTrajectory, goal_yaml, joint_trajectory, write_ros2_goal

__all__ = [
    "BAG_STORAGES",
    "DEFAULT_TOPIC",
    "JointTrajectory",
    "goal_yaml",
    "joint_trajectory",
    "write_bag",
    "write_ros2_goal",
]
