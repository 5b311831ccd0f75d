"""Case A, the paper's proposed method: a robot may ask the robot it perceives to change
its speed or direction, and each robot decides whether to obey a request with the action
adjustment function."""

from .base import Scheme

SCHEME = Scheme(
    name="A",
    title="requests: 'please do move k', weighed by the receiver's Q-values",
    message="request",
    speech=True,
    source="Table 1: actions of the body and speech acts; Fig. 5: the action adjustment function",
    colour="tab:red",
    marker="o",
)
