"""What a communication scheme declares: the interface every case implements.

A scheme is a value: its name (the setting ``case.name`` and the stored column), what its
robots may say, what a message carries and who perceives it, how a request is answered,
and what the speaker perceives back. The compiled trial loop reads these declarations
from the parameter vector (:func:`bodyexp.model.loop.layout.pack`) and never a case's name, so
a scheme that combines them anew is one module and one line in :mod:`.registry`.

Message kinds (what a receiver perceives as the message feature of its state):

``none``
    no message: the feature has one value.
``request``
    the speaker's speech act "please do move k", addressed to the robot it perceives
    when it speaks; the addressee perceives it (one of the five moves, or none) and
    answers it with the action adjustment function (``adjustment.rule``). A move of the
    speaker withdraws it; it lives ``case.request_lifetime`` steps (0: until withdrawn).
``move``
    the robot's latest move, broadcast: the robot perceiving the speaker sees it, as
    information; no request, nothing to answer. It lives ``case.request_lifetime`` steps.

With ``answer = True`` (requests only) the speaker perceives the answer to its latest
request as one more factor of its message feature: none yet, accepted or refused.
"""

from __future__ import annotations

from dataclasses import dataclass

MESSAGES = ("request", "move", "none")


@dataclass(frozen=True)
class Scheme:
    """A communication scheme (a case of the experiments)."""

    #: The case's name: the value of ``case.name``, a column of the results database.
    name: str
    #: One line: what the robots say.
    title: str
    #: What a message carries (one of :data:`MESSAGES`).
    message: str
    #: Whether the robots have speech actions (one request per move: Table 1's 5..9).
    speech: bool
    #: Whether the speaker perceives the answer to its latest request.
    answer: bool = False
    #: Where it comes from: the paper's sentence, or what it adds to the paper.
    source: str = ""
    #: How figures draw it: a matplotlib colour and marker.
    colour: str = "tab:gray"
    marker: str = "o"

    def __post_init__(self) -> None:
        if self.message not in MESSAGES:
            raise ValueError(f"scheme {self.name}: message = {self.message!r} is not allowed: "
                             f"one of {', '.join(MESSAGES)}")  # fmt: skip
        if self.speech != (self.message == "request"):
            raise ValueError(f"scheme {self.name}: speech actions go with request messages")
        if self.answer and self.message != "request":
            raise ValueError(f"scheme {self.name}: only a request has an answer to perceive")

    @property
    def message_values(self) -> int:
        """Values of the message feature of a robot's state."""
        if self.message == "none":
            return 1
        return 6 * (3 if self.answer else 1)  # five moves or none; x (none, accepted, refused)

    @property
    def n_actions(self) -> int:
        """Table 1's five moves, and a request for each with speech."""
        return 10 if self.speech else 5
