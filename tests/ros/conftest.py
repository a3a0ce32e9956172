"""The ROS tests' graph file is made for ``petriflow deploy`` with a bag the test makes:
it is not a test module to collect."""

collect_ignore = ["scan_graph.py"]
