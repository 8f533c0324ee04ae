"""Goals, suggestions and supervised goal-directed sequences (see docs/tasks.md)."""

from sati.tasks.checks import Check, Checks
from sati.tasks.goals import (
    COOL,
    GOAL_KINDS,
    WARM,
    AtPose,
    ClearRegion,
    Goal,
    InRegion,
    LineUp,
    ObjectPose,
    OnTop,
    OutOfRegion,
    PutInRegion,
    Region,
    SortByColour,
    TargetPoses,
    Tower,
    stack,
)
from sati.tasks.layout import Layout, Placed
from sati.tasks.plan import Plan, Step
from sati.tasks.planner import PlannerParams, plan
from sati.tasks.runner import Executed, RunnerReport, TaskRunner
from sati.tasks.suggest import Suggester, Suggestion, suggest
from sati.tasks.verify import VerifyParams
from sati.tasks.view import perceived

__all__ = [
    "COOL", "GOAL_KINDS", "WARM", "AtPose", "Check", "Checks", "ClearRegion", "Executed", "Goal", "InRegion",
    "Layout", "LineUp", "ObjectPose", "OnTop", "OutOfRegion", "Placed", "Plan", "PlannerParams", "PutInRegion",
    "Region", "RunnerReport", "SortByColour", "Step", "Suggester", "Suggestion", "TargetPoses", "TaskRunner",
    "Tower", "VerifyParams", "perceived", "plan", "stack", "suggest",
]
