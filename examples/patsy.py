"""The design sketch as a graph file: a planner hands activity on to a follower."""

from petriflow import Event, Graph, Input, Node, Output, node


class Pose:
    """A goal pose."""


class Path:
    """A planned path."""


@node
def goals() -> Pose:
    """Publish the current goal."""
    return Pose()


class PathPlanner(Node):
    goal = Input(Pose)
    path = Output(Path, emits="maybe")  # ⊥ while no path is found: the planner stays active
    no_path = Event(triggered_by="process")

    def process(self, goal):
        return Path()


class PathFollower(Node):
    path = Input(Path)

    def process(self, path):
        return None


graph = Graph("patsy", level="afg")
source = graph.add(goals, "goals")
planner = graph.add(PathPlanner, "planner", active=True)
follower = graph.add(PathFollower, "follower")
graph.connect(source.out, planner.goal)
graph.connect(planner.path, follower.path, active=True)
