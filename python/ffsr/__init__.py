"""ffsr: singularity analysis and quasi-self-motion path planning for free-floating space
robots (planar n-link and spatial URDF arms), from Python.

A thin layer over the Rust library and the ``ffsr`` CLI's file formats: the same numbers,
the same validation messages. Angles are degrees at this interface (names end in ``_deg``),
lengths metres, masses kg, inertias kg m², times seconds.

>>> import ffsr
>>> robot = ffsr.Robot.paper()
>>> e = robot.eval(18.0, [-35.0, 27.0, -5.0])
>>> round(e.kappa, 6) > 0
True
>>> arm = ffsr.SpatialRobot.from_urdf("robot.urdf")  # doctest: +SKIP
>>> arm.eval([10, -70, 90, -110, 30, 0]).jacobian.shape  # doctest: +SKIP
(6, 6)
>>> p = ffsr.plan("paper")          # the paper's QSM study, like `ffsr plan`
>>> p.summary["completed"]
True

Bad input raises ``ValueError``; a plan that cannot start raises ``ffsr.PlanError`` (a plan
that stops on the way is a result: ``completed`` is False and ``stop_reason`` says why, as
in the CLI; ``plan(..., strict=True)`` raises ``PlanError`` instead).
"""

from ._ffsr import (
    Eval,
    EvalBatch,
    Plan,
    PlanError,
    Robot,
    SpatialEval,
    SpatialEvalBatch,
    SpatialPlan,
    SpatialRobot,
    Study,
    __version__,
    best_attitude,
    classify_pose,
    ik,
    mjcf,
    plan,
    singular_surface,
    urdf,
)
from ._study import study

__all__ = [
    "Eval",
    "EvalBatch",
    "Plan",
    "PlanError",
    "Robot",
    "SpatialEval",
    "SpatialEvalBatch",
    "SpatialPlan",
    "SpatialRobot",
    "Study",
    "__version__",
    "best_attitude",
    "classify_pose",
    "ik",
    "mjcf",
    "plan",
    "singular_surface",
    "study",
    "urdf",
]
