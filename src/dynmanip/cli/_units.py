"""Units of the task components, for the CLI's labels: m/s^2, rad/s^2 or both."""

from __future__ import annotations

__all__ = ["describe_task", "radius_unit", "task_units"]


def task_units(task_axes) -> tuple[str, str]:
    """(unit of the task accelerations, of the task positions), for labels."""
    from ..robot import is_angular

    angular = [is_angular(name) for name in task_axes]
    if any(angular) and all(angular):
        return "rad/s^2", "rad"
    if any(angular):
        return "m/s^2 | rad/s^2", "m | rad"
    return "m/s^2", "m"


def describe_task(task_axes) -> str:
    """``x, y, z (m/s^2); rz (rad/s^2)``: the task components and their units."""
    from ..robot import is_angular

    linear = [a for a in task_axes if not is_angular(a)]
    angular = [a for a in task_axes if is_angular(a)]
    parts = [f"{', '.join(linear)} (m/s^2)"] if linear else []
    parts += [f"{', '.join(angular)} (rad/s^2)"] if angular else []
    return "; ".join(parts)


def radius_unit(robot) -> str:
    """The unit of r* for ``robot``'s task: "weighted units" under a task_scale."""
    if getattr(robot, "task_scale", None) is not None:
        return "(weighted units)"
    return task_units(robot.task_axes)[0]
