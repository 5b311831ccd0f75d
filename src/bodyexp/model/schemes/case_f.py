"""Case F: learned symbols. A speech act emits one of ``case.symbols`` symbols that carry no
meaning given in advance; the robot perceiving the speaker sees the last symbol it said
in its state (as case B's robots see a move), and learns what, if anything, to make of
it. No request, no adjustment function: whatever a symbol comes to mean, the robots
learn it with the paper's SMDP Q-learning over the larger state."""

from .base import Scheme

SCHEME = Scheme(
    name="F",
    title="learned symbols: one of case.symbols symbols, no meaning given, seen as a move is",
    message="symbol",
    speech=True,
    source="this project: emergent communication (learned symbols) beside the paper's "
    "designed speech acts",
    colour="tab:olive",
    marker="P",
)
