"""Case D: case A's requests, and the speaker perceives their answer.

The paper's robots ask without ever learning whether they were obeyed: a refused request
and an accepted one look the same to the speaker. Here the answer to a robot's latest
request (none yet, accepted, refused) is one more factor of its message feature, so the
speaker can learn in which situations asking pays. Everything else is case A's: the same
speech acts, addressee, lifetime and action adjustment function.
"""

from .base import Scheme

SCHEME = Scheme(
    name="D",
    title="requests whose answer the speaker perceives (accepted, refused, none yet)",
    message="request",
    speech=True,
    answer=True,
    source="not in the paper: case A, with the request's answer in the speaker's state",
    colour="tab:purple",
    marker="D",
)
