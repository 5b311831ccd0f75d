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
``symbol``
    one of ``case.symbols`` symbols, chosen by a speech act (Table 1's moves, then one
    speech action per symbol) and given no meaning in advance: the robot perceiving the
    speaker sees it, as a move is seen; nothing to answer, no adjustment function. It
    stands until it expires (``case.request_lifetime``) or the speaker says another.

Who hears a message (``hearers``):

``addressee``
    requests only: the robot the speaker perceives when it speaks, the request's addressee
    (the default of a request).
``range``
    every robot within ``case.hearing_range`` mm of the speaker while the message stands
    (distances at the hearer's observation).
``all``
    every robot (the default of a move: the robot perceiving the speaker sees its move).
``nobody``
    no message (the only value, and the default, of ``none``).

A hearer of a request answers it with the action adjustment function; a request heard by
several robots is answered by each, and the speaker's ``HEARD`` is the latest answer given
(robots decide in the order of their numbers). A robot that hears several messages sees
one: the one of the robot it perceives, else the nearest speaker's
(:func:`bodyexp.model.loop.sensing.perceive_among`).

With ``answer = True`` (requests only) the speaker perceives the answer to its latest
request as one more factor of its message feature: none yet, accepted or refused.
"""

from __future__ import annotations

from dataclasses import dataclass

MESSAGES = ("request", "move", "none", "symbol")
HEARERS = ("addressee", "range", "all", "nobody")
#: Who may hear each kind of message; the first is its default.
HEARERS_OF = {"request": ("addressee", "range", "all"), "move": ("all", "range"),
              "none": ("nobody",), "symbol": ("all", "range")}  # fmt: skip
#: The most symbols a symbol scheme has (``case.symbols``).
MAX_SYMBOLS = 8
#: The kinds of message a speech act makes.
SPOKEN = ("request", "symbol")


@dataclass(frozen=True)
class Scheme:
    """A communication scheme (a case of the experiments)."""

    #: The case's name: the value of ``case.name``, a column of the results database.
    name: str
    #: One line: what the robots say.
    title: str
    #: What a message carries (one of :data:`MESSAGES`).
    message: str
    #: Whether the robots have speech actions (one request per move: Table 1's 5..9; or
    #: one per symbol).
    speech: bool
    #: Whether the speaker perceives the answer to its latest request.
    answer: bool = False
    #: Who hears a message (one of :data:`HEARERS`; "" = the message's default).
    hearers: str = ""
    #: Where it comes from: the paper's sentence, or what it adds to the paper.
    source: str = ""
    #: How figures draw it: a matplotlib colour and marker.
    colour: str = "tab:gray"
    marker: str = "o"

    def __post_init__(self) -> None:
        if self.message not in MESSAGES:
            raise ValueError(f"scheme {self.name}: message = {self.message!r} is not allowed: "
                             f"one of {', '.join(MESSAGES)}")  # fmt: skip
        if self.speech != (self.message in SPOKEN):
            raise ValueError(f"scheme {self.name}: speech actions go with request or symbol "
                             "messages")  # fmt: skip
        if self.answer and self.message != "request":
            raise ValueError(f"scheme {self.name}: only a request has an answer to perceive")
        allowed = HEARERS_OF[self.message]
        if self.hearers == "":
            object.__setattr__(self, "hearers", allowed[0])
        if self.hearers not in allowed:
            raise ValueError(f"scheme {self.name}: hearers = {self.hearers!r} is not allowed for "
                             f"a {self.message} message: one of {', '.join(allowed)}")  # fmt: skip

    def message_values(self, symbols: int = 0) -> int:
        """Values of the message feature of a robot's state (``symbols``: the vocabulary of
        a symbol scheme, ``case.symbols``)."""
        if self.message == "none":
            return 1
        if self.message == "symbol":
            return self._vocabulary(symbols) + 1  # a symbol, or none
        return 6 * (3 if self.answer else 1)  # five moves or none; x (none, accepted, refused)

    def n_actions(self, symbols: int = 0) -> int:
        """Table 1's five moves, and a request for each with speech (or one speech act
        per symbol of a symbol scheme)."""
        if self.message == "symbol":
            return 5 + self._vocabulary(symbols)
        return 10 if self.speech else 5

    def _vocabulary(self, symbols: int) -> int:
        if not 2 <= symbols <= MAX_SYMBOLS:
            raise ValueError(f"scheme {self.name}: its symbols = {symbols} (case.symbols) must "
                             f"be 2..{MAX_SYMBOLS}")  # fmt: skip
        return symbols
