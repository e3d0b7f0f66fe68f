"""ROS 2 transport of the shared-control node: DDS through Cyclone DDS (PyPI ``cyclonedds``)."""
