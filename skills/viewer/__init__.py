"""The browser viewer (viser): a live or recorded execution, from its records."""
from skills.viewer.models import PlanSummary, TaskSummary, Transition
from skills.viewer.server import RunHandle, Viewer
from skills.viewer.state import Timeline, ViewState

__all__ = ["PlanSummary", "RunHandle", "TaskSummary", "Timeline", "Transition", "ViewState", "Viewer"]
