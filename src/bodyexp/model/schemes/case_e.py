"""Case E: case A's requests, heard by every robot within range.

In case A a request is addressed to one robot, the one the speaker perceives. Here it is
spoken aloud: every robot within ``case.hearing_range`` of the speaker hears it while it
stands, and each answers it with the action adjustment function at its own decisions, as
an addressee does (several may obey one request). With two robots it is case A whenever
the robots are within range, and no message at all when they are not.
"""

from .base import Scheme

SCHEME = Scheme(
    name="E",
    title="requests heard by every robot within case.hearing_range, each answering",
    message="request",
    speech=True,
    hearers="range",
    source="not in the paper: case A's requests, heard by every robot in range",
    colour="tab:brown",
    marker="v",
)
