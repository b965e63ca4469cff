"""The dance: its schema, its YAML loading and its validation against the model."""

from adonis_drake.tasks.schema import Goal, Subtask, Task
from adonis_drake.tasks.validation import (
    DEFAULT_TASK_PATH,
    check_goals_outside_body,
    check_reachability,
    load_task,
    model_limits_deg,
    validate_joint_angles,
    validate_task,
)
from adonis_drake.tasks.yaml_loading import TaskError, load_yaml_typed

__all__ = ["DEFAULT_TASK_PATH", "Goal", "Subtask", "Task", "TaskError", "check_goals_outside_body",
           "check_reachability",
           "load_task", "load_yaml_typed", "model_limits_deg", "validate_joint_angles", "validate_task"]
